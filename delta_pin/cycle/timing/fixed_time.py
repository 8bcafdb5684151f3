"""Least copper losses in a fixed cycle time: one barrier problem with the time constraint, solved jointly.

The legs' discretizations are those of :mod:`delta_pin.cycle.timing.energy` (the same unknowns x = ṡ² at the
interior grid points, the same envelope, caps and log barrier Φ). Their durations must add up to S:

    minimize Σ_legs ∫u² dt + Φ/t   subject to   Σ_legs T_leg(x) = S,

whose Lagrangian Σ (w·T + ∫u² dt) + Φ/t is the weighted cost of :func:`~delta_pin.cycle.timing.energy.weighted_timing`
with the time weight w as the multiplier. Newton's method on the optimality conditions (each leg's gradient
zero, ΣT = S) solves for the legs' x and w together: each leg's Hessian is tridiagonal, so a step is two
O(N) LDLᵀ solves per leg (the gradient and the duration's gradient) and one scalar equation for the change
of w (the Schur complement of the bordered system). The steps are damped on the ℓ1 merit
Σ(∫u² dt + Φ/t) + ρ·|ΣT − S| (ρ above |w|, so the Newton step descends it) and stay strictly feasible; the
barrier parameter t grows tenfold until the duality gap is below
:data:`~delta_pin.cycle.timing.energy.GAP_TOL` of the cost, as in the weighted solve.

The mid-interval margin check runs on every leg after the solve. Where it raises margins, the margins are those
it settles on at the solved w from the planning margin (each leg's own weighted solve at w,
:func:`~delta_pin.cycle.timing.energy.weighted_timing`, which is what a search on w ends with); they move a little
with w, so the joint solve is repeated with them until they stay put (within :data:`MARGIN_TOL`): the optimum is
then that of the legs' weighted problems at its w, the search's. Without raised margins (the common case) it is
one joint solve.

w > 0 for cycles faster than the minimum-energy one and w < 0 for slower ones, bounded below by −B, B the
cheapest holding effort rate (the cost of lingering). A solve whose w leaves (−B, W_MAX) did not reach S:
the cycle time is too close to the minimum for the energy grid, or too long.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ...errors import ConvergenceError, InfeasibleError
from ..coefficients import PathDynamics
from ..grid_laws import TimeLaw
from .constraints import Limits
from .energy import GAP_TOL, BarrierProblem, Weighted, damped_ldl_solve, ldl_solve, weighted_timing
from .margin_check import MAX_MARGIN_ROUNDS, margin_bumps
from .phase_plane import phase_plane_passes

#: Largest time weight: beyond it a cycle time counts as too close to the minimum (each leg is then
#: a near-minimum-time law, on the envelope's barrier).
W_MAX = 1e6

#: Relative mismatch |ΣT − S|/S above which a finished solve counts as not converged (the old search's rule).
RTOL = 1e-6

#: Largest change of a margin [1] between two joint solves at which the margins count as settled (they are
#: ~1e-4; the energy moves by ~1e-3 of their change).
MARGIN_TOL = 1e-10

#: Growth of the barrier parameter t between the Newton rounds.
T_GROWTH = 10.0

#: Most Newton steps of one joint solve (over all barrier parameters).
MAX_NEWTON = 400

#: The start slows each leg's minimum-time law by the first of these factors on x = ṡ² that is strictly
#: feasible (after the one that makes the legs add up to S).
START_FACTORS = (0.25, 0.1, 0.03, 0.01, 1e-3)


def holding_rate(dyns: Sequence[PathDynamics], limits: Limits) -> float:
    """B [1]: the smallest effort rate u² of holding still at a grid point of any leg (the bound −B on w)."""
    return min(float(np.min((d.c**2 / np.asarray(limits.torque) ** 2).sum(axis=1) / 3.0)) for d in dyns)


def _start(dyn: PathDynamics, limits: Limits, margins: np.ndarray, factor: float,
           fastest: TimeLaw | None = None) -> np.ndarray:
    """A strictly feasible x (N,) [m²/s²]: the minimum-time law with x scaled by ``factor`` (the one that reaches
    S) or, where that leaves the envelope, by the first feasible :data:`START_FACTORS`.

    Args:
        fastest: the leg's minimum-time law on any grid (read at this grid's points); else it is solved here.
    """
    probe = BarrierProblem(dyn, limits, margins, 1.0, 0.0)
    laws = [] if fastest is None else [np.interp(dyn.s, fastest.s, fastest.x)]
    for k in range(2):
        if k == len(laws):  # the given law did not fit this grid: the passes on it
            laws.append(phase_plane_passes(dyn, limits, margins, False)[0].x)
        for f in ((factor,) if factor < 1.0 else ()) + START_FACTORS:
            x = laws[k] * f
            if np.all(x[1:-1] > 0.0) and np.all(probe.constraints(x) < 0.0):
                return x
        if fastest is None:
            break
    raise InfeasibleError("found no point strictly inside the envelope to start the energy optimization",
                          "motion strictly inside the envelope")


def _solve_joint(problems: Sequence[BarrierProblem], xs: list[np.ndarray], cycle_time: float, w: float,
                 bound: float) -> tuple[list[np.ndarray], float, int]:
    """Newton on the optimality conditions of the legs' barrier problems with ΣT = S (module doc).

    Args:
        problems: one per leg; their ``w_time`` is set to the current w. xs: strictly feasible starts (N_l,).
        w: the starting multiplier [1]; bound: B, the holding rate (w must stay above −B).

    Returns:
        (xs, w, Newton steps).
    """
    m = sum(p.m for p in problems)
    for p in problems:
        p.w_energy = 1.0

    def totals(xs_: Sequence[np.ndarray]) -> tuple[float, float]:
        costs = [p.cost(x) for p, x in zip(problems, xs_, strict=True)]
        return sum(c[0] for c in costs), sum(c[1] for c in costs)

    def merit(xs_: Sequence[np.ndarray], t: float, rho: float) -> float:
        total = 0.0
        for p, x in zip(problems, xs_, strict=True):
            p.w_time = 0.0
            total += p.value(x, t)
            if not math.isfinite(total):
                return math.inf
        return total + rho * abs(totals(xs_)[0] - cycle_time)

    duration, effort = totals(xs)
    scale = max(abs(w) * cycle_time + effort, 1e-12)
    t = 10.0 * m / scale
    rho, steps = 0.0, 0
    while True:
        for _ in range(100):
            pieces = []
            for p, x in zip(problems, xs, strict=True):
                p.w_time = w
                grad, diag, off = p.derivatives(x, t)
                g_t = p.duration_gradient(x)[1:-1]
                gi, di, oi = grad[1:-1], diag[1:-1], off[1:-1]
                found = damped_ldl_solve(di, oi, gi)
                if found is None:
                    raise ConvergenceError("the fixed-cycle-time energy optimization found no descent direction",
                                           "fixed-cycle-time Newton method", steps, float(np.linalg.norm(gi)))
                a, dd = found
                b = ldl_solve(dd, oi.tolist(), g_t.tolist())
                assert b is not None  # the same positive definite matrix
                pieces.append((gi, np.asarray(dd), oi, g_t, np.asarray(a), np.asarray(b)))
            duration = totals(xs)[0]
            residual = duration - cycle_time
            # bordered Newton system: H·dx + ∇T·dw = −g, ∇T·dx = −(ΣT − S); Schur complement in dw
            dw = (residual - sum(float(g_t @ a) for _, _, _, g_t, a, _ in pieces)) / \
                sum(float(g_t @ b) for _, _, _, g_t, _, b in pieces)
            dxs = [-a - dw * b for _, _, _, _, a, b in pieces]
            curvature = sum(float(dd @ dx**2 + 2.0 * (oi * dx[:-1]) @ dx[1:])
                            for (_, dd, oi, *_), dx in zip(pieces, dxs, strict=True))
            steps += 1
            if (curvature <= 1e-12 * scale and abs(residual) <= 1e-12 * cycle_time) or steps > MAX_NEWTON:
                break
            w_new = w + dw
            rho = max(rho, 2.0 * abs(w_new))
            # directional derivative of the merit: ∇(∫u² dt + Φ/t)·dx − ρ·|ΣT − S|
            slope = sum(float((gi - w * g_t) @ dx) for (gi, _, _, g_t, _, _), dx in zip(pieces, dxs, strict=True))
            slope -= rho * abs(residual)
            f0 = merit(xs, t, rho)
            step = 1.0
            while step > 1e-12:
                trial = []
                for x, dx in zip(xs, dxs, strict=True):
                    full = x.copy()
                    full[1:-1] += step * dx
                    trial.append(full)
                f1 = merit(trial, t, rho)
                if f1 <= f0 + 0.25 * step * min(slope, 0.0):
                    break
                step *= 0.5
            else:
                break
            xs, w = trial, w + step * dw
            if not (-bound < w < W_MAX):
                return xs, w, steps
        effort = totals(xs)[1]
        scale = max(abs(w) * cycle_time + effort, 1e-12)
        if m / t <= GAP_TOL * scale:
            return xs, w, steps
        if steps > MAX_NEWTON:  # not at the gap: say so rather than hand back a law short of the optimum
            raise ConvergenceError(f"the fixed-cycle-time energy optimization did not reach its duality gap in "
                                   f"{MAX_NEWTON} Newton steps", "fixed-cycle-time Newton method", steps,
                                   m / t / scale)
        t *= T_GROWTH


def fixed_time_timing(dyns: Sequence[PathDynamics], limits: Limits, cycle_time: float, *, check: bool = True,
                      fastest: Sequence[TimeLaw] | None = None, on_round: Callable[[], object] | None = None
                      ) -> tuple[list[Weighted], float]:
    """Least copper losses with the legs' durations adding up to ``cycle_time`` S [s] (module doc).

    Args:
        dyns: each leg's coefficients on its energy grid; limits: the envelope and caps.
        check: run the mid-interval margin check on every leg (re-solving with raised margins).
        fastest: the legs' minimum-time laws (on their own grids) to start from; else solved on these grids.
        on_round: called after each joint solve (progress).

    Returns:
        each leg's timing (its ``newton_steps`` are the joint solve's) and the time weight w [1].

    Raises:
        ConvergenceError: S not reached (too close to the minimum, or too long for any admissible weight),
            ``residual`` ΣT − S [s]; the Newton method not at its duality gap within :data:`MAX_NEWTON` steps;
            or the margin check did not settle.
    """
    bound = holding_rate(dyns, limits)
    margins = [np.full(len(d.s), limits.margin) for d in dyns]
    if fastest is None:
        fastest = [phase_plane_passes(d, limits, mg, False)[0] for d, mg in zip(dyns, margins, strict=True)]
    # x = ṡ² scaled by f stretches a law's time by 1/√f: the factor that makes the fastest legs last S
    factor = (sum(law.duration for law in fastest) / cycle_time) ** 2
    xs = [_start(d, limits, mg, factor, law) for d, mg, law in zip(dyns, margins, fastest, strict=True)]
    w, total_steps = 0.0, 0
    rounds = [1] * len(dyns)
    for solves in range(1, MAX_MARGIN_ROUNDS + 1):
        problems = [BarrierProblem(d, limits, mg, 0.0, 1.0) for d, mg in zip(dyns, margins, strict=True)]
        xs = [x if np.all(p.constraints(x) < 0.0) else _start(d, limits, mg, factor, law)
              for p, x, d, mg, law in zip(problems, xs, dyns, margins, fastest, strict=True)]
        xs, w, steps = _solve_joint(problems, xs, cycle_time, w, bound)
        total_steps += steps
        if on_round is not None:
            on_round()
        residual = sum(p.cost(x)[0] for p, x in zip(problems, xs, strict=True)) - cycle_time
        if w >= W_MAX:
            raise ConvergenceError(f"cycle time {cycle_time:.6g} s is too close to the minimum to reach",
                                   "fixed-cycle-time weight search", 0, residual, "s")
        if w <= -bound:
            raise ConvergenceError(
                f"cycle time {cycle_time:.6g} s is too long: even lingering costs less effort than the time weight "
                "allows", "fixed-cycle-time weight search", 0, residual, "s")
        if abs(residual) > RTOL * cycle_time:
            raise ConvergenceError(f"the fixed cycle time {cycle_time:.6g} s search did not converge",
                                   "fixed-cycle-time weight search", total_steps, residual, "s")
        laws = [TimeLaw.constant(d.s, x) for d, x in zip(dyns, xs, strict=True)]
        if not check or (solves == 1 and all(margin_bumps(d, law, limits)[0].size == 0
                                             for d, law in zip(dyns, laws, strict=True))):
            break
        # The margins are those the margin check settles on at this w, starting from the planning margin (what
        # each leg's own weighted solve at w plans with); they move a little with w, so solve again until they
        # stay put: the joint optimum is then that of the legs' weighted problems at its w.
        at_w = [weighted_timing(d, limits, w, 1.0, start=x) for d, x in zip(dyns, xs, strict=True)]
        rounds = [r.rounds for r in at_w]
        moved = max(float(np.max(np.abs(r.margins - mg))) for r, mg in zip(at_w, margins, strict=True))
        if moved <= MARGIN_TOL:
            break
        margins = [r.margins for r in at_w]
    else:
        raise ConvergenceError(f"the margins of the fixed cycle time {cycle_time:.6g} s did not settle in "
                               f"{MAX_MARGIN_ROUNDS} solves", "fixed-cycle-time margin check", MAX_MARGIN_ROUNDS, moved)
    out = [Weighted(law=law, dyn=d, limits=limits, margins=mg, rounds=r, effort=p.cost(x)[1],
                    newton_steps=total_steps)
           for law, d, mg, r, p, x in zip(laws, dyns, margins, rounds, problems, xs, strict=True)]
    return out, w
