"""Conveyor tracking: picking products off a moving belt (and optionally placing them on a second one).

The belt
--------
The product rides a belt along +y at speed U [m/s], on the line x = x_pick, z = z_pick (the task's pick
point gives x and z). It is at y = y₀ (``belt_y0``, default the task's pick y) when the robot leaves the
place for it. The place is static or on a second belt along +y at U₂ through the place point.

The motion
----------
A moving belt end of a leg is a **tracking stretch**: the platform meets the belt line with the belt's
velocity (0, U, 0), stays with it for the grip time T at exactly that velocity (a straight line of
length U·T timed at constant ṡ = U), then rises off it. Around it the paths are those of
:mod:`delta_pin.cycle.path`, joined where the tangent is vertical (the one direction every vertical
plane shares, :func:`~delta_pin.cycle.path.join_paths`):

    … → (down, vertical) — descent fillet in the belt's plane → pick, moving at U along +y
      → grip line (U·T along +y) → rise fillet in the belt's plane → (up, vertical) → …

The descent fillet is the PH fillet of the static path mirrored in z (vertical down to horizontal +y,
zero curvature at both ends, so every joint stays G2), dropping :data:`TRACK_RISE` × h (h the lift
``height``) over :data:`TRACK_SPAN` × h along the belt; the rise fillet is its mirror image. The part between
the belts' fillets (or the static ends) is the static PH path lifting the rest of h, so the travel height is
the static cycle's, max(z_pick, z_place) + h. A belt at rest is a static end, as
in the static cycle, with no dwell (the static cycle has none): with both belts at rest the plan *is* the
static cycle of :func:`~delta_pin.cycle.planner.plan_cycle` (a test checks the cycle time to 1e-9 s).

Each leg is timed by the phase-plane minimum-time solver with its boundary path speeds (ṡ = U at a
moving end, 0 at a static one; :func:`~delta_pin.cycle.timing.time_optimal`'s ``ends``). The cycle starts
at the pick instant: legs ``grip`` (loaded), ``pick→place`` (loaded), ``release`` (loaded, a moving place
only), ``place→pick`` (empty); it is a :class:`~delta_pin.cycle.planner.Cycle` like the static one.

The intercept
-------------
The pick point moves with the product, so it is found by a root-find on the pick's y, y_k: the return
leg (place → pick at y_k, arriving at U) takes T_ret(y_k), and the product must be there then:

    g(y_k) = y_k − y₀ − U·T_ret(y_k) = 0,   y_k ∈ [y₀, y_hi(U)].

g(y₀) = −U·T_ret < 0 and g′ = 1 − U·T′_ret ≈ 1 (T_ret changes slowly with y_k), so a secant iteration
from y₀ and the first fixed-point step y₀ + U·T_ret(y₀) converges in a few steps (each one minimum-time
solve of the return leg). With products spaced so that the robot takes one per cycle, each leaves the
place with the next product at y₀: the same intercept every cycle, the periodic steady state.

The **pick window** is the interval of pick points y_k at which the pick and the whole tracking stretch
lie on the reachable part of the belt line [y_a, y_b] (the effective workspace: joint, singularity and
box limits, at the pick's x and z): the descent's span before the pick, the grip line U·T and the rise's
span after it, so y_k ∈ [y_a + w, y_b − U·T − w] with w = TRACK_SPAN·h. No intercept exists when
g(y_hi) < 0: the belt carries the product out of the window before the robot can reach it. The
**highest belt speed** solves g = 0 at the window's end y_hi(U) = y_b − w − U·T, i.e.
U = (y_b − w − y₀)/(T + T_ret(y_hi(U))), by fixed-point iteration in U (contracting: T_ret varies slowly).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import (
    ConvergenceError,
    InfeasibleError,
    InvalidParametersError,
    UnreachableError,
    as_float_array,
    format_point,
)
from ..kinematics import joint_motion
from ..motor import MotorParams
from ..params import DeltaParams
from ..workspace_limits import in_effective_workspace
from .limits import Limits
from .path import PHQuintic, PlanarPath, check_in_workspace, join_paths, ph_fillet, ph_line, pick_place_path
from .planner import Cycle, CycleTask, Leg, SolverOptions, check_holding_along, loaded_limits, plan_cycle
from .timelaw import TimeLaw
from .timing import time_optimal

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

#: The solver options when none are given (the defaults of :class:`~delta_pin.cycle.planner.SolverOptions`).
DEFAULT_OPTIONS = SolverOptions()

#: Sampling of the belt line to find its reachable interval [m] (then bisected to 1e-10 m).
REACH_SPACING_M = 1e-3


def _number(name: str, value: object, unit: str, *, positive: bool = False, optional: bool = False,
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
        object.__setattr__(self, "belt_speed", _number("belt_speed", self.belt_speed, "m/s", high=MAX_BELT_SPEED))
        object.__setattr__(self, "place_belt_speed", _number("place_belt_speed", self.place_belt_speed, "m/s",
                                                             high=MAX_BELT_SPEED))
        grip = _number("grip_time", self.grip_time, "s", positive=True, high=1e3)
        if grip is not None and grip < MIN_GRIP_TIME:
            raise InvalidParametersError(f"grip_time must be at least {MIN_GRIP_TIME:g} s (a gripper acts in "
                                         f"milliseconds; shorter, the grip line degenerates), got {grip:g} s",
                                         "grip_time", grip)
        object.__setattr__(self, "grip_time", grip)
        object.__setattr__(self, "belt_y0", _number("belt_y0", self.belt_y0, "m", optional=True, high=100.0))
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


# ---------------------------------------------------------------------------- geometry
def _belt_plane(point: np.ndarray, start_y: float) -> tuple[tuple[float, float], tuple[float, float]]:
    return (float(point[0]), float(start_y)), (0.0, 1.0)


def descent(point: np.ndarray, rise: float, span: float) -> PlanarPath:
    """The fillet from vertical down to +y ending at ``point`` (3,) [m], dropping ``rise`` over ``span`` along y."""
    up = ph_fillet(0j, rise, span)  # vertical up → +h; mirrored in z: vertical down → +h
    piece = PHQuintic(up.w0.conjugate(), up.w1.conjugate(), up.w2.conjugate(), complex(0.0, point[2] + rise))
    origin, direction = _belt_plane(point, point[1] - span)
    return PlanarPath((piece,), origin, direction, "ph")


def ascent(point: np.ndarray, rise: float, span: float) -> PlanarPath:
    """The fillet from +y at ``point`` (3,) [m] to vertical up, rising ``rise`` over ``span`` along y."""
    down = ph_fillet(0j, rise, span, down=True)  # +h → vertical down; mirrored in z: +h → vertical up
    piece = PHQuintic(down.w0.conjugate(), down.w1.conjugate(), down.w2.conjugate(), complex(0.0, point[2]))
    origin, direction = _belt_plane(point, point[1])
    return PlanarPath((piece,), origin, direction, "ph")


def belt_line(point: np.ndarray, length: float) -> PlanarPath:
    """The straight stretch from ``point`` (3,) [m] along +y of ``length`` [m]."""
    origin, direction = _belt_plane(point, point[1])
    return PlanarPath((ph_line(complex(0.0, point[2]), complex(length, point[2])),), origin, direction, "ph")


def leg_path(start: np.ndarray, start_moving: bool, end: np.ndarray, end_moving: bool, height: float,
             span: float, fillet_width: float | None = None, *, reverse_middle: bool = False,
             rise: float | None = None) -> PlanarPath:
    """A leg from ``start`` to ``end`` (3,) [m]: rising off a belt at a moving start, descending onto one at a
    moving end (tracking fillets of ``rise`` [m], default :data:`TRACK_RISE` × ``height``, over ``span`` [m]
    along the belt), and between them the static PH path lifting the rest of ``height`` [m], so that the travel
    height stays the static path's (built from its far end and reversed when ``reverse_middle``, which is how
    the static cycle's return leg is built)."""
    rise = TRACK_RISE * height if rise is None else rise
    parts: list[PlanarPath] = []
    a, b = start, end
    if start_moving:
        parts.append(ascent(start, rise, span))
        a = parts[-1].end
    tail = descent(end, rise, span) if end_moving else None
    if tail is not None:
        b = tail.start
    lift = height - rise if start_moving or end_moving else height
    parts.append(pick_place_path(b, a, lift, fillet_width=fillet_width).reversed() if reverse_middle
                 else pick_place_path(a, b, lift, fillet_width=fillet_width))
    if tail is not None:
        parts.append(tail)
    return join_paths(parts)


