"""A planned cycle: its legs (path, robot, time law) and the :class:`Cycle` they make, a
:class:`~delta_pin.motion.Motion`, with what sizing needs from it (metrics, grip force, step loss).

A :class:`Cycle`'s switch times are every grid point of every leg's time law (s̈ may jump at each)
and every joint of its paths' pieces, its segments are its legs with their robots (the payload on the
loaded legs only), so it can be replayed, simulated and shown like a line. :func:`~delta_pin.cycle.planner.plan_cycle`
makes one.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from ..dynamics.dispatch import torques
from ..errors import InvalidParametersError
from ..kinematics import JointMotion, joint_motion
from ..motion import MotionSamples, Segment, assemble, check_side, stretch_of, uniform_times
from ..motor import MotorParams
from ..params import DeltaParams
from .grid_laws import JerkLaw, TimeLaw
from .path import PlanarPath
from .sizing import MotorMetrics, StepLoss, motor_metrics, step_loss
from .timing.constraints import Limits

#: Samples per grid interval for the metrics (Simpson, odd).
METRIC_SAMPLES = 5


@dataclass(frozen=True)
class Leg:
    """One rest-to-rest stretch of the cycle.

    Attributes:
        name: e.g. ``"pick→place"`` or ``"place→pick 2/3"``.
        path: its path; params: the robot moving it (payload and reflected rotor inertia included).
        load_kg: the picked object's mass carried on this leg [kg].
        law: its time law.
    """

    name: str
    path: PlanarPath
    params: DeltaParams
    load_kg: float
    law: TimeLaw | JerkLaw

    @property
    def duration(self) -> float:
        return self.law.duration

    def motion(self, t: ArrayLike, side: str = "right") -> JointMotion:
        """Platform and joint motion at local times t ∈ [0, duration] [s]."""
        q = self.law.at(t, side)
        return _motion(self.params, self.path, q.s, q.sd, q.sdd)

    def motion_in(self, interval: np.ndarray, tau: np.ndarray) -> JointMotion:
        """Platform and joint motion at times τ (N,) [s] after the start of grid intervals ``interval`` (N,)
        of its law (each τ within [0, dt_i]): the formula of that interval even at its ends."""
        s, sd, sdd = self.law.local(interval, np.clip(tau, 0.0, self.law.dt[interval]))
        return _motion(self.params, self.path, s, sd, sdd)

    def joint_times(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the leg passes the joints of its path's pieces that are no grid point of its law: the
        grid interval (J,) and the time τ (J,) [s] into it (the path's curvature, or its rate, may
        change there). Bisection on the interval's closed-form s(τ), to the last bit."""
        s = self.law.s
        joints = self.path.breaks[1:-1]
        i = np.clip(np.searchsorted(s, joints, side="right") - 1, 0, len(s) - 2)
        inside = (joints > s[i]) & (joints < s[i + 1])
        i, joints = i[inside], joints[inside]
        lo, hi = np.zeros(joints.size), self.law.dt[i].copy()
        for _ in range(80):  # s(τ) increases on the interval (ṡ > 0 inside a leg): halve until lo, hi meet
            mid = 0.5 * (lo + hi)
            below = self.law.local(i, mid)[0] < joints
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return i, hi


def _motion(params: DeltaParams, path: PlanarPath, s: np.ndarray, sd: np.ndarray, sdd: np.ndarray) -> JointMotion:
    """The joint motion of ``path`` at arc lengths s [m] with path speeds ṡ [m/s] and accelerations s̈ [m/s²], (N,)."""
    p, dp, ddp = path.evaluate(s)
    return joint_motion(params, p, dp * sd[:, None], dp * sdd[:, None] + ddp * (sd**2)[:, None])


def rest_motion(params: DeltaParams, path: PlanarPath, s: np.ndarray) -> JointMotion:
    """The robot at rest at arc lengths ``s`` (N,) [m] of ``path``: zero joint rates and accelerations."""
    zero = np.zeros_like(np.asarray(s, dtype=float))
    return _motion(params, path, s, zero, zero)


@dataclass(frozen=True)
class QuadratureSamples:
    """A cycle at the instants its metrics integrate over: every leg's law sampled per grid interval, both ends
    (a grid point twice, so a jump of s̈ there is resolved), M samples in all.

    Attributes:
        t: (M,) cycle times [s]; weights: (M,) Simpson weights [s], each leg's intervals integrated on their own,
            Σ = the cycle time; theta_dot: (M, 3) motor rates [rad/s]; tau: (M, 3) motor torques [N·m] (Pinocchio,
            with each leg's robot); leg: (M,) the index of the leg each sample belongs to.
    """

    t: np.ndarray
    weights: np.ndarray
    theta_dot: np.ndarray
    tau: np.ndarray
    leg: np.ndarray

    def __len__(self) -> int:
        return int(self.t.size)


