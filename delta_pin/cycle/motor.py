"""Motor (servo + gearbox) parameters, the torque–speed envelope and per-trajectory sizing metrics.

Model (all three motors identical), motor side → joint side through the gear ratio G:

* **envelope**: a linear torque–speed line from the peak torque at standstill to zero at the
  no-load speed. At the joint: ``|τ| ≤ τ_avail(θ̇) = G·τ_peak·(1 − G·|θ̇|/ω_nl)`` (zero beyond
  the joint no-load speed ω_nl/G). It is symmetric in the sign of θ̇ and of τ (four quadrants,
  braking included);
* **continuous rating**: the RMS torque over a cycle must stay below ``G·τ_cont`` (thermal limit);
* **rotor inertia**: ``J_rotor`` (rotor plus gearbox input, motor side) is reflected to the arm
  as ``G²·J_rotor`` and added to the robot's ``I_motor`` for the dynamics (:meth:`MotorParams.apply_to`);
* **copper losses**: a motor's Joule heating is ``(τ_motor/k_m)²`` [W] with the motor constant
  ``k_m = k_t/√R`` [N·m/√W] and ``τ_motor = τ_joint/G``; a trajectory's energy is
  ``E = Σ_k ∫ (τ_k/(G·k_m))² dt`` [J]. The gearbox is taken as lossless and rigid.

Parameters load from TOML like :class:`~delta_pin.params.DeltaParams` (``name = value`` lines, or a
``[motor]`` table); speeds may be given in rpm as ``<name>_rpm`` (the edge conversion).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .._config import RPM, Schema, Suffix, param
from ..errors import InvalidParametersError
from ..params import DeltaParams

#: The packaged example motor, relative to the package.
EXAMPLE_FILE = "data/motors/example.toml"


@dataclass(frozen=True)
class MotorParams:
    """One motor with its gearbox [SI, motor side unless stated]; the robot has three of them.

    The four ratings are required; :meth:`example` loads the documented example motor
    (``delta_pin/data/motors/example.toml``).
    """

    # Physical ranges, checked before any maths: up to a 1e6 N·m servo, 1e5 rad/s (about 1e6 rpm) at
    # the motor, a 1e4:1 gearbox (below 1: a speed-up).
    peak_torque: float = param("N·m", "peak (stall) torque of the motor", low=0.0, low_open=True, high=1e6)
    continuous_torque: float = param("N·m", "continuous (rated) torque of the motor", low=0.0, low_open=True,
                                     high=1e6)
    no_load_speed: float = param("rad/s", "motor speed at which the envelope reaches zero torque", suffix=RPM,
                                 low=0.0, low_open=True, high=1e5)
    motor_constant: float = param("N·m/√W", "motor constant k_m = k_t/√R (copper losses (τ/k_m)² W)", low=0.0,
                                  low_open=True, high=1e3)
    gear_ratio: float = param("1", "gear ratio G = motor speed / arm speed", 1.0, low=1e-3, high=1e4)
    rotor_inertia: float = param("kg·m²", "rotor (+ gearbox input) inertia about the motor shaft", 0.0, low=0.0,
                                 high=10.0)
    name: str = param("", "a label for reports", "motor")

    def __post_init__(self) -> None:
        _validate(vars(self))

    # -- construction ------------------------------------------------------------------
    def replace(self, **overrides: Any) -> MotorParams:
        """A copy with some fields changed (validated). ``<speed>_rpm`` keys are accepted; the errors
        speak the unit each value was written in."""
        return MotorParams.from_dict(overrides, self)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: MotorParams | None = None) -> MotorParams:
        """Motor parameters from a mapping of field names to values (on top of ``base``, if given)."""
        normalised = SCHEMA.normalise(values)
        if base is None:
            SCHEMA.check_complete(normalised)
        _validate({**(vars(base) if base is not None else {}), **normalised}, SCHEMA.written(values))
        return cls(**normalised) if base is None else dataclasses.replace(base, **normalised)

    @classmethod
    def from_toml(cls, path: str | Path, base: MotorParams | None = None) -> MotorParams:
        """Motor parameters from a TOML file of ``name = value`` lines (a ``[motor]`` table is also accepted)."""
        return cls.from_dict(SCHEMA.load(path), base)

    @classmethod
    def example(cls) -> MotorParams:
        """The documented example motor, read from the packaged ``data/motors/example.toml``."""
        text = resources.files("delta_pin").joinpath(EXAMPLE_FILE).read_text(encoding="utf-8")
        return cls.from_dict(SCHEMA.loads(text, f"delta_pin/{EXAMPLE_FILE}"))

    # -- joint side --------------------------------------------------------------------
    @property
    def joint_peak_torque(self) -> float:
        """G·τ_peak [N·m]: the envelope at standstill, at the arm."""
        return self.gear_ratio * self.peak_torque

    @property
    def joint_continuous_torque(self) -> float:
        """G·τ_cont [N·m] at the arm."""
        return self.gear_ratio * self.continuous_torque

    @property
    def joint_no_load_speed(self) -> float:
        """ω_nl/G [rad/s]: the arm speed at which the envelope reaches zero."""
        return self.no_load_speed / self.gear_ratio

    @property
    def reflected_inertia(self) -> float:
        """G²·J_rotor [kg·m²], added to each arm's inertia about its shaft."""
        return self.gear_ratio**2 * self.rotor_inertia

    @property
    def copper_loss_at_peak(self) -> float:
        """(τ_peak/k_m)² [W]: one motor's Joule heating at peak torque (the energy normalization)."""
        return (self.peak_torque / self.motor_constant) ** 2

    def available_torque(self, theta_dot: npt.ArrayLike) -> np.ndarray:
        """τ_avail(θ̇) = G·τ_peak·max(0, 1 − |θ̇|/(ω_nl/G)) [N·m] at the arm, for arm speeds θ̇ [rad/s]."""
        w = np.abs(np.asarray(theta_dot, dtype=float))
        return self.joint_peak_torque * np.maximum(0.0, 1.0 - w / self.joint_no_load_speed)

    def copper_power(self, tau_joint: npt.ArrayLike) -> np.ndarray:
        """Joule heating (τ_joint/(G·k_m))² [W] of each motor for arm torques τ [N·m] (same shape)."""
        return (np.asarray(tau_joint, dtype=float) / (self.gear_ratio * self.motor_constant)) ** 2

    def apply_to(self, params: DeltaParams) -> DeltaParams:
        """The robot with the reflected rotor inertia added to ``I_motor``."""
        return params.replace(I_motor=params.I_motor + self.reflected_inertia)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


