"""Jerk- and torque-rate-limited minimum time along a fixed path: direct collocation solved by IPOPT.

The problem
-----------
The minimum-time problem of :mod:`delta_pin.cycle.timing.phase_plane` (the torque–speed envelope, the platform
caps, the grip limit) plus, at every instant,

    |d³p/dt³| = |p‴·ṡ³ + 3p″·ṡ·s̈ + p′·s⃛| ≤ J                           (platform jerk, the norm)
    |dτ_k/dt| = |a′_k·ṡ·s̈ + a_k·s⃛ + b′_k·ṡ³ + 2b_k·ṡ·s̈ + c′_k·ṡ| ≤ R      (each motor, at the arm)

(τ = a·s̈ + b·ṡ² + c, :mod:`delta_pin.cycle.coefficients`; primes are d/ds). With motor friction the
envelope rows take τ + φ·ṡ + χ and the torque rate gains the viscous part's φ′·ṡ² + φ·s̈; the Coulomb part χ
is constant while a motor keeps its direction and steps by 2c_f where it reverses, which no timing can ramp:
the limit and the reported rates are those of the torque less that step. These are third-order
path constraints: s⃛ enters, so the phase plane (ṡ², s̈) no longer holds the state and the exact
forward/backward passes do not apply. Third-order extensions of the passes exist but are fragile
(the admissible s̈ at a point depends on the whole past); instead the problem is transcribed on the
bang-bang solution's grid (refined, below) and solved as one sparse nonlinear program with CasADi and IPOPT (optional
extra ``timing``: ``pip install "delta_pin[timing]"``).

Transcription
-------------
On the grid s_0 … s_{N−1} the law is a :class:`~delta_pin.cycle.grid_laws.JerkLaw`: constant s⃛ on each
interval (s̈ linear in time), ṡ and s̈ continuous, rest with s̈ = 0 at both ends. The variables are ṡ_i
and s̈_i at the inner grid points and the interval durations Δt_i; the knot equations
``h_i = ṡ_iΔt_i + Δt_i²(2s̈_i + s̈_{i+1})/6`` and ``ṡ_{i+1} = ṡ_i + Δt_i(s̈_i + s̈_{i+1})/2`` hold exactly
for that law, and the cost is ΣΔt_i. Every constraint is imposed at every grid point, the third-order
ones with the jerk of the interval on each side. The envelope |τ_k| ≤ T_k·f(|θ′_k|ṡ/Ω_k) is smooth
in ṡ for the line and for a concave catalogue curve (the minimum of its pieces' lines, one smooth
constraint per piece); a non-concave curve (a stepper's 1/speed fall) enters as CasADi's piecewise
linear function. p‴ and a′, b′, c′ are central differences along s of p″ and of the inverse-dynamics
coefficients (step :data:`FD_STEP`).

Between grid points the constraints are not imposed; as in :func:`~delta_pin.cycle.timing.phase_plane.minimum_time`
the result is checked at :data:`CHECK_FRACTIONS` of every interval — torques by inverse dynamics, the
jerk and torque rate as time differences of the resampled platform acceleration and torques
(independent of the formulas above) — and where a sample uses more than 1 − δ/2 of a limit both ends
of its interval get a larger margin and the program is solved again from the last solution.

Grid and warm start: the bang-bang law (:func:`~delta_pin.cycle.timing.phase_plane.time_optimal`, solved anyway: its
time is the lower bound reported next to the jerk-limited one). A continuous s̈ must ramp where the
bang-bang s̈ jumps (from rest, at its switches, into rest), and a ramp over one interval costs O(Δt):
those intervals are cut into :data:`REFINE_SPLITS` of equal time (:func:`refined_start`; on the default
leg with 120 points and a loose limit the gap to the bang-bang time falls from 4.8 % to 0.5 %). The
start takes the bang-bang speeds there, its accelerations averaged across the jumps, slowed down
uniformly until it meets the rate limits at the grid points (:func:`feasible_start`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from ...dynamics.dispatch import torques
from ...errors import ConvergenceError, InfeasibleError, InvalidParametersError, MissingDependencyError
from ...kinematics import joint_motion
from ...params import DeltaParams
from ..coefficients import PathDynamics, path_dynamics, rigid_params
from ..grid_laws import JerkLaw, TimeLaw
from ..path import PlanarPath
from .constraints import Limits, check_rate_limit
from .phase_plane import MinimumTime, minimum_time
from .rates import CHECK_FRACTIONS, resampled_rates
from .result import Timing
from .solver_progress import IterationWatch

#: The command that installs the solver.
INSTALL = 'pip install "delta_pin[timing]"'

#: Step of the central differences along s for p‴ and a′, b′, c′ [m]: their truncation error is
#: O(FD_STEP²·|f‴|) ≈ 1e-12 relative, their rounding error ε·|f|/FD_STEP ≈ 1e-10 relative.
FD_STEP = 1e-6

#: Grid refinement of :func:`refined_start`: intervals cut, how many at each end, the jump that cuts its
#: neighbours (relative to the largest |s̈|). Measured on the default cycle's leg (120 points, a loose
#: limit): without it the ramps from and into rest alone cost 4.7 % of the bang-bang time.
REFINE_SPLITS, REFINE_ENDS, REFINE_JUMP = 8, 4, 0.05

#: Most solves of the margin check.
MAX_ROUNDS = 8

#: Longest leg a rate limit may ask for [s]: a limit whose own lower bound on a leg's time exceeds it
#: is refused as too tight to finish (:func:`time_floor`).
MAX_LEG_TIME = 60.0

#: IPOPT's settings: tolerances on the scaled problem (constraints are relative to their limits).
IPOPT_OPTIONS: dict[str, Any] = {"tol": 1e-9, "constr_viol_tol": 1e-10, "acceptable_tol": 1e-7,
                                 "max_iter": 3000, "print_level": 0, "sb": "yes", "mu_strategy": "monotone"}
# monotone μ: from the slowed-down feasible start it took 105 + 61 iterations on a 200-point leg where the
# adaptive strategy took 185 + 23 and twice the time (measured)


def require_casadi() -> ModuleType:
    """CasADi, or :class:`MissingDependencyError` with the pip command."""
    try:
        import casadi
    except ImportError as exc:
        raise MissingDependencyError(
            f"jerk- and torque-rate-limited timing needs CasADi ({exc.msg}); install it with: {INSTALL}",
            "casadi", INSTALL) from None
    return casadi


# ---------------------------------------------------------------------------- path data
def _coefficients(params: DeltaParams, path: PlanarPath, s: np.ndarray, mass_model: str, method: str
                  ) -> tuple[np.ndarray, ...]:
    """p, p′, p″ (N, 3), a, b, c (N, 3) of the rigid mechanism and θ′ (N, 3) of ``path`` at arc lengths s (N,) [m]
    (as :func:`path_dynamics`)."""
    rigid = rigid_params(params)
    p, dp, ddp = path.evaluate(s)
    zero = np.zeros_like(p)
    moving = joint_motion(rigid, p, dp, ddp)
    c = torques(rigid, joint_motion(rigid, p, zero, zero), method, mass_model)
    a = torques(rigid, joint_motion(rigid, p, zero, dp), method, mass_model) - c
    b = torques(rigid, moving, method, mass_model) - c
    return p, dp, ddp, a, b, c, moving.theta_dot


@dataclass(frozen=True)
class RateData:
    """The derivatives along s the third-order constraints need, at the grid of ``dyn`` (N, 3) each:
    p‴ [1/m²], a′ [N·s²/m], b′ [N·s²/m²·m⁻¹·m], c′ [N·m/m]; with motor friction φ′ = b_f·θ″ [N·m·s/m²], the
    viscous friction's (the torque rate gains d(φ·ṡ)/dt = φ′·ṡ² + φ·s̈), else None."""

    dddp: np.ndarray
    da: np.ndarray
    db: np.ndarray
    dc: np.ndarray
    dphi: np.ndarray | None = None


