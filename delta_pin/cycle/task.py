"""What a cycle is and how it is computed: :class:`CycleTask` (pick, place, lift, payload, path kind,
platform caps) and :class:`SolverOptions` (grid sizes, the envelope's planning margin, the mass model).

Both are frozen and validated when made, so a task can be planned with several objectives or motors
(:func:`~delta_pin.cycle.planner.plan_cycle`, :func:`~delta_pin.cycle.planner.pareto_front`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import cached_property

from ..description import check_mass_model
from ..errors import InvalidParametersError, check_point
from .coefficients import DEFAULT_POINTS
from .path import PlanarPath, cycle_legs
from .timing.constraints import DEFAULT_MARGIN, check_rate_limit

#: Grid points of the energy and κ optimizations (the barrier method's grid).
DEFAULT_ENERGY_POINTS = 300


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
            each motor's |dτ/dt| at the arm [N·m/s] > 0, or None (minimum time, :mod:`delta_pin.cycle.timing.jerk`).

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
        margin: relative planning margin δ on the envelope [1], in [0, 0.5) (:mod:`delta_pin.cycle.timing.constraints`).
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


#: The solver options when none are given (the defaults of :class:`SolverOptions`).
DEFAULT_OPTIONS = SolverOptions()
