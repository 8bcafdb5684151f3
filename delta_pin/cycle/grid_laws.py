"""The planner's time laws on an arc-length grid: :class:`GridLaw` (what they share: the grid, mapping times to
intervals, sampling), :class:`TimeLaw` (s̈ linear in s within an interval: the phase-plane and energy timings) and
:class:`JerkLaw` (s̈ linear in time: the jerk- and torque-rate-limited timing). Both implement
:class:`~delta_pin.time_law.PathTimeLaw`, the one protocol of every time law of the package.

**TimeLaw.** A time law s(t) on an arc-length grid: ṡ² at the grid points, s̈ linear in s within each interval.

On interval i (σ = s − s_i ∈ [0, h_i]) the path acceleration runs linearly from α_i (just after s_i)
to ω_i (just before s_{i+1}):

    s̈(σ) = α_i + C_i·σ,   C_i = (ω_i − α_i)/h_i,   ṡ²(σ) = x_i + 2α_i·σ + C_i·σ²,   x_{i+1} = x_i + h_i(α_i + ω_i),

so ṡ is continuous and s̈ may jump at the grid points (the jumps of a bang-bang law). With α_i = ω_i
this is the usual piecewise-constant s̈ (TOPP-RA's discretization). In time, σ(τ) solves the linear
ODE σ̈ = α + C·σ with σ(0) = 0, σ̇(0) = ṡ_i, in closed form:

    σ(τ) = ṡ_i·S(τ) + α·K(τ),   S = sinh(√C·τ)/√C,   K = (cosh(√C·τ) − 1)/C

(entire functions of C·τ², evaluated by series near 0, trigonometric for C < 0). Interval durations
∫ dσ/ṡ are exact for constant s̈ and otherwise 16-point Gauss–Legendre in a variable that clusters
at both ends (it removes the 1/√σ singularity of an interval that starts or ends at rest).

**JerkLaw.** A jerk-continuous time law: s̈ piecewise linear in **time** on an arc-length grid (constant s⃛
per interval).

:class:`TimeLaw` lets s̈ run linearly in *s* within an interval. That cannot
start from rest with s̈ = 0: a law s̈ = f(s) with f(0) = 0 and f Lipschitz keeps s ≡ 0 forever (a
jerk-limited start has s ∝ t³, s̈ ∝ s^(1/3)). A jerk-limited plan therefore needs its own law: on
interval i (grid points s_i → s_{i+1}, duration Δt_i) the path jerk is constant,

    s⃛ = j_i = (s̈_{i+1} − s̈_i)/Δt_i,   s(τ) = s_i + ṡ_i·τ + s̈_i·τ²/2 + j_i·τ³/6,   τ ∈ [0, Δt_i],

with ṡ and s̈ continuous at every grid point (s̈ continuous: the platform acceleration never jumps,
only its rate at the grid points). The knots satisfy
``h_i = ṡ_i·Δt_i + Δt_i²·(2s̈_i + s̈_{i+1})/6`` and ``ṡ_{i+1} = ṡ_i + Δt_i·(s̈_i + s̈_{i+1})/2``; a law
from an optimizer meets them to its tolerance, and :meth:`JerkLaw.local` clips s to the interval so
that a residual of that size never leaves it. Like :class:`TimeLaw` it is a
:class:`GridLaw` (a :class:`~delta_pin.time_law.PathTimeLaw`: ``at`` and ``sample``
give :class:`~delta_pin.time_law.LawSamples`) with the grid members a
:class:`~delta_pin.cycle.solution.Cycle` uses (``s``, ``x``, ``sd``, ``dt``, ``t``, ``local``, ``reversed``),
plus :meth:`JerkLaw.local_jerk`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..errors import InvalidParametersError, as_float_array
from ..time_law import LawSamples, check_per_interval, simpson_weights

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)
_V = 0.5 * (_GL_NODES + 1.0)  # nodes on [0, 1]
_W = 0.5 * _GL_WEIGHTS
# σ = h·(3v² − 2v³): dσ/dv = 6h·v(1 − v) vanishes at both ends, cancelling ṡ ∝ √σ at rest
_MAP = 3.0 * _V**2 - 2.0 * _V**3
_DMAP = 6.0 * _V * (1.0 - _V)


class GridLaw(ABC):
    """A time law on an arc-length grid, evaluated through its intervals: what :class:`TimeLaw` and
    :class:`~delta_pin.cycle.grid_laws.JerkLaw` share, a :class:`~delta_pin.time_law.PathTimeLaw` whose
    stretches are the grid intervals. A subclass gives the grid ``s`` (N,) [m], the grid times ``t`` (N,),
    interval durations ``dt`` (N − 1,) [s], the grid speeds ``sd`` (N,) [m/s] and :meth:`local`; times are
    mapped to intervals, and intervals sampled, here."""

    s: np.ndarray

    @property
    @abstractmethod
    def t(self) -> np.ndarray:
        """Times of the grid points [s], (N,)."""

    @property
    @abstractmethod
    def dt(self) -> np.ndarray:
        """Interval durations [s], (N − 1,)."""

    @property
    @abstractmethod
    def sd(self) -> np.ndarray:
        """ṡ at the grid points [m/s], (N,)."""

    @property
    @abstractmethod
    def duration(self) -> float:
        """T [s]."""

    @abstractmethod
    def local(self, i: npt.ArrayLike, tau: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s [m], ṡ [m/s], s̈ [m/s²] at local times τ ∈ [0, dt_i] [s] of intervals i (arrays of one shape): the
        grid laws' own evaluation, interval by interval (:meth:`at` and :meth:`sample` map times onto it)."""

    # -- the PathTimeLaw protocol -----------------------------------------------------------
    @property
    def length(self) -> float:
        """s at the last grid point [m]."""
        return float(self.s[-1])

    @property
    def start_speed(self) -> float:
        """ṡ at the first grid point [m/s] (0 from rest; a moving end's speed otherwise)."""
        return float(self.sd[0])

    @property
    def end_speed(self) -> float:
        """ṡ at the last grid point [m/s]."""
        return float(self.sd[-1])

    @property
    def switch_times(self) -> np.ndarray:
        """The grid times [s] (N,): the ends of the intervals, where s̈ (or its rate) may jump."""
        return self.t

    def at(self, t: npt.ArrayLike, side: str = "right") -> LawSamples:
        """s [m], ṡ [m/s], s̈ [m/s²] at times t ∈ [0, duration] [s], each (M,).

        At a grid point s̈ may jump: ``side="right"`` takes the interval that starts there (the last
        point takes the last interval), ``side="left"`` the one that ends there (t = 0 the first).
        """
        times = np.atleast_1d(as_float_array(t, "t"))
        if times.ndim != 1:
            raise InvalidParametersError(f"t must be a time or a 1-D array of times [s], got shape {times.shape}",
                                         "t", t)
        grid_t = self.t
        if not np.all((times >= -1e-12 * grid_t[-1]) & (times <= grid_t[-1] * (1.0 + 1e-12))):  # NaN fails too
            raise InvalidParametersError(f"times outside [0, {grid_t[-1]:.6g}] s", "t", times)
        if not isinstance(side, str) or side not in ("left", "right"):
            raise InvalidParametersError(f"side must be 'left' or 'right', got {side!r}", "side", side)
        i = np.clip(np.searchsorted(grid_t, times, side="left" if side == "left" else "right") - 1, 0, len(self.s) - 2)
        s, sd, sdd = self.local(i, np.clip(times - grid_t[i], 0.0, self.dt[i]))
        return LawSamples(times, s, sd, sdd)

    def sample(self, per_interval: int = 5) -> LawSamples:
        """Samples at ``per_interval`` (odd, ≥ 3) equally spaced times in every interval, both ends included.

        Every grid point appears twice (end of one interval, start of the next), so a jump of s̈
        there is resolved. The weights (M,) [s] are Simpson's per interval, whose sum is the duration:
        ``weights @ f`` integrates f over time with each interval's smooth pieces integrated separately.
        """
        k = check_per_interval(per_interval)
        frac = np.linspace(0.0, 1.0, k)
        n = len(self.s) - 1
        i = np.repeat(np.arange(n), k)
        tau = (frac[None, :] * self.dt[:, None]).ravel()
        s, sd, sdd = self.local(i, tau)
        return LawSamples(self.t[i] + tau, s, sd, sdd, simpson_weights(self.dt, k))


