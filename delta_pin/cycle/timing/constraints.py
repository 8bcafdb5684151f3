"""The constraints of a timing: the motors' torque–speed envelope at the arms and platform caps.

Per motor k, with a relative planning margin δ (per grid point, see :mod:`delta_pin.cycle.timing.margin_check`):

    |τ_k| ≤ (1 − δ)·T_k·(1 − |θ̇_k|/Ω_k),   T_k = G·τ_peak,  Ω_k = ω_nl/G,

and optionally a platform speed cap |v| ≤ v_cap and acceleration cap |a| ≤ a_cap, and a **grip**
limit |a − g| ≤ A_grip (g = (0, 0, −g₀): the force F = m·|a − g| that holds a product of mass m, its
inertial load plus its weight, at most the gripper's F_max = m·A_grip). Along an arc-length path
(unit tangent p′ ⟂ p″, |p″| = κ), with u = s̈ and x = ṡ²:

    |p′·u + p″·x + g₀·ẑ|² = u² + κ²x² + 2g₀·(p′_z·u + p″_z·x) + g₀² ≤ A_grip²,

a second-order path constraint like the acceleration cap: a quadratic in u for a given x, and in
x where u is affine in x, so the minimum-time steps solve it exactly as they solve the cap.

A catalogue curve replaces the line by its **shape** f, normalized: (ξ, φ) points from (0, 1) to
(1, φ_end), piecewise linear and non-increasing, with ``|τ_k| ≤ (1 − δ)·T_k·f(|θ̇_k|/Ω_k)`` and the
motor's highest speed a hard limit ``|θ̇_k| ≤ (1 − δ)·Ω_k`` (the margin shrinks it too, so that the
margin check can push a speed that bulges between grid points back under it). On piece m,
f(ξ) = A_m − B_m·ξ: the constraint has the line's form with that piece's T_k·A_m and slope, which
is how the solvers use it (:mod:`delta_pin.cycle.timing.phase_plane`, :mod:`delta_pin.cycle.timing.energy`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ...errors import InfeasibleError, InvalidParametersError, as_float_array, as_real, format_point
from ...motor import MotorParams
from ..coefficients import PathDynamics

#: Relative planning margin δ on the envelope at the grid points (see :mod:`delta_pin.cycle.timing.margin_check`).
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
        shape: the envelope's normalized shape (ξ, φ) points (module doc), or None for the line; with a
            shape, ``speed`` is each motor's highest arm speed (finite).
        grip_accel: the grip limit A_grip on |a − g| [m/s²] (F_max over the carried mass), or None.
        gravity: g₀ [m/s²] of the grip limit (along −z).
    """

    torque: tuple[float, float, float]
    speed: tuple[float, float, float] = (math.inf, math.inf, math.inf)
    margin: float = DEFAULT_MARGIN
    max_speed: float | None = None
    max_accel: float | None = None
    shape: tuple[tuple[float, float], ...] | None = None
    grip_accel: float | None = None
    gravity: float = 9.81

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
        for name, unit in (("max_speed", "m/s"), ("max_accel", "m/s²"), ("grip_accel", "m/s²")):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(as_real(v, name, unit)) and v > 0.0):
                raise InvalidParametersError(f"{name} must be > 0 {unit}, got {v}", name, v)
        gravity = as_real(self.gravity, "gravity", "m/s²")
        if not (math.isfinite(gravity) and gravity >= 0.0):
            raise InvalidParametersError(f"gravity must be ≥ 0 m/s², got {self.gravity}", "gravity", self.gravity)
        if self.shape is not None:
            object.__setattr__(self, "shape", _check_shape(self.shape))
            if not all(math.isfinite(w) for w in speed):
                raise InvalidParametersError(f"a shaped envelope needs finite highest speeds, got {self.speed}",
                                             "speed", self.speed)

    @classmethod
    def from_motor(cls, motor: MotorParams, *, margin: float = DEFAULT_MARGIN, max_speed: float | None = None,
                   max_accel: float | None = None) -> Limits:
        """The motor's torque–speed envelope at the arm (the line, or its catalogue curve), on all three motors."""
        return cls((motor.joint_peak_torque,) * 3, (motor.joint_no_load_speed,) * 3, margin, max_speed, max_accel,
                   motor.envelope_shape)

    @property
    def pieces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The shape's pieces f(ξ) = A_m − B_m·ξ on [ξ_m, ξ_{m+1}]: (ξ (M + 1,), A (M,), B (M,)); the line's one
        piece without a shape."""
        pts = np.array(self.shape if self.shape is not None else ((0.0, 1.0), (1.0, 0.0)), dtype=float)
        xi, phi = pts[:, 0], pts[:, 1]
        slope = -np.diff(phi) / np.diff(xi)
        return xi, phi[:-1] + slope * xi[:-1], slope

    def available(self, theta_dot: npt.ArrayLike) -> np.ndarray:
        """Unmargined envelope T_k·max(0, 1 − |θ̇_k|/Ω_k) [N·m], (…, 3); with a shape, T_k·f(|θ̇_k|/Ω_k) (0 beyond
        the highest speed)."""
        t, w = np.asarray(self.torque), np.asarray(self.speed)
        if self.shape is None:
            return t * np.maximum(0.0, 1.0 - np.abs(np.asarray(theta_dot, dtype=float)) / w)
        xi = np.abs(np.asarray(theta_dot, dtype=float)) / w
        pts = np.array(self.shape)
        return t * np.interp(xi, pts[:, 0], pts[:, 1], right=0.0)

    def available_within(self, theta_dot: npt.ArrayLike) -> np.ndarray:
        """As :meth:`available`, but the shape's last torque held beyond the highest speed (which the speed usage
        of the margin check covers instead: a small overshoot is then a speed excess, not an infinite torque one)."""
        if self.shape is None:
            return self.available(theta_dot)
        t, w = np.asarray(self.torque), np.asarray(self.speed)
        pts = np.array(self.shape)
        return t * np.interp(np.abs(np.asarray(theta_dot, dtype=float)) / w, pts[:, 0], pts[:, 1])


def _check_shape(shape: object) -> tuple[tuple[float, float], ...]:
    """A normalized envelope shape as float pairs, or InvalidParametersError: from (0, 1) to ξ = 1, ξ increasing,
    φ in [0, 1] and not increasing."""
    try:
        pts = as_float_array(shape, "shape")
    except InvalidParametersError:
        pts = np.zeros((0,))
    ok = pts.ndim == 2 and pts.shape[0] >= 2 and pts.shape[1] == 2
    if ok:
        xi, phi = pts[:, 0], pts[:, 1]
        ok = bool(xi[0] == 0.0 and abs(xi[-1] - 1.0) <= 1e-12 and phi[0] == 1.0 and np.all(np.diff(xi) > 0.0)
                  and np.all(phi >= 0.0) and np.all(np.diff(phi) <= 1e-9))
    if not ok:
        raise InvalidParametersError(
            "an envelope shape must be (speed fraction, torque fraction) points from (0, 1) to speed fraction 1, "
            f"speeds increasing, torques in [0, 1] not increasing; got {shape!r}", "shape", shape)
    return tuple((float(a), float(b)) for a, b in pts)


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


def check_rate_limit(name: str, value: float | None, unit: str) -> float | None:
    """A rate limit as a float > 0 (finite), or None; else InvalidParametersError naming it."""
    if value is None:
        return None
    if isinstance(value, bool):
        raise InvalidParametersError(f"{name} must be a number, got {value!r}", name, value)
    v = as_real(value, name, unit)
    if not (math.isfinite(v) and v > 0.0):
        raise InvalidParametersError(f"{name} must be finite and > 0 {unit}, got {v}", name, v)
    return v
