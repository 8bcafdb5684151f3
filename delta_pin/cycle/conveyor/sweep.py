"""A belt-speed sweep: picks/min and the pick window against the belt speed, with the highest belt speed."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ...errors import InfeasibleError, InvalidParametersError, as_float_array
from ...motor import MotorParams
from ...params import DeltaParams
from ..task import DEFAULT_OPTIONS, SolverOptions
from .geometry import belt_reach, pick_window
from .plan import belt_speed_limit, plan_conveyor
from .task import MAX_BELT_SPEED, ConveyorTask, check_number


@dataclass(frozen=True)
class SweepRow:
    """One belt speed of a sweep: the speed [m/s], the pick window [m], and the plan's pick y [m], cycle time [s]
    and picks/min, or None where no intercept exists (``reason`` says why)."""

    belt_speed: float
    window: tuple[float, float]
    pick_y: float | None
    cycle_time: float | None
    picks_per_min: float | None
    reason: str = ""

    def as_dict(self) -> dict:
        return {"belt_speed_m_s": self.belt_speed, "pick_window_m": list(self.window), "pick_y_m": self.pick_y,
                "cycle_time_s": self.cycle_time, "picks_per_min": self.picks_per_min, "feasible":
                self.cycle_time is not None, **({"reason": self.reason} if self.reason else {})}


@dataclass(frozen=True)
class BeltSweep:
    """Picks/min and the pick window against the belt speed, with the highest belt speed [m/s], what bounds it
    (:class:`BeltSpeedLimit`) and the reach [m]."""

    rows: tuple[SweepRow, ...]
    max_belt_speed: float
    reach: tuple[float, float]
    bound: str = "window"

    def as_dict(self) -> dict:
        return {"max_belt_speed_m_s": self.max_belt_speed, "max_belt_speed_bound": self.bound,
                "belt_reach_m": list(self.reach), "rows": [r.as_dict() for r in self.rows]}


def belt_speed_sweep(params: DeltaParams, motor: MotorParams, task: ConveyorTask, speeds: Sequence[float], *,
                     options: SolverOptions = DEFAULT_OPTIONS,
                     progress: Callable[[int, int], None] | None = None) -> BeltSweep:
    """Plan ``task`` at every belt speed of ``speeds`` [m/s] (each ≥ 0) and find the highest belt speed.

    A speed without an intercept (the window is missed, or the envelope cannot track the belt) is a row without a
    plan; any other error is raised.
    """
    array = as_float_array(speeds, "speeds")
    if array.ndim != 1 or array.size < 2:
        raise InvalidParametersError(f"speeds must be a sequence of at least 2 belt speeds [m/s], got {speeds!r}",
                                     "speeds", speeds)
    values = [float(check_number("speeds", float(v), "m/s", high=MAX_BELT_SPEED) or 0.0) for v in array]
    reach = belt_reach(params, task)
    limit = belt_speed_limit(params, motor, task, options, reach)
    top = limit.speed
    rows = []
    for k, u in enumerate(values):
        probe = task.with_speed(u)
        window = pick_window(reach, probe)
        if u > top:
            rows.append(SweepRow(u, window, None, None, None, f"above the highest belt speed {top:.4f} m/s"))
        else:
            try:
                plan = plan_conveyor(params, motor, probe, options=options)
                rows.append(SweepRow(u, window, plan.pick_y, plan.cycle.cycle_time, plan.cycle.picks_per_min))
            except InfeasibleError as exc:
                rows.append(SweepRow(u, window, None, None, None, str(exc)))
        if progress is not None:
            progress(k + 1, len(values))
    return BeltSweep(tuple(rows), top, reach, limit.bound)
