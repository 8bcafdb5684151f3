"""Identification data files: a motion and the motor torques measured along it, as CSV.

Two layouts, told apart by their header (a header row is required; column order is free, other
columns are ignored):

* **platform**: ``t, x, y, z, vx, vy, vz, ax, ay, az, tau1, tau2, tau3`` — time [s], the platform's
  position [m], velocity [m/s] and acceleration [m/s²], the motor torques [N·m]
  (``delta-pin control -o`` writes these, with unit suffixes: ``t_s, x_m, vx_m_s, ax_m_s2, tau1_Nm``);
* **motors**: ``t, theta1, theta2, theta3, tau1, tau2, tau3`` — the motor angles [rad] as the
  encoders read them (θ_encoder; the robot's ``encoder_offsets`` are added), optionally with their
  rates ``dtheta1..3`` [rad/s] and accelerations ``ddtheta1..3`` [rad/s²]. Missing rates or
  accelerations are **differentiated**: second-order central differences in time
  (``numpy.gradient`` with ``edge_order=2``, unequal steps allowed), θ̇ from θ and θ̈ from θ̇ — fine
  for smooth, densely sampled logs; filter noisy encoder data before (a derivative amplifies noise).

Every name is also accepted with its unit suffix (``t_s``, ``x_m``, ``vx_m_s``, ``ax_m_s2``,
``theta1_rad``, ``dtheta1_rad_s``, ``ddtheta1_rad_s2``, ``tau1_Nm``) and the motor angles as
``motor1_rad`` etc. (the names ``torques`` and ``cycle`` write). When both layouts are present the
platform one is used.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..calibrate.measurements import read_table
from ..errors import InvalidParametersError
from ..kinematics import JointMotion, joint_motion
from ..params import DeltaParams
from .states import motion_from_motors

PLATFORM_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "tau1", "tau2", "tau3")
MOTOR_COLUMNS = ("t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3")
RATE_COLUMNS = ("dtheta1", "dtheta2", "dtheta3")
ACCEL_COLUMNS = ("ddtheta1", "ddtheta2", "ddtheta3")

_SUFFIX = {"t": "_s", "x": "_m", "y": "_m", "z": "_m", "vx": "_m_s", "vy": "_m_s", "vz": "_m_s", "ax": "_m_s2",
           "ay": "_m_s2", "az": "_m_s2", **{f"tau{i}": "_Nm" for i in (1, 2, 3)},
           **{f"theta{i}": "_rad" for i in (1, 2, 3)}, **{f"dtheta{i}": "_rad_s" for i in (1, 2, 3)},
           **{f"ddtheta{i}": "_rad_s2" for i in (1, 2, 3)}}
_ALIASES = {**{f"theta{i}": (f"motor{i}_rad",) for i in (1, 2, 3)},
            **{f"dtheta{i}": (f"motor{i}_rad_s",) for i in (1, 2, 3)},
            **{f"ddtheta{i}": (f"motor{i}_rad_s2",) for i in (1, 2, 3)}}


@dataclass(frozen=True)
class TorqueData:
    """A measured motion and its motor torques.

    Attributes:
        t: (N,) [s]; joints: the joint motion; tau: (N, 3) [N·m]; layout: ``"platform"`` or ``"motors"``;
        differentiated: what was differentiated (``""``, ``"rates and accelerations"`` or ``"accelerations"``).
    """

    t: np.ndarray
    joints: JointMotion
    tau: np.ndarray
    layout: str
    differentiated: str = ""

    def __len__(self) -> int:
        return int(self.t.size)


def _spellings(name: str) -> tuple[str, ...]:
    return (name, name + _SUFFIX.get(name, ""), *_ALIASES.get(name, ()))


def _find(columns: dict[str, np.ndarray], names: tuple[str, ...]) -> list[np.ndarray | None]:
    """Each of ``names``' column under the first of its spellings the file has, or None."""
    return [next((columns[s] for s in _spellings(name) if s in columns), None) for name in names]


