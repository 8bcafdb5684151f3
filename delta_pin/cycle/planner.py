"""A pick-and-place cycle: paths, legs, timing by objective, the resampled trajectory and its metrics.

The cycle is pick → place → pick ("and back"). The picked object (``payload``) is carried from pick
to place and the platform returns empty; the robot's own ``params.payload`` (e.g. a gripper) rides
on both legs. Each leg starts and ends at rest: the PH path is one leg each way, the corner path
(only G0 at its corners) three. Without friction and with an envelope symmetric in speed, a leg
played backwards in time is admissible on the reversed path, so with equal loads the return leg
takes exactly as long as the outward one (a test checks it).

A plan takes the robot (:class:`~delta_pin.params.DeltaParams`), its motors
(:class:`~delta_pin.motor.MotorParams`), a :class:`CycleTask` — *what* to do: pick, place,
lift, payload, path kind, platform caps — and :class:`SolverOptions` — *how* to compute it: grid
sizes, the envelope's planning margin, the mass model. Both are frozen and validated when made, so a
task can be planned with several objectives or motors (:func:`plan_cycle`, :func:`pareto_front`).

Objectives (:func:`plan_cycle`):

* ``"time"``: minimum time per leg (:func:`~delta_pin.cycle.timing.time_optimal`);
* ``"kappa"``: the seed's J_κ = ∫(κ + (1 − κ)·u²) dt per leg with the same κ
  (:mod:`delta_pin.cycle.energy`; κ = 1 is minimum time, κ = 0 minimum energy);
* ``"energy"``: minimum copper losses — alone (κ = 0) or with a fixed cycle time S, found as the
  common weight w on time (``w·T + ∫u² dt`` per leg) whose legs add up to S.

A :class:`Cycle` is a :class:`~delta_pin.motion.Motion`: its switch times are every grid point of
every leg's time law (s̈ may jump at each), its segments are its legs with their robots (the
payload on the loaded legs only), so it can be replayed, simulated and shown like a line.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike

from ..description import check_mass_model
from ..dynamics.dispatch import torques
from ..dynamics.holding import check_holding
from ..errors import (
    ConvergenceError,
    InfeasibleError,
    InvalidParametersError,
    as_float_array,
    as_real,
    check_point,
)
from ..kinematics import JointMotion, joint_motion
from ..motion import Segment, assemble, check_side, uniform_times
from ..motor import MotorParams
from ..params import DeltaParams
from .coefficients import DEFAULT_POINTS, PathDynamics, path_dynamics
from .energy import check_kappa, kappa_timing, weighted_timing
from .jerk import check_rate_limit, jerk_limited_time, rate_report
from .jerklaw import JerkLaw
from .limits import DEFAULT_MARGIN, Limits
from .path import PlanarPath, check_in_workspace, corner_path, pick_place_path
from .sizing import MotorMetrics, StepLoss, motor_metrics, step_loss
from .timelaw import TimeLaw
from .timing import MinimumTime, graded_grid, time_optimal

PATHS = ("ph", "corner")
OBJECTIVES = ("time", "energy", "kappa")

#: Grid points of the energy and κ optimizations (the barrier method's grid).
DEFAULT_ENERGY_POINTS = 300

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
        s, sd, sdd = self.law.at(t, side)
        return _motion(self.params, self.path, s, sd, sdd)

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
    def quadrature(self) -> dict:
        """Samples of every leg (:data:`METRIC_SAMPLES` per grid interval, both ends) with Simpson
        weights, their joint motion and torques from an independent inverse-dynamics run."""
        parts: dict[str, list[np.ndarray]] = {"t": [], "w": [], "theta_dot": [], "tau": [], "leg": []}
        for k, (leg, t0) in enumerate(zip(self.legs, self.starts, strict=True)):
            t, s, sd, sdd, w = leg.law.sample(METRIC_SAMPLES)
            motion = _motion(leg.params, leg.path, s, sd, sdd)
            parts["t"].append(t0 + t)
            parts["w"].append(w)
            parts["theta_dot"].append(motion.theta_dot)
            parts["tau"].append(torques(leg.params, motion, "pinocchio", self.mass_model))
            parts["leg"].append(np.full(len(t), k))
        return {key: np.concatenate(v) for key, v in parts.items()}

    @cached_property
    def metrics(self) -> MotorMetrics:
        """Peak/RMS torque, peak speed, envelope margin per motor and copper losses over the cycle."""
        q = self.quadrature
        return motor_metrics(self.motor, q["w"], q["theta_dot"], q["tau"])

    @cached_property
    def grip_force(self) -> np.ndarray:
        """The force holding the product, payload·|a − g| [N], at the quadrature samples of every leg
        (:attr:`quadrature`, (M,)): 0 on the legs that carry none."""
        parts = []
        for leg in self.legs:
            _, s, sd, sdd, _ = leg.law.sample(METRIC_SAMPLES)
            if leg.load_kg == 0.0:
                parts.append(np.zeros(len(s)))
                continue
            _, dp, ddp = leg.path.evaluate(s)
            a = dp * sdd[:, None] + ddp * (sd**2)[:, None]
            parts.append(leg.load_kg * np.linalg.norm(a + np.array([0.0, 0.0, leg.params.g]), axis=1))
        return np.concatenate(parts)

    @cached_property
    def step_loss(self) -> StepLoss | None:
        """For a stepper (``motor.kind == "stepper"``), where its required torque exceeds ``pull_out_safety``
        times its pull-out curve (:func:`~delta_pin.cycle.sizing.step_loss`); None for a servo."""
        if self.motor.kind != "stepper":
            return None
        q = self.quadrature
        return step_loss(self.motor, q["t"], q["w"], q["theta_dot"], q["tau"])

    def sample(self, dt: float = 1e-3) -> dict:
        """The cycle on a uniform time grid, SI arrays: times 0, dt, 2·dt, … (the step exact, the last one
        up to the cycle time shorter) plus every leg's start and the end
        (:func:`~delta_pin.motion.uniform_times`, the rule of every uniformly sampled output).

        Keys: ``t`` (M,), ``p``, ``v``, ``a`` (M, 3) platform; ``theta``, ``theta_dot``,
        ``theta_ddot``, ``tau`` (M, 3) motors. A leg's end (rest) is included once, as the next
        leg's start (with the next leg's robot), except for the cycle's last instant.

        Raises:
            InvalidParametersError: dt not finite, ≤ 0 or longer than the cycle.
        """
        starts = self.starts
        t = uniform_times(self.cycle_time, dt, starts, "cycle")
        leg_of = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.legs) - 1)
        out: dict[str, list[np.ndarray]] = {k: [] for k in ("t", "p", "v", "a", "theta", "theta_dot", "theta_ddot",
                                                          "tau")}
        for k, (leg, t0) in enumerate(zip(self.legs, starts, strict=True)):
            local = np.clip(t[leg_of == k] - t0, 0.0, leg.duration)
            if local.size == 0:
                continue
            motion = leg.motion(local)
            tau = torques(leg.params, motion, "pinocchio", self.mass_model)
            for key, value in (("t", t0 + local), ("p", motion.p), ("v", motion.v), ("a", motion.a),
                               ("theta", motion.theta), ("theta_dot", motion.theta_dot),
                               ("theta_ddot", motion.theta_ddot), ("tau", tau)):
                out[key].append(value)
        out["t"] = [t]  # the grid's own times (t0 + local reproduces them only up to rounding)
        return {k: np.concatenate(v) for k, v in out.items()}

    def summary(self) -> dict:
        """The JSON summary of ``delta-pin cycle --json`` (SI; per-motor lists in motor order)."""
        m = self.metrics
        return {
            "cycle_time_s": self.cycle_time,
            "picks_per_min": self.picks_per_min,
            "peak_torque_Nm": m.peak_torque_Nm.tolist(),
            "rms_torque_Nm": m.rms_torque_Nm.tolist(),
            "peak_speed_rad_s": m.peak_speed_rad_s.tolist(),
            "envelope_margin": m.envelope_margin.tolist(),
            "energy_J": m.energy_J,
            "rms_ratio": m.rms_ratio.tolist(),
            "continuous_torque_Nm": self.motor.joint_continuous_torque,
            "path": self.path_kind,
            "objective": self.objective,
            "kappa": self.kappa,
            "legs": [{"name": leg.name, "duration_s": leg.duration, "load_kg": leg.load_kg,
                      "length_m": leg.path.length, "grid_points": len(leg.law.s)} for leg in self.legs],
            "motor": self.motor.name,
            **({"step_loss": self.step_loss.as_dict()} if self.step_loss is not None else {}),
            "max_grip_force_N": self.max_grip_force,
            "max_payload_accel_m_s2": self.max_payload_accel,
            "peak_grip_force_N": float(self.grip_force.max()),
            **self.rate_summary(),
        }

    def rate_summary(self) -> dict:
        """The rate keys of :meth:`summary`: the achieved ``max_jerk_m_s3`` and ``max_torque_rate_Nm_s`` (3) with
        the jumps at the switches (:func:`~delta_pin.cycle.jerk.rate_report`), the limits asked for
        (``limit_max_jerk_m_s3``, ``limit_max_torque_rate_Nm_s``) and, with one, the bang-bang cycle time."""
        return {**rate_report(self.legs, self.mass_model), "limit_max_jerk_m_s3": self.max_jerk,
                "limit_max_torque_rate_Nm_s": self.max_torque_rate,
                "bang_bang_cycle_time_s": None if self.bang_bang is None else self.bang_bang.cycle_time}


# ---------------------------------------------------------------------------- planning
def _real(name: str, value: object) -> float:
    """``value`` as a float, or InvalidParametersError (a bool or a non-number is refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidParametersError(f"{name} must be a number, got {value!r}", name, value)
    return float(value)


@dataclass(frozen=True)
class CycleTask:
    """What the cycle is: pick → place → pick, the load and the platform's caps [SI].

    Validated when made (the messages name the value and the limit); the paths are built then too,
    so a bad lift or pair of points fails here, before any planning.

    Attributes:
        pick, place: (3,) points [m] (any array-like; stored as tuples of floats).
        height: lift above the higher of the two points [m], > 0.
        payload: the picked object's mass [kg], ≥ 0, carried from pick to place only (the robot's
            own ``params.payload`` rides both ways).
        path_kind: ``"ph"`` (smooth, G2) or ``"corner"`` (up, across, down; stops at the corners).
        fillet_width: horizontal span of each fillet of the ``"ph"`` path [m], at most half the
            horizontal distance; None: that largest one.
        max_speed: platform speed cap [m/s] > 0, or None; max_accel: acceleration cap [m/s²] > 0, or None.
        max_grip_force: the gripper's holding force [N] > 0, or None: on the legs that carry the payload,
            payload·|a − g| ≤ it (the product's inertial load plus its weight; suction cups, fragile products).
        max_payload_accel: platform acceleration cap [m/s²] > 0 on the legs that carry the payload, or None.
        max_jerk: platform jerk limit |d³p/dt³| ≤ J [m/s³] > 0 on every leg, or None; max_torque_rate: limit on
            each motor's |dτ/dt| at the arm [N·m/s] > 0, or None (minimum time, :mod:`delta_pin.cycle.jerk`).

    Raises:
        InvalidParametersError: a point not a finite (3,) point, pick = place or the same horizontal
            position, height ≤ 0, a bad fillet width (or one for the corner path), payload < 0, an
            unknown path kind, a cap ≤ 0.
    """

    pick: tuple[float, float, float]
    place: tuple[float, float, float]
    height: float = 0.025
    payload: float = 0.0
    path_kind: str = "ph"
    fillet_width: float | None = None
    max_speed: float | None = None
    max_accel: float | None = None
    max_grip_force: float | None = None
    max_payload_accel: float | None = None
    max_jerk: float | None = None
    max_torque_rate: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_jerk", check_rate_limit("max_jerk", self.max_jerk, "m/s³"))
        object.__setattr__(self, "max_torque_rate", check_rate_limit("max_torque_rate", self.max_torque_rate,
                                                                     "N·m/s"))
        for name in ("pick", "place"):
            object.__setattr__(self, name, tuple(float(v) for v in check_point(getattr(self, name), name)))
        payload = _real("payload", self.payload)
        if not (math.isfinite(payload) and payload >= 0.0):
            raise InvalidParametersError(f"payload must be ≥ 0 kg, got {payload}", "payload", payload)
        object.__setattr__(self, "payload", payload)
        object.__setattr__(self, "height", _real("height", self.height))
        for name, unit in (("max_speed", "m/s"), ("max_accel", "m/s²"), ("fillet_width", "m"),
                           ("max_grip_force", "N"), ("max_payload_accel", "m/s²")):
            value = getattr(self, name)
            if value is None:
                continue
            value = _real(name, value)
            if name != "fillet_width" and not (math.isfinite(value) and value > 0.0):
                raise InvalidParametersError(f"{name} must be > 0 {unit}, got {value}", name, value)
            object.__setattr__(self, name, value)
        if self.fillet_width is not None and self.path_kind != "ph":
            # the corner path has no fillets: a width would be silently ignored
            raise InvalidParametersError(f"fillet_width applies only to the ph path, not {self.path_kind!r}",
                                         "fillet_width", self.fillet_width)
        if self.max_grip_force is not None and payload == 0.0:
            # a massless product needs no grip: the limit would be silently void
            raise InvalidParametersError(f"max_grip_force ({self.max_grip_force:g} N) needs a payload > 0 kg",
                                         "max_grip_force", self.max_grip_force)
        _ = self._route  # building the paths runs their checks (points, height, path kind, fillet width)

    @cached_property
    def _route(self) -> tuple[list[tuple[str, PlanarPath, bool]], PlanarPath]:
        return cycle_legs(self.pick, self.place, self.height, self.path_kind, self.fillet_width)

    @property
    def path(self) -> PlanarPath:
        """The pick → place path (the return leg runs it backwards)."""
        return self._route[1]

    @property
    def legs(self) -> tuple[tuple[str, PlanarPath, bool], ...]:
        """Every rest-to-rest leg in order as (name, path, loaded): one each way on ``"ph"``, three on ``"corner"``."""
        return tuple(self._route[0])


@dataclass(frozen=True)
class SolverOptions:
    """How a cycle is planned: grid sizes, the envelope's planning margin, the mass model.

    Attributes:
        n_points: grid points of a minimum-time leg (≥ 3; :data:`~delta_pin.cycle.coefficients.DEFAULT_POINTS`).
        n_energy: grid points of an energy or κ leg (≥ 3; :data:`DEFAULT_ENERGY_POINTS`).
        margin: relative planning margin δ on the envelope [1], in [0, 0.5) (:mod:`delta_pin.cycle.limits`).
        mass_model: the inverse dynamics' mass model (``"lumped"``, ``"distributed"``, ``"adams"``).

    Raises:
        InvalidParametersError: a grid size not an integer ≥ 3, a margin outside [0, 0.5), an unknown
            mass model.
    """

    n_points: int = DEFAULT_POINTS
    n_energy: int = DEFAULT_ENERGY_POINTS
    margin: float = DEFAULT_MARGIN
    mass_model: str = "lumped"

    def __post_init__(self) -> None:
        for name in ("n_points", "n_energy"):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 3:
                raise InvalidParametersError(
                    f"{name} must be an integer ≥ 3 (a path grid needs at least 3 points), got {n!r}", name, n)
            object.__setattr__(self, name, int(n))
        margin = _real("margin", self.margin)
        if not (0.0 <= margin < 0.5):
            raise InvalidParametersError(f"margin must lie in [0, 0.5), got {margin}", "margin", margin)
        object.__setattr__(self, "margin", margin)
        check_mass_model(self.mass_model)


def cycle_legs(pick: npt.ArrayLike, place: npt.ArrayLike, height: float = 0.025, path: str = "ph",
               fillet_width: float | None = None) -> tuple[list[tuple[str, PlanarPath, bool]], PlanarPath]:
    """The legs (name, path, loaded) of a cycle, and the pick → place path.

    Args:
        pick, place: (3,) points [m]; height: lift [m]; path: ``"ph"`` or ``"corner"``;
        fillet_width: of the ``"ph"`` path [m] (None: the largest).

    Raises:
        InvalidParametersError: bad points, height, path kind.
    """
    if not isinstance(path, str) or path not in PATHS:
        raise InvalidParametersError(f"unknown path {path!r}; expected one of {', '.join(PATHS)}", "path", path)
    out = pick_place_path(pick, place, height, fillet_width=fillet_width) if path == "ph" \
        else corner_path(pick, place, height)
    back = out.reversed()
    legs: list[tuple[str, PlanarPath, bool]] = []
    for name, p, loaded in (("pick→place", out, True), ("place→pick", back, False)):
        pieces = p.legs()
        for k, piece in enumerate(pieces):
            label = name if len(pieces) == 1 else f"{name} {k + 1}/{len(pieces)}"
            legs.append((label, piece, loaded))
    return legs, out


def check_holding_along(params: DeltaParams, path: PlanarPath, limits: Limits, mass_model: str, what: str) -> None:
    """Raise unless every motor can hold the platform at every point of ``path`` (1 mm sampling).

    Raises:
        InfeasibleError: naming the first point along the path, the motor, the torque needed.
    """
    s, p = path.sample()
    check_holding(params, p, limits.torque, mass_model, margin=limits.margin, what=what,
                  where=lambda i: f"arc length {s[i]:.4g} m along the path")


@dataclass(frozen=True)
class _Setup:
    """Limits and the minimum-time legs of a cycle: what every objective starts from.

    ``legs``: per leg (name, path, the robot moving it, load [kg], its minimum-time solution).
    """

    task: CycleTask
    options: SolverOptions
    limits: Limits
    legs: tuple[tuple[str, PlanarPath, DeltaParams, float, MinimumTime], ...]

    @property
    def minimum_time(self) -> float:
        return float(sum(res.duration for *_, res in self.legs))

    def minimum_time_laws(self) -> list[TimeLaw]:
        return [res.law for *_, res in self.legs]

    def energy_dynamics(self) -> list[PathDynamics]:
        """Coefficients of every leg on the energy grid (graded by its minimum-time law)."""
        n, mass_model = self.options.n_energy, self.options.mass_model
        return [path_dynamics(prm, p, _energy_grid(p, res.law, n), mass_model=mass_model)
                for _, p, prm, _, res in self.legs]

    def cycle(self, motor: MotorParams, laws: Sequence[TimeLaw | JerkLaw], objective: str, kappa: float | None = None,
              weight: float | None = None) -> Cycle:
        legs = tuple(Leg(n, p, prm, load, law) for (n, p, prm, load, _), law in zip(self.legs, laws, strict=True))
        return Cycle(legs, motor, self.limits, self.task.path_kind, objective, kappa, weight,
                     mass_model=self.options.mass_model, minimum_time=self.minimum_time,
                     max_grip_force=self.task.max_grip_force, max_payload_accel=self.task.max_payload_accel)


def _check_type(name: str, value: object, kind: type) -> None:
    # The signature changed from keywords to these objects: say so rather than fail on an attribute.
    if not isinstance(value, kind):
        raise InvalidParametersError(f"{name} must be a {kind.__name__}, got {type(value).__name__} {value!r}",
                                     name, value)


class _Counter:
    """Leg solves done and expected, reported to a ``progress(done, total)`` callback (or to nothing)."""

    def __init__(self, progress: Callable[[int, int], None] | None, total: int) -> None:
        if progress is not None and not callable(progress):
            raise InvalidParametersError(f"progress must be a callable progress(done, total) or None, got "
                                         f"{progress!r}", "progress", progress)
        self.progress, self.done, self.total = progress, 0, total

    def step(self, count: int = 1) -> None:
        self.done += count
        self.total = max(self.total, self.done)
        if self.progress is not None:
            self.progress(self.done, self.total)

    def expect(self, count: int) -> None:
        self.total += count


def _setup(params: DeltaParams, motor: MotorParams, task: CycleTask, options: SolverOptions,
           counter: _Counter | None = None) -> _Setup:
    """Check the task against the robot and motor (workspace, holding torque) and time every leg fastest."""
    _check_type("task", task, CycleTask)
    _check_type("options", options, SolverOptions)
    limits = Limits.from_motor(motor, margin=options.margin, max_speed=task.max_speed, max_accel=task.max_accel)
    out = task.path
    check_in_workspace(params, out)
    robot = motor.apply_to(params)
    loaded = robot.replace(payload=robot.payload + task.payload)
    for what, p, prm in ((f" with a {task.payload:g} kg payload" if task.payload else "", out, loaded),
                         ("", out.reversed(), robot)):
        check_holding_along(prm, p, limits, options.mass_model, what)
    carrying = loaded_limits(limits, task, params.g)
    legs = []
    for name, leg_path, is_loaded in task.legs:
        prm = loaded if is_loaded else robot
        legs.append((name, leg_path, prm, task.payload if is_loaded else 0.0,
                     time_optimal(prm, leg_path, carrying if is_loaded else limits, options.n_points,
                                  mass_model=options.mass_model)))
        if counter is not None:
            counter.step()
    return _Setup(task, options, limits, tuple(legs))


def loaded_limits(limits: Limits, task: CycleTask, gravity: float) -> Limits:
    """The limits of the legs that carry the payload: the acceleration cap lowered to ``max_payload_accel`` and
    the grip limit |a − g| ≤ max_grip_force/payload (gravity g₀ [m/s²] along −z).

    Raises:
        InfeasibleError: a grip force that cannot even hold the product's weight (with the planning margin).
    """
    if task.max_grip_force is None and task.max_payload_accel is None:
        return limits
    accel = limits.max_accel
    if task.max_payload_accel is not None:
        accel = task.max_payload_accel if accel is None else min(accel, task.max_payload_accel)
    grip = None
    if task.max_grip_force is not None:
        grip = task.max_grip_force / task.payload
        weight = task.payload * gravity
        if grip * (1.0 - limits.margin) <= gravity:
            raise InfeasibleError(
                f"max_grip_force {task.max_grip_force:.6g} N cannot hold the {task.payload:g} kg product still: its "
                f"weight is {weight:.6g} N (with the planning margin {limits.margin:g}, more than "
                f"{weight / (1.0 - limits.margin):.6g} N is needed)", "grip force", task.max_grip_force,
                weight / (1.0 - limits.margin), "N")
    return dataclasses.replace(limits, max_accel=accel, grip_accel=grip, gravity=gravity)


def _check_second_order(task: CycleTask, objective: str) -> None:
    """The gripper limits are folded into the minimum-time solver only: refuse them with other objectives."""
    for name, value in (("max_grip_force", task.max_grip_force), ("max_payload_accel", task.max_payload_accel),
                        ("max_jerk", task.max_jerk), ("max_torque_rate", task.max_torque_rate)):
        if value is not None and objective != "time":
            raise InvalidParametersError(f"{name} applies to the minimum-time objective only, not {objective!r}",
                                         name, value)


def plan_cycle(params: DeltaParams, motor: MotorParams, task: CycleTask, *, objective: str = "time",
               kappa: float | None = None, cycle_time: float | None = None,
               options: SolverOptions = SolverOptions(),
               progress: Callable[[int, int], None] | None = None,
               on_iteration: Callable[[int], object] | None = None) -> Cycle:
    """Plan the cycle pick → place → pick of ``task`` and time it by ``objective``.

    Args:
        params: the robot (``params.payload`` rides on both legs); motor: its three motors.
        task: what to do (points, lift, payload, path kind, platform caps).
        objective: ``"time"``, ``"energy"`` (with ``cycle_time`` S [s]: minimum energy in S) or
            ``"kappa"`` (with ``kappa`` ∈ [0, 1]).
        options: how to compute it (grid sizes, planning margin, mass model).
        progress: ``progress(done, total)`` after every leg's timing solve (the total grows by the
            legs at each step of the fixed-cycle-time search, whose length is not known in advance).
        on_iteration: with a rate limit, ``on_iteration(k)`` after each IPOPT iteration of the rate-limited
            timing, k counted over its legs (:func:`~delta_pin.cycle.jerk.jerk_limited_time`; a leg takes
            seconds to minutes).

    Raises:
        InvalidParametersError: bad input (κ outside [0, 1], …; the task's and options' own checks run
            when they are made).
        InfeasibleError: a cycle time below the minimum, a motor too weak to hold the platform.
        UnreachableError: a path leaves the effective workspace (naming the first point).
        InfeasibleError: a motor too weak to hold the platform, no admissible motion, a cycle time
            below the minimum.
        ConvergenceError: a timing solver did not converge (the margin check, the fixed-time search).
    """
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise InvalidParametersError(f"unknown objective {objective!r}; expected one of {', '.join(OBJECTIVES)}",
                                     "objective", objective)
    if objective == "kappa":
        if kappa is None:
            raise InvalidParametersError("the kappa objective needs a value of kappa in [0, 1]", "kappa", kappa)
        kappa = check_kappa(kappa)
    elif kappa is not None:
        raise InvalidParametersError(f"kappa applies only to the kappa objective, not {objective!r}", "kappa", kappa)
    if cycle_time is not None:
        if objective != "energy":
            raise InvalidParametersError("a fixed cycle time applies only to the energy objective", "cycle_time",
                                         cycle_time)
        if not (math.isfinite(as_real(cycle_time, "cycle_time", "s")) and cycle_time > 0.0):
            raise InvalidParametersError(f"cycle time must be > 0 s, got {cycle_time}", "cycle_time", cycle_time)
    legs = len(task.legs) if isinstance(task, CycleTask) else 0
    if isinstance(task, CycleTask):
        _check_second_order(task, objective)
    fastest = objective == "time" or (objective == "kappa" and kappa == 1.0)
    counter = _Counter(progress, legs * (1 if fastest else 2))
    setup = _setup(params, motor, task, options, counter)
    if fastest:
        cycle = setup.cycle(motor, setup.minimum_time_laws(), objective, 1.0 if objective == "kappa" else None)
        if task.max_jerk is None and task.max_torque_rate is None:
            return cycle
        counter.expect(len(setup.legs))
        counter.step(0)  # the new total, before the rate-limited solves' seconds to minutes
        rated = []
        iterations = 0  # of IPOPT, over the legs

        def tick(k: int, before: int) -> None:
            nonlocal iterations
            iterations = before + k
            if on_iteration is not None:
                on_iteration(iterations)

        for *_, res in setup.legs:
            rated.append(jerk_limited_time(res, max_jerk=task.max_jerk, max_torque_rate=task.max_torque_rate,
                                           on_iteration=None if on_iteration is None else
                                           functools.partial(tick, before=iterations)).law)
            counter.step()
        return dataclasses.replace(cycle, legs=tuple(dataclasses.replace(leg, law=law)
                                                     for leg, law in zip(cycle.legs, rated, strict=True)),
                                   max_jerk=task.max_jerk, max_torque_rate=task.max_torque_rate, bang_bang=cycle)
    if cycle_time is not None and cycle_time < setup.minimum_time * (1.0 - 1e-9):
        raise InfeasibleError(
            f"cycle time {cycle_time:.6g} s is shorter than the minimum {setup.minimum_time:.6g} s of this cycle "
            "with this motor", "cycle time", cycle_time, setup.minimum_time, "s")
    dyns = setup.energy_dynamics()
    if cycle_time is None:
        k = 0.0 if kappa is None else kappa
        laws = []
        for d in dyns:
            laws.append(kappa_timing(d, setup.limits, k).law)
            counter.step()
        return setup.cycle(motor, laws, objective, k)
    laws, weight = fixed_time(dyns, setup.limits, cycle_time, counter=counter)
    return setup.cycle(motor, laws, objective, None, weight)


#: κ values of a Pareto sweep: denser where the cycle time changes fastest (small κ).
DEFAULT_KAPPAS = (1.0, 0.8, 0.6, 0.45, 0.35, 0.27, 0.2, 0.15, 0.1, 0.06, 0.03, 0.0)


@dataclass(frozen=True)
class ParetoPoint:
    """One point of the time–energy front: κ, the cycle time [s] and its copper losses [J]."""

    kappa: float
    cycle_time_s: float
    energy_J: float


def pareto_front(params: DeltaParams, motor: MotorParams, task: CycleTask, *,
                 kappas: Iterable[float] = DEFAULT_KAPPAS, options: SolverOptions = SolverOptions(),
                 progress: Callable[[int, int], None] | None = None) -> list[ParetoPoint]:
    """Cycle time and copper losses of the J_κ-optimal cycles of ``task`` for each κ (κ = 1: minimum time).

    Each κ < 1 is warm-started from the previous solution; the energies are those of
    :attr:`Cycle.metrics` (resampled, independent inverse dynamics). ``progress(done, total)`` follows
    the leg solves (minimum time, then one per leg and κ < 1).
    """
    values = as_float_array(kappas, "kappas")
    if values.ndim != 1 or values.size == 0:
        raise InvalidParametersError(f"kappas must be a non-empty sequence of κ values in [0, 1], got {kappas!r}",
                                     "kappas", kappas)
    kappas = [check_kappa(k) for k in values]
    legs = len(task.legs) if isinstance(task, CycleTask) else 0
    if isinstance(task, CycleTask):
        _check_second_order(task, "pareto front")
    counter = _Counter(progress, legs * (1 + sum(1 for k in kappas if k != 1.0)))
    setup = _setup(params, motor, task, options, counter)
    dyns: list[PathDynamics] | None = None
    starts: list[np.ndarray | None] = []
    points = []
    for k in sorted(kappas, reverse=True):
        if k == 1.0:
            cycle = setup.cycle(motor, setup.minimum_time_laws(), "kappa", 1.0)
        else:
            if dyns is None:
                dyns = setup.energy_dynamics()
                starts = [None] * len(dyns)
            results = []
            for d, x0 in zip(dyns, starts, strict=True):
                results.append(kappa_timing(d, setup.limits, k, start=x0))
                counter.step()
            starts = [r.law.x for r in results]
            cycle = setup.cycle(motor, [r.law for r in results], "kappa", k)
        points.append(ParetoPoint(k, cycle.cycle_time, cycle.metrics.energy_J))
    return points


def _energy_grid(path: PlanarPath, law: TimeLaw, n: int) -> np.ndarray:
    """The energy optimization's grid: graded by arc length, turning and the minimum-time law's
    time (less by time than the minimum-time grid: slower laws spread their time more evenly)."""
    return graded_grid(path, n, (0.3, 0.3, 0.4), law)


def fixed_time(dyns: Sequence[PathDynamics], limits: Limits, cycle_time: float, *,
               rtol: float = 1e-6, counter: _Counter | None = None) -> tuple[list[TimeLaw], float]:
    """Minimum copper losses with the legs' durations adding up to ``cycle_time`` [s].

    Minimizes ``Σ_legs (w·T + ∫u² dt)`` with one weight w for all legs (the Lagrange multiplier of
    the time constraint), found by a safeguarded secant search so that ΣT = S to ``rtol``.
    w > 0 for cycles faster than the minimum-energy one, w < 0 (bounded below by the cheapest
    holding effort) for slower ones.

    Returns:
        the legs' laws and w.

    Raises:
        ConvergenceError: the search fails (e.g. S unreachably long); ``iterations`` counts its
            secant steps (0: no weight brackets S), ``residual`` is ΣT − S [s] where it stopped.
    """
    starts: list[np.ndarray | None] = [None] * len(dyns)  # each leg's last solution warm-starts its next solve

    def total(w: float) -> tuple[float, list[TimeLaw]]:
        if counter is not None and counter.done >= counter.total:
            counter.expect(len(dyns))  # one more step of the search: its length is not known in advance
        res = []
        for d, x0 in zip(dyns, starts, strict=True):
            res.append(weighted_timing(d, limits, w, 1.0, start=x0))
            if counter is not None:
                counter.step()
        for k, r in enumerate(res):
            starts[k] = r.law.x
        return sum(r.duration for r in res) - cycle_time, [r.law for r in res]

    f0, laws0 = total(0.0)
    if abs(f0) <= rtol * cycle_time:
        return laws0, 0.0
    to_w: Callable[[float], float]
    if f0 > 0.0:  # faster than the minimum-energy cycle: w > 0, search in φ = log w
        # Bracket by decades from w = 1 (w weighs seconds against the normalized effort ∫u² dt [s], so its
        # natural scale is 1): a huge w makes each solve a near-minimum-time one, the barrier's slowest,
        # so the search never starts at the extreme ends of (1e-6, 1e6) unless the root lies there.
        to_w = math.exp
        lo_end, hi_end, decade = math.log(1e-6), math.log(1e6), math.log(10.0)
        phi = 0.0
        f_phi = total(to_w(phi))[0]
        if f_phi > 0.0:  # still too slow: raise w
            lo, f_lo = phi, f_phi
            while f_phi > 0.0 and phi < hi_end - 1e-9:
                lo, f_lo = phi, f_phi
                phi = min(phi + decade, hi_end)
                f_phi = total(to_w(phi))[0]
            hi, f_hi = phi, f_phi
        else:  # fast enough already: lower w
            hi, f_hi = phi, f_phi
            while f_phi <= 0.0 and phi > lo_end + 1e-9:
                hi, f_hi = phi, f_phi
                phi = max(phi - decade, lo_end)
                f_phi = total(to_w(phi))[0]
            lo, f_lo = (phi, f_phi) if f_phi > 0.0 else (lo_end, f0)
    else:  # slower: w ∈ (−B, 0) with B the cheapest holding effort rate; φ ∈ (0, 1) → w = −B·φ
        rate = min(float(np.min((d.c**2 / np.asarray(limits.torque) ** 2).sum(axis=1) / 3.0)) for d in dyns)
        lo, hi = 0.0, 1.0 - 1e-6
        to_w = lambda phi: -rate * phi  # noqa: E731
        f_lo = f0
        f_hi = total(to_w(hi))[0]
    if f0 > 0.0 and f_hi > 0.0:
        raise ConvergenceError(f"cycle time {cycle_time:.6g} s is too close to the minimum to reach",
                               "fixed-cycle-time weight search", 0, f_hi, "s")
    if f0 < 0.0 and f_hi < 0.0:
        raise ConvergenceError(
            f"cycle time {cycle_time:.6g} s is too long: even lingering costs less effort than the time weight allows",
            "fixed-cycle-time weight search", 0, f_hi, "s")
    side = 0
    for _ in range(60):  # Illinois (modified regula falsi) on φ
        phi = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        f, laws = total(to_w(phi))
        if abs(f) <= rtol * cycle_time:
            return laws, to_w(phi)
        if (f > 0.0) == (f_lo > 0.0):
            lo, f_lo = phi, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = phi, f
            if side == 1:
                f_lo *= 0.5
            side = 1
    raise ConvergenceError(f"the fixed cycle time {cycle_time:.6g} s search did not converge",
                           "fixed-cycle-time weight search", 60, f, "s")  # the 60 steps of the loop above
