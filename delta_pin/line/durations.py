"""Pick durations from the dynamics: a table per robot of the planned legs over its place points, the product's
lateral offset and the pick's y, built once with the project's conveyor planner and interpolated, with its error
against direct plans measured (:func:`table_error`).

Everything is planned in the robot's line frame (:func:`in_line_frame`: the robot turned so that the belt runs
along +y). For a pick at (x, y) (x = centre_x + u for a lateral offset u) the table holds, for each place point b,
the return leg place b → pick T_ret(b, u, y), arriving at the belt's speed (the empty robot), and what follows the
pick until the robot is at place b, T_after(b, u, y) = T (the grip) + T_out (the loaded leg pick → place) [+ T on
a moving place belt, the release] — each leg timed by :func:`delta_pin.cycle.conveyor.leg_timing.return_leg` and
``outward_leg``, the minimum-time solves :func:`~delta_pin.cycle.conveyor.plan.plan_conveyor` uses. A cycle from
place a to place b is T_ret(a, ·) + T_after(b, ·). The y grid spans the robot's **pick window** common to the whole
width (the tightest window over the lateral grid, from :func:`~delta_pin.cycle.conveyor.geometry.belt_reach` and
``pick_window``; it does not depend on the place). Both are interpolated by bicubic splines (bilinear below four
points an axis).

The intercept on the table: a robot leaving place a when the (tracked) product is at y₀ of its frame meets it at
the root of y − y₀ − U·T_ret(a, u, y), found by fixed-point iteration (a contraction: U·|∂T_ret/∂y| ≪ 1) to
1e-12 m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import RectBivariateSpline

from ..cycle.conveyor.geometry import belt_line, belt_reach, pick_window
from ..cycle.conveyor.leg_timing import leg_robots, outward_leg, return_leg
from ..cycle.conveyor.task import ConveyorTask
from ..cycle.solution import Cycle, Leg
from ..cycle.task import CycleTask, SolverOptions
from ..cycle.thermal import winding_loss_20
from ..cycle.timing.moving_ends import constant_speed_law
from ..dynamics.dispatch import torques
from ..errors import ConvergenceError, InvalidParametersError, as_float_array
from ..kinematics import joint_motion
from ..motor import THERMAL_FIELDS, MotorParams
from ..params import DeltaParams
from .description import Line, Station, quarter_turns

#: The table's intercept stops when the fixed-point step is below this [m].
INTERCEPT_TOL_M = 1e-12

#: Most fixed-point steps of the table's intercept.
MAX_STEPS = 60


@dataclass(frozen=True, eq=False)
class DurationTable:
    """Planned durations of one robot over its place points, lateral offset u and pick y (module doc), SI.

    Attributes:
        u: lateral offsets [m], (nu,), increasing; y: pick points along the belt in the line frame [m], (ny,).
        ret: T_ret [s] of the return leg from each place, (P, nu, ny); after: T_after [s] of the grip and the
            loaded leg to each place, (P, nu, ny). Arrays of (nu, ny) are one place's.
        speed: the belt speed U [m/s]; window: the pick window common over the width [m].
        ret_loss, after_loss: the copper losses at 20 °C, ∫I²·R20 dt [J] of each motor over the return leg from
            and over the grip and loaded leg to each place, (P, nu, ny, 3); hold_loss: I²·R20 [W] of each motor
            holding the empty platform at each place, (P, 3). None: planned without them (``thermal=False``).
    """

    u: np.ndarray
    y: np.ndarray
    ret: np.ndarray
    after: np.ndarray
    speed: float
    window: tuple[float, float]
    ret_loss: np.ndarray | None = None
    after_loss: np.ndarray | None = None
    hold_loss: np.ndarray | None = None
    _splines: tuple[tuple[RectBivariateSpline, RectBivariateSpline], ...] = field(init=False, repr=False)
    _loss_splines: tuple[tuple[tuple[RectBivariateSpline, ...], tuple[RectBivariateSpline, ...]], ...] = field(
        init=False, repr=False, default=())

    def __post_init__(self) -> None:
        for name in ("u", "y", "ret", "after"):
            a = np.array(as_float_array(getattr(self, name), name), dtype=float)
            if name in ("ret", "after") and a.ndim == 2:
                a = a[None]
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        grid = (len(self.u), len(self.y))
        if self.ret.ndim != 3 or self.ret.shape[1:] != grid or self.after.shape != self.ret.shape:
            raise InvalidParametersError(f"duration table of shape {self.ret.shape}, {self.after.shape} for grids "
                                         f"of {grid[0]} × {grid[1]} (places × lateral × belt)", "table",
                                         self.ret.shape)
        if not (np.all(np.isfinite(self.ret)) and np.all(self.ret > 0) and np.all(np.isfinite(self.after))
                and np.all(self.after > 0)):
            raise InvalidParametersError("duration table entries must be finite and > 0 s", "table", None)
        ku, ky = (3 if len(a) >= 4 else 1 for a in (self.u, self.y))
        object.__setattr__(self, "_splines", tuple(
            (RectBivariateSpline(self.u, self.y, r, kx=ku, ky=ky), RectBivariateSpline(self.u, self.y, a, kx=ku,
                                                                                       ky=ky))
            for r, a in zip(self.ret, self.after, strict=True)))
        self._check_losses(ku, ky)

    def _check_losses(self, ku: int, ky: int) -> None:
        given = [x is not None for x in (self.ret_loss, self.after_loss, self.hold_loss)]
        if not any(given):
            return
        if not all(given):
            raise InvalidParametersError("a duration table's losses come all together (ret_loss, after_loss, "
                                         "hold_loss) or not at all", "ret_loss", None)
        shape = (*self.ret.shape, 3)
        for name, want in (("ret_loss", shape), ("after_loss", shape), ("hold_loss", (self.places, 3))):
            a = np.array(as_float_array(getattr(self, name), name), dtype=float)
            if a.shape != want or not np.all(np.isfinite(a)) or np.any(a < 0.0):
                raise InvalidParametersError(f"duration table {name} must be finite, ≥ 0 and of shape {want}, got "
                                             f"shape {a.shape}", name, a.shape)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        assert self.ret_loss is not None and self.after_loss is not None
        object.__setattr__(self, "_loss_splines", tuple(
            tuple(tuple(RectBivariateSpline(self.u, self.y, q[..., j], kx=ku, ky=ky) for j in range(3))
                  for q in (r, a))
            for r, a in zip(self.ret_loss, self.after_loss, strict=True)))

    @property
    def has_losses(self) -> bool:
        """Whether the table holds the motors' copper losses (planned with ``thermal=True``)."""
        return self.ret_loss is not None

    def losses(self, u: float, y: float, place: int = 0, to: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(∫I²·R20 dt [J] of the return leg from ``place``, of the grip and loaded leg to ``to`` (default the
        same)), (3,) each, of a pick at (u, y) [m] (clipped to the table; interpolated, ≥ 0).

        Raises:
            InvalidParametersError: a table planned without losses.
        """
        if not self._loss_splines:
            raise InvalidParametersError("this duration table was planned without the motors' losses: build it "
                                         "with thermal=True", "thermal", False)
        a, b = self._clip(u, y)
        back = self._loss_splines[place][0]
        ahead = self._loss_splines[place if to is None else to][1]
        return (np.maximum([float(s.ev(a, b)) for s in back], 0.0),
                np.maximum([float(s.ev(a, b)) for s in ahead], 0.0))

    @classmethod
    def constant(cls, return_time: float, after: float, speed: float, window: tuple[float, float],
                 width: float = 0.2) -> DurationTable:
        """A table of the same durations everywhere [s]: for checks whose closed form needs one cycle time."""
        u = np.array([-width / 2, width / 2])
        y = np.array(window, dtype=float)
        return cls(u, y, np.full((2, 2), return_time), np.full((2, 2), after), speed, (float(y[0]), float(y[1])))

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:  # the splines are remade, not pickled (Dask workers)
        return (DurationTable, (self.u, self.y, self.ret, self.after, self.speed, self.window, self.ret_loss,
                                self.after_loss, self.hold_loss))

    @property
    def places(self) -> int:
        """How many place points the table holds."""
        return len(self.ret)

    def _clip(self, u: float, y: float) -> tuple[float, float]:
        return min(max(u, self.u[0]), self.u[-1]), min(max(y, self.y[0]), self.y[-1])

    def return_time(self, u: float, y: float, place: int = 0) -> float:
        """T_ret [s] from place point ``place`` to a pick at lateral offset u [m] and y [m] (clipped to the
        table)."""
        a, b = self._clip(u, y)
        return float(self._splines[place][0].ev(a, b))

    def after_time(self, u: float, y: float, place: int = 0) -> float:
        """T_after [s]: grip, loaded leg to place point ``place`` (and release) of a pick at (u, y) [m]."""
        a, b = self._clip(u, y)
        return float(self._splines[place][1].ev(a, b))

    def cycle_time(self, u: float, y: float, place: int = 0, to: int | None = None) -> float:
        """T_ret from ``place`` + T_after to ``to`` (default the same place) [s] of a pick at (u, y) [m]."""
        return self.return_time(u, y, place) + self.after_time(u, y, place if to is None else to)

    def nearest_place(self, u: float, y: float) -> int:
        """The place point whose loaded leg from a pick at (u, y) [m] is the shortest (the lowest index on a
        tie)."""
        times = [self.after_time(u, y, b) for b in range(self.places)]
        return int(np.argmin(times))

    @property
    def min_cycle(self) -> float:
        """A lower bound [s] of every cycle of the interpolated table: the least over a 41 × 41 grid of the domain
        and the planned points of the quickest return leg (from any place) plus the quickest loaded leg (to any);
        with one place, its shortest cycle (the robot's highest rate is 60 / it picks/min)."""
        u = np.linspace(self.u[0], self.u[-1], 41)
        y = np.linspace(self.y[0], self.y[-1], 41)
        dense = (np.min([s[0](u, y) for s in self._splines], axis=0)
                 + np.min([s[1](u, y) for s in self._splines], axis=0))
        return float(min(np.min(dense), np.min(self.ret.min(axis=0) + self.after.min(axis=0))))

    @property
    def mean_cycle(self) -> float:
        """The mean planned cycle [s] over the grid, the places in turn (each return leg with each loaded leg)."""
        return float(np.mean(self.ret) + np.mean(self.after))

    def intercept(self, u: float, y0: float, place: int = 0) -> tuple[float, float]:
        """(pick y [m], T_ret [s]) of a robot leaving place point ``place`` with the product at y0 [m] (module
        doc)."""
        y = y0 + self.speed * self.return_time(u, y0, place)
        for _ in range(MAX_STEPS):
            t = self.return_time(u, y, place)
            nxt = y0 + self.speed * t
            if abs(nxt - y) <= INTERCEPT_TOL_M:
                return nxt, self.return_time(u, nxt, place)
            y = nxt
        raise ConvergenceError(f"the table's intercept did not converge in {MAX_STEPS} steps", "table intercept",
                               MAX_STEPS, abs(nxt - y), "m")

    def launch_range(self, u: float, margin: float = 0.0, place: int = 0) -> tuple[float, float]:
        """Where the product may be (its y [m] in the line frame) when the robot leaves place point ``place`` so
        that the pick falls in the window shrunk by ``margin`` [m] at each end: (y_lo − U·T_ret(u, y_lo), y_hi −
        U·T_ret(u, y_hi)) with [y_lo, y_hi] the shrunk window."""
        lo, hi = self.window[0] + margin, self.window[1] - margin
        return (lo - self.speed * self.return_time(u, lo, place), hi - self.speed * self.return_time(u, hi, place))


def in_line_frame(params: DeltaParams, direction: float) -> DeltaParams:
    """The robot ``params`` expressed in its line frame (:mod:`delta_pin.line.description`) for a belt running at
    azimuth ``direction`` [rad] in the robot's own frame, a multiple of π/2: the frame turned by
    ρ = direction − π/2 about z, so every motor azimuth becomes φᵢ − ρ and the workspace box (every robot has one,
    given or derived) is turned with it (the dynamics are unchanged: gravity is along z).

    Raises:
        InvalidParametersError: ``direction`` not a multiple of π/2 (:func:`~delta_pin.line.description.quarter_turns`).
    """
    turns = quarter_turns(direction)
    if turns == 0:
        return params
    rho = turns * math.pi / 2
    azimuths = tuple(math.remainder(a - rho, 2.0 * math.pi) for a in params.motor_azimuths)

    def neg(v: float | None) -> float | None:
        return None if v is None else -v

    x0, x1, y0, y1 = params.x_min, params.x_max, params.y_min, params.y_max
    # a point p of the robot's frame is R(−ρ)·p in the line frame: (y, −x) for ρ = 90°, (−x, −y) for 180°,
    # (−y, x) for 270°, so the box's sides trade places and signs
    turned = {1: (y0, y1, neg(x1), neg(x0)), 2: (neg(x1), neg(x0), neg(y1), neg(y0)),
              3: (neg(y1), neg(y0), x0, x1)}[turns]
    return params.replace(motor_azimuths=azimuths, **dict(zip(("x_min", "x_max", "y_min", "y_max"), turned,
                                                              strict=True)))


@dataclass(frozen=True)
class StationRobot:
    """A station's robot (in its line frame), motor and conveyor task at lateral offset 0 and its first place
    (what its table is planned with), and its place points [m]."""

    params: DeltaParams
    motor: MotorParams
    task: ConveyorTask
    options: SolverOptions
    places: tuple[tuple[float, float, float], ...] = ()

    def at(self, u: float, place: int = 0) -> ConveyorTask:
        """The conveyor task with the product at lateral offset ``u`` [m] (the pick's x moved by u), to and from
        place point ``place``."""
        pick = self.task.task.pick
        target = self.places[place] if self.places else self.task.task.place
        ctask = CycleTask(pick=(pick[0] + u, 0.0, pick[2]), place=target, height=self.task.task.height,
                          payload=self.task.task.payload)
        return ConveyorTask(ctask, self.task.belt_speed, self.task.grip_time,
                            place_belt_speed=self.task.place_belt_speed)


def station_motor(station: Station) -> MotorParams:
    """The motor of ``station``: its motor file read, or the example motor where it names none."""
    return MotorParams.from_toml(station.motor) if station.motor else MotorParams.example()


def station_robot(line: Line, station: Station) -> StationRobot:
    """The robot (turned into its line frame, :func:`in_line_frame`), motor and task of ``station`` on ``line``
    (its files read; the thesis robot and example motor where none is named)."""
    params = DeltaParams.from_toml(station.params) if station.params else DeltaParams()
    params = in_line_frame(params, line.belt.direction)
    motor = station_motor(station)
    belt, grip = line.belt, line.gripper
    places = station.place_points
    ctask = CycleTask(pick=(belt.centre_x, 0.0, belt.z), place=places[0], height=grip.height,
                      payload=line.stream.payload)
    task = ConveyorTask(ctask, belt.speed, grip.grip_time, place_belt_speed=station.place_belt_speed)
    return StationRobot(params, motor, task, SolverOptions(n_points=line.simulation.planner_points), places)


@dataclass(frozen=True)
class PickPlan:
    """One pick planned directly: T_ret and T_after [s] (module doc) and, if asked, the copper losses at 20 °C
    ∫I²·R20 dt [J] of each motor over the return leg and over the grip, loaded leg (and release), (3,) each."""

    ret_s: float
    after_s: float
    ret_loss: np.ndarray | None = None
    after_loss: np.ndarray | None = None


def direct_plan(robot: StationRobot, u: float, y: float, place: int = 0, *, losses: bool = False) -> PickPlan:
    """The pick at lateral offset u and pick y [m] planned directly (no table), from and to place point ``place``;
    with ``losses`` the legs' copper losses too, from the torques of the cycle's quadrature samples (the legs as
    :func:`~delta_pin.cycle.conveyor.plan.plan_conveyor` joins them: grip, loaded leg, release, return)."""
    task = robot.at(u, place)
    legs = leg_robots(robot.params, robot.motor, task.task, robot.options)
    t_ret, back_path, back_law = return_leg(robot.params, legs, task, y, robot.options)
    out_path, out_law = outward_leg(robot.params, legs, task, y, robot.options)
    release = task.grip_time if task.place_belt_speed > 0.0 else 0.0
    plan = PickPlan(float(t_ret), float(task.grip_time + out_law.duration + release))
    if not losses:
        return plan
    ctask, load = task.task, task.task.payload
    grip = belt_line(task.pick_point(y), task.grip_length())
    seq = [Leg("grip", grip, legs.loaded, load, constant_speed_law(grip.length, task.belt_speed)),
           Leg("pick→place", out_path, legs.loaded, load, out_law)]
    if task.place_belt_speed > 0.0:
        line = belt_line(np.asarray(ctask.place), task.grip_length(task.place_belt_speed))
        seq.append(Leg("release", line, legs.loaded, load, constant_speed_law(line.length, task.place_belt_speed)))
    seq.append(Leg("place→pick", back_path, legs.empty, 0.0, back_law))
    q = Cycle(tuple(seq), robot.motor, legs.limits, "ph", "time", mass_model=robot.options.mass_model).quadrature
    loss = q.weights[:, None] * winding_loss_20(robot.motor, q.tau)
    back = q.leg == len(seq) - 1
    return dataclasses.replace(plan, ret_loss=loss[back].sum(axis=0), after_loss=loss[~back].sum(axis=0))


def direct_durations(robot: StationRobot, u: float, y: float, place: int = 0) -> tuple[float, float]:
    """(T_ret, T_after) [s] planned directly at lateral offset u and pick y [m] (no table), from and to place
    point ``place``."""
    plan = direct_plan(robot, u, y, place)
    return plan.ret_s, plan.after_s


def hold_loss(robot: StationRobot, place: int = 0) -> np.ndarray:
    """I²·R20 [W] of each motor holding the empty platform still at place point ``place``, (3,)."""
    legs = leg_robots(robot.params, robot.motor, robot.at(0.0, place).task, robot.options)
    point = np.asarray(robot.places[place] if robot.places else robot.task.task.place, dtype=float)[None]
    zero = np.zeros((1, 3))
    tau = torques(legs.empty, joint_motion(legs.empty, point, zero, zero), "pinocchio", robot.options.mass_model)
    return winding_loss_20(robot.motor, tau[0])


def common_window(robot: StationRobot, offsets: np.ndarray) -> tuple[float, float]:
    """The pick window [m] common to the lateral offsets ``offsets`` [m] (the tightest of theirs)."""
    lo, hi = -np.inf, np.inf
    for u in offsets:
        task = robot.at(float(u))
        w = pick_window(belt_reach(robot.params, task), task)
        lo, hi = max(lo, w[0]), min(hi, w[1])
    if not hi > lo:
        raise InvalidParametersError(f"the pick windows across the belt have no common part ([{lo:.4g}, {hi:.4g}] "
                                     "m): narrow the belt or move it", "width", None)
    return float(lo), float(hi)


def build_table(line: Line, station: Station, progress: Callable[[int, int], None] | None = None,
                robot: StationRobot | None = None, *, thermal: bool = False) -> DurationTable:
    """The duration table of ``station`` (module doc): places × ``lateral_points`` × ``belt_points`` plans of both
    legs; with ``thermal`` the motors' copper losses of each too (:func:`direct_plan`, :func:`hold_loss`).

    Raises:
        InfeasibleError, UnreachableError: a grid point the robot cannot plan (the message names it).
        InvalidParametersError: ``thermal`` for a motor without thermal data.
    """
    robot = station_robot(line, station) if robot is None else robot
    if thermal and not robot.motor.has_thermal:
        raise InvalidParametersError(f"the winding temperatures need the motor's thermal data "
                                     f"({', '.join(THERMAL_FIELDS)}); motor {robot.motor.name!r} of the robot at "
                                     f"{station.position:g} m has none", "motor", station.motor)
    sim = line.simulation
    u = np.linspace(-line.belt.width / 2, line.belt.width / 2, sim.lateral_points)
    window = common_window(robot, u)
    y = np.linspace(window[0], window[1], sim.belt_points)
    ret = np.empty((max(1, len(robot.places)), len(u), len(y)))
    after = np.empty_like(ret)
    ret_loss, after_loss = np.zeros((*ret.shape, 3)), np.zeros((*ret.shape, 3))
    total = ret.size
    for index in np.ndindex(ret.shape):
        b, i, j = index
        plan = direct_plan(robot, float(u[i]), float(y[j]), b, losses=thermal)
        ret[index], after[index] = plan.ret_s, plan.after_s
        if thermal:
            ret_loss[index], after_loss[index] = plan.ret_loss, plan.after_loss
        if progress is not None:
            progress(int(np.ravel_multi_index(index, ret.shape)) + 1, total)
    if not thermal:
        return DurationTable(u, y, ret, after, line.belt.speed, window)
    holding = np.array([hold_loss(robot, b) for b in range(len(ret))])
    return DurationTable(u, y, ret, after, line.belt.speed, window, ret_loss, after_loss, holding)


def table_key(station: Station) -> tuple[Any, ...]:
    """What a station's duration table depends on besides the line: its files, place points and place belt."""
    return (station.params, station.motor, station.place_points, station.place_belt_speed)


def build_tables(line: Line, progress: Callable[[int, int], None] | None = None, *, thermal: bool = False
                 ) -> tuple[DurationTable, ...]:
    """One table per robot of ``line``, planned once per distinct robot (:func:`table_key`); ``thermal``: with the
    motors' losses (:func:`build_table`).

    Raises:
        InvalidParametersError: ``line`` not a :class:`~delta_pin.line.description.Line`; ``thermal`` for a motor
            without thermal data.
    """
    if not isinstance(line, Line):
        raise InvalidParametersError(f"line must be a Line, got {type(line).__name__}", "line", line)
    keys = [table_key(s) for s in line.robots]
    distinct = list(dict.fromkeys(keys))
    per = [line.simulation.lateral_points * line.simulation.belt_points * len(line.robots[keys.index(k)].place_points)
           for k in distinct]
    made: dict[tuple, DurationTable] = {}
    for k, key in enumerate(distinct):
        station = line.robots[keys.index(key)]
        before, whole = sum(per[:k]), sum(per)
        step = None if progress is None else (lambda done, _total, b=before, w=whole: progress(b + done, w))
        made[key] = build_table(line, station, step, thermal=thermal)
    return tuple(made[key] for key in keys)


@dataclass(frozen=True)
class TableError:
    """The table against direct plans at ``points`` (M, 2) of (u, y) [m]: the largest absolute errors [s] of T_ret,
    T_after and the cycle, and the largest relative error of the cycle [1]."""

    points: np.ndarray = field(repr=False)
    max_return_s: float
    max_after_s: float
    max_cycle_s: float
    max_cycle_rel: float


def table_error(table: DurationTable, robot: StationRobot, count: int = 8, seed: int = 0) -> TableError:
    """The table's interpolation error at ``count`` random points (u, y) over its domain, drawn with ``seed``,
    each planned directly (:func:`direct_durations`); with several place points, point i uses place i mod P."""
    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(table.u[0], table.u[-1], count), rng.uniform(*table.window, count)])
    er, ea, ec, rel = [], [], [], []
    for i, (u, y) in enumerate(pts):
        b = i % table.places
        d_ret, d_after = direct_durations(robot, float(u), float(y), b)
        t_ret, t_after = table.return_time(u, y, b), table.after_time(u, y, b)
        er.append(abs(t_ret - d_ret))
        ea.append(abs(t_after - d_after))
        ec.append(abs(t_ret + t_after - d_ret - d_after))
        rel.append(ec[-1] / (d_ret + d_after))
    return TableError(pts, max(er), max(ea), max(ec), max(rel))
