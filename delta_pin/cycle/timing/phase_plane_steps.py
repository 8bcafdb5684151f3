"""The exact per-step solves of the phase-plane passes (:mod:`delta_pin.cycle.timing.phase_plane`).

With one end of an interval fixed, the constraints of that end bound its acceleration linearly; the
free end's acceleration is affine in its x = r², so its constraints are quadratics in r — each step's
extreme is an admissible root or bound, found exactly on plain Python floats (the passes' inner loop).
:class:`PhaseSteps` is the torque–speed line's, :class:`ShapedPhaseSteps` a catalogue curve's.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from ..coefficients import PathDynamics
from .constraints import Limits

#: Largest change of ṡ within an interval, relative to its smaller end value, for the linear law.
LINEAR_SPEED_CHANGE = 0.25


class PhaseSteps:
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
                    r = root_below(qa, qb, qc, r)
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
        return largest_with_step(self, i, lo, x_mvc, y_max)


def root_below(qa: float, qb: float, qc: float, r: float) -> float:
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


class ShapedPhaseSteps(PhaseSteps):
    """:class:`PhaseSteps` for a catalogue envelope (:attr:`Limits.shape`): on piece m of the shape the room of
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
        phi = self.phi[j] if self.friction else (0.0, 0.0, 0.0)  # the viscous term, as in PhaseSteps.free_end
        r_lo, r = math.sqrt(max(v_lo, 0.0)), math.sqrt(max(v_hi, 0.0))
        # The walk of PhaseSteps.free_end, piece by piece: a violated constraint moves r to its largest root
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
                        root = root_below(qa, qb, qc, r)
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


def largest_with_step(steps: PhaseSteps, i: int, lo: float, hi: float, y_max: float) -> float:
    """The largest x' in [lo, hi) with an admissible forward step from grid point i, by bisection
    (``lo`` must have one, ``hi`` not)."""
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        if steps.forward(i, mid, y_max) is not None:
            lo = mid
        else:
            hi = mid
    return lo
