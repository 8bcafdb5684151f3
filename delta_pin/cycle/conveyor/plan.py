"""The conveyor cycle and the highest belt speed: the intercept, then every leg timed with its boundary speeds;
the highest pick belt speed with an intercept, confirmed by a whole plan at it (so the two live together).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...errors import ConvergenceError, InfeasibleError, InvalidParametersError
from ...motor import MotorParams
from ...params import DeltaParams
from ..path import check_in_workspace
from ..planner import check_holding_along, plan_cycle
from ..solution import Cycle, Leg
from ..task import DEFAULT_OPTIONS, SolverOptions
from ..timing.moving_ends import constant_speed_law
from .geometry import belt_line, belt_reach, outward_path, pick_window
from .intercept import Intercept, intercept, no_intercept
from .leg_timing import check_grip, leg_robots, outward_leg, return_leg
from .task import MAX_ITERATIONS, ConveyorTask


@dataclass(frozen=True)
class BeltSpeedLimit:
    """The highest pick belt speed [m/s] with an intercept, and what bounds it: ``"window"`` (beyond it the belt
    carries the product out of the pick window before the robot reaches it) or ``"envelope"`` (beyond it the motors
    cannot bring the platform to the belt's speed by the end of the descent)."""

    speed: float
    bound: str


def belt_speed_limit(params: DeltaParams, motor: MotorParams, task: ConveyorTask,
                     options: SolverOptions = DEFAULT_OPTIONS, reach: tuple[float, float] | None = None
                     ) -> BeltSpeedLimit:
    """The highest pick belt speed with an intercept inside the pick window (module doc): the U with g = 0 at the
    window's end, U = (y_b − w − y₀)/(T + T_ret(y_b − w − U·T)), by fixed-point iteration to 1e-9 m/s; where the
    motors cannot meet the belt at a probed speed (the return leg cannot reach it by the pick, or the loaded leg
    cannot brake from it after the grip), the speed they allow there, which the solver gives exactly for that
    geometry. The result is confirmed by a whole plan at it (stepping down where the envelope allows less at the
    intercept than at the window's end).

    Raises:
        InfeasibleError: the window holds no moving pick at all (y₀ too close to its end).
        ConvergenceError: the search did not settle in :data:`MAX_ITERATIONS` solves.
    """
    reach = belt_reach(params, task) if reach is None else reach
    room = reach[1] - task.span - task.y0
    if room <= 0.0:
        raise InfeasibleError(f"the belt line is reachable only {reach[1] - task.y0:.4g} m downstream of y₀ = "
                              f"{task.y0:g} m, less than the descent's span {task.span:g} m: no moving pick fits",
                              "belt speed", None, 0.0, "m/s")
    robots = leg_robots(params, motor, task.task, options)

    def probe(u: float) -> tuple[str, float]:
        """("window", map(U)) with the fixed-point map U ↦ room/(T + T_ret(y_hi(U))) — g at the window's end is
        (T + T_ret)·(map(U) − U), so U has an intercept iff map(U) ≥ U — or ("envelope", the highest speed the
        motors allow there) where they cannot meet the belt at U: the return leg's reachable end speed or the
        loaded leg's largest start speed, exact for that geometry."""
        trial = task.with_speed(u)
        end = reach[1] - task.span - trial.grip_length()
        try:
            t_ret = return_leg(params, robots, trial, end, options)[0]
            outward_leg(params, robots, trial, end, options)  # the loaded platform must get off the belt's speed too
        except InfeasibleError as exc:
            if not exc.quantity.startswith("path speed") or exc.available is None:
                raise
            return "envelope", float(exc.available)
        return "window", room / (task.grip_time + t_ret)

    def confirmed(limit: BeltSpeedLimit) -> BeltSpeedLimit:
        """The limit checked by a whole plan at it: where the envelope allows less at the intercept than at the
        window's end (the probes' geometry), step down to what it allows there."""
        speed, bound = limit.speed, limit.bound
        for k in range(8):
            exc = _failure(params, motor, task.with_speed(speed), options)
            if exc is None:
                return BeltSpeedLimit(speed, bound)
            # the probes' geometry differs from the plan's by the intercept: step below what failed, by a growing
            # fraction (1e-7, 1e-6, …) or to what the envelope allows there, whichever is lower
            lower = exc.available if exc.available is not None and exc.available < speed else speed
            speed, bound = min(lower, speed * (1.0 - 1e-7 * 10.0**k)) - 1e-9, "envelope" if exc.available else bound
        raise ConvergenceError("the highest belt speed could not be confirmed by a plan", "highest belt speed", 8,
                               None, "m/s")

    bound = "window"
    u = room / (task.grip_time + return_leg(params, robots, task.with_speed(0.0), task.y0, options)[0])
    for _ in range(MAX_ITERATIONS):
        kind, value = probe(u)
        if kind == "envelope":
            u, bound = value * (1.0 - 1e-9) - 1e-12, "envelope"  # what the motors allow, just below
            continue
        if value >= u and (bound == "envelope" or value - u <= 1e-9):
            # an intercept at u: the envelope's speed (the window would allow more), or the window's fixed point
            return confirmed(BeltSpeedLimit(u if bound == "envelope" else min(u, value) - 1e-9, bound))
        if value < u and u - value <= 1e-9:
            return confirmed(BeltSpeedLimit(value - 1e-9, "window"))
        u, bound = value, "window"  # the fixed-point step
    raise ConvergenceError(f"the highest belt speed search did not converge in {MAX_ITERATIONS} solves",
                           "highest belt speed", MAX_ITERATIONS, None, "m/s")


def _failure(params: DeltaParams, motor: MotorParams, task: ConveyorTask, options: SolverOptions
             ) -> InfeasibleError | None:
    """None if ``task`` has a plan, else its no-intercept error (any other error is raised)."""
    try:
        _plan(params, motor, task, options, None, False)
    except InfeasibleError as exc:
        if exc.quantity != "belt speed":
            raise
        return exc
    return None


def max_belt_speed(params: DeltaParams, motor: MotorParams, task: ConveyorTask,
                   options: SolverOptions = DEFAULT_OPTIONS, reach: tuple[float, float] | None = None) -> float:
    """The highest pick belt speed [m/s] at which the robot intercepts the product inside the pick window
    (:func:`belt_speed_limit`, which also says what bounds it).

    Raises:
        InfeasibleError: the window holds no moving pick at all (y₀ too close to its end).
    """
    return belt_speed_limit(params, motor, task, options, reach).speed


@dataclass(frozen=True)
class ConveyorPlan:
    """A planned conveyor cycle and its intercept.

    Attributes:
        cycle: the :class:`~delta_pin.cycle.solution.Cycle` (a Motion), starting at the pick instant.
        task: the conveyor task; intercept: where and when the robot meets the product.
        reach: the reachable belt line [y_a, y_b] [m]; window: the pick window at this speed [m].
    """

    cycle: Cycle
    task: ConveyorTask
    intercept: Intercept
    reach: tuple[float, float]
    window: tuple[float, float]

    @property
    def pick_y(self) -> float:
        return self.intercept.pick_y

    @property
    def grip_interval(self) -> tuple[float, float]:
        """Start and end of the grip stretch in cycle time [s] (0, 0 with a static pick)."""
        return (0.0, self.cycle.legs[0].duration) if self.cycle.legs[0].name == "grip" else (0.0, 0.0)

    def product_position(self, t: np.ndarray) -> np.ndarray:
        """Where the belt has carried the product at cycle times t (N,) [s] (0: the pick instant), independently of
        the platform: (x_pick, y₀ + U·(T_ret + t), z_pick), (N, 3) [m], since it was at y₀ when the robot left the
        place T_ret before the pick. On the grip stretch the platform's distance to it is the intercept's residual."""
        t = np.asarray(t, dtype=float)
        p = np.repeat(self.task.pick_point(self.task.y0)[None, :], len(t), axis=0)
        p[:, 1] += self.task.belt_speed * (self.intercept.return_time + t)
        return p

    def summary(self, limit: BeltSpeedLimit | None = None) -> dict:
        """The conveyor part of ``delta-pin cycle --json`` (SI), with the highest belt speed when given."""
        return {
            "belt_speed_m_s": self.task.belt_speed,
            "place_belt_speed_m_s": self.task.place_belt_speed,
            "grip_time_s": self.task.grip_time,
            "belt_y0_m": self.task.y0,
            "pick_y_m": self.pick_y,
            "pick_point_m": self.task.pick_point(self.pick_y).tolist(),
            "belt_reach_m": list(self.reach),
            "pick_window_m": list(self.window),
            "return_time_s": self.intercept.return_time,
            "intercept_residual_m": self.intercept.residual,
            "intercept_solves": self.intercept.iterations,
            "cycle_time_s": self.cycle.cycle_time,
            "picks_per_min": self.cycle.picks_per_min,
            "max_belt_speed_m_s": None if limit is None else limit.speed,
            "max_belt_speed_bound": None if limit is None else limit.bound,
        }


def plan_conveyor(params: DeltaParams, motor: MotorParams, task: ConveyorTask, *,
                  options: SolverOptions = DEFAULT_OPTIONS,
                  progress: Callable[[int, int], None] | None = None) -> ConveyorPlan:
    """The minimum-time conveyor cycle of ``task``: intercept, then every leg timed with its boundary speeds.

    Raises:
        InvalidParametersError: a bad task (its own checks), y₀ outside the pick window.
        UnreachableError: a path, or the belt line at y₀, outside the effective workspace.
        InfeasibleError: no intercept inside the pick window (naming the highest belt speed), a motor too
            weak to hold or to track, a belt speed the envelope cannot reach at a pick or place.
        ConvergenceError: a timing or the intercept did not converge.
    """
    return _plan(params, motor, task, options, progress, True)


def _plan(params: DeltaParams, motor: MotorParams, task: ConveyorTask, options: SolverOptions,
          progress: Callable[[int, int], None] | None, explain: bool) -> ConveyorPlan:
    """:func:`plan_conveyor`, raising as it does; ``explain``: name the highest belt speed when there is no
    intercept (False inside the highest-speed search itself, which only needs to know that there is none)."""
    if not isinstance(task, ConveyorTask):
        raise InvalidParametersError(f"task must be a ConveyorTask, got {type(task).__name__}", "task", task)
    if not isinstance(options, SolverOptions):
        raise InvalidParametersError(f"options must be SolverOptions, got {type(options).__name__}", "options", options)
    ctask = task.task
    reach = belt_reach(params, task)
    window = pick_window(reach, task)
    if not task.moving and ctask.path_kind != "ph":  # the corner path's static cycle, three legs each way
        cycle = plan_cycle(params, motor, dataclasses.replace(ctask, pick=tuple(task.pick_point(task.y0))),
                           options=options, progress=progress)
        return ConveyorPlan(cycle, task, Intercept(task.y0, float(cycle.legs[-1].duration), 0.0, 0), reach, window)
    highest = (lambda: max_belt_speed(params, motor, task, options)) if explain else None
    hit = intercept(params, motor, task, options, reach, highest=highest)
    if progress is not None:
        progress(hit.iterations, hit.iterations + 2)
    robots = leg_robots(params, motor, ctask, options)
    u, u2, mm = task.belt_speed, task.place_belt_speed, options.mass_model
    pick = task.pick_point(hit.pick_y)
    place = np.asarray(ctask.place)
    if hit.leg is not None:
        back_path, back_law = hit.leg
    else:
        _, back_path, back_law = return_leg(params, robots, task, hit.pick_y, options)
    out = outward_path(task, hit.pick_y)
    for what, p, prm in ((f" with a {ctask.payload:g} kg payload" if ctask.payload else "", out, robots.loaded),
                         ("", back_path, robots.empty)):
        check_holding_along(prm, p, robots.limits, mm, what)
    try:
        out_path, out_law = outward_leg(params, robots, task, hit.pick_y, options)
    except InfeasibleError as exc:
        if not (u > 0.0 and exc.quantity == "path speed at the start"):
            raise
        raise no_intercept(task, window,
                           f"the motors cannot brake the loaded platform off the belt's speed after the grip at "
                           f"y = {hit.pick_y + task.grip_length():.4f} m ({exc.available:.4g} m/s at most)", highest,
                           exc.available) from None
    legs: list[Leg] = []
    if u > 0.0:
        grip = belt_line(pick, task.grip_length())
        check_in_workspace(params, grip)
        check_grip(robots.loaded, grip, u, robots.carrying, mm, "grip")
        legs.append(Leg("grip", grip, robots.loaded, ctask.payload, constant_speed_law(grip.length, u)))
    legs.append(Leg("pick→place", out_path, robots.loaded, ctask.payload, out_law))
    if u2 > 0.0:
        release = belt_line(place, task.grip_length(u2))
        check_in_workspace(params, release)
        check_grip(robots.loaded, release, u2, robots.carrying, mm, "release")
        legs.append(Leg("release", release, robots.loaded, ctask.payload, constant_speed_law(release.length, u2)))
    legs.append(Leg("place→pick", back_path, robots.empty, 0.0, back_law))
    total = float(sum(leg.duration for leg in legs))
    cycle = Cycle(tuple(legs), motor, robots.limits, "ph", "time", mass_model=mm, minimum_time=total,
                  max_grip_force=ctask.max_grip_force, max_payload_accel=ctask.max_payload_accel)
    if progress is not None:
        progress(hit.iterations + 2, hit.iterations + 2)
    return ConveyorPlan(cycle, task, hit, reach, window)