def rate_data(dyn: PathDynamics) -> RateData:
    """Central differences (:data:`FD_STEP`; one-sided at the path's ends) of p″, a, b, c along s."""
    length = dyn.path.length
    hi = np.minimum(dyn.s + FD_STEP, length)
    lo = np.maximum(dyn.s - FD_STEP, 0.0)
    span = (hi - lo)[:, None]
    _, _, ddp_hi, a_hi, b_hi, c_hi, th_hi = _coefficients(dyn.params, dyn.path, hi, dyn.mass_model, dyn.method)
    _, _, ddp_lo, a_lo, b_lo, c_lo, th_lo = _coefficients(dyn.params, dyn.path, lo, dyn.mass_model, dyn.method)
    dphi = np.asarray(dyn.params.viscous_friction) * (th_hi - th_lo) / span if dyn.has_friction else None
    return RateData((ddp_hi - ddp_lo) / span, (a_hi - a_lo) / span, (b_hi - b_lo) / span, (c_hi - c_lo) / span,
                    dphi)


def _friction_rate(dyn: PathDynamics, rates: RateData, sl: slice, v: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """d(φ·ṡ)/dt = φ′·ṡ² + φ·s̈ [N·m/s] (M, 3) of the viscous friction at the points ``sl``, for speeds v and
    accelerations acc (M, 1). The Coulomb part χ has no rate (module doc)."""
    assert rates.dphi is not None
    return np.asarray(rates.dphi[sl] * v**2 + dyn.viscous[sl] * acc)


def time_floor(dyn: PathDynamics, max_jerk: float | None, max_torque_rate: float | None) -> float:
    """A lower bound on the leg's time [s] from the rate limits alone.

    The torque must change from the holding torque at the start to that at the end:
    T ≥ max_k |c_k(L) − c_k(0)|/R. A rest-to-rest move of length L along a line with |s⃛| ≤ J needs
    (32·L/J)^(1/3) (bang-bang jerk); on a curved path s⃛ is not the jerk's only part, so this one is
    an estimate (used to refuse absurd limits and to slow the warm start, not as a bound in a result).
    """
    floor = 0.0
    if max_torque_rate is not None:
        floor = max(floor, float(np.max(np.abs(dyn.c[-1] - dyn.c[0]))) / max_torque_rate)
    if max_jerk is not None:
        floor = max(floor, (32.0 * dyn.path.length / max_jerk) ** (1.0 / 3.0))
    return floor


# ---------------------------------------------------------------------------- the program
@dataclass(frozen=True)
class _Program:
    """One leg's data, in plain arrays (N points)."""

    dyn: PathDynamics
    rates: RateData
    limits: Limits
    max_jerk: float | None
    max_torque_rate: float | None


def _envelope_rooms(ca: ModuleType, prog: _Program, v: Any, scale: np.ndarray) -> list[tuple[int, Any]]:
    """Per motor k the envelope at speed v, T_k·(1 − δ)·f(ξ) as expressions: a list of (k, room) (several per
    motor for a concave curve, each piece's line)."""
    lim = prog.limits
    _, amp, slope = lim.pieces
    concave = bool(np.all(np.diff(slope) >= -1e-12))
    out: list[tuple[int, Any]] = []
    for k in range(3):
        torque = lim.torque[k] * scale
        speed = lim.speed[k]
        xi = (np.abs(prog.dyn.dtheta[:, k]) / speed if math.isfinite(speed) else np.zeros(len(scale))) * v
        if concave:
            out.extend((k, torque * (amp[m] - slope[m] * xi)) for m in range(len(amp)))
        else:
            pts = np.array(lim.shape) if lim.shape is not None else np.array([[0.0, 1.0], [1.0, 0.0]])
            f = ca.vertcat(*[ca.pw_lin(xi[i], ca.DM(pts[:, 0]), ca.DM(pts[:, 1])) for i in range(len(scale))])
            out.append((k, torque * f))
    return out


def _solve(prog: _Program, margins: np.ndarray, start: JerkLaw, ipopt: dict[str, Any],
           on_iteration: Callable[[], object] | None = None) -> tuple[JerkLaw, str]:
    """One IPOPT solve from ``start`` (``on_iteration()`` after each iteration); returns the law and IPOPT's
    return status."""
    ca = require_casadi()
    dyn, lim, rates = prog.dyn, prog.limits, prog.rates
    n_pts = len(dyn.s)
    n = n_pts - 1
    h = np.diff(dyn.s)
    v_ref = max(float(start.v.max()), 1e-6)
    a_ref = max(float(np.abs(start.acc).max()), 1e-6)
    d_ref = start.durations.copy()
    w = ca.SX.sym("w", n_pts - 2)
    al = ca.SX.sym("al", n_pts - 2)
    d = ca.SX.sym("d", n)
    zero = ca.SX(1, 1)
    v = ca.vertcat(zero, v_ref * w, zero)
    acc = ca.vertcat(zero, a_ref * al, zero)
    dt = d_ref * d
    g_eq = ca.vertcat((v[:-1] * dt + dt**2 * (2.0 * acc[:-1] + acc[1:]) / 6.0 - h) / h,
                      (v[:-1] + dt * (acc[:-1] + acc[1:]) / 2.0 - v[1:]) / v_ref)
    ineq: list[Any] = []  # each ≤ 0, scaled by its limit
    scale = 1.0 - margins
    v2 = v**2
    friction = dyn.has_friction
    if friction:  # f = φ·ṡ + χ while moving (coefficients module doc); at the rest ends the instant after rest
        phi, chi = dyn.viscous, dyn.coulomb
    for k, room in _envelope_rooms(ca, prog, v, scale):
        tau = dyn.a[:, k] * acc + dyn.b[:, k] * v2 + dyn.c[:, k]
        if friction:
            tau = tau + phi[:, k] * v + chi[:, k]
        ineq += [(tau - room) / lim.torque[k], (-tau - room) / lim.torque[k]]
    if lim.shape is not None:
        for k in range(3):
            ineq.append(np.abs(dyn.dtheta[:, k]) * v / lim.speed[k] - scale)
    if lim.max_speed is not None:
        ineq.append(v / lim.max_speed - scale)
    if lim.max_accel is not None:
        ineq.append((acc**2 + dyn.kappa**2 * v2**2) / lim.max_accel**2 - scale**2)
    if lim.grip_accel is not None:
        gz = dyn.dp[:, 2] * acc + dyn.ddp[:, 2] * v2 + lim.gravity
        gx = dyn.dp[:, 0] * acc + dyn.ddp[:, 0] * v2
        gy = dyn.dp[:, 1] * acc + dyn.ddp[:, 1] * v2
        ineq.append((gx**2 + gy**2 + gz**2) / lim.grip_accel**2 - scale**2)
    jerk = (acc[1:] - acc[:-1]) / dt  # s⃛ on each interval
    for sl, js in ((slice(0, n), jerk), (slice(1, n_pts), jerk)):  # each interval's jerk at both of its ends
        vv, aa = v[sl], acc[sl]
        if prog.max_jerk is not None:
            comps = [rates.dddp[sl, c] * vv**3 + 3.0 * dyn.ddp[sl, c] * vv * aa + dyn.dp[sl, c] * js
                     for c in range(3)]
            ineq.append((comps[0]**2 + comps[1]**2 + comps[2]**2) / prog.max_jerk**2 - scale[sl]**2)
        if prog.max_torque_rate is not None:
            for k in range(3):
                rate = (rates.da[sl, k] * vv * aa + dyn.a[sl, k] * js + rates.db[sl, k] * vv**3
                        + 2.0 * dyn.b[sl, k] * vv * aa + rates.dc[sl, k] * vv)
                if friction:
                    assert rates.dphi is not None
                    rate = rate + rates.dphi[sl, k] * vv**2 + dyn.viscous[sl, k] * aa
                ineq += [rate / prog.max_torque_rate - scale[sl], -rate / prog.max_torque_rate - scale[sl]]
    g_in = ca.vertcat(*ineq)
    z = ca.vertcat(w, al, d)
    cost = ca.sum1(dt) / float(np.sum(d_ref))
    n_eq, n_in = int(g_eq.shape[0]), int(g_in.shape[0])
    watch = None if on_iteration is None else IterationWatch(ca, int(z.shape[0]), n_eq + n_in, on_iteration)
    solver = ca.nlpsol("jerk_timing", "ipopt", {"x": z, "f": cost, "g": ca.vertcat(g_eq, g_in)},
                       {"ipopt": ipopt, "print_time": False,
                        **({} if watch is None else {"iteration_callback": watch.callback})})
    z0 = np.concatenate([start.v[1:-1] / v_ref, start.acc[1:-1] / a_ref, np.ones(n)])
    lbx = np.concatenate([np.zeros(n_pts - 2), np.full(n_pts - 2, -np.inf), np.full(n, 1e-6)])
    res = solver(x0=z0, lbx=lbx, ubx=np.inf, lbg=np.concatenate([np.zeros(n_eq), np.full(n_in, -np.inf)]),
                 ubg=np.zeros(n_eq + n_in))
    if watch is not None:
        watch.reraise()  # Ctrl-C during the solve stopped IPOPT: it is raised here, not taken for a result
    status = str(solver.stats()["return_status"])
    zs = np.asarray(res["x"]).ravel()
    law_v = np.concatenate([[0.0], v_ref * zs[: n_pts - 2], [0.0]])
    law_a = np.concatenate([[0.0], a_ref * zs[n_pts - 2: 2 * (n_pts - 2)], [0.0]])
    durations = d_ref * zs[2 * (n_pts - 2):]
    if not (np.all(np.isfinite(zs)) and np.all(durations > 0.0)):
        raise ConvergenceError(f"IPOPT returned no usable timing (status {status})", "IPOPT", 0)
    return JerkLaw(dyn.s, law_v, law_a, durations), status


SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""IPOPT's return statuses accepted as converged."""


def usages(prog: _Program, law: JerkLaw) -> dict[str, np.ndarray]:
    """Per interval (N − 1,) the largest use [1] of each limit at :data:`CHECK_FRACTIONS`: ``"torque"`` (the
    full envelope), ``"jerk"``, ``"torque_rate"``, and the caps that are set (``"max_speed"``, ``"max_accel"``,
    ``"grip"``, ``"motor_speed"``)."""
    dyn, lim = prog.dyn, prog.limits
    r = resampled_rates(dyn.params, dyn.path, law, dyn.mass_model)
    avail = lim.available_within(r["theta_dot"])
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(avail > 0.0, np.abs(r["tau"]) / np.where(avail > 0.0, avail, 1.0), np.inf)
    out = {"torque": use.max(axis=1)}
    if lim.shape is not None:
        out["motor_speed"] = (np.abs(r["theta_dot"]) / np.asarray(lim.speed)).max(axis=1)
    if lim.max_accel is not None:
        out["max_accel"] = np.linalg.norm(r["a"], axis=1) / lim.max_accel
    if lim.max_speed is not None:
        out["max_speed"] = law.local(r["interval"], r["t_local"])[1] / lim.max_speed
    if lim.grip_accel is not None:
        out["grip"] = np.linalg.norm(r["a"] + np.array([0.0, 0.0, lim.gravity]), axis=1) / lim.grip_accel
    if prog.max_jerk is not None:
        out["jerk"] = r["jerk"] / prog.max_jerk
    if prog.max_torque_rate is not None:
        out["torque_rate"] = np.abs(r["torque_rate"]).max(axis=1) / prog.max_torque_rate
    n = len(law.s) - 1
    return {k: np.maximum.reduceat(u, np.arange(0, len(u), CHECK_FRACTIONS.size))[:n] for k, u in out.items()}


# ---------------------------------------------------------------------------- one leg
@dataclass(frozen=True)
class JerkLimited(Timing):
    """A jerk- or torque-rate-limited timing (:class:`~delta_pin.cycle.timing.result.Timing`; ``dyn`` its refined
    grid) and its by-products.

    Attributes:
        law: the law; bang_bang: the minimum-time (unlimited-rate) solution it started from.
        status: IPOPT's return status of the last solve.
    """

    law: JerkLaw
    bang_bang: MinimumTime
    status: str


def refined_start(law: TimeLaw, splits: int = REFINE_SPLITS, ends: int = REFINE_ENDS,
                  jump: float = REFINE_JUMP) -> JerkLaw:
    """A :class:`JerkLaw` near the bang-bang ``law`` on its grid refined where s̈ cannot follow it.

    A continuous s̈ must ramp where the bang-bang s̈ jumps: from rest (s̈ = 0 before the start), at its
    switches and into rest. Over one interval such a ramp costs O(Δt) of time, so the ``ends`` intervals at
    each end and every interval next to a jump above ``jump`` of the largest |s̈| are cut into ``splits``
    intervals of equal time. The start has the law's speeds at the new points, its accelerations averaged
    across each jump (zero at both ends) and its durations.
    """
    n = len(law.s) - 1
    steps = np.ones(n, dtype=int)
    steps[:ends] = steps[n - ends:] = splits
    jumps = np.abs(law.alpha[1:] - law.omega[:-1]) > jump * max(float(np.abs(law.alpha).max()), 1e-300)
    steps[1:][jumps] = splits
    steps[:-1][jumps] = splits
    t0 = law.t
    times = np.concatenate([t0[i] + law.dt[i] * np.arange(k) / k for i, k in enumerate(steps)] + [[law.duration]])
    left = law.at(times, "left")
    right = law.at(times, "right")
    s = right.s
    s[0], s[-1] = 0.0, law.s[-1]
    acc = 0.5 * (left.sdd + right.sdd)
    acc[0] = acc[-1] = 0.0
    keep = np.concatenate([[True], np.diff(s) > 0.0])  # a sub-interval of zero length (rounding at rest)
    keep[-1] = True
    s, times, v, acc = s[keep], times[keep], right.sd[keep], acc[keep]
    v[0] = v[-1] = 0.0
    return JerkLaw(s, v, acc, np.diff(times))


def slowed(law: JerkLaw, r: float) -> JerkLaw:
    """``law`` played r (≥ 1) times slower: speeds /r, accelerations /r², durations ·r."""
    r = max(1.0, r)
    return JerkLaw(law.s, law.v / r, law.acc / r**2, law.durations * r)


def knot_usage(prog: _Program, law: JerkLaw) -> float:
    """The largest use [1] of the rate limits at the grid points by ``law``, from the program's own formulas
    (each interval's jerk at both of its ends)."""
    dyn, rates = prog.dyn, prog.rates
    jerk = law.jerk
    use = 0.0
    for sl in (slice(0, -1), slice(1, None)):
        v, a = law.v[sl, None], law.acc[sl, None]
        js = jerk[:, None]
        if prog.max_jerk is not None:
            jp = rates.dddp[sl] * v**3 + 3.0 * dyn.ddp[sl] * v * a + dyn.dp[sl] * js
            use = max(use, float(np.linalg.norm(jp, axis=1).max()) / prog.max_jerk)
        if prog.max_torque_rate is not None:
            rate = rates.da[sl] * v * a + dyn.a[sl] * js + rates.db[sl] * v**3 + 2.0 * dyn.b[sl] * v * a \
                + rates.dc[sl] * v
            if dyn.has_friction:
                rate = rate + _friction_rate(dyn, rates, sl, v, a)
            use = max(use, float(np.abs(rate).max()) / prog.max_torque_rate)
    return use


def feasible_start(prog: _Program, law: JerkLaw, floor: float) -> JerkLaw:
    """The warm start: ``law`` (:func:`refined_start`) slowed down uniformly until it meets the rate limits at
    the grid points. Every third derivative scales as r⁻³ under a slow-down by r and the gravity part of a
    torque rate as r⁻¹, so a large enough r always does; a start inside the limits spares IPOPT a long
    restoration from the bang-bang law's huge jerks at its switches."""
    lo = max(1.0, floor / law.duration)
    if knot_usage(prog, slowed(law, lo)) <= 0.9:
        return slowed(law, lo)
    hi = 2.0 * lo
    while knot_usage(prog, slowed(law, hi)) > 0.9 and hi < 1e6:
        lo, hi = hi, 2.0 * hi
    for _ in range(30):
        mid = math.sqrt(lo * hi)
        if knot_usage(prog, slowed(law, mid)) > 0.9:
            lo = mid
        else:
            hi = mid
    return slowed(law, hi)


def jerk_limited_time(dyn: PathDynamics, limits: Limits, *, max_jerk: float | None = None,
                      max_torque_rate: float | None = None, bang_bang: MinimumTime | None = None,
                      ipopt: dict[str, Any] | None = None,
                      on_iteration: Callable[[int], object] | None = None) -> JerkLimited:
    """The fastest law along ``dyn``'s path within ``limits`` and the rate limits, on ``dyn``'s grid refined.

    Args:
        dyn: the path's coefficients on its grid; limits: the envelope and caps.
        max_jerk: platform jerk limit J [m/s³] (the norm of d³p/dt³), or None.
        max_torque_rate: limit R on each |dτ_k/dt| at the arm [N·m/s], or None.
        bang_bang: the minimum-time timing of ``dyn`` within ``limits`` (the warm start and the lower bound), if
            already solved (:func:`~delta_pin.cycle.timing.phase_plane.time_optimal`); else it is solved here.
        ipopt: IPOPT options overriding :data:`IPOPT_OPTIONS`.
        on_iteration: ``on_iteration(k)`` after each IPOPT iteration, k the iterations so far over all the
            margin check's solves (what a progress display shows: a solve takes seconds to minutes).

    Raises:
        InvalidParametersError: a limit not finite and > 0, or neither given.
        InfeasibleError: a limit too tight to finish a leg within :data:`MAX_LEG_TIME`, or IPOPT finds the
            program infeasible (naming the rate limits).
        ConvergenceError: IPOPT stops without converging (its status in the message) or the margin check
            does not settle.
        MissingDependencyError: CasADi is not installed.
    """
    max_jerk = check_rate_limit("max_jerk", max_jerk, "m/s³")
    max_torque_rate = check_rate_limit("max_torque_rate", max_torque_rate, "N·m/s")
    if max_jerk is None and max_torque_rate is None:
        raise InvalidParametersError("a rate-limited timing needs max_jerk or max_torque_rate", "max_jerk", None)
    require_casadi()
    if bang_bang is None:
        bang_bang = minimum_time(dyn, limits)
    start = refined_start(bang_bang.law)
    base = dyn
    dyn = path_dynamics(base.params, base.path, start.s, mass_model=base.mass_model, method=base.method)
    named = " and ".join(f"{name} {value:g} {unit}" for name, value, unit in
                         (("max_jerk", max_jerk, "m/s³"), ("max_torque_rate", max_torque_rate, "N·m/s"))
                         if value is not None)
    floor = time_floor(dyn, max_jerk, max_torque_rate)
    if floor > MAX_LEG_TIME:
        which = "max_torque_rate" if max_torque_rate is not None and \
            float(np.max(np.abs(dyn.c[-1] - dyn.c[0]))) / max_torque_rate > MAX_LEG_TIME else "max_jerk"
        limit = max_torque_rate if which == "max_torque_rate" else max_jerk
        raise InfeasibleError(
            f"{which} {limit:g} {'N·m/s' if which == 'max_torque_rate' else 'm/s³'} is too tight to finish: a leg "
            f"of {dyn.path.length:.4g} m would need at least about {floor:.4g} s, more than {MAX_LEG_TIME:g} s",
            which, limit, None, "N·m/s" if which == "max_torque_rate" else "m/s³")
    options = {**IPOPT_OPTIONS, **(ipopt or {})}
    prog = _Program(dyn, rate_data(dyn), limits, max_jerk, max_torque_rate)
    margins = np.interp(dyn.s, base.s, bang_bang.margins)
    first = feasible_start(prog, start, floor)
    status = ""
    iterations = 0

    def count() -> None:
        nonlocal iterations
        iterations += 1
        if on_iteration is not None:
            on_iteration(iterations)

    for rounds in range(1, MAX_ROUNDS + 1):
        # every round from the feasible start: the last solution rides the limits that the raised margins
        # now cut, and IPOPT started there wandered off (3000 iterations on a 440-point leg, measured)
        law, status = _solve(prog, margins, first, options, None if on_iteration is None else count)
        if status not in SUCCESS:
            if "Infeasible" in status:
                raise InfeasibleError(f"no timing along the path meets {named} with the torque envelope (IPOPT: "
                                      f"{status})", named, None, None)
            raise ConvergenceError(f"IPOPT did not converge on the rate-limited timing: {status}", "IPOPT", rounds)
        use = usages(prog, law)
        over = np.max(np.stack(list(use.values())), axis=0) - (1.0 - 0.5 * prog.limits.margin)
        bad = np.flatnonzero(over > 0.0)
        if bad.size == 0:
            return JerkLimited(law=law, dyn=dyn, limits=limits, margins=margins, rounds=rounds, bang_bang=bang_bang,
                               status=status)
        bump = 2.0 * over[bad] + 0.5 * prog.limits.margin
        if np.any(margins[bad] + bump >= 0.5):
            break
        margins[bad] += bump
        margins[bad + 1] += bump
    worst = max(use, key=lambda name: float(np.max(use[name])))
    raise ConvergenceError(
        f"the check between grid points of the rate-limited timing did not settle in {rounds} solves on "
        f"{len(dyn.s)} points ({worst} varies too fast between them; use more points)", "rate-limit margin check",
        rounds, float(np.max(over)))