# ---------------------------------------------------------------------------- the belt line's reach
def belt_reach(params: DeltaParams, task: ConveyorTask) -> tuple[float, float]:
    """The reachable interval [y_a, y_b] [m] of the belt line (x, z of the pick) that holds y₀: every point of
    it in the effective workspace (joint, singularity and box limits); its ends to 1e-10 m.

    Raises:
        UnreachableError: the product's start point (x_pick, y₀, z_pick) is outside the effective workspace.
    """
    y0 = task.y0
    if not bool(in_effective_workspace(params, task.pick_point(y0))):
        raise UnreachableError(f"the belt line's point {format_point(task.pick_point(y0))} m (y₀ = {y0:g} m) lies "
                               "outside the effective workspace", task.pick_point(y0))
    reach = params.L1 + params.L2 + params.RA + params.RB  # no point farther than this is reachable

    def end(direction: float) -> float:
        n = max(2, math.ceil(reach / REACH_SPACING_M) + 1)
        ys = y0 + direction * np.linspace(0.0, reach, n)
        inside = np.asarray(in_effective_workspace(params, np.column_stack(
            [np.full(n, task.task.pick[0]), ys, np.full(n, task.task.pick[2])])))
        k = int(np.argmin(inside)) if not inside.all() else n - 1
        lo, hi = ys[k - 1], ys[k]  # the first point outside lies within one sample of the last inside
        for _ in range(60):
            if abs(hi - lo) <= 1e-10:
                break
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if in_effective_workspace(params, task.pick_point(mid)) else (lo, mid)
        return float(lo)

    return end(-1.0), end(1.0)