def _stack(found: list[np.ndarray | None]) -> np.ndarray:
    return np.stack([c for c in found if c is not None], axis=-1)


def load_data(path: str | Path, params: DeltaParams, *, min_samples: int = 1, label: str = "DATA") -> TorqueData:
    """Read an identification file (see the module docstring) for the robot ``params``.

    Raises:
        InvalidParametersError: missing columns (naming them and both layouts), non-finite values, times not
            strictly increasing, fewer than ``min_samples`` rows (naming how many are needed).
        UnreachableError, SingularConfigurationError: a sample the kinematics cannot place.
    """
    path = Path(path)
    # only the columns of the two layouts are read (and must be finite numbers): other columns are ignored
    known = dict.fromkeys(s for name in (*PLATFORM_COLUMNS, *MOTOR_COLUMNS, *RATE_COLUMNS, *ACCEL_COLUMNS)
                          for s in _spellings(name))
    columns = read_table(path, (), tuple(known), what=label)
    plat = _find(columns, PLATFORM_COLUMNS)
    mot = _find(columns, MOTOR_COLUMNS)
    if all(k is not None for k in plat):
        layout, found = "platform", plat
    elif all(k is not None for k in mot):
        layout, found = "motors", mot
    else:
        missing_p = [n for n, k in zip(PLATFORM_COLUMNS, plat, strict=True) if k is None]
        missing_m = [n for n, k in zip(MOTOR_COLUMNS, mot, strict=True) if k is None]
        raise InvalidParametersError(
            f"{label} {path} lacks columns: the platform layout needs {', '.join(missing_p)}, the motor layout "
            f"{', '.join(missing_m)} (columns of either found: {', '.join(columns) or 'none'})", "data",
            list(columns))
    cols = _stack(found)
    n = len(cols)
    if n < min_samples:
        raise InvalidParametersError(f"{label} {path} has {n} samples; the identification needs at least "
                                     f"{min_samples} (one per identified parameter)", "samples", n)
    t = cols[:, 0]
    if n > 1 and not np.all(np.diff(t) > 0.0):
        k = int(np.argmax(~(np.diff(t) > 0.0)))
        raise InvalidParametersError(f"{label} {path}: the times must increase strictly, but line {k + 3} has "
                                     f"t = {t[k + 1]:g} s after {t[k]:g} s", "t", float(t[k + 1]))
    tau = cols[:, -3:]
    if layout == "platform":
        jm = joint_motion(params, cols[:, 1:4], cols[:, 4:7], cols[:, 7:10], times=t)
        return TorqueData(t=t, joints=jm, tau=tau, layout=layout)
    theta = np.asarray(params.arm_angles(cols[:, 1:4]))
    rates = _find(columns, RATE_COLUMNS)
    accels = _find(columns, ACCEL_COLUMNS)
    differentiated = ""
    if all(k is not None for k in rates):
        theta_dot = _stack(rates)
    else:
        if n < 3:
            raise InvalidParametersError(f"{label} {path} has {n} samples: differentiating the motor angles needs at "
                                         "least 3 (or give dtheta1..3 and ddtheta1..3)", "samples", n)
        theta_dot = np.gradient(theta, t, axis=0, edge_order=2)
        differentiated = "rates and accelerations"
    if all(k is not None for k in accels):
        theta_ddot = _stack(accels)
    else:
        if n < 3:
            raise InvalidParametersError(f"{label} {path} has {n} samples: differentiating the motor rates needs at "
                                         "least 3 (or give ddtheta1..3)", "samples", n)
        theta_ddot = np.gradient(theta_dot, t, axis=0, edge_order=2)
        differentiated = differentiated or "accelerations"
    jm = motion_from_motors(params, theta, theta_dot, theta_ddot)
    return TorqueData(t=t, joints=jm, tau=tau, layout=layout, differentiated=differentiated)
