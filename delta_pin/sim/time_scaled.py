"""A motion played slower: the same path at a fraction of its speed (a time-scaled :class:`~delta_pin.motion.Motion`).

``TimeScaled(motion, r)`` passes every point of ``motion`` at the same place, at time t/r: position
p(t) = p₀(r·t), velocity r·v₀(r·t), acceleration r²·a₀(r·t) (and so for every joint). A minimum-time
cycle keeps some motor on its torque–speed envelope almost all the time; played at r < 1 its inertial
torques drop by r² and its speeds by r, which leaves a controller's feedback the envelope margin it
needs (``delta-pin control --cycle --rate-fraction``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParametersError, as_real
from ..kinematics import JointMotion
from ..motion import Motion, Segment, check_motion, check_side


class TimeScaled:
    """``motion`` at ``fraction`` r ∈ (0, 1] of its speed: duration T/r, the same path and segments (a Motion).

    Attributes:
        motion: the original motion; fraction: r [1].

    Raises:
        InvalidParametersError: r outside (0, 1] (above 1 the motion would be faster than it was planned),
            or ``motion`` not a Motion.
    """

    def __init__(self, motion: Motion, fraction: float):
        self.fraction = self.check_fraction(fraction)
        self.motion = check_motion(motion)
        r = self.fraction
        self._switches = np.asarray(self.motion.switch_times, dtype=float)
        scaled = self._switches / r
        scaled[-1] = self.motion.duration / r  # the same rounding as ``duration``
        self._scaled = scaled

    @staticmethod
    def check_fraction(fraction: object) -> float:
        """``fraction`` as a float in (0, 1], else :class:`InvalidParametersError`."""
        r = as_real(fraction, "rate fraction")
        if not (math.isfinite(r) and 0.0 < r <= 1.0):
            raise InvalidParametersError(f"rate fraction must lie in (0, 1] of the planned speed, got {fraction}",
                                         "rate_fraction", fraction)
        return r

    @property
    def duration(self) -> float:
        """T/r [s]."""
        return self.motion.duration / self.fraction

    @property
    def switch_times(self) -> np.ndarray:
        """The original switch times divided by r [s]."""
        return self._scaled

    @property
    def segments(self) -> tuple[Segment, ...]:
        """The original segments, their bounds divided by r (they stay on switch times)."""
        bounds = {float(s): float(t) for s, t in zip(self._switches, self._scaled, strict=True)}
        return tuple(Segment(bounds[float(s.start)], bounds[float(s.end)], s.params) for s in self.motion.segments)

    def _original_times(self, t: np.ndarray) -> np.ndarray:
        """r·t, with a t on a scaled switch mapped to the original switch exactly (so ``side`` keeps its meaning)."""
        original = self.fraction * t
        k = np.clip(np.searchsorted(self._scaled, t), 0, self._scaled.size - 1)
        on_switch = self._scaled[k] == t
        original[on_switch] = self._switches[k[on_switch]]
        return np.clip(original, 0.0, self.motion.duration)

    def evaluate(self, t: ArrayLike, side: str = "right") -> JointMotion:
        """The joint motion at times t (N,) [s] ⊂ [0, T/r]: the original's at r·t, rates × r, accelerations × r²."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        slack = 1e-12 * self.duration
        if np.any(~np.isfinite(times)) or np.any(times < -slack) or np.any(times > self.duration + slack):
            raise InvalidParametersError(f"times must lie in [0, {self.duration:.6g}] s", "t", t)
        jm = self.motion.evaluate(self._original_times(times), check_side(side))
        r, r2 = self.fraction, self.fraction**2
        return JointMotion(p=jm.p, v=r * jm.v, a=r2 * jm.a, q=jm.q, qd=r * jm.qd, qdd=r2 * jm.qdd)
