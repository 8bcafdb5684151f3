"""The constraints of a timing: the motors' torque–speed envelope at the arms and platform caps.

Per motor k, with a relative planning margin δ (per grid point, see :mod:`delta_pin.cycle.timing`):

    |τ_k| ≤ (1 − δ)·T_k·(1 − |θ̇_k|/Ω_k),   T_k = G·τ_peak,  Ω_k = ω_nl/G,

and optionally a platform speed cap |v| ≤ v_cap and acceleration cap |a| ≤ a_cap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InfeasibleError, InvalidParametersError, as_float_array, as_real, format_point
from .coefficients import PathDynamics
from .motor import MotorParams

#: Relative planning margin δ on the envelope at the grid points (see :mod:`delta_pin.cycle.timing`).
DEFAULT_MARGIN = 1e-4


@dataclass(frozen=True)
class Limits:
    """Constraints of a timing, at the arms (SI).

    Attributes:
        torque: (3,) envelope at standstill T_k [N·m].
        speed: (3,) arm speed where the envelope reaches zero Ω_k [rad/s]; ``inf`` for constant limits.
        margin: relative planning margin δ on the envelope [1].
        max_speed: platform speed cap [m/s] or None.
        max_accel: platform acceleration cap [m/s²] or None.
    """

    torque: tuple[float, float, float]
    speed: tuple[float, float, float] = (math.inf, math.inf, math.inf)
    margin: float = DEFAULT_MARGIN
    max_speed: float | None = None
    max_accel: float | None = None

    def __post_init__(self) -> None:
        torque, speed = _three(self.torque), _three(self.speed)
        if torque is None or any(not (math.isfinite(t) and t > 0.0) for t in torque):
            raise InvalidParametersError(f"torque limits must be three finite values > 0 N·m, got {self.torque}",
                                         "torque", self.torque)
        if speed is None or any(not (w > 0.0) for w in speed):
            raise InvalidParametersError(f"speed limits must be three values > 0 rad/s, got {self.speed}",
                                         "speed", self.speed)
        margin = as_real(self.margin, "margin")
        if not (0.0 <= margin < 0.5):
            raise InvalidParametersError(f"margin must lie in [0, 0.5), got {self.margin}", "margin", self.margin)
        for name, unit in (("max_speed", "m/s"), ("max_accel", "m/s²")):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(as_real(v, name, unit)) and v > 0.0):
                raise InvalidParametersError(f"{name} must be > 0 {unit}, got {v}", name, v)

    @classmethod
    def from_motor(cls, motor: MotorParams, *, margin: float = DEFAULT_MARGIN, max_speed: float | None = None,
                   max_accel: float | None = None) -> Limits:
        """The motor's linear torque–speed envelope at the arm, on all three motors."""
        return cls((motor.joint_peak_torque,) * 3, (motor.joint_no_load_speed,) * 3, margin, max_speed, max_accel)

    def available(self, theta_dot: npt.ArrayLike) -> np.ndarray:
        """Unmargined envelope T_k·max(0, 1 − |θ̇_k|/Ω_k) [N·m], (…, 3)."""
        t, w = np.asarray(self.torque), np.asarray(self.speed)
        return t * np.maximum(0.0, 1.0 - np.abs(np.asarray(theta_dot, dtype=float)) / w)


def _three(values: object) -> tuple[float, ...] | None:
    """Three real numbers as floats, or None (the caller names the limits in its message)."""
    try:
        arr = as_float_array(values, "limits")
    except InvalidParametersError:
        return None
    return tuple(float(v) for v in arr) if arr.shape == (3,) else None


def check_static(dyn: PathDynamics, limits: Limits, what: str = "") -> None:
    """Raise unless every motor can hold the platform still at every grid point (|c| < margined T).

    Raises:
        InfeasibleError: naming the motor, the point, the torque needed and the limit.
    """
    limit = (1.0 - limits.margin) * np.asarray(limits.torque)
    over = np.abs(dyn.c) >= limit
    if np.any(over):
        i, k = np.argwhere(over)[0]
        load = f" with {what}" if what else ""
        raise InfeasibleError(
            f"motor {k + 1} is too weak to hold the platform{load} against gravity at {format_point(dyn.p[i])} m: "
            f"it needs {abs(dyn.c[i, k]):.4g} N·m at the arm, the envelope gives {limits.torque[k]:.4g} N·m "
            f"at standstill", f"holding torque of motor {k + 1}", abs(dyn.c[i, k]), limits.torque[k], "N·m", dyn.p[i])