@dataclass(frozen=True)
class TimeLaw(GridLaw):
    """A timing on a grid (N points, N − 1 intervals), SI: from rest to rest, or with moving ends (x_0, x_{N−1} > 0).

    Attributes:
        s: (N,) grid [m]; x: (N,) ṡ² at the grid points [m²/s²].
        alpha: (N − 1,) s̈ at the start of each interval [m/s²]; omega: (N − 1,) s̈ at its end.
    """

    s: np.ndarray
    x: np.ndarray
    alpha: np.ndarray
    omega: np.ndarray
    _dt: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("s", "x", "alpha", "omega"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        if not (self.s.ndim == 1 and self.x.shape == self.s.shape
                and self.alpha.shape == self.omega.shape == (len(self.s) - 1,)):
            raise InvalidParametersError("a time law needs s, x (N,) and alpha, omega (N − 1,)", "law", None)
        object.__setattr__(self, "x", np.maximum(self.x, 0.0))
        object.__setattr__(self, "_dt", _durations(self))

    @classmethod
    def constant(cls, s: npt.ArrayLike, x: npt.ArrayLike) -> TimeLaw:
        """The law with s̈ constant on each interval, s̈_i = (x_{i+1} − x_i)/(2h_i), for a grid s (N,) [m]
        and ṡ² there x (N,) [m²/s²]."""
        s, x = np.asarray(s, dtype=float), np.asarray(x, dtype=float)
        u = np.diff(x) / (2.0 * np.diff(s))
        return cls(s, x, u, u.copy())

    # -- grid quantities -------------------------------------------------------------------
    @property
    def sd(self) -> np.ndarray:
        """ṡ at the grid points [m/s], (N,)."""
        return np.sqrt(self.x)

    @property
    def curvature(self) -> np.ndarray:
        """C_i = (ω_i − α_i)/h_i [1/s²], (N − 1,)."""
        return (self.omega - self.alpha) / np.diff(self.s)

    @property
    def dt(self) -> np.ndarray:
        """Interval durations [s], (N − 1,)."""
        return self._dt

    @property
    def t(self) -> np.ndarray:
        """Times of the grid points [s], (N,)."""
        return np.concatenate([[0.0], np.cumsum(self._dt)])

    @property
    def duration(self) -> float:
        return float(np.sum(self._dt))

    @property
    def is_constant(self) -> bool:
        return bool(np.array_equal(self.alpha, self.omega))

    # -- evaluation ------------------------------------------------------------------------
    def local(self, i: npt.ArrayLike, tau: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, ṡ, s̈ at local times τ ∈ [0, dt_i] [s] of intervals i (arrays of one shape)."""
        i = np.asarray(i)
        tau = np.asarray(tau, dtype=float)
        h = self.s[i + 1] - self.s[i]
        q0, alpha, c = self.sd[i], self.alpha[i], self.curvature[i]
        big_s, big_k = _sk(c * tau**2, tau)
        sigma = np.clip(q0 * big_s + alpha * big_k, 0.0, h)
        sd = np.maximum(q0 * (1.0 + c * big_k) + alpha * big_s, 0.0)
        return self.s[i] + sigma, sd, alpha + c * sigma

    def reversed(self) -> TimeLaw:
        """The time-reversed law on the reversed path (s̃ = L − s): the same motion played backwards."""
        length = self.s[-1]
        return TimeLaw(length - self.s[::-1], self.x[::-1], -self.omega[::-1], -self.alpha[::-1])


def _sk(z: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """S(τ) = τ·Σ zⁿ/(2n+1)!, K(τ) = τ²·Σ zⁿ/(2n+2)! with z = C·τ² (sinh/cosh forms, series near 0)."""
    z = np.asarray(z, dtype=float)
    small = np.abs(z) <= 1.0
    zs = np.where(small, z, 0.0)
    f1, f2 = np.zeros_like(zs), np.zeros_like(zs)
    term1, term2 = np.ones_like(zs), np.full_like(zs, 0.5)
    for n in range(1, 14):  # |z| ≤ 1: the 13th terms are below 1e-25
        f1 += term1
        f2 += term2
        term1 = term1 * zs / ((2 * n) * (2 * n + 1))
        term2 = term2 * zs / ((2 * n + 1) * (2 * n + 2))
    zl = np.where(small, 1.0, z)
    root = np.sqrt(np.abs(zl))
    pos = zl > 0.0
    with np.errstate(over="ignore"):
        g1 = np.where(pos, np.sinh(root), np.sin(root)) / root
        g2 = np.where(pos, np.cosh(root) - 1.0, 1.0 - np.cos(root)) / root**2
    f1 = np.where(small, f1, g1)
    f2 = np.where(small, f2, g2)
    return tau * f1, tau**2 * f2


def _durations(law: TimeLaw) -> np.ndarray:
    h = np.diff(law.s)
    q = np.sqrt(law.x)
    const = law.alpha == law.omega
    dt = np.empty_like(h)
    with np.errstate(divide="ignore", invalid="ignore"):
        dt[const] = 2.0 * h[const] / (q[:-1][const] + q[1:][const])
    idx = np.flatnonzero(~const)
    if idx.size:
        hh = h[idx][:, None]
        sigma = hh * _MAP[None, :]
        c = ((law.omega[idx] - law.alpha[idx]) / h[idx])[:, None]
        xs = law.x[idx][:, None] + 2.0 * law.alpha[idx][:, None] * sigma + c * sigma**2
        dt[idx] = (hh * (_W * _DMAP)[None, :] / np.sqrt(np.maximum(xs, 1e-300))).sum(axis=1)
    if not np.all(np.isfinite(dt)) or np.any(dt <= 0.0):
        k = int(np.argmax(~np.isfinite(dt) | (dt <= 0.0)))
        raise InvalidParametersError(f"the time law stops inside interval {k} (ṡ = 0 at both of its ends)",
                                     "law", k)
    return dt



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