@dataclass(frozen=True)
class Cycle:
    """A planned cycle and what sizing needs from it.

    Attributes:
        legs: the legs in order (pick → place, then back).
        motor: the motor; limits: the envelope and caps used.
        path_kind: ``"ph"`` or ``"corner"``; objective: ``"time"``, ``"energy"`` or ``"kappa"``.
        kappa: κ of a ``"kappa"`` objective (1 for time, 0 for pure energy), else None.
        weight: the weight on time of a fixed-cycle-time energy plan, else None.
        mass_model: the inverse-dynamics mass model.
        minimum_time: the minimum cycle time of this task, robot and motor [s] (every objective's plan
            times the legs fastest first), or None where unknown.
        max_grip_force, max_payload_accel: the task's limits on the loaded legs [N, m/s²], or None.
        max_jerk, max_torque_rate: the task's rate limits [m/s³, N·m/s], or None; bang_bang: with a rate
            limit, the minimum-time cycle without it (the jerk-limited plan's warm start), else None.
    """

    legs: tuple[Leg, ...]
    motor: MotorParams
    limits: Limits
    path_kind: str
    objective: str
    kappa: float | None = None
    weight: float | None = None
    mass_model: str = "lumped"
    minimum_time: float | None = None
    max_grip_force: float | None = None
    max_payload_accel: float | None = None
    max_jerk: float | None = None
    max_torque_rate: float | None = None
    bang_bang: Cycle | None = None

    @property
    def cycle_time(self) -> float:
        """Duration of pick → place → pick [s]."""
        return float(sum(leg.duration for leg in self.legs))

    @property
    def picks_per_min(self) -> float:
        return 60.0 / self.cycle_time

    @property
    def starts(self) -> np.ndarray:
        """Start time of each leg [s]."""
        return np.concatenate([[0.0], np.cumsum([leg.duration for leg in self.legs])[:-1]])

    # -------------------------------------------------------------- the Motion protocol
    @property
    def duration(self) -> float:
        """The cycle time [s]."""
        return self.cycle_time

    @cached_property
    def _grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The switch times (K + 1,) [s] in cycle time, and per stretch (K,) its leg, the index of the
        leg's grid interval it lies in and that interval's start time [s]. A leg's end is the next
        leg's start; the last is the cycle time."""
        starts, leg, index, origin = [], [], [], []
        for k, (law_leg, t0) in enumerate(zip(self.legs, self.starts, strict=True)):
            law = law_leg.law
            n = len(law.s) - 1
            grid = t0 + law.t[:-1]
            inner, tau = law_leg.joint_times()
            starts += [grid, grid[inner] + tau]
            leg += [np.full(n + inner.size, k)]
            index += [np.arange(n), inner]
            origin += [grid, grid[inner]]
        t, ij = np.concatenate(starts), np.concatenate(index)
        order = np.argsort(t, kind="stable")
        keep = np.concatenate([[True], np.diff(t[order]) > 0.0])  # a joint within rounding of a grid point
        order = order[keep]
        return (np.concatenate([t[order], [self.cycle_time]]), np.concatenate(leg)[order], ij[order],
                np.concatenate(origin)[order])

    @property
    def switch_times(self) -> np.ndarray:
        """Every grid point of every leg's time law [s] (s̈ may jump at each) and every joint of its path's
        pieces (the curvature's rate may jump there), 0 first, the cycle time last."""
        return self._grid[0]

    @property
    def segments(self) -> tuple[Segment, ...]:
        """One per leg, with the leg's robot: the picked object's mass rides on the loaded legs only."""
        starts = self.starts
        ends = [*starts[1:], self.cycle_time]
        return tuple(Segment(float(t0), float(t1), leg.params)
                     for leg, t0, t1 in zip(self.legs, starts, ends, strict=True))

    def evaluate(self, t: ArrayLike, side: str = "right") -> JointMotion:
        """The cycle's joint motion at cycle times t (N,) [s]; on a grid point (a leg's start or end
        included) the interval that starts there (``"right"``) or ends there (``"left"``).

        Raises:
            InvalidParametersError: a time outside [0, cycle time] or a bad side.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        times, leg_of, index_of, origin = self._grid
        slack = 1e-12 * self.cycle_time
        if np.any(t < -slack) or np.any(t > times[-1] + slack) or not np.all(np.isfinite(t)):
            bad = t[(t < -slack) | (t > times[-1] + slack) | ~np.isfinite(t)][0]
            raise InvalidParametersError(f"time {bad} s lies outside the cycle [0, {self.cycle_time:.6g}] s", "t", bad)
        j = np.clip(np.searchsorted(times, t, side=check_side(side)) - 1, 0, len(leg_of) - 1)
        # τ from the interval's own start time in cycle time, so a t on a grid point is exactly τ = 0
        # (or the interval's full length from the left), never a rounding away on the wrong side
        tau = t - origin[j]
        parts = []
        for k in np.unique(leg_of[j]):
            idx = np.flatnonzero(leg_of[j] == k)
            parts.append((idx, self.legs[int(k)].motion_in(index_of[j[idx]], tau[idx])))
        if len(parts) == 1:
            return parts[0][1]
        return assemble(len(t), parts) if parts else self.legs[0].motion_in(j, tau)  # none: an empty motion

    @cached_property
    def quadrature(self) -> QuadratureSamples:
        """Samples of every leg (:data:`METRIC_SAMPLES` per grid interval, both ends) with Simpson
        weights, their joint motion and torques from an independent inverse-dynamics run."""
        parts: dict[str, list[np.ndarray]] = {"t": [], "weights": [], "theta_dot": [], "tau": [], "leg": []}
        for k, (leg, t0) in enumerate(zip(self.legs, self.starts, strict=True)):
            q = leg.law.sample(METRIC_SAMPLES)
            assert q.weights is not None  # a law's sample() always gives them
            motion = _motion(leg.params, leg.path, q.s, q.sd, q.sdd)
            parts["t"].append(t0 + q.t)
            parts["weights"].append(q.weights)
            parts["theta_dot"].append(motion.theta_dot)
            parts["tau"].append(torques(leg.params, motion, "pinocchio", self.mass_model))
            parts["leg"].append(np.full(len(q), k))
        return QuadratureSamples(**{key: np.concatenate(v) for key, v in parts.items()})

    @cached_property
    def metrics(self) -> MotorMetrics:
        """Peak/RMS torque, peak speed, envelope margin per motor and copper losses over the cycle."""
        q = self.quadrature
        return motor_metrics(self.motor, q.weights, q.theta_dot, q.tau)

    @cached_property
    def grip_force(self) -> np.ndarray:
        """The force holding the product, payload·|a − g| [N], at the quadrature samples of every leg
        (:attr:`quadrature`, (M,)): 0 on the legs that carry none."""
        parts = []
        for leg in self.legs:
            q = leg.law.sample(METRIC_SAMPLES)
            if leg.load_kg == 0.0:
                parts.append(np.zeros(len(q)))
                continue
            _, dp, ddp = leg.path.evaluate(q.s)
            a = dp * q.sdd[:, None] + ddp * (q.sd**2)[:, None]
            parts.append(leg.load_kg * np.linalg.norm(a + np.array([0.0, 0.0, leg.params.g]), axis=1))
        return np.concatenate(parts)

    @cached_property
    def step_loss(self) -> StepLoss | None:
        """For a stepper (``motor.kind == "stepper"``), where its required torque exceeds ``pull_out_safety``
        times its pull-out curve (:func:`~delta_pin.cycle.sizing.step_loss`); None for a servo."""
        if self.motor.kind != "stepper":
            return None
        q = self.quadrature
        return step_loss(self.motor, q.t, q.weights, q.theta_dot, q.tau)

    def sample(self, dt: float = 1e-3) -> MotionSamples:
        """The cycle on a uniform time grid: times 0, dt, 2·dt, … (the step exact, the last one up to the
        cycle time shorter) plus every leg's start and the end (:func:`~delta_pin.motion.uniform_times`, the
        rule of every uniformly sampled output), as every motion's samples (:func:`~delta_pin.motion.sample`,
        each sample's stretch from the right) with the motor torques ``tau`` (M, 3) [N·m] of each leg's robot.

        A leg's end (rest) is included once, as the next leg's start (with the next leg's robot; its
        ``segment`` is the leg), except for the cycle's last instant.

        Raises:
            InvalidParametersError: dt not finite, ≤ 0 or longer than the cycle.
        """
        starts = self.starts
        t = uniform_times(self.cycle_time, dt, starts, "cycle")
        leg_of = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.legs) - 1)
        parts, tau = [], np.empty((len(t), 3))
        for k, (leg, t0) in enumerate(zip(self.legs, starts, strict=True)):
            index = np.flatnonzero(leg_of == k)
            if index.size == 0:
                continue
            motion = leg.motion(np.clip(t[index] - t0, 0.0, leg.duration))
            tau[index] = torques(leg.params, motion, "pinocchio", self.mass_model)
            parts.append((index, motion))
        # the grid's own times (t0 + local reproduces them only up to rounding)
        return MotionSamples(t=t, joints=parts[0][1] if len(parts) == 1 else assemble(len(t), parts),
                             stretch=stretch_of(self.switch_times, t, "right"), segment=leg_of, tau=tau)
