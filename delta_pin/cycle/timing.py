"""Minimum-time timing along a fixed path (the phase-plane problem), exact per-step solves.

The problem
-----------
Find the fastest s(t) from rest to rest such that at every instant, for each motor k,

    |a_k(s)·s̈ + b_k(s)·ṡ² + c_k(s)| ≤ T_k·(1 − |θ′_k(s)|·ṡ/Ω_k)          (the torque–speed envelope)

(:mod:`delta_pin.cycle.coefficients`, :mod:`delta_pin.cycle.limits`), and the optional caps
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
On the grid s_0 … s_{N−1} the law of :class:`~delta_pin.cycle.timelaw.TimeLaw` is used:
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
extreme is an admissible root or bound, found exactly (:class:`_Steps`).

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
  :data:`~delta_pin.cycle.limits.DEFAULT_MARGIN`; it scales the caps too). After a solve, the
  torques at seven instants inside every interval are computed by inverse dynamics; where one
  uses more than 1 − δ/2 of the full envelope the margins at that interval's ends are raised and
  the problem re-solved (two or three rounds typically; a :class:`~delta_pin.errors.ConvergenceError`
  if it does not settle). Tests resample the result finely and check it against the full envelope.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from ..dynamics import lagrange
from ..dynamics.dispatch import torques
from ..errors import ConvergenceError, InfeasibleError, InvalidParametersError, as_count, as_float_array, format_point
from ..kinematics import inverse_kinematics, joint_motion, motor_velocity
from ..params import DeltaParams
from .coefficients import DEFAULT_POINTS, PathDynamics, path_dynamics
from .limits import Limits, check_static
from .path import PlanarPath
from .timelaw import TimeLaw

SCHEMES = ("linear", "constant")
"""Discretizations of s̈ within an interval (see the module doc)."""

#: Weights of arc length, tangent turning and time in the grid spacing of :func:`timing_grid`.
DEFAULT_GRID_WEIGHTS = (0.1, 0.2, 0.7)

#: Largest change of ṡ within an interval, relative to its smaller end value, for the linear law.
LINEAR_SPEED_CHANGE = 0.25

#: Instants of every interval (fractions of its duration) where the margin check evaluates the
#: torques. Seven: where s̈ changes much within an interval (a switch) the bulge can peak close to
#: an end, between the quarter points.
CHECK_FRACTIONS = np.arange(1, 8) / 8.0

#: Most re-solves of the margin check.
MAX_MARGIN_ROUNDS = 8

#: What a solve of :func:`with_margin_check` hands back besides its law.
Result = TypeVar("Result")


# ---------------------------------------------------------------------------- per-step solves
class _Steps:
    """Exact per-step solves on plain Python floats (the sequential passes' inner loop).

    Point j's constraints: for each motor k, ``|a u + b x + c + f| ≤ T_jk − γ_jk·√x`` (T, γ margined
    at point j; f the motor friction, φ_jk·√x + χ_jk moving and 0 at rest: the module doc), and the caps.
    """

    def __init__(self, dyn: PathDynamics, limits: Limits, margins: np.ndarray, mvc: np.ndarray, linear: bool):
        torque = (1.0 - margins)[:, None] * np.asarray(limits.torque, dtype=float)[None, :]  # (N, 3)
        gamma = torque * np.abs(dyn.dtheta) / np.asarray(limits.speed, dtype=float)[None, :]
        self.n = len(dyn.s)
        self.h = dyn.steps.tolist()
        self.linear = linear
        self.a, self.b, self.c = dyn.a.tolist(), dyn.b.tolist(), dyn.c.tolist()
        self.g, self.T = gamma.tolist(), torque.tolist()
        self.tol = (1e-12 * np.asarray(limits.torque)).tolist()
        # the margins apply to the caps as well: the mid-interval check covers them too
        scale = (1.0 - margins).tolist()
        self.x_cap = [math.inf] * self.n if limits.max_speed is None else [(limits.max_speed * f) ** 2 for f in scale]
        self.acc = None if limits.max_accel is None else [limits.max_accel * f for f in scale]
        self.k2 = (dyn.kappa**2).tolist()
        self.mvc = mvc.tolist()
        # the grip limit |p′u + p″x + g₀ẑ| ≤ A (limits module doc): g₀·p′_z, g₀·p″_z and g₀² − A² per point
        self.grip = None if limits.grip_accel is None else (
            (limits.gravity * dyn.dp[:, 2]).tolist(), (limits.gravity * dyn.ddp[:, 2]).tolist(),
            [limits.gravity**2 - (limits.grip_accel * f) ** 2 for f in scale])
        # motor friction f = φ·ṡ + χ while moving, 0 at rest (coefficients module doc): the torque a·u + b·x + c + f
        # must stay in each window, so moving, c becomes c + χ and the room's speed term γ·r gains ±φ·r
        self.friction = dyn.has_friction
        if self.friction:
            self.phi = dyn.viscous.tolist()
            self.c_rest = self.c
            self.c = (dyn.c + dyn.coulomb).tolist()

    def _grip_u(self, j: int, x: float, lo: float, hi: float) -> tuple[float, float] | None:
        """[lo, hi] narrowed to the s̈ the grip limit admits at point j with ṡ² = x, or None if empty."""
        assert self.grip is not None
        gt, gn, g0 = self.grip[0][j], self.grip[1][j], self.grip[2][j]
        disc = gt * gt - (self.k2[j] * x * x + 2.0 * gn * x + g0)
        if disc < 0.0:
            return None
        lim = math.sqrt(disc)
        return max(lo, -gt - lim), min(hi, -gt + lim)

    def u_range(self, j: int, x: float) -> tuple[float, float] | None:
        """Admissible s̈ interval at point j with ṡ² = x, or None."""
        r = math.sqrt(x)
        gj, tj = self.g[j], self.T[j]
        return self._within(j, x, [tj[k] - gj[k] * r for k in range(3)])

    def _within(self, j: int, x: float, rooms: list[float]) -> tuple[float, float] | None:
        """The s̈ interval at point j with ṡ² = x where each motor's torque stays within its ``rooms[k]``
        (the envelope left at this speed) and the acceleration and grip caps hold, or None."""
        lo, hi = -math.inf, math.inf
        aj, bj, cj, tj = self.a[j], self.b[j], self.c[j], self.T[j]
        if self.friction:
            # the mechanism's torque within [−room − f, room − f]; at rest (x = 0) both the rest instant (f = 0)
            # and the instant after it (f = χ: the motor has started to turn) must fit
            r = math.sqrt(x)
            nums = [[bj[k] * x + cj[k] + self.phi[j][k] * r] + ([self.c_rest[j][k]] if x == 0.0 else [])
                    for k in range(3)]
        for k in range(3):
            room = rooms[k]
            if room < -self.tol[k]:
                return None
            ak = aj[k]
            for num in (nums[k] if self.friction else (bj[k] * x + cj[k],)):
                if abs(ak) <= 1e-12 * tj[k]:
                    if abs(num) > room + self.tol[k]:
                        return None
                    continue
                u1, u2 = (-room - num) / ak, (room - num) / ak
                if u1 > u2:
                    u1, u2 = u2, u1
                lo, hi = max(lo, u1), min(hi, u2)
        if self.acc is not None:
            room = self.acc[j] ** 2 - self.k2[j] * x * x
            if room < 0.0:
                return None
            lim = math.sqrt(room)
            lo, hi = max(lo, -lim), min(hi, lim)
        if self.grip is not None:
            window = self._grip_u(j, x, lo, hi)
            if window is None:
                return None
            lo, hi = window
        return (lo, hi) if lo <= hi + 1e-12 * max(1.0, abs(hi)) else None

    def free_end(self, j: int, p: float, q: float, v_lo: float, v_hi: float) -> float | None:
        """Largest v ∈ [v_lo, v_hi] admissible at point j as ṡ² = v with s̈ = p·v + q, or None.

        Each torque constraint ±(a(p·r² + q) + b·r² + c) + γ·r ≤ T is a quadratic in r = √v;
        the acceleration cap (p·v + q)² + κ²v² ≤ a_cap² a quadratic in v.
        """
        window = self._cap_window(j, p, q, v_lo, v_hi)
        if window is None:
            return None
        v_lo, v_hi = window
        aj, bj, cj, gj, tj, tol = self.a[j], self.b[j], self.c[j], self.g[j], self.T[j], self.tol
        quads = []
        phi = self.phi[j] if self.friction else (0.0, 0.0, 0.0)
        for k in range(3):
            alpha = aj[k] * p + bj[k]
            beta = aj[k] * q + cj[k]
            if self.friction:  # ±(α r² + β + φ r) + γ r ≤ T: the viscous term shifts the linear coefficient
                quads.append((alpha, gj[k] + phi[k], beta - tj[k], tol[k]))
                quads.append((-alpha, gj[k] - phi[k], -beta - tj[k], tol[k]))
            else:
                quads.append((alpha, gj[k], beta - tj[k], tol[k]))
                quads.append((-alpha, gj[k], -beta - tj[k], tol[k]))
        r_lo, r = math.sqrt(max(v_lo, 0.0)), math.sqrt(max(v_hi, 0.0))
        # Walk down from the top: while some constraint is violated at r, move r to that
        # constraint's largest root below it. Every constraint holds at the returned r, and no
        # larger r ≤ r_hi satisfies them all (each move skips only values violating one of them).
        for _ in range(24):
            for qa, qb, qc, qt in quads:
                if (qa * r + qb) * r + qc > qt:
                    r = _root_below(qa, qb, qc, r)
                    break
            else:
                if self.friction and r == 0.0 and not self._rest_fits(j, q):
                    return None
                return min(r * r, v_hi)  # r_hi² may round above v_hi
            if r < r_lo * (1.0 - 1e-15) - 1e-300:
                return None
        return None

    def _rest_fits(self, j: int, u: float) -> bool:
        """Whether s̈ = u at rest at point j keeps every motor's frictionless torque a·u + c within its standstill
        envelope (at rest the friction vanishes: the instant before the motor turns)."""
        aj, cj, tj, tol = self.a[j], self.c_rest[j], self.T[j], self.tol
        return all(abs(aj[k] * u + cj[k]) <= tj[k] + tol[k] for k in range(3))

    def _cap_window(self, j: int, p: float, q: float, v_lo: float, v_hi: float) -> tuple[float, float] | None:
        """[v_lo, v_hi] narrowed by the acceleration cap (a quadratic in v), or None if empty."""
        if self.acc is not None:
            qa, qb, qc = p * p + self.k2[j], 2.0 * p * q, q * q - self.acc[j] ** 2
            disc = qb * qb - 4.0 * qa * qc
            if disc < 0.0:
                return None
            sq = math.sqrt(disc)
            v_lo, v_hi = max(v_lo, (-qb - sq) / (2.0 * qa)), min(v_hi, (-qb + sq) / (2.0 * qa))
        if self.grip is not None:
            # (p·v + q)² + κ²v² + 2·(g₀p′_z·(p·v + q) + g₀p″_z·v) + g₀² − A² ≤ 0, a quadratic in v (qa > 0)
            gt, gn, g0 = self.grip[0][j], self.grip[1][j], self.grip[2][j]
            qa, qb, qc = p * p + self.k2[j], 2.0 * (p * q + gt * p + gn), q * q + 2.0 * gt * q + g0
            disc = qb * qb - 4.0 * qa * qc
            if disc < 0.0:
                return None
            sq = math.sqrt(disc)
            v_lo, v_hi = max(v_lo, (-qb - sq) / (2.0 * qa)), min(v_hi, (-qb + sq) / (2.0 * qa))
        if v_hi < v_lo:
            if v_hi < v_lo - 1e-12 * max(1.0, v_lo):
                return None
            v_lo = v_hi  # a rounding-level overlap: keep the upper bound (it is a hard one, e.g. β)
        return v_lo, v_hi

    # -- the two steps ---------------------------------------------------------------------
    def forward(self, i: int, x: float, y_max: float) -> tuple[float, float, float] | None:
        """(x_{i+1}, α_i, ω_i): the largest admissible x_{i+1} ≤ y_max from x_i = x, or None."""
        rng = self.u_range(i, x)
        if rng is None:
            return None
        h, j = self.h[i], i + 1
        y_max = min(y_max, self.x_cap[j], self.mvc[j] * (1.0 + 1e-9) + 1e-300)
        if self.linear:
            # α at its upper bound, the free end's ω = (y − x)/h − α
            alpha = rng[1]
            y = self.free_end(j, 1.0 / h, -x / h - alpha, 0.0, y_max)
            step = None if y is None else (y, alpha, (y - x) / h - alpha)
            if step is None:
                # The free end needs more deceleration than ω allows at any y ≤ y_max: y_max
                # itself may be admissible with a smaller α (the braking bound is reached).
                # (When a y < y_max is returned, its upper side binds and a smaller α cannot help.)
                step = self._split(i, x, y_max, rng)
            if step is not None and self._smooth(i, x, step[0], step[1], step[2]):
                return step
        # constant s̈ (the scheme asked for, or where the linear law is not acceptable: _smooth)
        e = 0.5 / h
        lo, hi = max(0.0, x + rng[0] / e), min(y_max, x + rng[1] / e)
        y = self.free_end(j, e, -e * x, lo, hi)
        return None if y is None else (y, (y - x) * e, (y - x) * e)

    def _split(self, i: int, x: float, y: float, rng: tuple[float, float]) -> tuple[float, float, float] | None:
        """(y, α, ω) with α + ω = (y − x)/h admissible at both ends for a given y, or None (``rng``: the
        admissible s̈ range at the interval's start, :meth:`u_range`).

        Among the admissible splits one with α and ω of the same sign is preferred (no overshoot or
        dip of ṡ² inside the interval); otherwise ω is as large as admissible.
        """
        r2 = self.u_range(i + 1, y)
        if r2 is None:
            return None
        total = (y - x) / self.h[i]
        lo, hi = max(rng[0], total - r2[1]), min(rng[1], total - r2[0])
        # (y − x)/h carries a rounding error of about ε·max(x, y)/h
        if lo > hi + 1e-12 * max(1.0, abs(hi)) + 1e-13 * max(x, y) / self.h[i]:
            return None
        lo = min(lo, hi)
        # prefer a split without a sign change (α, ω both of the sign of their sum), else keep ω largest
        same_lo, same_hi = (max(lo, 0.0), min(hi, total)) if total >= 0.0 else (max(lo, total), min(hi, 0.0))
        alpha = same_lo if same_lo <= same_hi else lo
        return y, alpha, total - alpha

    def _smooth(self, i: int, x: float, y: float, alpha: float, omega: float) -> bool:
        """Whether the linear law (α, ω) of interval i from ṡ² = x to y is acceptable.

        ṡ must change by at most :data:`LINEAR_SPEED_CHANGE` of its smaller end value (near rest
        ṡ ∝ √σ is not smooth in s, and the envelope's speed term bulges between the ends), and ṡ²
        must neither overshoot both ends (α > 0 > ω: it could cross the maximum-velocity curve) nor
        dip below zero.
        """
        qx, qy = math.sqrt(x), math.sqrt(y)
        if abs(qy - qx) > LINEAR_SPEED_CHANGE * min(qx, qy) or alpha > 0.0 > omega:
            return False
        return not (alpha < 0.0 < omega and x - alpha * alpha * self.h[i] / (omega - alpha) < 0.0)

    def backward(self, i: int, y: float) -> float | None:
        """Largest admissible x_i from which interval i reaches x_{i+1} = y (maximal deceleration)."""
        j = i + 1
        rng = self.u_range(j, y)
        if rng is None:
            return None
        h = self.h[i]
        x_hi = min(self.x_cap[i], self.mvc[i] * (1.0 + 1e-9) + 1e-300)
        if self.linear:
            omega = rng[0]  # ω at its lower bound, the free end's α = (y − x)/h − ω
            x = self.free_end(i, -1.0 / h, y / h - omega, 0.0, x_hi)
            if x is not None and self._smooth(i, x, y, (y - x) / h - omega, omega):
                return x
        e = 0.5 / h
        return self.free_end(i, -e, e * y, max(0.0, y - rng[1] / e), min(x_hi, y - rng[0] / e))

    def controllable(self, i: int, y_max: float, x_greedy: float | None) -> float | None:
        """β_i: the largest x_i ≤ MVC_i with an admissible step to some x_{i+1} ≤ y_max.

        The greedy step (maximal deceleration into x_{i+1} = y_max) is a lower bound, and it is the
        bound unless a slightly larger x_i still has a forward step — which happens where the
        fixed end's admissible s̈ interval closes steeply with speed (near the maximum-velocity
        curve), so that a lower x_{i+1} admits a larger x_i. Then the threshold of "a forward
        step exists" is bisected between the greedy value and the MVC.
        """
        lo = x_greedy
        if lo is not None and self.forward(i, lo * (1.0 + 1e-9) + 1e-15, y_max) is None:
            return lo
        x_mvc = self.mvc[i]
        if self.forward(i, x_mvc, y_max) is not None:
            return x_mvc
        if lo is None:
            lo = 0.0
            if self.forward(i, 0.0, y_max) is None:
                return None
        return _largest_with_step(self, i, lo, x_mvc, y_max)


def _root_below(qa: float, qb: float, qc: float, r: float) -> float:
    """The largest root ρ < r of qa·ρ² + qb·ρ + qc (positive at r), or −1 if there is none."""
    if abs(qa) <= 1e-300:
        return -qc / qb if qb > 0.0 else -1.0
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return -1.0
    root = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
    r1 = root / qa
    r2 = qc / root if root != 0.0 else r1
    lo, hi = (r1, r2) if r1 <= r2 else (r2, r1)
    # qa > 0: positive outside [lo, hi], so r > hi and hi is the crossing; qa < 0: positive inside,
    # so r ∈ (lo, hi) and lo is the crossing.
    return hi if qa > 0.0 else lo


class _ShapedSteps(_Steps):
    """:class:`_Steps` for a catalogue envelope (:attr:`Limits.shape`): on piece m of the shape the room of
    motor k at point j is ``T_jk·A_m − γ_jkm·r`` (r = ṡ, γ_jkm = T_jk·B_m·|θ′_jk|/Ω_k) for r in that piece's
    speed range, and r ≤ (1 − δ_j)·Ω_k/|θ′_jk| (the highest speed). Each torque constraint is then a
    continuous piecewise quadratic in r; the walk of :meth:`free_end` steps down through its pieces.
    """

    def __init__(self, dyn: PathDynamics, limits: Limits, margins: np.ndarray, mvc: np.ndarray, linear: bool):
        super().__init__(dyn, limits, margins, mvc, linear)
        xi, a_m, b_m = limits.pieces
        self.xi, self.A, self.B = xi.tolist(), a_m.tolist(), b_m.tolist()
        speed = np.asarray(limits.speed, dtype=float)
        w = np.abs(dyn.dtheta)  # (N, 3)
        # r per unit ξ for each motor at each point (inf where the motor does not move along the path)
        with np.errstate(divide="ignore"):
            self.r_of_xi = (speed[None, :] / w).tolist()
            r_max = ((1.0 - margins)[:, None] * speed[None, :] / w).min(axis=1)
        self.x_max = (r_max**2).tolist()
        self.slope = (np.asarray(self.T) * w / speed[None, :]).tolist()  # T_jk·|θ′_jk|/Ω_k: γ per unit B

    def _piece(self, j: int, k: int, r: float) -> int:
        """The shape's piece holding speed r of motor k at point j (the lower one on a breakpoint)."""
        scale = self.r_of_xi[j][k]
        if not math.isfinite(scale):
            return 0
        m = bisect.bisect_left(self.xi, r / scale) - 1
        return min(max(m, 0), len(self.A) - 1)

    def u_range(self, j: int, x: float) -> tuple[float, float] | None:
        if x > self.x_max[j] * (1.0 + 1e-12):
            return None
        r = math.sqrt(x)
        tj, sj = self.T[j], self.slope[j]
        rooms = []
        for k in range(3):
            m = self._piece(j, k, r)
            rooms.append(tj[k] * self.A[m] - sj[k] * self.B[m] * r)
        return self._within(j, x, rooms)

    def free_end(self, j: int, p: float, q: float, v_lo: float, v_hi: float) -> float | None:
        window = self._cap_window(j, p, q, v_lo, min(v_hi, self.x_max[j]))
        if window is None:
            return None
        v_lo, v_hi = window
        aj, bj, cj, tj, tol = self.a[j], self.b[j], self.c[j], self.T[j], self.tol
        alphas = [aj[k] * p + bj[k] for k in range(3)]
        betas = [aj[k] * q + cj[k] for k in range(3)]
        phi = self.phi[j] if self.friction else (0.0, 0.0, 0.0)  # the viscous term, as in _Steps.free_end
        r_lo, r = math.sqrt(max(v_lo, 0.0)), math.sqrt(max(v_hi, 0.0))
        # The walk of _Steps.free_end, piece by piece: a violated constraint moves r to its largest root
        # below r within the current piece, or, if it has none there, to just below the piece's start (the
        # constraint is continuous, so it is violated there too and the next round continues in the piece
        # below). Each move skips only values that violate one constraint.
        for _ in range(32 + 8 * len(self.A)):
            for k in range(3):
                m = self._piece(j, k, r)
                gam, top = self.slope[j][k] * self.B[m], tj[k] * self.A[m]
                start = self.xi[m] * self.r_of_xi[j][k] if m > 0 else 0.0
                moved = False
                for sign in (1.0, -1.0):
                    qa, qc = sign * alphas[k], sign * betas[k] - top
                    qb = gam + sign * phi[k] if self.friction else gam
                    if (qa * r + qb) * r + qc > tol[k]:
                        root = _root_below(qa, qb, qc, r)
                        r = root if root >= start else (start * (1.0 - 1e-15) if m > 0 else -1.0)
                        moved = True
                        break
                if moved:
                    break
            else:
                if self.friction and r == 0.0 and not self._rest_fits(j, q):
                    return None
                return min(r * r, v_hi)
            if r < r_lo * (1.0 - 1e-15) - 1e-300:
                return None
        return None


# ---------------------------------------------------------------------------- the passes
@dataclass(frozen=True)
class MinimumTime:
    """A minimum-time law and its by-products.

    Attributes:
        law: the time law.
        dyn: the coefficients it was planned on (its grid).
        limits: the limits.
        beta: (N,) controllable bound on ṡ² [m²/s²] (backward pass).
        mvc: (N,) maximum-velocity curve [m²/s²] (with the margins).
        margins: (N,) the relative envelope margins finally used at the grid points.
        rounds: solves run by the margin check (1 = the first plan passed).
    """

    law: TimeLaw
    dyn: PathDynamics
    limits: Limits
    beta: np.ndarray
    mvc: np.ndarray
    margins: np.ndarray
    rounds: int

    @property
    def duration(self) -> float:
        return self.law.duration


def phase_plane_passes(dyn: PathDynamics, limits: Limits, margins: np.ndarray, linear: bool,
                       ends: tuple[float, float] = (0.0, 0.0)) -> tuple[TimeLaw, np.ndarray, np.ndarray]:
    """The backward and forward passes on ``dyn``'s grid with these margins (one solve, no margin check).

    Args:
        dyn: the path's coefficients on its grid of N points; limits: the envelope and caps.
        margins: (N,) relative envelope margins δ at the grid points [1].
        linear: s̈ linear in s within an interval (``scheme="linear"``), else constant (the law of
            :meth:`TimeLaw.constant`, which :mod:`delta_pin.cycle.energy` starts from).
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
    steps = (_Steps if limits.shape is None else _ShapedSteps)(dyn, limits, margins, mvc, linear)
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
            beta[i] = _largest_with_step(steps, i, 0.0, x[i], beta[i + 1])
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


def _largest_with_step(steps: _Steps, i: int, lo: float, hi: float, y_max: float) -> float:
    """The largest x' in [lo, hi) with an admissible forward step from grid point i, by bisection
    (``lo`` must have one, ``hi`` not)."""
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        if steps.forward(i, mid, y_max) is not None:
            lo = mid
        else:
            hi = mid
    return lo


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
        law, beta, mvc = phase_plane_passes(dyn, limits, margins, scheme == "linear", _check_ends(ends))
        return law, (law, beta, mvc)

    (law, beta, mvc), margins, rounds = with_margin_check(dyn, limits, solve, check)
    return MinimumTime(law, dyn, limits, beta, mvc, margins, rounds)


def _check_ends(ends: tuple[float, float]) -> tuple[float, float]:
    """The boundary path speeds (ṡ_start, ṡ_end) [m/s] checked: two finite numbers ≥ 0."""
    try:
        start, end = (float(v) for v in ends)
    except (TypeError, ValueError):
        raise InvalidParametersError(f"ends must be two path speeds ≥ 0 m/s, got {ends!r}", "ends", ends) from None
    if not (math.isfinite(start) and math.isfinite(end) and start >= 0.0 and end >= 0.0):
        raise InvalidParametersError(f"ends must be two finite path speeds ≥ 0 m/s, got {ends!r}", "ends", ends)
    return start, end


def with_margin_check(dyn: PathDynamics, limits: Limits, solve: Callable[[np.ndarray], tuple[TimeLaw, Result]],
                      check: bool = True) -> tuple[Result, np.ndarray, int]:
    """Solve with the planning margins, then raise them where the torque bulges between grid points.

    Args:
        solve: ``margins -> (law, result)``; it is called again after each raise.
        check: run the mid-interval check at all (else one solve with the default margins).

    Returns:
        (result, margins, rounds) of the last solve.
    """
    margins = np.full(len(dyn.s), limits.margin)
    for rounds in range(1, MAX_MARGIN_ROUNDS + 1):
        law, result = solve(margins)
        if not check:
            break
        bad, bump = margin_bumps(dyn, law, limits)
        if bad.size == 0:
            break
        if rounds >= MAX_MARGIN_ROUNDS or np.any(margins[bad] + bump >= 0.5):
            raise_unconverged(dyn, rounds, float(np.max(bump) - 0.5 * limits.margin) / 2.0,
                              binding_constraint(dyn, law, limits, bad))
        margins[bad] += bump
        margins[bad + 1] += bump
    return result, margins, rounds


def margin_bumps(dyn: PathDynamics, law: TimeLaw, limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Intervals whose checked torques use more than 1 − δ/2 of the full envelope, and the margin
    increase for both of their ends (twice the excess plus δ/2: the bulge's own size, with room)."""
    over = midpoint_usage(dyn, law, limits) - (1.0 - 0.5 * limits.margin)
    bad = np.flatnonzero(over > 0.0)
    return bad, 2.0 * over[bad] + 0.5 * limits.margin


def raise_unconverged(dyn: PathDynamics, rounds: int = MAX_MARGIN_ROUNDS, excess: float | None = None,
                      binding: str = "torque") -> None:
    """Raise the :class:`ConvergenceError` of a margin check that did not settle.

    Args:
        rounds: the solves run; excess: the largest checked usage's excess over 1 − δ/2 of its limit
            in the last round [1] (its residual).
        binding: which limit the worst checked sample exceeded (:func:`binding_constraint`): the motors'
            envelope (``"torque"``), or a platform cap (``"max_accel"``, ``"max_speed"``), named in the message.
    """
    caps = {"max_accel": "the platform acceleration cap max_accel",
            "max_speed": "the platform speed cap max_speed",
            "motor_speed": "the motors' highest speed",
            "grip": "the grip-force limit"}
    if binding in caps:
        why = (f"{caps[binding]} is what binds between them: the motion along the curved path varies too fast "
               "for it; raise the cap, or use more points")
    else:
        why = "the torque varies too fast between them; use more points"
    raise ConvergenceError(
        f"the envelope check between grid points did not settle in {MAX_MARGIN_ROUNDS} rounds on a grid of "
        f"{len(dyn.s)} points ({why})", "envelope margin check", rounds, excess)


def binding_constraint(dyn: PathDynamics, law: TimeLaw, limits: Limits, bad: np.ndarray) -> str:
    """Which limit the checked samples of the intervals ``bad`` exceed most: ``"torque"`` (the envelope),
    ``"max_accel"`` or ``"max_speed"`` (the caps)."""
    usages = midpoint_usages(dyn, law, limits)
    worst = {name: float(np.max(use[bad], initial=-np.inf)) for name, use in usages.items()}
    return max(worst, key=lambda name: worst[name])


def midpoint_usage(dyn: PathDynamics, law: TimeLaw, limits: Limits) -> np.ndarray:
    """Largest |τ_k|/τ_avail,k over the motors at :data:`CHECK_FRACTIONS` of every interval's
    duration, (N − 1,) [1] (also the caps' usage, when given).

    The torques come from inverse dynamics of the actual motion (not from a, b, c) — Method A for the
    lumped model, else the planning method — against the unmargined envelope.
    """
    return np.max(np.stack(list(midpoint_usages(dyn, law, limits).values())), axis=0)


def midpoint_usages(dyn: PathDynamics, law: TimeLaw, limits: Limits) -> dict[str, np.ndarray]:
    """The usages of :func:`midpoint_usage` by limit: ``"torque"`` (the envelope, every motor),
    ``"max_accel"`` and ``"max_speed"`` (the caps that are set), ``"motor_speed"`` (|θ̇_k|/Ω_k, a shaped
    envelope's highest speed), ``"grip"`` (|a − g|/A_grip, the grip limit), each (N − 1,) [1]."""
    n = len(law.s) - 1
    frac = CHECK_FRACTIONS
    idx = np.repeat(np.arange(n), frac.size)
    s, sd, sdd = law.local(idx, (frac[None, :] * law.dt[:, None]).ravel())
    p, dp, ddp = dyn.path.evaluate(s)
    v, a = dp * sd[:, None], dp * sdd[:, None] + ddp * (sd**2)[:, None]
    if dyn.mass_model == "lumped":
        # Method A is the lumped model exactly (it agrees with Pinocchio to ~1e-15) and ~20× faster
        tau = lagrange.torques(dyn.params, p, v, a)
        theta_dot = motor_velocity(dyn.params, p, inverse_kinematics(dyn.params, p), v)
    else:
        motion = joint_motion(dyn.params, p, v, a)
        tau, theta_dot = torques(dyn.params, motion, dyn.method, dyn.mass_model), motion.theta_dot
    avail = limits.available_within(theta_dot)
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(avail > 0.0, np.abs(tau) / np.where(avail > 0.0, avail, 1.0), np.inf)
    out = {"torque": use.max(axis=1)}
    if limits.shape is not None:
        out["motor_speed"] = (np.abs(theta_dot) / np.asarray(limits.speed)).max(axis=1)
    if limits.max_accel is not None:
        out["max_accel"] = np.linalg.norm(a, axis=1) / limits.max_accel
    if limits.max_speed is not None:
        out["max_speed"] = sd / limits.max_speed
    if limits.grip_accel is not None:
        out["grip"] = np.linalg.norm(a + np.array([0.0, 0.0, limits.gravity]), axis=1) / limits.grip_accel
    return {name: u.reshape(n, frac.size).max(axis=1) for name, u in out.items()}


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
        if friction:  # moving: the friction φ·ṡ + χ shifts the window (the _Steps doc)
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


# ---------------------------------------------------------------------------- grid and one call
def graded_grid(path: PlanarPath, n_points: int, weights: tuple[float, float, float], law: TimeLaw | None = None
                ) -> np.ndarray:
    """Arc lengths [m] of ``n_points`` spaced evenly in w_s·s/L + w_θ·θ(s)/Θ + w_t·t(s)/T.

    θ is the tangent's cumulative turning (:meth:`PlanarPath.turning`, Θ its total) and t(s) the
    time of ``law`` (its weight is ignored without one): points crowd where the path turns and
    where the motion is slow.
    """
    n_points = as_count(n_points, "n_points", 3)
    w_s, w_turn, w_t = weights
    fine = np.linspace(0.0, path.length, max(4 * n_points, 2000))
    xi = w_s * fine / path.length
    turn = path.turning(fine)
    xi = xi + (w_turn * turn / turn[-1] if turn[-1] > 1e-9 else w_turn * fine / path.length)
    if law is not None:
        t = np.interp(fine, law.s, law.t)
        xi = xi + w_t * t / law.duration
    else:
        xi = xi / (w_s + w_turn)
    s = np.interp(np.linspace(0.0, xi[-1], n_points), xi, fine)
    s[0], s[-1] = 0.0, path.length
    return s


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
    ends = _check_ends(ends)
    grid = timing_grid(params, path, limits, n_points, mass_model=mass_model, method=method, ends=ends) if graded \
        else n_points
    dyn = path_dynamics(params, path, grid, mass_model=mass_model, method=method)
    return minimum_time(dyn, limits, scheme=scheme, ends=ends)