def pick_window(reach: tuple[float, float], task: ConveyorTask, speed: float | None = None) -> tuple[float, float]:
    """The pick points y_k [m] whose tracking stretch lies on the reachable belt line ``reach``: the descent's span
    before the pick, the grip line U·T and the rise's span after it (at ``speed``, default the belt speed)."""
    u = task.belt_speed if speed is None else speed
    w = task.span if u > 0.0 else 0.0
    return reach[0] + w, reach[1] - w - task.grip_length(u)


# ---------------------------------------------------------------------------- the legs
@dataclass(frozen=True)
class _Robots:
    """The robots and limits of the legs."""

    empty: DeltaParams
    loaded: DeltaParams
    limits: Limits
    carrying: Limits


def _robots(params: DeltaParams, motor: MotorParams, task: CycleTask, options: SolverOptions) -> _Robots:
    limits = Limits.from_motor(motor, margin=options.margin, max_speed=task.max_speed, max_accel=task.max_accel)
    robot = motor.apply_to(params)
    return _Robots(robot, robot.replace(payload=robot.payload + task.payload), limits,
                   loaded_limits(limits, task, params.g))


def _constant_law(length: float, speed: float) -> TimeLaw:
    """Constant path speed ``speed`` [m/s] along ``length`` [m]."""
    return TimeLaw(np.array([0.0, length]), np.array([speed**2, speed**2]), np.zeros(1), np.zeros(1))


