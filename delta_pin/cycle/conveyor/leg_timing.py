"""The legs of a conveyor cycle timed: the robots (empty, loaded) and limits, the minimum-time timing of each leg
with its boundary path speeds (ṡ = U at a moving end), and the check of a constant-speed grip stretch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...dynamics.dispatch import torques
from ...errors import InfeasibleError, format_point
from ...kinematics import joint_motion
from ...motor import MotorParams
from ...params import DeltaParams
from ..grid_laws import TimeLaw
from ..path import PlanarPath, check_in_workspace
from ..planner import loaded_limits
from ..task import CycleTask, SolverOptions
from ..timing.constraints import Limits
from ..timing.phase_plane import time_optimal
from .geometry import outward_path, return_path
from .task import ConveyorTask


@dataclass(frozen=True)
class LegRobots:
    """The robots and limits of the legs."""

    empty: DeltaParams
    loaded: DeltaParams
    limits: Limits
    carrying: Limits


def leg_robots(params: DeltaParams, motor: MotorParams, task: CycleTask, options: SolverOptions) -> LegRobots:
    limits = Limits.from_motor(motor, margin=options.margin, max_speed=task.max_speed, max_accel=task.max_accel)
    robot = motor.apply_to(params)
    return LegRobots(robot, robot.replace(payload=robot.payload + task.payload), limits,
                   loaded_limits(limits, task, params.g))


def outward_leg(params: DeltaParams, robots: LegRobots, task: ConveyorTask, pick_y: float,
             options: SolverOptions) -> tuple[PlanarPath, TimeLaw]:
    path = outward_path(task, pick_y)
    check_in_workspace(params, path)
    res = time_optimal(robots.loaded, path, robots.carrying, options.n_points, mass_model=options.mass_model,
                       ends=(task.belt_speed, task.place_belt_speed))
    return path, res.law


def return_leg(params: DeltaParams, robots: LegRobots, task: ConveyorTask, pick_y: float,
                 options: SolverOptions) -> tuple[float, PlanarPath, TimeLaw]:
    path = return_path(task, pick_y)
    check_in_workspace(params, path)
    res = time_optimal(robots.empty, path, robots.limits, options.n_points, mass_model=options.mass_model,
                       ends=(task.place_belt_speed, task.belt_speed))
    return res.duration, path, res.law


def check_grip(robot: DeltaParams, path: PlanarPath, speed: float, limits: Limits, mass_model: str,
                name: str) -> None:
    """Raise unless the motors carry the constant-speed stretch ``path`` within their envelope."""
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
