"""The intercept: where the robot meets the product on the belt (module doc of :mod:`delta_pin.cycle.conveyor`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ...errors import ConvergenceError, InfeasibleError, InvalidParametersError
from ...motor import MotorParams
from ...params import DeltaParams
from ..grid_laws import TimeLaw
from ..path import PlanarPath
from ..task import DEFAULT_OPTIONS, SolverOptions
from .geometry import belt_reach, pick_window
from .leg_timing import leg_robots, return_leg
from .task import INTERCEPT_TOL_M, MAX_ITERATIONS, ConveyorTask


@dataclass(frozen=True)
class Intercept:
    """Where the robot meets the product: the pick's y [m], the return leg's duration [s], the residual
    g = y_k − y₀ − U·T_ret [m] and the solves it took; ``leg``: the return leg's path and time law at the pick
    (None where not kept)."""

    pick_y: float
    return_time: float
    residual: float
    iterations: int
    leg: tuple[PlanarPath, TimeLaw] | None = field(default=None, repr=False, compare=False)


def no_intercept(task: ConveyorTask, window: tuple[float, float], why: str, highest: Callable[[], float] | None = None,
                 envelope: float | None = None) -> InfeasibleError:
    """The error of a belt speed without an intercept; ``highest``: with the highest belt speed it gives (a search),
    else with ``envelope``, the speed the envelope allows where it failed [m/s] (None: the window was missed)."""
    top = highest() if highest is not None else envelope
    limit = f"; the highest belt speed with an intercept is {top:.4f} m/s" if highest is not None and top is not None \
        else ""
    return InfeasibleError(
        f"belt speed {task.belt_speed:g} m/s: {why} (pick window [{window[0]:.4f}, {window[1]:.4f}] m at this speed)"
        f"{limit}", "belt speed", task.belt_speed, top, "m/s", task.pick_point(window[1]))


def intercept(params: DeltaParams, motor: MotorParams, task: ConveyorTask,
              options: SolverOptions = DEFAULT_OPTIONS, reach: tuple[float, float] | None = None, *,
              highest: Callable[[], float] | None = None) -> Intercept:
    """Solve g(y) = y − y₀ − U·T_ret(y) = 0 for the pick's y (module doc), by a secant iteration (``highest``:
    a failure names the highest belt speed it gives, :func:`~delta_pin.cycle.conveyor.plan.max_belt_speed`).

    Raises:
        InvalidParametersError: y₀ outside the pick window (upstream of it the robot would wait).
        InfeasibleError: no intercept inside the pick window (the message gives the highest belt speed).
    """
    reach = belt_reach(params, task) if reach is None else reach
    window = pick_window(reach, task)
    y0, u = task.y0, task.belt_speed
    robots = leg_robots(params, motor, task.task, options)
    if window[1] < y0:
        raise no_intercept(task, window, f"the pick window ends before y₀ = {y0:g} m",
                           highest)
    if y0 < window[0]:
        raise InvalidParametersError(
            f"belt_y0 {y0:g} m lies upstream of the pick window [{window[0]:.4f}, {window[1]:.4f}] m: start the "
            "product inside it", "belt_y0", y0)
    if u == 0.0:
        t, path, law = return_leg(params, robots, task, y0, options)
        return Intercept(y0, t, 0.0, 1, (path, law))
    cache: dict[float, float] = {}
    legs: dict[float, tuple[PlanarPath, TimeLaw]] = {}

    def g(y: float) -> float:
        if y not in cache:
            try:
                t_ret, path, law = return_leg(params, robots, task, y, options)
                cache[y], legs[y] = t_ret, (path, law)
            except InfeasibleError as exc:
                if not exc.quantity.startswith("path speed"):
                    raise
                # the envelope cannot bring the platform to the belt's speed there: no intercept at this speed
                raise no_intercept(task, window,
                                   f"the motors cannot bring the platform to the belt's speed at y = {y:.4f} m "
                                   f"({exc.quantity}: {exc.available:.4g} m/s at most)", highest,
                                   exc.available) from None
        return y - y0 - u * cache[y]

    a, ga = y0, g(y0)
    b = min(y0 + u * cache[y0], window[1])
    gb = g(b)
    if b >= window[1] and gb < -INTERCEPT_TOL_M:
        raise no_intercept(task, window, "the belt carries the product out of the pick window "
                           "before the robot can reach it", highest)
    for _ in range(MAX_ITERATIONS):
        if abs(gb) <= INTERCEPT_TOL_M:
            return Intercept(b, cache[b], gb, len(cache), legs[b])
        step = gb * (b - a) / (gb - ga) if gb != ga else gb
        a, ga = b, gb
        b = min(max(b - step, y0), window[1])
        gb = g(b)
        if b >= window[1] and gb < -INTERCEPT_TOL_M:
            raise no_intercept(task, window, "the belt carries the product out of the pick "
                               "window before the robot can reach it", highest)
    raise ConvergenceError(f"the conveyor intercept did not converge in {MAX_ITERATIONS} solves "
                           f"(|g| = {abs(gb):.3g} m)", "conveyor intercept", MAX_ITERATIONS, abs(gb), "m")