def _return_path(task: ConveyorTask, pick_y: float) -> PlanarPath:
    ctask, u, u2 = task.task, task.belt_speed, task.place_belt_speed
    place = np.asarray(ctask.place)
    start = place + np.array([0.0, task.grip_length(u2), 0.0]) if u2 > 0.0 else place
    return leg_path(start, u2 > 0.0, task.pick_point(pick_y), u > 0.0, ctask.height, task.span,
                    ctask.fillet_width, reverse_middle=True)


def _out_path(task: ConveyorTask, pick_y: float) -> PlanarPath:
    ctask, u, u2 = task.task, task.belt_speed, task.place_belt_speed
    start = task.pick_point(pick_y) + np.array([0.0, task.grip_length(), 0.0])
    return leg_path(start, u > 0.0, np.asarray(ctask.place), u2 > 0.0, ctask.height, task.span, ctask.fillet_width)


def _out_law(params: DeltaParams, robots: _Robots, task: ConveyorTask, pick_y: float,
             options: SolverOptions) -> tuple[PlanarPath, TimeLaw]:
    path = _out_path(task, pick_y)
    check_in_workspace(params, path)
    res = time_optimal(robots.loaded, path, robots.carrying, options.n_points, mass_model=options.mass_model,
                       ends=(task.belt_speed, task.place_belt_speed))
    return path, res.law


def _return_time(params: DeltaParams, robots: _Robots, task: ConveyorTask, pick_y: float,
                 options: SolverOptions) -> tuple[float, PlanarPath, TimeLaw]:
    path = _return_path(task, pick_y)
    check_in_workspace(params, path)
    res = time_optimal(robots.empty, path, robots.limits, options.n_points, mass_model=options.mass_model,
                       ends=(task.place_belt_speed, task.belt_speed))
    return res.duration, path, res.law


def _check_grip(robot: DeltaParams, path: PlanarPath, speed: float, limits: Limits, mass_model: str,
                name: str) -> None:
    """Raise unless the motors carry the constant-speed stretch ``path`` within their envelope."""
    from ..dynamics.dispatch import torques

    s = np.linspace(0.0, path.length, 21)
    p, dp, ddp = path.evaluate(s)
    motion = joint_motion(robot, p, dp * speed, ddp * speed**2)
    tau = torques(robot, motion, "pinocchio", mass_model)
    avail = limits.available(motion.theta_dot) * (1.0 - limits.margin)
    over = np.abs(tau) > avail
    if np.any(over):
        i, k = np.argwhere(over)[0]
        raise InfeasibleError(
            f"motor {k + 1} cannot carry the {name} stretch at {speed:g} m/s: it needs {abs(tau[i, k]):.4g} N·m at "
            f"{format_point(p[i])} m, the envelope gives {avail[i, k]:.4g} N·m at that speed",
            f"{name} torque of motor {k + 1}", float(abs(tau[i, k])), float(avail[i, k]), "N·m", p[i])


# ---------------------------------------------------------------------------- intercept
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


def _no_intercept(params: DeltaParams, motor: MotorParams, task: ConveyorTask, options: SolverOptions,
                  window: tuple[float, float], why: str, explain: bool = True,
                  envelope: float | None = None) -> InfeasibleError:
    """The error of a belt speed without an intercept; ``explain``: with the highest belt speed (a search), else
    with ``envelope``, the speed the envelope allows where it failed [m/s] (None: the window was missed)."""
    top = max_belt_speed(params, motor, task, options) if explain else envelope
    limit = f"; the highest belt speed with an intercept is {top:.4f} m/s" if explain and top is not None else ""
    return InfeasibleError(
        f"belt speed {task.belt_speed:g} m/s: {why} (pick window [{window[0]:.4f}, {window[1]:.4f}] m at this speed)"
        f"{limit}", "belt speed", task.belt_speed, top, "m/s", task.pick_point(window[1]))


