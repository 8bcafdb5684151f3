"""Pick durations from the dynamics: a table per robot of the planned legs over the product's lateral offset and
the pick's y, built once with the project's conveyor planner and interpolated, with its error against direct
plans measured (:func:`table_error`).

For a pick at (x, y) of the robot's frame (x = centre_x + u for a lateral offset u) the table holds the return
leg place → pick T_ret(u, y), arriving at the belt's speed (the empty robot), and what follows it until the robot is
back at the place, T_after(u, y) = T (the grip) + T_out (the loaded leg pick → place) [+ T on a moving place belt,
the release] — each leg timed by :func:`delta_pin.cycle.conveyor.leg_timing.return_leg` and ``outward_leg``, the
minimum-time solves :func:`~delta_pin.cycle.conveyor.plan.plan_conveyor` uses. The y grid spans the robot's
**pick window** common to the whole width (the tightest window over the lateral grid, from
:func:`~delta_pin.cycle.conveyor.geometry.belt_reach` and ``pick_window``). Both are interpolated by bicubic
splines (bilinear below four points an axis).

The intercept on the table: a robot leaving the place when the (tracked) product is at y₀ of its frame meets it at
the root of y − y₀ − U·T_ret(u, y), found by fixed-point iteration (a contraction: U·|∂T_ret/∂y| ≪ 1) to 1e-12 m.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import RectBivariateSpline

from ..cycle.conveyor.geometry import belt_reach, pick_window
from ..cycle.conveyor.leg_timing import leg_robots, outward_leg, return_leg
from ..cycle.conveyor.task import ConveyorTask
from ..cycle.task import CycleTask, SolverOptions
from ..errors import ConvergenceError, InvalidParametersError, as_float_array
from ..motor import MotorParams
from ..params import DeltaParams
from .description import Line, Station

#: The table's intercept stops when the fixed-point step is below this [m].
INTERCEPT_TOL_M = 1e-12

#: Most fixed-point steps of the table's intercept.
MAX_STEPS = 60


@dataclass(frozen=True, eq=False)
class DurationTable:
    """Planned durations of one robot over lateral offset u and pick y (module doc), SI.

    Attributes:
        u: lateral offsets [m], (nu,), increasing; y: pick points along the belt in the robot's frame [m], (ny,).
        ret: T_ret [s], (nu, ny); after: T_after [s], (nu, ny).
        speed: the belt speed U [m/s]; window: the pick window common over the width [m].
    """

    u: np.ndarray
    y: np.ndarray
    ret: np.ndarray
    after: np.ndarray
    speed: float
    window: tuple[float, float]
    _splines: tuple[RectBivariateSpline, RectBivariateSpline] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("u", "y", "ret", "after"):
            a = np.array(as_float_array(getattr(self, name), name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if self.ret.shape != (len(self.u), len(self.y)) or self.after.shape != self.ret.shape:
            raise InvalidParametersError(f"duration table of shape {self.ret.shape}, {self.after.shape} for grids "
                                         f"of {len(self.u)} × {len(self.y)}", "table", self.ret.shape)
        if not (np.all(np.isfinite(self.ret)) and np.all(self.ret > 0) and np.all(np.isfinite(self.after))
                and np.all(self.after > 0)):
            raise InvalidParametersError("duration table entries must be finite and > 0 s", "table", None)
        ku, ky = (3 if len(a) >= 4 else 1 for a in (self.u, self.y))
        object.__setattr__(self, "_splines", tuple(RectBivariateSpline(self.u, self.y, v, kx=ku, ky=ky)
                                                   for v in (self.ret, self.after)))

    @classmethod
    def constant(cls, return_time: float, after: float, speed: float, window: tuple[float, float],
                 width: float = 0.2) -> DurationTable:
        """A table of the same durations everywhere [s]: for checks whose closed form needs one cycle time."""
        u = np.array([-width / 2, width / 2])
        y = np.array(window, dtype=float)
        return cls(u, y, np.full((2, 2), return_time), np.full((2, 2), after), speed, (float(y[0]), float(y[1])))

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:  # the splines are remade, not pickled (Dask workers)
        return (DurationTable, (self.u, self.y, self.ret, self.after, self.speed, self.window))

    def _clip(self, u: float, y: float) -> tuple[float, float]:
        return min(max(u, self.u[0]), self.u[-1]), min(max(y, self.y[0]), self.y[-1])

    def return_time(self, u: float, y: float) -> float:
        """T_ret [s] of a pick at lateral offset u [m] and y [m] (clipped to the table)."""
        a, b = self._clip(u, y)
        return float(self._splines[0].ev(a, b))

    def after_time(self, u: float, y: float) -> float:
        """T_after [s]: grip, loaded leg (and release) of a pick at (u, y) [m]."""
        a, b = self._clip(u, y)
        return float(self._splines[1].ev(a, b))

    def cycle_time(self, u: float, y: float) -> float:
        """T_ret + T_after [s] of a pick at (u, y) [m]."""
        return self.return_time(u, y) + self.after_time(u, y)

    @property
    def min_cycle(self) -> float:
        """The shortest cycle [s] of the interpolated table: its least value on a 41 × 41 grid of the domain and at
        the planned points (the robot's highest rate is 60 / it picks/min)."""
        u = np.linspace(self.u[0], self.u[-1], 41)
        y = np.linspace(self.y[0], self.y[-1], 41)
        dense = self._splines[0](u, y) + self._splines[1](u, y)
        return float(min(np.min(dense), np.min(self.ret + self.after)))

    def intercept(self, u: float, y0: float) -> tuple[float, float]:
        """(pick y [m], T_ret [s]) of a robot leaving the place with the product at y0 [m] (module doc)."""
        y = y0 + self.speed * self.return_time(u, y0)
        for _ in range(MAX_STEPS):
            t = self.return_time(u, y)
            nxt = y0 + self.speed * t
            if abs(nxt - y) <= INTERCEPT_TOL_M:
                return nxt, self.return_time(u, nxt)
            y = nxt
        raise ConvergenceError(f"the table's intercept did not converge in {MAX_STEPS} steps", "table intercept",
                               MAX_STEPS, abs(nxt - y), "m")

    def launch_range(self, u: float, margin: float = 0.0) -> tuple[float, float]:
        """Where the product may be (its y [m] in the robot's frame) when the robot leaves the place so that the
        pick falls in the window shrunk by ``margin`` [m] at each end: (y_lo − U·T_ret(u, y_lo), y_hi − U·T_ret(u,
        y_hi)) with [y_lo, y_hi] the shrunk window."""
        lo, hi = self.window[0] + margin, self.window[1] - margin
        return lo - self.speed * self.return_time(u, lo), hi - self.speed * self.return_time(u, hi)


@dataclass(frozen=True)
class StationRobot:
    """A station's robot, motor and conveyor task at lateral offset 0 (what its table is planned with)."""

    params: DeltaParams
    motor: MotorParams
    task: ConveyorTask
    options: SolverOptions

    def at(self, u: float) -> ConveyorTask:
        """The conveyor task with the product at lateral offset ``u`` [m] (the pick's x moved by u)."""
        pick = self.task.task.pick
        ctask = CycleTask(pick=(pick[0] + u, 0.0, pick[2]), place=self.task.task.place, height=self.task.task.height,
                          payload=self.task.task.payload)
        return ConveyorTask(ctask, self.task.belt_speed, self.task.grip_time,
                            place_belt_speed=self.task.place_belt_speed)


def station_robot(line: Line, station: Station) -> StationRobot:
    """The robot, motor and task of ``station`` on ``line`` (its files read; the thesis robot and example motor
    where none is named)."""
    params = DeltaParams.from_toml(station.params) if station.params else DeltaParams()
    motor = MotorParams.from_toml(station.motor) if station.motor else MotorParams.example()
    belt, grip = line.belt, line.gripper
    ctask = CycleTask(pick=(belt.centre_x, 0.0, belt.z), place=station.place, height=grip.height,
                      payload=line.stream.payload)
    task = ConveyorTask(ctask, belt.speed, grip.grip_time, place_belt_speed=station.place_belt_speed)
    return StationRobot(params, motor, task, SolverOptions(n_points=line.simulation.planner_points))


def direct_durations(robot: StationRobot, u: float, y: float) -> tuple[float, float]:
    """(T_ret, T_after) [s] planned directly at lateral offset u and pick y [m] (no table)."""
    task = robot.at(u)
    legs = leg_robots(robot.params, robot.motor, task.task, robot.options)
    t_ret = return_leg(robot.params, legs, task, y, robot.options)[0]
    law = outward_leg(robot.params, legs, task, y, robot.options)[1]
    release = task.grip_time if task.place_belt_speed > 0.0 else 0.0
    return float(t_ret), float(task.grip_time + law.duration + release)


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
                robot: StationRobot | None = None) -> DurationTable:
    """The duration table of ``station`` (module doc): ``lateral_points`` × ``belt_points`` plans of both legs.

    Raises:
        InfeasibleError, UnreachableError: a grid point the robot cannot plan (the message names it).
    """
    robot = station_robot(line, station) if robot is None else robot
    sim = line.simulation
    u = np.linspace(-line.belt.width / 2, line.belt.width / 2, sim.lateral_points)
    window = common_window(robot, u)
    y = np.linspace(window[0], window[1], sim.belt_points)
    ret = np.empty((len(u), len(y)))
    after = np.empty_like(ret)
    total = ret.size
    for i, ui in enumerate(u):
        for j, yj in enumerate(y):
            ret[i, j], after[i, j] = direct_durations(robot, float(ui), float(yj))
            if progress is not None:
                progress(i * len(y) + j + 1, total)
    return DurationTable(u, y, ret, after, line.belt.speed, window)


