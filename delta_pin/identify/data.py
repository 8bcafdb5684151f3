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

A ``delta-pin control --controller all`` log has one run per controller, each run's columns prefixed with
its name (``pd_x_m``, ``computed-torque_tau1_Nm``; ``t_s`` shared): every complete run is read and the runs
pooled, or one chosen by name (:func:`load_data`'s ``controller``).

The file is read as :func:`~delta_pin.tables.read_table` reads a table (a byte-order mark, CRLF
lines and blank lines accepted, a column named twice refused), every value read within its column's physical
range (:func:`data_ranges`: the positions and angles as a measurements file's, generous bounds on the rest);
differentiated rates and accelerations are held to the same ranges.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidParametersError
from ..kinematics import JointMotion, joint_motion
from ..params import DeltaParams
from ..tables import ANGLE_RANGE, ColumnRange, Table, column_ranges, read_header, read_table
from .states import motion_from_motors

PLATFORM_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "tau1", "tau2", "tau3")
MOTOR_COLUMNS = ("t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3")
RATE_COLUMNS = ("dtheta1", "dtheta2", "dtheta3")
ACCEL_COLUMNS = ("ddtheta1", "ddtheta2", "ddtheta3")

_SUFFIX = {"t": "_s", "x": "_m", "y": "_m", "z": "_m", "vx": "_m_s", "vy": "_m_s", "vz": "_m_s", "ax": "_m_s2",
           "ay": "_m_s2", "az": "_m_s2", **{f"tau{i}": "_Nm" for i in (1, 2, 3)},
           **{f"theta{i}": "_rad" for i in (1, 2, 3)}, **{f"dtheta{i}": "_rad_s" for i in (1, 2, 3)},
           **{f"ddtheta{i}": "_rad_s2" for i in (1, 2, 3)}}
TIME_RANGE = ColumnRange(-1e10, 1e10, "s", "about 300 years either way: any clock, UNIX time included")
VELOCITY_RANGE = ColumnRange(-1e3, 1e3, "m/s", "faster than sound: no robot's platform")
ACCEL_RANGE = ColumnRange(-1e5, 1e5, "m/s²", "10 000 g: no robot's platform")
RATE_RANGE = ColumnRange(-1e4, 1e4, "rad/s", "95 000 rpm at the arm: no motor's")
ANGULAR_ACCEL_RANGE = ColumnRange(-1e7, 1e7, "rad/s²", "10⁴ rad/s within a millisecond: no motor's")
TORQUE_RANGE = ColumnRange(-1e6, 1e6, "N·m", "the parameters' bound on a friction torque: no robot motor's")
"""The generous physical ranges of the identification columns that the robot does not bound."""

_ALIASES = {**{f"theta{i}": (f"motor{i}_rad",) for i in (1, 2, 3)},
            **{f"dtheta{i}": (f"motor{i}_rad_s",) for i in (1, 2, 3)},
            **{f"ddtheta{i}": (f"motor{i}_rad_s2",) for i in (1, 2, 3)}}


@dataclass(frozen=True)
class TorqueData:
    """A measured motion and its motor torques.

    Attributes:
        t: (N,) [s]; joints: the joint motion; tau: (N, 3) [N·m]; layout: ``"platform"`` or ``"motors"``;
        differentiated: what was differentiated (``""``, ``"rates and accelerations"`` or ``"accelerations"``);
        runs: the controllers whose runs were pooled (a control log's), or ``()`` for a file of one run.
    """

    t: np.ndarray
    joints: JointMotion
    tau: np.ndarray
    layout: str
    differentiated: str = ""
    runs: tuple[str, ...] = ()

    def __len__(self) -> int:
        return int(self.t.size)


def data_ranges(params: DeltaParams) -> dict[str, ColumnRange]:
    """The physical range of each identification column (its plain name, e.g. ``vx``) for the robot ``params``:
    the positions and the motor angles as :func:`~delta_pin.tables.column_ranges`, the rest the
    generous bounds :data:`TIME_RANGE` … :data:`TORQUE_RANGE`."""
    measured = column_ranges(params)
    kinds = {"t": TIME_RANGE, **{c: measured[c] for c in ("x", "y", "z")},
             **dict.fromkeys(("vx", "vy", "vz"), VELOCITY_RANGE), **dict.fromkeys(("ax", "ay", "az"), ACCEL_RANGE),
             **dict.fromkeys(RATE_COLUMNS, RATE_RANGE), **dict.fromkeys(ACCEL_COLUMNS, ANGULAR_ACCEL_RANGE),
             **dict.fromkeys(("tau1", "tau2", "tau3"), TORQUE_RANGE)}
    return {**kinds, **dict.fromkeys(("theta1", "theta2", "theta3"), ANGLE_RANGE)}


def _spellings(name: str) -> tuple[str, ...]:
    return (name, name + _SUFFIX.get(name, ""), *_ALIASES.get(name, ()))


def _find(columns: dict[str, np.ndarray], names: tuple[str, ...]) -> list[np.ndarray | None]:
    """Each of ``names``' column under the first of its spellings the file has, or None."""
    return [next((columns[s] for s in _spellings(name) if s in columns), None) for name in names]


def _stack(found: list[np.ndarray | None]) -> np.ndarray:
    return np.stack([c for c in found if c is not None], axis=-1)


def runs_of(header: list[str]) -> list[str]:
    """The column prefixes of a header whose ``tau1`` column they prefix, in file order: ``""`` for a file of one
    run, the controllers' ``"<name>_"`` for a ``delta-pin control --controller all`` log."""
    out: dict[str, None] = {}
    for name in header:
        for spelling in _spellings("tau1"):
            if name.endswith(spelling):
                out[name[:-len(spelling)]] = None
    return list(out)


def _layout(columns: dict[str, np.ndarray], prefix: str) -> tuple[str, list[np.ndarray | None]] | None:
    """The layout of the run with this column prefix and its columns (t also unprefixed), or None if incomplete."""
    def column(name: str) -> np.ndarray | None:
        for p in (prefix, "") if name == "t" else (prefix,):  # the time is shared by a log's runs
            for s in _spellings(name):
                if p + s in columns:
                    return columns[p + s]
        return None

    def find(names: tuple[str, ...]) -> list[np.ndarray | None]:
        return [column(n) for n in names]

    for layout, names in (("platform", PLATFORM_COLUMNS), ("motors", MOTOR_COLUMNS)):
        found = find(names)
        if all(c is not None for c in found):
            return layout, found + find(RATE_COLUMNS) + find(ACCEL_COLUMNS)
    return None


def load_data(path: str | Path, params: DeltaParams, *, min_samples: int = 1, label: str = "DATA",
              controller: str | None = None) -> TorqueData:
    """Read an identification file (see the module docstring) for the robot ``params``.

    A ``delta-pin control --controller all`` log holds one run per controller, its columns prefixed
    ``<controller>_`` (the time ``t_s`` shared): ``controller`` picks one, else every complete run is read and
    they are pooled (one plant, several motions), each run's times shifted to follow the previous run's end, so
    that ``t`` increases. A file whose unprefixed columns form a layout is one run (prefixed columns ignored).

    Raises:
        InvalidParametersError: missing columns (naming them and both layouts), an unknown ``controller`` (naming
            the file's), non-finite values, times not strictly increasing, fewer than ``min_samples`` rows.
        UnreachableError, SingularConfigurationError: a sample the kinematics cannot place.
    """
    path = Path(path)
    prefixes = runs_of(read_header(path, label))
    # only the columns of the layouts are read (and must be finite numbers): other columns are ignored
    ranges = data_ranges(params)
    known = {p + s: ranges[name] for p in dict.fromkeys(["", *prefixes])
             for name in (*PLATFORM_COLUMNS, *MOTOR_COLUMNS, *RATE_COLUMNS, *ACCEL_COLUMNS) for s in _spellings(name)}
    columns = read_table(path, (), tuple(known), what=label, ranges=known)
    complete = {p: found for p in prefixes if (found := _layout(columns, p)) is not None}
    named = [p[:-1] for p in complete if p]
    if controller is not None:
        if controller + "_" not in complete:
            raise InvalidParametersError(
                f"{label} {path} has no complete columns of controller {controller!r} (" +
                (f"its controllers: {', '.join(named)})" if named else "it is not a log of several controllers)"),
                "controller", controller)
        chosen = [controller + "_"]
    else:
        chosen = [""] if "" in complete else list(complete)
    if not chosen:
        plat = [n for n in PLATFORM_COLUMNS if not any(s in columns for s in _spellings(n))]
        mot = [n for n in MOTOR_COLUMNS if not any(s in columns for s in _spellings(n))]
        raise InvalidParametersError(
            f"{label} {path} lacks columns: the platform layout needs {', '.join(plat)}, the motor layout "
            f"{', '.join(mot)} (columns of either found: {', '.join(columns) or 'none'})", "data", list(columns))
    layouts = {complete[p][0] for p in chosen}
    if len(layouts) > 1:
        raise InvalidParametersError(f"{label} {path}: its runs have different layouts (platform and motors); choose "
                                     "one with --controller", "data", named)
    n = len(chosen) * len(next(iter(columns.values())))  # every column has the file's rows
    if n < min_samples:
        raise InvalidParametersError(f"{label} {path} has {n} samples; the identification needs at least "
                                     f"{min_samples} (one per identified parameter)", "samples", n)
    runs = [dataclasses.replace(_run(columns, params, *complete[p]), runs=(p[:-1],) if p else ()) for p in chosen]
    if len(runs) == 1:
        return runs[0]
    times = [runs[0].t]
    for run in runs[1:]:  # each run after the previous one's end, by its own first step
        step = run.t[1] - run.t[0] if len(run) > 1 else 1.0
        times.append(run.t - run.t[0] + times[-1][-1] + step)
    joints = JointMotion(**{f.name: np.concatenate([getattr(r.joints, f.name) for r in runs])
                            for f in dataclasses.fields(JointMotion)})
    return TorqueData(t=np.concatenate(times), joints=joints, tau=np.concatenate([r.tau for r in runs]),
                      layout=runs[0].layout, differentiated=runs[0].differentiated,
                      runs=tuple(p[:-1] for p in chosen))


def _derivative(table: Table, values: np.ndarray, t: np.ndarray, of: str, limits: ColumnRange) -> np.ndarray:
    """d values / dt (N, 3) by second-order central differences, within ``limits`` (else refused, naming the row):
    angles within range can still give rates beyond any motor when the times are steps of nanoseconds."""
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # an overflow is refused just below
        rate = np.gradient(values, t, axis=0, edge_order=2)
    bad = limits.outside(rate).any(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        worst = float(rate[k][limits.outside(rate[k])][0])
        raise InvalidParametersError(f"{table.label}: {table.row(k)}: the {of} differentiated in time reach "
                                     f"{worst:.6g} {limits.unit}, outside {limits.text()}; are the times in s?",
                                     of, worst)
    return np.asarray(rate)


def _run(table: Table, params: DeltaParams, layout: str, found: list[np.ndarray | None]) -> TorqueData:
    """One run's data: its layout's columns (then the rates' and accelerations', each found or None)."""
    label = table.label
    main = found[:len(PLATFORM_COLUMNS if layout == "platform" else MOTOR_COLUMNS)]
    rates, accels = found[len(main):len(main) + 3], found[len(main) + 3:]
    cols = _stack(main)
    n = len(cols)
    t = cols[:, 0]
    if n > 1 and not np.all(np.diff(t) > 0.0):
        k = int(np.argmax(~(np.diff(t) > 0.0)))
        raise InvalidParametersError(f"{label}: the times must increase strictly, but {table.row(k + 1)} has "
                                     f"t = {t[k + 1]:g} s after {t[k]:g} s", "t", float(t[k + 1]))
    tau = cols[:, -3:]
    if layout == "platform":
        jm = joint_motion(params, cols[:, 1:4], cols[:, 4:7], cols[:, 7:10], times=t)
        return TorqueData(t=t, joints=jm, tau=tau, layout=layout)
    theta = np.asarray(params.arm_angles(cols[:, 1:4]))
    differentiated = ""
    if all(k is not None for k in rates):
        theta_dot = _stack(rates)
    else:
        if n < 3:
            raise InvalidParametersError(f"{label} has {n} samples: differentiating the motor angles needs at "
                                         "least 3 (or give dtheta1..3 and ddtheta1..3)", "samples", n)
        theta_dot = _derivative(table, theta, t, "motor rates", RATE_RANGE)
        differentiated = "rates and accelerations"
    if all(k is not None for k in accels):
        theta_ddot = _stack(accels)
    else:
        if n < 3:
            raise InvalidParametersError(f"{label} has {n} samples: differentiating the motor rates needs at "
                                         "least 3 (or give ddtheta1..3)", "samples", n)
        theta_ddot = _derivative(table, theta_dot, t, "motor accelerations", ANGULAR_ACCEL_RANGE)
        differentiated = differentiated or "accelerations"
    jm = motion_from_motors(params, theta, theta_dot, theta_ddot)
    return TorqueData(t=t, joints=jm, tau=tau, layout=layout, differentiated=differentiated)