def intercept(params: DeltaParams, motor: MotorParams, task: ConveyorTask,
              options: SolverOptions = DEFAULT_OPTIONS, reach: tuple[float, float] | None = None, *,
              explain: bool = True) -> Intercept:
    """Solve g(y) = y − y₀ − U·T_ret(y) = 0 for the pick's y (module doc), by a secant iteration (``explain``:
    a failure names the highest belt speed, found by :func:`belt_speed_limit`).

    Raises:
        InvalidParametersError: y₀ outside the pick window (upstream of it the robot would wait).
        InfeasibleError: no intercept inside the pick window (the message gives the highest belt speed).
    """
    reach = belt_reach(params, task) if reach is None else reach
    window = pick_window(reach, task)
    y0, u = task.y0, task.belt_speed
    robots = _robots(params, motor, task.task, options)
    if window[1] < y0:
        raise _no_intercept(params, motor, task, options, window, f"the pick window ends before y₀ = {y0:g} m",
                            explain)
    if y0 < window[0]:
        raise InvalidParametersError(
            f"belt_y0 {y0:g} m lies upstream of the pick window [{window[0]:.4f}, {window[1]:.4f}] m: start the "
            "product inside it", "belt_y0", y0)
    if u == 0.0:
        t, path, law = _return_time(params, robots, task, y0, options)
        return Intercept(y0, t, 0.0, 1, (path, law))
    cache: dict[float, float] = {}
    legs: dict[float, tuple[PlanarPath, TimeLaw]] = {}

    def g(y: float) -> float:
        if y not in cache:
            try:
                t_ret, path, law = _return_time(params, robots, task, y, options)
                cache[y], legs[y] = t_ret, (path, law)
            except InfeasibleError as exc:
                if not exc.quantity.startswith("path speed"):
                    raise
                # the envelope cannot bring the platform to the belt's speed there: no intercept at this speed
                raise _no_intercept(params, motor, task, options, window,
                                    f"the motors cannot bring the platform to the belt's speed at y = {y:.4f} m "
                                    f"({exc.quantity}: {exc.available:.4g} m/s at most)", explain,
                                    exc.available) from None
        return y - y0 - u * cache[y]

    a, ga = y0, g(y0)
    b = min(y0 + u * cache[y0], window[1])
    gb = g(b)
    if b >= window[1] and gb < -INTERCEPT_TOL_M:
        raise _no_intercept(params, motor, task, options, window, "the belt carries the product out of the pick window "
                            "before the robot can reach it", explain)
    for _ in range(MAX_ITERATIONS):
        if abs(gb) <= INTERCEPT_TOL_M:
            return Intercept(b, cache[b], gb, len(cache), legs[b])
        step = gb * (b - a) / (gb - ga) if gb != ga else gb
        a, ga = b, gb
        b = min(max(b - step, y0), window[1])
        gb = g(b)
        if b >= window[1] and gb < -INTERCEPT_TOL_M:
            raise _no_intercept(params, motor, task, options, window, "the belt carries the product out of the pick "
                                "window before the robot can reach it", explain)
    raise ConvergenceError(f"the conveyor intercept did not converge in {MAX_ITERATIONS} solves "
                           f"(|g| = {abs(gb):.3g} m)", "conveyor intercept", MAX_ITERATIONS, abs(gb), "m")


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
    robots = _robots(params, motor, task.task, options)

    def probe(u: float) -> tuple[str, float]:
        """("window", map(U)) with the fixed-point map U ↦ room/(T + T_ret(y_hi(U))) — g at the window's end is
        (T + T_ret)·(map(U) − U), so U has an intercept iff map(U) ≥ U — or ("envelope", the highest speed the
        motors allow there) where they cannot meet the belt at U: the return leg's reachable end speed or the
        loaded leg's largest start speed, exact for that geometry."""
        trial = task.with_speed(u)
        end = reach[1] - task.span - trial.grip_length()
        try:
            t_ret = _return_time(params, robots, trial, end, options)[0]
            _out_law(params, robots, trial, end, options)  # the loaded platform must get off the belt's speed too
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
    u = room / (task.grip_time + _return_time(params, robots, task.with_speed(0.0), task.y0, options)[0])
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