def build_tables(line: Line, progress: Callable[[int, int], None] | None = None) -> tuple[DurationTable, ...]:
    """One table per robot of ``line``, planned once per distinct robot (files, place, place belt).

    Raises:
        InvalidParametersError: ``line`` not a :class:`~delta_pin.line.description.Line`.
    """
    if not isinstance(line, Line):
        raise InvalidParametersError(f"line must be a Line, got {type(line).__name__}", "line", line)
    keys = [(s.params, s.motor, s.place, s.place_belt_speed) for s in line.robots]
    distinct = list(dict.fromkeys(keys))
    per = line.simulation.lateral_points * line.simulation.belt_points
    made: dict[tuple, DurationTable] = {}
    for k, key in enumerate(distinct):
        station = line.robots[keys.index(key)]
        step = None if progress is None else (lambda done, _total, k=k: progress(k * per + done, len(distinct) * per))
        made[key] = build_table(line, station, step)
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
    each planned directly (:func:`direct_durations`)."""
    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(table.u[0], table.u[-1], count), rng.uniform(*table.window, count)])
    er, ea, ec, rel = [], [], [], []
    for u, y in pts:
        d_ret, d_after = direct_durations(robot, float(u), float(y))
        t_ret, t_after = table.return_time(u, y), table.after_time(u, y)
        er.append(abs(t_ret - d_ret))
        ea.append(abs(t_after - d_after))
        ec.append(abs(t_ret + t_after - d_ret - d_after))
        rel.append(ec[-1] / (d_ret + d_after))
    return TableError(pts, max(er), max(ea), max(ec), max(rel))
