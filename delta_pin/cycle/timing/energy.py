"""Time–energy trade-off along a fixed path: the seed's cost J_κ = ∫(κ + (1 − κ)·u²) dt.

Cost
----
u² = Σ_k (τ_k/T_k)²/3 is the mean squared torque normalized by the envelope at standstill
(T_k = G·τ_peak at the arm), so ``∫u² dt = E/(3·P_peak)``: the copper losses
E = Σ_k ∫ (τ_k/(G·k_m))² dt [J] of three identical motors over their loss at peak torque
P_peak = (τ_peak/k_m)² [W] (:mod:`delta_pin.motor`). J_κ is in seconds; κ = 1 is minimum
time, κ = 0 minimum energy. A fixed cycle time S with minimum energy is the same problem with a
weight w on time, ``J = w·T + ∫u² dt``, w the multiplier of T = S (:mod:`~delta_pin.cycle.timing.fixed_time`; w < 0 for
cycles slower than the minimum-energy one, whose copper losses rise again as the motors hold
the arms up longer).

Discretization and solver
-------------------------
Unknowns are ṡ² at the interior grid points, x_1 … x_{N−2} (x_0 = x_{N−1} = 0), with s̈ constant on
each interval (u_i = (x_{i+1} − x_i)/(2h_i), the law of :meth:`TimeLaw.constant`); interval i lasts
2h_i/(√x_i + √x_{i+1}) and its ∫u² dt is that duration times the mean of u² at its two ends. The
envelope (with the planning margins) and the caps are required at both ends of every interval,
as in :mod:`delta_pin.cycle.timing.phase_plane`. Every term couples only x_i and x_{i+1}, so the Hessian is
tridiagonal: a log-barrier interior-point method takes Newton steps by an O(N) LDLᵀ solve.
The time and energy terms are convex (∫u² dt is a sum of squares of affine functions of x over
the concave √x_i + √x_{i+1}); the envelope's speed term makes the constraints slightly non-convex,
so an indefinite Hessian is damped (Levenberg) until the factorization is positive definite.
It starts from the minimum-time law slowed down (strictly inside the envelope).

With motor friction the torques at the grid points are τ = a·u + b·x + c + φ·√x + χ (χ at the rest ends too,
the instant after rest; :mod:`delta_pin.cycle.coefficients`), so friction's heat-producing torque is in the
copper losses and in the envelope, and the rest instants' frictionless torques (a·u + c at x = 0) are
constrained as well (12 rows). φ·√x is not affine in x: its curvature −φ/(4x^{3/2}) enters the Hessian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ConvergenceError, InfeasibleError, InvalidParametersError, as_real
from ..coefficients import PathDynamics
from ..grid_laws import TimeLaw
from .constraints import Limits
from .margin_check import with_margin_check
from .phase_plane import phase_plane_passes
from .result import Timing

#: Relative duality gap at which the barrier method stops.
GAP_TOL = 1e-9


def check_kappa(kappa: float) -> float:
    """κ as a float in [0, 1], or InvalidParametersError."""
    k = as_real(kappa, "kappa")
    if not (math.isfinite(k) and 0.0 <= k <= 1.0):
        raise InvalidParametersError(f"kappa must lie in [0, 1], got {kappa}", "kappa", kappa)
    return k


@dataclass(frozen=True)
class Weighted(Timing):
    """A timing (:class:`~delta_pin.cycle.timing.result.Timing`) that minimizes ``w_time·T + w_energy·∫u² dt``.

    Attributes:
        law: the time law (s̈ constant per interval).
        effort: ∫u² dt [s] (copper losses E = 3·P_peak·effort); newton_steps: total Newton steps.
    """

    law: TimeLaw
    effort: float
    newton_steps: int


class BarrierProblem:
    """The discretized problem on one grid: cost, barrier, gradient and tridiagonal Hessian.

    The unknowns x (N,) are ṡ² at the grid points [m²/s²], x_0 = x_{N−1} = 0 (see the module doc).
    The objective is ``w_time·T + w_energy·∫u² dt`` [s]; :meth:`value` and :meth:`derivatives` add
    the log barrier Φ of the constraints, F = J + Φ/t with the barrier parameter t [1/s].

    Args:
        dyn: the path's coefficients on its grid of N points; limits: the envelope and caps.
        margins: (N,) relative envelope margins δ at the grid points [1].
        w_time, w_energy: weights on the duration and on ∫u² dt [1].
    """

    def __init__(self, dyn: PathDynamics, limits: Limits, margins: np.ndarray, w_time: float, w_energy: float):
        self.h = dyn.steps
        self.e = 0.5 / self.h
        self.a, self.b, self.c = dyn.a, dyn.b, dyn.c
        self.inv_t2 = 1.0 / np.asarray(limits.torque, dtype=float) ** 2 / 3.0  # u² = Σ τ²/T²/3
        torque = (1.0 - margins)[:, None] * np.asarray(limits.torque, dtype=float)[None, :]
        self.T = torque
        self.g = torque * np.abs(dyn.dtheta) / np.asarray(limits.speed, dtype=float)[None, :]
        self.k2 = dyn.kappa**2
        scale = 1.0 - margins  # the margins apply to the caps too
        self.v2 = None if limits.max_speed is None else (limits.max_speed * scale[1:-1]) ** 2
        self.pieces: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        if limits.shape is not None:
            # a catalogue envelope: on its piece m the room is T·A_m − T·B_m·|θ′|/Ω·√x (the line's form with
            # that piece's numbers, picked by the current speed), and the motors' highest speed caps x
            speed = np.asarray(limits.speed, dtype=float)
            self.pieces = limits.pieces
            self.T0, self.xi_per_q = torque, np.abs(dyn.dtheta) / speed[None, :]
            with np.errstate(divide="ignore"):
                cap = np.minimum(((scale[:, None] * speed[None, :] / np.abs(dyn.dtheta)) ** 2).min(axis=1), 1e30)
            self.v2 = cap[1:-1] if self.v2 is None else np.minimum(self.v2, cap[1:-1])
        self.a2 = None if limits.max_accel is None else (limits.max_accel * scale) ** 2
        self.w_time, self.w_energy = w_time, w_energy
        self.n = len(dyn.s)
        # motor friction f = φ·√x + χ while moving (coefficients module doc): in the torques at every grid point,
        # the fixed rest ends included (the instant after rest), plus the rest instants' own frictionless torques
        self.friction = dyn.has_friction
        if self.friction:
            self.phi, self.c_rest = dyn.viscous, dyn.c
            self.c = dyn.c + dyn.coulomb
        # number of inequality constraints (for the duality gap m/t)
        self.m = (12 * (self.n - 1) + (self.n - 2) * (1 + (self.v2 is not None))
                  + 2 * (self.n - 1) * (self.a2 is not None) + 12 * self.friction)

    # -- pieces ----------------------------------------------------------------------------
    def _envelope(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(T, γ) (N, 3) of the envelope's room T − γ·√x at grid speeds q = √x (N,): the line's constants, or
        the catalogue piece each motor's speed lies on."""
        if self.pieces is None:
            return self.T, self.g
        xi, a_m, b_m = self.pieces
        m = np.clip(np.searchsorted(xi, self.xi_per_q * q[:, None], side="left") - 1, 0, a_m.size - 1)
        return self.T0 * a_m[m], self.T0 * b_m[m] * self.xi_per_q

    def _torques(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = np.diff(x) * self.e
        tl = self.a[:-1] * u[:, None] + self.b[:-1] * x[:-1, None] + self.c[:-1]
        tr = self.a[1:] * u[:, None] + self.b[1:] * x[1:, None] + self.c[1:]
        if self.friction:  # the viscous part φ·√x (the Coulomb part is in c)
            q = np.sqrt(np.maximum(x, 0.0))[:, None]
            tl, tr = tl + self.phi[:-1] * q[:-1], tr + self.phi[1:] * q[1:]
        return u, tl, tr

    def _rest_torques(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The frictionless torques (3,) at the two rest ends (x_0 = x_{N−1} = 0), at the first and last
        interval's s̈: the rest instants themselves, before the motors turn (with friction only)."""
        e = self.e
        return (self.a[0] * (x[1] - x[0]) * e[0] + self.c_rest[0],
                self.a[-1] * (x[-1] - x[-2]) * e[-1] + self.c_rest[-1])

    def constraints(self, x: np.ndarray) -> np.ndarray:
        """All inequality values g ≤ 0 stacked (feasibility test), plus −x for the interior points."""
        q = np.sqrt(np.maximum(x, 0.0))
        u, tl, tr = self._torques(x)
        top, gam = self._envelope(q)
        gl = gam[:-1] * q[:-1, None] - top[:-1]
        gr = gam[1:] * q[1:, None] - top[1:]
        parts = [tl + gl, -tl + gl, tr + gr, -tr + gr, -x[1:-1, None]]
        if self.v2 is not None:
            parts.append((x[1:-1] - self.v2)[:, None])
        if self.a2 is not None:
            parts.append((u**2 + self.k2[:-1] * x[:-1] ** 2 - self.a2[:-1])[:, None])
            parts.append((u**2 + self.k2[1:] * x[1:] ** 2 - self.a2[1:])[:, None])
        if self.friction:
            first, last = self._rest_torques(x)
            parts += [first - self.T[0], -first - self.T[0], last - self.T[-1], -last - self.T[-1]]
        return np.concatenate([p.ravel() for p in parts])

    def cost(self, x: np.ndarray) -> tuple[float, float]:
        """(T, ∫u² dt) [s, s] of the law with these grid speeds x (N,) [m²/s²]."""
        q = np.sqrt(np.maximum(x, 0.0))
        dt = 2.0 * self.h / (q[:-1] + q[1:])
        _, tl, tr = self._torques(x)
        mean_sq = 0.5 * ((tl**2 * self.inv_t2).sum(axis=1) + (tr**2 * self.inv_t2).sum(axis=1))
        return float(dt.sum()), float((dt * mean_sq).sum())

    def duration_gradient(self, x: np.ndarray) -> np.ndarray:
        """∂T/∂x (N,) [s/(m²/s²)] at the grid speeds x (N,); zero at the fixed rest ends."""
        q = np.sqrt(np.maximum(x, 0.0))
        qs = np.where(q > 0.0, q, 1.0)
        s2 = (q[:-1] + q[1:]) ** 2
        grad = np.zeros(self.n)
        grad[:-1] += -self.h / (s2 * qs[:-1])
        grad[1:] += -self.h / (s2 * qs[1:])
        grad[0] = grad[-1] = 0.0
        return grad

    def value(self, x: np.ndarray, t: float) -> float:
        """F = J + Φ/t at x (N,) [m²/s²]; inf outside the strictly feasible set."""
        g = self.constraints(x)
        if np.any(g >= 0.0):
            return math.inf
        duration, effort = self.cost(x)
        return self.w_time * duration + self.w_energy * effort - np.log(-g).sum() / t

    def derivatives(self, x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gradient (N,), Hessian diagonal (N,) and off-diagonal (N − 1,) of F = J + Φ/t in x."""
        n = self.n
        h, e = self.h, self.e
        q = np.sqrt(np.maximum(x, 0.0))
        interior = np.zeros(n, dtype=bool)
        interior[1:-1] = True
        qs = np.where(q > 0.0, q, 1.0)  # safe divisor; terms of the fixed end points are dropped
        ql, qr = qs[:-1], qs[1:]
        ml, mr = interior[:-1].astype(float), interior[1:].astype(float)  # free ends of each interval
        s = q[:-1] + q[1:]
        # pair-wise accumulators: gradient (N−1, 2) and Hessian blocks (N−1, 2, 2) per interval
        grad = np.zeros((n - 1, 2))
        hess = np.zeros((n - 1, 2, 2))

        # time: D = 2h/(q_l + q_r)
        dur = 2.0 * h / s
        d_d = np.stack([-h / (s**2 * ql) * ml, -h / (s**2 * qr) * mr], axis=1)
        dd_ll = (h / (s**3 * ql**2) + h / (2.0 * s**2 * ql**3)) * ml
        dd_rr = (h / (s**3 * qr**2) + h / (2.0 * s**2 * qr**3)) * mr
        dd_lr = h / (s**3 * ql * qr) * ml * mr
        h_d = np.stack([np.stack([dd_ll, dd_lr], axis=1), np.stack([dd_lr, dd_rr], axis=1)], axis=1)

        # effort: D·M, M = mean over the two ends of Σ τ²/T²/3
        u, tl, tr = self._torques(x)
        dtl = np.stack([-self.a[:-1] * e[:, None] + self.b[:-1], self.a[:-1] * e[:, None]], axis=1)  # (n−1, 2, 3)
        dtr = np.stack([-self.a[1:] * e[:, None], self.a[1:] * e[:, None] + self.b[1:]], axis=1)
        if self.friction:
            # φ·√x: d/dx = φ/(2√x), d²/dx² = −φ/(4√x³) at each interval's own free end (the fixed ends have none)
            dtl[:, 0, :] += self.phi[:-1] / (2.0 * ql[:, None]) * ml[:, None]
            dtr[:, 1, :] += self.phi[1:] / (2.0 * qr[:, None]) * mr[:, None]
            ddtl = -self.phi[:-1] / (4.0 * ql[:, None] ** 3) * ml[:, None]
            ddtr = -self.phi[1:] / (4.0 * qr[:, None] ** 3) * mr[:, None]
        w = self.inv_t2
        mean_sq = 0.5 * ((tl**2 * w).sum(axis=1) + (tr**2 * w).sum(axis=1))
        d_m = (np.einsum("nk,npk->np", tl * w, dtl) + np.einsum("nk,npk->np", tr * w, dtr))
        h_m = (np.einsum("npk,nqk->npq", dtl * w, dtl) + np.einsum("npk,nqk->npq", dtr * w, dtr))
        if self.friction:  # the torques are no longer affine in x: their curvature enters M's Hessian
            h_m[:, 0, 0] += (tl * w * ddtl).sum(axis=1)
            h_m[:, 1, 1] += (tr * w * ddtr).sum(axis=1)
        grad += self.w_time * d_d + self.w_energy * (mean_sq[:, None] * d_d + dur[:, None] * d_m)
        hess += self.w_time * h_d + self.w_energy * (
            mean_sq[:, None, None] * h_d + d_d[:, :, None] * d_m[:, None, :] + d_m[:, :, None] * d_d[:, None, :]
            + dur[:, None, None] * h_m)

        # barrier of the envelope at both ends: g = ±τ + γ·q − T
        inv_t = 1.0 / t
        top, slope = self._envelope(q)
        for tau, dtau, gam, tt, qq, end, mask in ((tl, dtl, slope[:-1], top[:-1], ql, 0, ml),
                                                  (tr, dtr, slope[1:], top[1:], qr, 1, mr)):
            dq = np.zeros((n - 1, 2, 3))
            dq[:, end, :] = (gam / (2.0 * qq[:, None])) * mask[:, None]
            ddq = -(gam / (4.0 * qq[:, None] ** 3)) * mask[:, None]  # (n−1, 3) on the (end, end) entry
            for sign in (1.0, -1.0):
                g = sign * tau + gam * (qq * mask)[:, None] - tt
                dg = sign * dtau + dq  # (n−1, 2, 3)
                r = 1.0 / -g
                grad += inv_t * np.einsum("nk,npk->np", r, dg)
                hess += inv_t * np.einsum("nk,npk,nqk->npq", r**2, dg, dg)
                curvature = ddq + sign * (ddtl if end == 0 else ddtr) if self.friction else ddq
                hess[:, end, end] += inv_t * (r * curvature).sum(axis=1)
        if self.friction:  # the rest instants' frictionless torques, linear in the first and last interval's x
            first, last = self._rest_torques(x)
            for row, tau, slope_x, tt in ((0, first, self.a[0] * e[0], self.T[0]),
                                          (n - 2, last, self.a[-1] * e[-1], self.T[-1])):
                dg_pair = np.stack([-slope_x, slope_x])  # (2, 3): d/dx of the interval's two ends
                for sign in (1.0, -1.0):
                    r = 1.0 / -(sign * tau - tt)
                    dg = sign * dg_pair
                    grad[row] += inv_t * (dg * r).sum(axis=1)
                    hess[row] += inv_t * np.einsum("k,pk,qk->pq", r**2, dg, dg)
        if self.a2 is not None:
            for end, kk, xx, cap in ((0, self.k2[:-1], x[:-1], self.a2[:-1]), (1, self.k2[1:], x[1:], self.a2[1:])):
                g = u**2 + kk * xx**2 - cap
                dg = np.stack([-2.0 * u * e, 2.0 * u * e], axis=1)
                dg[:, end] += 2.0 * kk * xx
                hg = np.zeros((n - 1, 2, 2))
                hg[:, 0, 0] = hg[:, 1, 1] = 2.0 * e**2
                hg[:, 0, 1] = hg[:, 1, 0] = -2.0 * e**2
                hg[:, end, end] += 2.0 * kk
                r = 1.0 / -g
                grad += inv_t * r[:, None] * dg
                hess += inv_t * (r[:, None, None] * hg + (r**2)[:, None, None] * dg[:, :, None] * dg[:, None, :])

        # assemble the per-interval pairs onto the grid
        g_full = np.zeros(n)
        g_full[:-1] += grad[:, 0]
        g_full[1:] += grad[:, 1]
        diag = np.zeros(n)
        diag[:-1] += hess[:, 0, 0]
        diag[1:] += hess[:, 1, 1]
        off = hess[:, 0, 1].copy()
        # x > 0 and the speed cap at the interior points
        xi = x[1:-1]
        g_full[1:-1] += -inv_t / xi
        diag[1:-1] += inv_t / xi**2
        if self.v2 is not None:
            g_full[1:-1] += inv_t / (self.v2 - xi)
            diag[1:-1] += inv_t / (self.v2 - xi) ** 2
        return g_full, diag, off


def damped_ldl_solve(diag: np.ndarray, off: np.ndarray, rhs: np.ndarray) -> tuple[list[float], list[float]] | None:
    """Solve the tridiagonal Newton system (diagonal (n,), off-diagonal (n − 1,)) for rhs (n,) with the least
    diagonal damping δ of 0, 1e-8, 1e-7, …, 1e8 (diag·(1 + δ)) that makes it positive definite.

    Returns:
        the solution and the damped diagonal it was solved with (to solve it for another right-hand side), or
        None if no damping up to 1e8 makes the system positive definite.
    """
    off_list, damping = off.tolist(), 0.0
    while True:
        damped = (diag + damping * np.maximum(diag, 1e-300)).tolist()
        solution = ldl_solve(damped, off_list, rhs.tolist())
        if solution is not None:
            return solution, damped
        damping = 1e-8 if damping == 0.0 else damping * 10.0
        if damping > 1e8:
            return None


def ldl_solve(diag: list[float], off: list[float], rhs: list[float]) -> list[float] | None:
    """Solve the symmetric tridiagonal system (diagonal (n,), off-diagonal (n − 1,)) for rhs (n,) by LDLᵀ;
    None unless positive definite."""
    n = len(diag)
    d = [0.0] * n
    lo = [0.0] * n
    y = [0.0] * n
    d0 = diag[0]
    if not d0 > 0.0:
        return None
    d[0], y[0] = d0, rhs[0]
    for k in range(1, n):
        lk = off[k - 1] / d[k - 1]
        dk = diag[k] - lk * off[k - 1]
        if not dk > 0.0:
            return None
        lo[k], d[k] = lk, dk
        y[k] = rhs[k] - lk * y[k - 1]
    z = [0.0] * n
    z[-1] = y[-1] / d[-1]
    for k in range(n - 2, -1, -1):
        z[k] = y[k] / d[k] - lo[k + 1] * z[k + 1]
    return z


def _barrier(problem: BarrierProblem, x0: np.ndarray, gap_tol: float = GAP_TOL,
             max_newton: int = 400) -> tuple[np.ndarray, int]:
    """Minimize w_T·T + w_E·∫u² dt inside the constraints from the strictly feasible x0."""
    x = x0.copy()
    duration, effort = problem.cost(x)
    scale = max(abs(problem.w_time) * duration + abs(problem.w_energy) * effort, 1e-12)
    t = 10.0 * problem.m / scale
    steps = 0
    while True:
        for _ in range(100):
            grad, diag, off = problem.derivatives(x, t)
            gi, di, oi = grad[1:-1], diag[1:-1], off[1:-1]
            found = damped_ldl_solve(di, oi, -gi)
            if found is None:
                raise ConvergenceError("the energy optimization found no descent direction",
                                       "barrier Newton method", steps, float(np.linalg.norm(gi)))
            dx = np.asarray(found[0])
            decrement = -float(gi @ dx)
            steps += 1
            if decrement <= 1e-12 * scale or steps > max_newton:
                break
            f0 = problem.value(x, t)
            step = 1.0
            full = np.zeros_like(x)
            full[1:-1] = dx
            while step > 1e-12:
                trial = x + step * full
                f1 = problem.value(trial, t)
                if f1 <= f0 - 0.25 * step * decrement:
                    break
                step *= 0.5
            else:
                break
            x = trial
        if problem.m / t <= gap_tol * scale or steps > max_newton:
            return x, steps
        t *= 10.0


def feasible_start(dyn: PathDynamics, limits: Limits, margins: np.ndarray) -> np.ndarray:
    """A strictly feasible x (N,) [m²/s²]: the minimum-time law (same grid, constant s̈, same margins) slowed down.

    Args:
        margins: (N,) relative envelope margins δ at the grid points [1].

    Raises:
        InvalidParametersError: no point strictly inside the envelope was found.
    """
    law, _, _ = phase_plane_passes(dyn, limits, margins, False)
    probe = BarrierProblem(dyn, limits, margins, 1.0, 0.0)
    for factor in (0.25, 0.1, 0.03, 0.01, 1e-3):
        x = law.x * factor
        if np.all(probe.constraints(x) < 0.0):
            return x
    raise InfeasibleError("found no point strictly inside the envelope to start the energy optimization",
                          "motion strictly inside the envelope")


def weighted_timing(dyn: PathDynamics, limits: Limits, w_time: float, w_energy: float, *,
                    start: np.ndarray | None = None, check: bool = True) -> Weighted:
    """The law minimizing ``w_time·T + w_energy·∫u² dt`` on ``dyn``'s grid (see the module doc).

    Args:
        start: a strictly feasible x to start from (e.g. a neighbouring solution of a sweep).
        check: run the mid-interval margin check of :func:`~delta_pin.cycle.timing.phase_plane.minimum_time`
            (re-solving with raised margins where the torque bulges between grid points).
    """
    steps_total = 0

    def solve(margins: np.ndarray) -> tuple[TimeLaw, tuple[TimeLaw, np.ndarray]]:
        nonlocal start, steps_total
        problem = BarrierProblem(dyn, limits, margins, w_time, w_energy)
        x0 = start if start is not None and np.all(problem.constraints(start) < 0.0) \
            else feasible_start(dyn, limits, margins)
        start = None  # a re-solve with raised margins starts afresh
        x, steps = _barrier(problem, x0)
        steps_total += steps
        law = TimeLaw.constant(dyn.s, x)
        return law, (law, x)

    (law, x), margins, rounds = with_margin_check(dyn, limits, solve, check)
    # the barrier's own T equals law.duration (the same sums of 2h/(√x_i + √x_{i+1})): only the effort is kept
    _, effort = BarrierProblem(dyn, limits, margins, w_time, w_energy).cost(x)
    return Weighted(law=law, dyn=dyn, limits=limits, margins=margins, rounds=rounds, effort=effort,
                    newton_steps=steps_total)


def kappa_timing(dyn: PathDynamics, limits: Limits, kappa: float, *, start: np.ndarray | None = None,
                 check: bool = True) -> Weighted:
    """The law minimizing the seed's J_κ = ∫(κ + (1 − κ)·u²) dt, κ ∈ [0, 1] (``start`` and ``check`` as
    in :func:`weighted_timing`)."""
    kappa = check_kappa(kappa)
    return weighted_timing(dyn, limits, kappa, 1.0 - kappa, start=start, check=check)