# ---------------------------------------------------------------------------- the plan
@dataclass(frozen=True)
class ConveyorPlan:
    """A planned conveyor cycle and its intercept.

    Attributes:
        cycle: the :class:`~delta_pin.cycle.planner.Cycle` (a Motion), starting at the pick instant.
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
    """The minimum-time conveyor cycle of ``task``: intercept, then every leg timed with its boundary speeds.

    Raises:
        InvalidParametersError: a bad task (its own checks), y₀ outside the pick window.
        UnreachableError: a path, or the belt line at y₀, outside the effective workspace.
        InfeasibleError: no intercept inside the pick window (naming the highest belt speed), a motor too
            weak to hold or to track, a belt speed the envelope cannot reach at a pick or place.
        ConvergenceError: a timing or the intercept did not converge.
    """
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
    hit = intercept(params, motor, task, options, reach, explain=explain)
    if progress is not None:
        progress(hit.iterations, hit.iterations + 2)
    robots = _robots(params, motor, ctask, options)
    u, u2, mm = task.belt_speed, task.place_belt_speed, options.mass_model
    pick = task.pick_point(hit.pick_y)
    place = np.asarray(ctask.place)
    if hit.leg is not None:
        back_path, back_law = hit.leg
    else:
        _, back_path, back_law = _return_time(params, robots, task, hit.pick_y, options)
    out = _out_path(task, hit.pick_y)
    for what, p, prm in ((f" with a {ctask.payload:g} kg payload" if ctask.payload else "", out, robots.loaded),
                         ("", back_path, robots.empty)):
        check_holding_along(prm, p, robots.limits, mm, what)
    try:
        out_path, out_law = _out_law(params, robots, task, hit.pick_y, options)
    except InfeasibleError as exc:
        if not (u > 0.0 and exc.quantity == "path speed at the start"):
            raise
        raise _no_intercept(params, motor, task, options, window,
                            f"the motors cannot brake the loaded platform off the belt's speed after the grip at "
                            f"y = {hit.pick_y + task.grip_length():.4f} m ({exc.available:.4g} m/s at most)", explain,
                            exc.available) from None
    legs: list[Leg] = []
    if u > 0.0:
        grip = belt_line(pick, task.grip_length())
        check_in_workspace(params, grip)
        _check_grip(robots.loaded, grip, u, robots.carrying, mm, "grip")
        legs.append(Leg("grip", grip, robots.loaded, ctask.payload, _constant_law(grip.length, u)))
    legs.append(Leg("pick→place", out_path, robots.loaded, ctask.payload, out_law))
    if u2 > 0.0:
        release = belt_line(place, task.grip_length(u2))
        check_in_workspace(params, release)
        _check_grip(robots.loaded, release, u2, robots.carrying, mm, "release")
        legs.append(Leg("release", release, robots.loaded, ctask.payload, _constant_law(release.length, u2)))
    legs.append(Leg("place→pick", back_path, robots.empty, 0.0, back_law))
    total = float(sum(leg.duration for leg in legs))
    cycle = Cycle(tuple(legs), motor, robots.limits, "ph", "time", mass_model=mm, minimum_time=total,
                  max_grip_force=ctask.max_grip_force, max_payload_accel=ctask.max_payload_accel)
    if progress is not None:
        progress(hit.iterations + 2, hit.iterations + 2)
    return ConveyorPlan(cycle, task, hit, reach, window)


# ---------------------------------------------------------------------------- the sweep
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
    values = [float(_number("speeds", float(v), "m/s", high=MAX_BELT_SPEED) or 0.0) for v in array]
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
