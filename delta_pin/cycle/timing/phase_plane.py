"""Minimum-time timing along a fixed path (the phase-plane problem), exact per-step solves.

The problem
-----------
Find the fastest s(t) from rest to rest such that at every instant, for each motor k,

    |a_k(s)·s̈ + b_k(s)·ṡ² + c_k(s)| ≤ T_k·(1 − |θ′_k(s)|·ṡ/Ω_k)          (the torque–speed envelope)

(:mod:`delta_pin.cycle.coefficients`, :mod:`delta_pin.cycle.timing.constraints`), and the optional caps
ṡ ≤ v_cap and s̈² + κ²ṡ⁴ ≤ a_cap². In the phase plane (x = ṡ², u = s̈) the ṡ = √x term makes
the admissible region non-linear, so each step below is solved exactly in closed form rather
than by linear programming.

**Motor friction** f = φ(s)·ṡ + χ(s) while moving (0 at rest; :mod:`delta_pin.cycle.coefficients`) is
folded into each motor's window at its speed: the rigid mechanism's torque a·s̈ + b·ṡ² + c must lie in
[−room − f, room − f], room = T_k·(1 − |θ′_k|·ṡ/Ω_k). Moving, χ adds to c and φ·ṡ to the room's speed term
(γ ± φ on the two sides), so every constraint keeps its form (a quadratic in r = ṡ) and is solved as
exactly. At a rest point both the rest instant (f = 0) and the instant after it (f = χ) must fit.

Discretization
--------------
On the grid s_0 … s_{N−1} the law of :class:`~delta_pin.cycle.grid_laws.TimeLaw` is used:
``scheme="linear"`` (default) lets s̈ run linearly in s from α_i to ω_i within interval i, and
requires (s_i, x_i, α_i) and (s_{i+1}, x_{i+1}, ω_i) to be admissible — both ends of every
interval can then sit on the limit, and the torque between grid points deviates from it by
O(h²) only. It falls back to constant s̈ where ṡ² would overshoot both ends of an interval
(α > 0 > ω: it could cross the maximum-velocity curve between them) and where ṡ changes by more
than a quarter within the interval — near rest, where ṡ ∝ √σ is not smooth in s.
``scheme="constant"`` (α_i = ω_i: TOPP-RA's interpolation discretization) requires the single s̈_i
to be admissible at both ends; there the end that is not binding lies O(h) below the limit (a
saw-tooth in time).

With one end fixed, the constraints of that end bound its acceleration linearly; the free end's
acceleration is affine in its x = r², so its constraints are quadratics in r — each step's
extreme is an admissible root or bound, found exactly (:mod:`~delta_pin.cycle.timing.phase_plane_steps`).

* **backward pass** (the controllable set): β_{N−1} = 0; β_i is the largest x_i ≤ MVC_i from
  which interval i reaches some x_{i+1} ≤ β_{i+1}. The greedy step (maximal deceleration into
  x_{i+1} = β_{i+1}) gives it unless a slightly larger x_i still has a forward step (near the
  maximum-velocity curve a lower x_{i+1} can admit a larger x_i); then the threshold of "a
  forward step exists" is bisected;
* **moving ends** (``ends``, a conveyor pick or place): β_{N−1} = ṡ_end² instead of 0 and x_0 = ṡ_start²; a
  start above β_0 (the platform cannot brake in time for the rest of the path) or a forward pass that ends
  below ṡ_end² (the path is too short to reach it) is an :class:`~delta_pin.errors.InfeasibleError` whose
  ``available`` is the speed the envelope allows there;
* **forward pass**: x_0 = 0 and each x_{i+1} the largest admissible value ≤ β_{i+1}: maximal
  acceleration until the braking bound is met, then along it — the bang-bang law. Where a speed
  below β_i has no admissible step (the controllable speeds are not an interval there — rare, on
  coarse grids), β_i is lowered to the largest speed that has one and the previous step redone.

Accuracy safeguards
-------------------
* **Grid.** :func:`timing_grid` spaces the points evenly in a blend of arc length, the tangent's
  turning angle and time taken from a coarse first solve, so that sharp turns (a small lift's
  fillets turn within millimetres) and slow stretches (leaving and reaching rest, the dips of the
  maximum-velocity curve) get short intervals.
* **Margin.** The envelope is planned with a relative margin δ (per grid point, default
  :data:`~delta_pin.cycle.timing.constraints.DEFAULT_MARGIN`; it scales the caps too). After a solve, the
  torques at seven instants inside every interval are computed by inverse dynamics; where one
  uses more than 1 − δ/2 of the full envelope the margins at that interval's ends are raised and
  the problem re-solved (two or three rounds typically; a :class:`~delta_pin.errors.ConvergenceError`
  if it does not settle). Tests resample the result finely and check it against the full envelope.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ...errors import ConvergenceError, InfeasibleError, InvalidParametersError, as_count, as_float_array, format_point
from ...params import DeltaParams
from ..coefficients import DEFAULT_POINTS, PathDynamics, path_dynamics
from ..grid_laws import TimeLaw
from ..path import PlanarPath
from .constraints import Limits, check_static
from .grid import graded_grid
from .margin_check import with_margin_check
from .moving_ends import check_ends
from .phase_plane_steps import PhaseSteps, ShapedPhaseSteps, largest_with_step
from .result import Timing

SCHEMES = ("linear", "constant")
"""Discretizations of s̈ within an interval (see the module doc)."""

#: Weights of arc length, tangent turning and time in the grid spacing of :func:`timing_grid`.
DEFAULT_GRID_WEIGHTS = (0.1, 0.2, 0.7)

# ---------------------------------------------------------------------------- the passes
@dataclass(frozen=True)
class MinimumTime(Timing):
    """A minimum-time timing (:class:`~delta_pin.cycle.timing.result.Timing`) and the passes' by-products.

    Attributes:
        law: the bang-bang time law.
        beta: (N,) controllable bound on ṡ² [m²/s²] (backward pass).
        mvc: (N,) maximum-velocity curve [m²/s²] (with the margins).
    """

    law: TimeLaw
    beta: np.ndarray
    mvc: np.ndarray


def phase_plane_passes(dyn: PathDynamics, limits: Limits, margins: np.ndarray, linear: bool,
                       ends: tuple[float, float] = (0.0, 0.0)) -> tuple[TimeLaw, np.ndarray, np.ndarray]:
    """The backward and forward passes on ``dyn``'s grid with these margins (one solve, no margin check).

    Args:
        dyn: the path's coefficients on its grid of N points; limits: the envelope and caps.
        margins: (N,) relative envelope margins δ at the grid points [1].
        linear: s̈ linear in s within an interval (``scheme="linear"``), else constant (the law of
            :meth:`TimeLaw.constant`, which :mod:`delta_pin.cycle.timing.energy` starts from).
        ends: the path speeds ṡ at the start and the end [m/s] (rest to rest by default; a moving end, e.g.
            a conveyor pick, fixes β_{N−1} = ṡ_end² and x_0 = ṡ_start²).

    Returns:
        (law, β, mvc): the bang-bang time law, the controllable bound β on ṡ² (N,) [m²/s²] and the
        maximum-velocity curve (N,) [m²/s²].

    Raises:
        InfeasibleError: no admissible motion (the envelope cannot brake or move the platform), or a
            moving end the envelope cannot start from or reach.
    """
    mvc = max_velocity_curve(dyn, limits, margins)
    steps = (PhaseSteps if limits.shape is None else ShapedPhaseSteps)(dyn, limits, margins, mvc, linear)
    n = steps.n
    x_start, x_end = ends[0] ** 2, ends[1] ** 2
    for k, x_k, what in ((0, x_start, "start"), (n - 1, x_end, "end")):
        if x_k > steps.mvc[k] * (1.0 + 1e-9) or x_k > steps.x_cap[k]:
            raise InfeasibleError(
                f"the path speed {math.sqrt(x_k):.6g} m/s at the {what} of the path ({format_point(dyn.p[k])} m) is "
                f"above the {math.sqrt(min(steps.mvc[k], steps.x_cap[k])):.6g} m/s the envelope and caps admit there",
                f"path speed at the {what}", math.sqrt(x_k), math.sqrt(min(steps.mvc[k], steps.x_cap[k])), "m/s",
                dyn.p[k])
    beta = [0.0] * n
    beta[-1] = x_end
    for i in range(n - 2, -1, -1):
        xb = steps.backward(i, beta[i + 1])
        if xb is None or xb < steps.mvc[i] * (1.0 - 1e-9):
            x_cap = steps.controllable(i, beta[i + 1], xb)
            if x_cap is not None and (xb is None or x_cap > xb):
                xb = x_cap
        if xb is None:
            prm = dyn.params
            friction = "" if not dyn.has_friction else (
                f" with the motors' friction ({', '.join(f'{v:g}' for v in prm.viscous_friction)} N·m·s/rad, "
                f"{', '.join(f'{v:g}' for v in prm.coulomb_friction)} N·m) against "
                f"{', '.join(f'{v:g}' for v in limits.torque)} N·m at standstill")
            raise InfeasibleError(
                f"no admissible motion through {format_point(dyn.p[i])} m (grid point {i}): the envelope "
                f"cannot brake the platform there{friction}", "admissible motion", point=dyn.p[i])
        beta[i] = xb
    if x_start > beta[0] * (1.0 + 1e-9):
        raise InfeasibleError(
            f"the path cannot be started at {ends[0]:.6g} m/s: from {format_point(dyn.p[0])} m the envelope brakes "
            f"in time for the rest of the path from at most {math.sqrt(beta[0]):.6g} m/s", "path speed at the start",
            ends[0], math.sqrt(beta[0]), "m/s", dyn.p[0])
    x = [0.0] * n
    x[0] = min(x_start, beta[0])
    alpha, omega = [0.0] * (n - 1), [0.0] * (n - 1)
    i = 0
    while i < n - 1:
        step = steps.forward(i, x[i], beta[i + 1])
        if step is None:
            # x_i ≤ β_i but no step from it: the controllable speeds at i are not an interval
            # (rare: coarse grids, switches between the two laws). Lower β_i to the largest x with
            # a step and redo the previous step under the tighter bound.
            if i == 0 or steps.forward(i, 0.0, beta[i + 1]) is None:
                # the backward pass found speeds there, so the discretization failed, not the design
                raise ConvergenceError(
                    f"the forward pass found no admissible step at {format_point(dyn.p[i])} m (grid point {i}); "
                    "try another grid", "phase-plane forward pass", i)
            beta[i] = largest_with_step(steps, i, 0.0, x[i], beta[i + 1])
            i -= 1
            continue
        x[i + 1], alpha[i], omega[i] = step
        i += 1
    if x[-1] < x_end * (1.0 - 1e-9):
        raise InfeasibleError(
            f"the path is too short to reach {ends[1]:.6g} m/s at its end {format_point(dyn.p[-1])} m: the envelope "
            f"accelerates the platform to {math.sqrt(x[-1]):.6g} m/s only", "path speed at the end", ends[1],
            math.sqrt(x[-1]), "m/s", dyn.p[-1])
    x[-1] = x_end
    return TimeLaw(dyn.s, np.array(x), np.array(alpha), np.array(omega)), np.array(beta), mvc


def minimum_time(dyn: PathDynamics, limits: Limits, *, scheme: str = "linear", check: bool = True,
                 ends: tuple[float, float] = (0.0, 0.0)) -> MinimumTime:
    """The fastest s(t) from rest to rest along ``dyn.path`` within ``limits`` on ``dyn``'s grid.

    Args:
        scheme: ``"linear"`` or ``"constant"`` s̈ within an interval (see the module doc).
        check: run the mid-interval margin check (re-solving with raised margins where needed).
        ends: path speeds ṡ [m/s] at the start and end (default rest to rest; :func:`phase_plane_passes`).

    Raises:
        InvalidParametersError: an unknown scheme.
        InfeasibleError: a motor cannot hold the platform statically somewhere on the path, or no
            admissible motion exists.
        ConvergenceError: the forward pass or the margin check did not settle on this grid.
    """
    if not isinstance(scheme, str) or scheme not in SCHEMES:
        raise InvalidParametersError(f"unknown scheme {scheme!r}; expected one of {', '.join(SCHEMES)}",
                                     "scheme", scheme)
    check_static(dyn, limits)

    def solve(margins: np.ndarray) -> tuple[TimeLaw, tuple[TimeLaw, np.ndarray, np.ndarray]]:
        law, beta, mvc = phase_plane_passes(dyn, limits, margins, scheme == "linear", check_ends(ends))
        return law, (law, beta, mvc)

    (law, beta, mvc), margins, rounds = with_margin_check(dyn, limits, solve, check)
    return MinimumTime(law=law, dyn=dyn, limits=limits, margins=margins, rounds=rounds, beta=beta, mvc=mvc)



def max_velocity_curve(dyn: PathDynamics, limits: Limits, margins: npt.ArrayLike | None = None,
                       iterations: int = 64) -> np.ndarray:
    """The maximum-velocity curve: the largest ṡ² with a non-empty admissible s̈ range, (N,) [m²/s²].

    ``margins``: the envelope margin δ per grid point (N,) [1] (default: ``limits.margin`` everywhere).

    Vectorized bisection per grid point from x = 0 (an island of admissible speeds above a gap
    would be missed; the passes never go above this curve).
    """
    margins = np.full(len(dyn.s), limits.margin) if margins is None else np.asarray(margins)
    torque = (1.0 - margins)[:, None] * np.asarray(limits.torque)[None, :]
    gamma = torque * np.abs(dyn.dtheta) / np.asarray(limits.speed)[None, :]

    if limits.shape is not None:
        shape = np.array(limits.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            xi_per_r = np.abs(dyn.dtheta) / np.asarray(limits.speed)[None, :]  # ξ = |θ′|·r/Ω

    friction = dyn.has_friction

    def feasible(x: np.ndarray) -> np.ndarray:
        r = np.sqrt(x)[:, None]
        if limits.shape is None:
            room = torque - gamma * r
        else:
            xi = xi_per_r * r
            room = np.where(xi <= (1.0 - margins)[:, None], torque * np.interp(xi, shape[:, 0], shape[:, 1]), -1.0)
        num = dyn.b * x[:, None] + dyn.c
        if friction:  # moving: the friction φ·ṡ + χ shifts the window (the PhaseSteps doc)
            num = num + dyn.viscous * r + dyn.coulomb
        with np.errstate(divide="ignore", invalid="ignore"):
            u1, u2 = (-room - num) / dyn.a, (room - num) / dyn.a
        lo = np.minimum(u1, u2).max(axis=1)
        hi = np.maximum(u1, u2).min(axis=1)
        ok = (room.min(axis=1) >= 0.0) & (lo <= hi)
        if limits.max_accel is not None:
            room_a = (limits.max_accel * (1.0 - margins)) ** 2 - dyn.kappa**2 * x**2
            cap = np.sqrt(np.maximum(room_a, 0.0))
            ok &= (room_a >= 0.0) & (np.maximum(lo, -cap) <= np.minimum(hi, cap))
            lo, hi = np.maximum(lo, -cap), np.minimum(hi, cap)
        if limits.grip_accel is not None:
            gt, gn = limits.gravity * dyn.dp[:, 2], limits.gravity * dyn.ddp[:, 2]
            disc = gt**2 - (dyn.kappa**2 * x**2 + 2.0 * gn * x + limits.gravity**2
                            - (limits.grip_accel * (1.0 - margins)) ** 2)
            lim = np.sqrt(np.maximum(disc, 0.0))
            ok &= (disc >= 0.0) & (np.maximum(lo, -gt - lim) <= np.minimum(hi, -gt + lim))
        return ok

    with np.errstate(divide="ignore"):
        bound = np.min(np.asarray(limits.speed) / np.maximum(np.abs(dyn.dtheta), 1e-300), axis=1) ** 2
    if limits.shape is not None:
        bound = bound * (1.0 - margins) ** 2  # the highest speed, margined
    hi = np.minimum(bound, 1e6)
    if limits.max_speed is not None:
        hi = np.minimum(hi, (limits.max_speed * (1.0 - margins)) ** 2)
    lo = np.zeros_like(hi)
    top = feasible(hi)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        ok = feasible(mid)
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return np.where(top, hi, lo)


def timing_grid(params: DeltaParams, path: PlanarPath, limits: Limits, n_points: int = DEFAULT_POINTS, *,
                weights: tuple[float, float, float] = DEFAULT_GRID_WEIGHTS, mass_model: str = "lumped",
                method: str = "pinocchio", ends: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """Arc lengths [m] of an ``n_points`` grid graded by arc length, turning and time (:func:`graded_grid`).

    The time comes from a coarse minimum-time solve (n_points/4 points, at least 60) on a grid
    graded by arc length and turning alone: slow stretches and sharp turns get short intervals.
    """
    n_points = as_count(n_points, "n_points", 3)
    w = as_float_array(weights, "weights")
    if w.shape != (3,) or not np.all(w >= 0.0) or w.sum() <= 0.0 or not np.isfinite(w.sum()):
        raise InvalidParametersError(f"grid weights must be three values ≥ 0, not all 0, got {weights}",
                                     "weights", weights)
    coarse_grid = graded_grid(path, max(60, n_points // 4), (0.5, 0.5, 0.0))
    coarse = path_dynamics(params, path, coarse_grid, mass_model=mass_model, method=method)
    law = minimum_time(coarse, limits, check=False, ends=ends).law
    return graded_grid(path, n_points, weights, law)


def time_optimal(params: DeltaParams, path: PlanarPath, limits: Limits, n_points: int = DEFAULT_POINTS, *,
                 graded: bool = True, scheme: str = "linear", mass_model: str = "lumped",
                 method: str = "pinocchio", ends: tuple[float, float] = (0.0, 0.0)) -> MinimumTime:
    """Minimum time along ``path``: grid (graded by a coarse solve, or uniform), coefficients, passes.

    Args:
        params: the robot as it moves (payload and reflected rotor inertia included).
        ends: path speeds ṡ [m/s] at the start and the end (default rest to rest).
    """
    n_points = as_count(n_points, "n_points", 3)
    ends = check_ends(ends)
    grid = timing_grid(params, path, limits, n_points, mass_model=mass_model, method=method, ends=ends) if graded \
        else n_points
    dyn = path_dynamics(params, path, grid, mass_model=mass_model, method=method)
    return minimum_time(dyn, limits, scheme=scheme, ends=ends)
