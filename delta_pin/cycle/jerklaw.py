"""A jerk-continuous time law: s̈ piecewise linear in **time** on an arc-length grid (constant s⃛ per interval).

:class:`~delta_pin.cycle.timelaw.TimeLaw` lets s̈ run linearly in *s* within an interval. That cannot
start from rest with s̈ = 0: a law s̈ = f(s) with f(0) = 0 and f Lipschitz keeps s ≡ 0 forever (a
jerk-limited start has s ∝ t³, s̈ ∝ s^(1/3)). A jerk-limited plan therefore needs its own law: on
interval i (grid points s_i → s_{i+1}, duration Δt_i) the path jerk is constant,

    s⃛ = j_i = (s̈_{i+1} − s̈_i)/Δt_i,   s(τ) = s_i + ṡ_i·τ + s̈_i·τ²/2 + j_i·τ³/6,   τ ∈ [0, Δt_i],

with ṡ and s̈ continuous at every grid point (s̈ continuous: the platform acceleration never jumps,
only its rate at the grid points). The knots satisfy
``h_i = ṡ_i·Δt_i + Δt_i²·(2s̈_i + s̈_{i+1})/6`` and ``ṡ_{i+1} = ṡ_i + Δt_i·(s̈_i + s̈_{i+1})/2``; a law
from an optimizer meets them to its tolerance, and :meth:`JerkLaw.local` clips s to the interval so
that a residual of that size never leaves it. Like :class:`~delta_pin.cycle.timelaw.TimeLaw` it is a
:class:`~delta_pin.cycle.timelaw.GridLaw` (a :class:`~delta_pin.time_law.PathTimeLaw`: ``at`` and ``sample``
give :class:`~delta_pin.time_law.LawSamples`) with the grid members a
:class:`~delta_pin.cycle.solution.Cycle` uses (``s``, ``x``, ``sd``, ``dt``, ``t``, ``local``, ``reversed``),
plus :meth:`JerkLaw.local_jerk`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..errors import InvalidParametersError
from .timelaw import GridLaw


@dataclass(frozen=True)
class JerkLaw(GridLaw):
    """A timing with continuous ṡ and s̈ on a grid (N points, N − 1 intervals), SI.

    Attributes:
        s: (N,) grid [m]; v: (N,) ṡ at the grid points [m/s]; acc: (N,) s̈ there [m/s²];
        durations: (N − 1,) interval durations Δt_i [s], > 0.
    """

    s: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    durations: np.ndarray
    _t: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("s", "v", "acc", "durations"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        n = len(self.s)
        if not (self.s.ndim == 1 and n >= 2 and self.v.shape == self.acc.shape == (n,)
                and self.durations.shape == (n - 1,)):
            raise InvalidParametersError("a jerk law needs s, v, acc (N,) and durations (N − 1,)", "law", None)
        if not (np.all(np.isfinite(self.durations)) and np.all(self.durations > 0.0)):
            raise InvalidParametersError("a jerk law's interval durations must be finite and > 0 s", "durations",
                                         self.durations)
        object.__setattr__(self, "v", np.maximum(self.v, 0.0))
        object.__setattr__(self, "_t", np.concatenate([[0.0], np.cumsum(self.durations)]))

    # -- grid quantities (the members a Cycle uses) ----------------------------------------
    @property
    def sd(self) -> np.ndarray:
        """ṡ at the grid points [m/s], (N,)."""
        return self.v

    @property
    def x(self) -> np.ndarray:
        """ṡ² at the grid points [m²/s²], (N,)."""
        return self.v**2

    @property
    def dt(self) -> np.ndarray:
        """Interval durations [s], (N − 1,)."""
        return self.durations

    @property
    def t(self) -> np.ndarray:
        """Times of the grid points [s], (N,)."""
        return self._t

    @property
    def duration(self) -> float:
        return float(self._t[-1])

    @property
    def jerk(self) -> np.ndarray:
        """s⃛ on each interval [m/s³], (N − 1,)."""
        return np.diff(self.acc) / self.durations

    # -- evaluation ------------------------------------------------------------------------
    def local(self, i: npt.ArrayLike, tau: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s [m], ṡ [m/s], s̈ [m/s²] at local times τ ∈ [0, Δt_i] [s] of intervals i (arrays of one shape)."""
        i = np.asarray(i)
        tau = np.asarray(tau, dtype=float)
        j = self.jerk[i]
        v0, a0 = self.v[i], self.acc[i]
        sigma = v0 * tau + a0 * tau**2 / 2.0 + j * tau**3 / 6.0
        sigma = np.clip(sigma, 0.0, self.s[i + 1] - self.s[i])
        return self.s[i] + sigma, np.maximum(v0 + a0 * tau + j * tau**2 / 2.0, 0.0), a0 + j * tau

    def local_jerk(self, i: npt.ArrayLike) -> np.ndarray:
        """s⃛ [m/s³] on intervals i (constant within each)."""
        return self.jerk[np.asarray(i)]

    def reversed(self) -> JerkLaw:
        """The time-reversed law on the reversed path (s̃ = L − s): the same motion played backwards."""
        length = self.s[-1]
        return JerkLaw(length - self.s[::-1], self.v[::-1], self.acc[::-1], self.durations[::-1])

    def residual(self) -> float:
        """Largest knot inconsistency, relative: max over intervals of |s(Δt_i) − s_{i+1}|/h_i and
        |ṡ(Δt_i) − ṡ_{i+1}|/max ṡ [1] (0 for an exact law)."""
        h, d = np.diff(self.s), self.durations
        a0, a1 = self.acc[:-1], self.acc[1:]
        pos = np.abs(self.v[:-1] * d + d**2 * (2.0 * a0 + a1) / 6.0 - h) / h
        vel = np.abs(self.v[:-1] + d * (a0 + a1) / 2.0 - self.v[1:]) / max(float(self.v.max()), 1e-300)
        return float(max(pos.max(), vel.max()))
