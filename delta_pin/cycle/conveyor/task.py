"""The conveyor task: the pick belt (and a place belt), the grip time, where the product starts; the constants
of the tracking stretch (module doc of :mod:`delta_pin.cycle.conveyor`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ...errors import InvalidParametersError
from ..task import CycleTask

#: Span of a tracking fillet along the belt, per unit of lift height [1]. Measured on the default cycle with
#: 1 kg at 0.5 m/s (300 points): 0.4117 s at 0.5, 0.4292 s at 1, 0.4567 s at 2 (with TRACK_RISE 0.5): a short
#: fillet turns late, so the platform comes down almost vertically and then meets the belt.
TRACK_SPAN = 0.5

#: Rise of a tracking fillet, per unit of lift height [1]; the path between the fillets lifts the rest, so the
#: travel height is the static path's (a fillet rising the whole lift would need another lift above it: 1.11× the
#: cycle time).
TRACK_RISE = 0.5

#: Default grip time T [s]: how long the platform moves with the product.
DEFAULT_GRIP_TIME = 0.05

#: Shortest grip time accepted [s].
MIN_GRIP_TIME = 1e-3

#: Highest belt speed accepted [m/s] (a delta's platform does not reach 20 m/s; beyond, a typo).
MAX_BELT_SPEED = 20.0

#: Intercept tolerance on the pick's y [m]: the root-find stops when |g| is below it.
INTERCEPT_TOL_M = 1e-10

#: Most iterations of the intercept and highest-speed searches.
MAX_ITERATIONS = 40

#: Sampling of the belt line to find its reachable interval [m] (then bisected to 1e-10 m).
REACH_SPACING_M = 1e-3


def check_number(name: str, value: object, unit: str, *, positive: bool = False, optional: bool = False,
            high: float | None = None) -> float | None:
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidParametersError(f"{name} must be a number [{unit}], got {value!r}", name, value)
    v = float(value)
    low_ok = v > 0.0 if positive else v >= 0.0
    if not (math.isfinite(v) and (low_ok or name == "belt_y0") and (high is None or abs(v) <= high)):
        bound = "> 0" if positive else "≥ 0"
        limit = f"finite and {bound} {unit}" if name != "belt_y0" else f"finite, |y| ≤ {high:g} {unit}"
        if high is not None and name != "belt_y0":
            limit += f" (at most {high:g} {unit})"
        raise InvalidParametersError(f"{name} must be {limit}, got {v:g}", name, v)
    return v


@dataclass(frozen=True)
class ConveyorTask:
    """A pick-and-place cycle whose product arrives on a belt along +y (and may leave on a second one), SI.

    Attributes:
        task: the cycle (pick x and z set the belt line; the place; lift; payload; caps).
        belt_speed: U [m/s] ≥ 0, the pick belt's speed along +y.
        grip_time: T [s] > 0, how long the platform moves with the product at a moving belt (also the
            release on a moving place belt).
        belt_y0: the product's y [m] when the robot leaves the place; None: the task's pick y.
        place_belt_speed: U₂ [m/s] ≥ 0, the place belt's speed along +y through the place point.

    Raises:
        InvalidParametersError: a negative, non-finite or absurd speed, a grip time ≤ 0, a moving belt with
            the corner path (it stops at its corners, so it cannot meet a moving product).
    """

    task: CycleTask
    belt_speed: float
    grip_time: float = DEFAULT_GRIP_TIME
    belt_y0: float | None = None
    place_belt_speed: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.task, CycleTask):
            raise InvalidParametersError(f"task must be a CycleTask, got {type(self.task).__name__}", "task",
                                         self.task)
        object.__setattr__(self, "belt_speed", check_number("belt_speed", self.belt_speed, "m/s", high=MAX_BELT_SPEED))
        object.__setattr__(self, "place_belt_speed", check_number("place_belt_speed", self.place_belt_speed, "m/s",
                                                             high=MAX_BELT_SPEED))
        grip = check_number("grip_time", self.grip_time, "s", positive=True, high=1e3)
        if grip is not None and grip < MIN_GRIP_TIME:
            raise InvalidParametersError(f"grip_time must be at least {MIN_GRIP_TIME:g} s (a gripper acts in "
                                         f"milliseconds; shorter, the grip line degenerates), got {grip:g} s",
                                         "grip_time", grip)
        object.__setattr__(self, "grip_time", grip)
        object.__setattr__(self, "belt_y0", check_number("belt_y0", self.belt_y0, "m", optional=True, high=100.0))
        if self.moving and self.task.path_kind != "ph":
            raise InvalidParametersError(
                f"a moving belt needs the ph path: the {self.task.path_kind!r} path stops at its corners",
                "path_kind", self.task.path_kind)
        if self.moving:
            # the moving-end legs are timed by the phase-plane solver (ends=…); the jerk-limited collocation
            # starts and ends at rest, so a rate limit here would be silently dropped
            for name in ("max_jerk", "max_torque_rate"):
                if getattr(self.task, name) is not None:
                    raise InvalidParametersError(
                        f"{name} cannot be combined with a moving belt: conveyor legs are timed bang-bang (the "
                        f"rate-limited timing runs rest to rest); got {name} = {getattr(self.task, name):g}",
                        name, getattr(self.task, name))

    @property
    def moving(self) -> bool:
        """Whether either belt moves."""
        return self.belt_speed > 0.0 or self.place_belt_speed > 0.0

    @property
    def y0(self) -> float:
        """The product's y when the robot leaves the place [m]."""
        return self.task.pick[1] if self.belt_y0 is None else float(self.belt_y0)

    @property
    def span(self) -> float:
        """Span of each tracking fillet along the belt [m]."""
        return TRACK_SPAN * self.task.height

    def grip_length(self, speed: float | None = None) -> float:
        """Length of the grip line U·T [m] (at ``speed``, default the belt speed)."""
        return (self.belt_speed if speed is None else speed) * self.grip_time

    def with_speed(self, speed: float) -> ConveyorTask:
        """The same task at another pick belt speed [m/s]."""
        return dataclasses.replace(self, belt_speed=speed)

    def pick_point(self, y: float) -> np.ndarray:
        """The belt line's point at y [m], (3,)."""
        return np.array([self.task.pick[0], y, self.task.pick[2]])