SCHEMA = Schema(MotorParams, subject="motor ", noun="motor parameter", table="motor", file_label="motor file",
                file_key="motor")
"""How :class:`MotorParams` is written in files and overrides (:mod:`delta_pin._config`)."""


def _validate(m: Mapping[str, Any], written: Mapping[str, Suffix] | None = None) -> None:
    """Check field values (SI) before any maths; messages in the units of ``written``."""
    if not isinstance(m.get("name", ""), str):
        raise InvalidParametersError(f"motor name must be a string, got {m['name']!r}", "name", m["name"])
    SCHEMA.check_values(m, written)
    if m["continuous_torque"] > m["peak_torque"]:
        raise InvalidParametersError(
            f"motor continuous_torque ({SCHEMA.quantity('continuous_torque', m['continuous_torque'])}) must not "
            f"exceed peak_torque ({SCHEMA.quantity('peak_torque', m['peak_torque'])})",
            "continuous_torque", m["continuous_torque"])


# ---------------------------------------------------------------------------- metrics
@dataclass(frozen=True)
class MotorMetrics:
    """Sizing figures of one trajectory, per motor (arm side, SI).

    Attributes:
        duration_s: the trajectory's duration [s].
        peak_torque_Nm: max |τ| (3,) [N·m].
        rms_torque_Nm: √(∫τ² dt / duration) (3,) [N·m].
        rms_ratio: RMS torque / continuous rating G·τ_cont (3,) [1]; above 1 the motor overheats.
        peak_speed_rad_s: max |θ̇| (3,) [rad/s].
        envelope_margin: 1 − max_t |τ|/τ_avail(θ̇) (3,) [1]; negative where the envelope is exceeded.
        energy_J: copper losses of the three motors Σ_k ∫ (τ_k/(G·k_m))² dt [J].
    """

    duration_s: float
    peak_torque_Nm: np.ndarray
    rms_torque_Nm: np.ndarray
    rms_ratio: np.ndarray
    peak_speed_rad_s: np.ndarray
    envelope_margin: np.ndarray
    energy_J: float

    def as_dict(self) -> dict:
        return {"duration_s": self.duration_s, "peak_torque_Nm": self.peak_torque_Nm.tolist(),
                "rms_torque_Nm": self.rms_torque_Nm.tolist(), "rms_ratio": self.rms_ratio.tolist(),
                "peak_speed_rad_s": self.peak_speed_rad_s.tolist(),
                "envelope_margin": self.envelope_margin.tolist(), "energy_J": self.energy_J}


def envelope_usage(motor: MotorParams, theta_dot: npt.ArrayLike, tau: npt.ArrayLike) -> np.ndarray:
    """|τ|/τ_avail(θ̇) [1] for arm speeds θ̇ [rad/s] and torques τ [N·m] (same shape as τ): ≤ 1 inside the
    envelope (inf where τ_avail = 0 and τ ≠ 0)."""
    avail = motor.available_torque(theta_dot)
    size = np.abs(np.asarray(tau, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(avail > 0.0, size / np.where(avail > 0.0, avail, 1.0), np.where(size > 0.0, np.inf, 0.0))


def motor_metrics(motor: MotorParams, weights: np.ndarray, theta_dot: np.ndarray, tau: np.ndarray) -> MotorMetrics:
    """Sizing figures from samples of a trajectory and their quadrature weights.

    Args:
        weights: (M,) quadrature weights [s] with Σ weights = duration (e.g. Simpson per interval,
            so that torque jumps between intervals are integrated exactly).
        theta_dot: (M, 3) arm speeds [rad/s]; tau: (M, 3) arm torques [N·m].
    """
    weights = np.asarray(weights, dtype=float)
    duration = float(weights.sum())
    tau = np.asarray(tau, dtype=float)
    mean_sq = weights @ tau**2 / duration
    rms = np.sqrt(mean_sq)
    usage = envelope_usage(motor, theta_dot, tau)
    return MotorMetrics(
        duration_s=duration,
        peak_torque_Nm=np.abs(tau).max(axis=0),
        rms_torque_Nm=rms,
        rms_ratio=rms / motor.joint_continuous_torque,
        peak_speed_rad_s=np.abs(theta_dot).max(axis=0),
        envelope_margin=1.0 - usage.max(axis=0),
        energy_J=float(weights @ motor.copper_power(tau).sum(axis=1)),
    )
