"""The duration tables: planned with the conveyor planner, interpolated, their error against direct plans."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers import THESIS, asymmetric_robot

from delta_pin.cycle.conveyor.plan import plan_conveyor
from delta_pin.dynamics.dispatch import torques
from delta_pin.errors import InvalidParametersError
from delta_pin.kinematics import joint_motion
from delta_pin.line.description import Line
from delta_pin.line.durations import DurationTable, direct_durations, in_line_frame, station_robot, table_error
from delta_pin.workspace_limits import in_effective_workspace


def test_table_holds_the_plans_at_its_points(small_line: Line, real_tables: tuple[DurationTable, ...]) -> None:
    table = real_tables[0]
    assert real_tables[1] is table and real_tables[2] is table  # identical robots: planned once
    robot = station_robot(small_line, small_line.robots[0])
    for i, j in ((0, 0), (2, 3), (1, 2)):
        ret, after = direct_durations(robot, float(table.u[i]), float(table.y[j]))
        # a spline interpolates its knots: only rounding separates them
        assert table.return_time(table.u[i], table.y[j]) == pytest.approx(ret, abs=1e-12)
        assert table.after_time(table.u[i], table.y[j]) == pytest.approx(after, abs=1e-12)
    assert table.window[0] < 0.0 < table.window[1]
    assert 60.0 / table.min_cycle > 60.0 / float(np.max(table.ret + table.after))


def test_interpolation_error_against_direct_plans(small_line: Line, real_tables: tuple[DurationTable, ...]) -> None:
    err = table_error(real_tables[0], station_robot(small_line, small_line.robots[0]), count=3, seed=1)
    # the coarse test grid (3 × 4 points over 0.2 m × 0.75 m): the cycle's curvature in y is ~1 s/m², so a
    # 0.25 m spacing leaves at most a few ms; a broken interpolation (or swapped axes) errs by ~0.05 s
    assert err.max_cycle_s < 0.01 and err.max_cycle_rel < 0.02
    assert err.max_return_s < 0.01 and err.max_after_s < 0.01


def test_intercept_solves_the_table_and_agrees_with_the_planner(small_line: Line,
                                                                real_tables: tuple[DurationTable, ...]) -> None:
    table = real_tables[0]
    y0 = -0.2
    y, t_ret = table.intercept(0.05, y0)
    assert abs(y - y0 - table.speed * table.return_time(0.05, y)) <= 1e-12
    robot = station_robot(small_line, small_line.robots[0])
    task = dataclasses.replace(robot.at(0.05), belt_y0=y0)
    plan = plan_conveyor(robot.params, robot.motor, task, options=robot.options)
    # the planner's own intercept: the table's return time is within its interpolation error (< 0.01 s, above),
    # so the pick y within U·0.01 s
    assert abs(plan.pick_y - y) < table.speed * 0.01
    assert abs(plan.cycle.cycle_time - (t_ret + table.after_time(0.05, y))) < 0.01


def test_constant_table_and_bad_tables() -> None:
    t = DurationTable.constant(0.2, 0.3, 0.5, (-0.3, 0.3))
    assert t.cycle_time(0.0, 0.1) == pytest.approx(0.5, abs=1e-12) and t.min_cycle == pytest.approx(0.5, abs=1e-12)
    assert t.intercept(0.0, -0.1) == pytest.approx((0.0, 0.2), abs=1e-12)
    lo, hi = t.launch_range(0.0, margin=0.01)
    assert lo == pytest.approx(-0.29 - 0.1, abs=1e-12) and hi == pytest.approx(0.29 - 0.1, abs=1e-12)
    with pytest.raises(InvalidParametersError, match="finite and > 0 s"):
        DurationTable(np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.zeros((2, 2)), np.ones((2, 2)), 0.5, (0.0, 1.0))


def _turn(points: np.ndarray, rho: float) -> np.ndarray:
    """Line-frame points (N, 3) in the robot's own frame: turned by ρ about z."""
    c, s = np.cos(rho), np.sin(rho)
    return points @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T


@pytest.mark.parametrize("robot", ["thesis", "asymmetric", "off-centre box"])
@pytest.mark.parametrize("direction_deg", [0.0, 180.0, 270.0, -90.0, 450.0])
def test_the_line_frame_robot_is_the_same_robot(robot: str, direction_deg: float) -> None:
    """The turned robot moves, loads and limits like the original one seen from the turned frame: the same motor
    angles by IK, the same torques by RNEA (friction and gravity included), the same workspace membership."""
    params = {"thesis": THESIS, "asymmetric": asymmetric_robot(),  # the last: a box whose four sides all differ
              "off-centre box": THESIS.replace(x_min=-0.1, x_max=0.3, y_min=-0.25, y_max=0.15)}[robot]
    turned = in_line_frame(params, math.radians(direction_deg))
    rho = math.radians(direction_deg - 90.0)
    rng = np.random.default_rng(3)
    p = np.column_stack([rng.uniform(-0.3, 0.3, 40), rng.uniform(-0.3, 0.3, 40), rng.uniform(-0.9, -0.6, 40)])
    v, a = rng.normal(0.0, 1.0, (40, 3)), rng.normal(0.0, 10.0, (40, 3))
    inside = np.asarray(in_effective_workspace(turned, p))
    assert np.array_equal(inside, np.asarray(in_effective_workspace(params, _turn(p, rho))))
    assert 5 < inside.sum() < 40  # both outcomes occur, so the box's sides are really compared
    p, v, a = p[inside], v[inside], a[inside]
    here = joint_motion(turned, p, v, a)
    there = joint_motion(params, _turn(p, rho), _turn(v, rho), _turn(a, rho))
    # the same closed-form IK on the same triangles: only rounding separates them
    assert np.allclose(here.theta, there.theta, atol=1e-12) and np.allclose(here.theta_dot, there.theta_dot, atol=1e-9)
    assert np.allclose(torques(turned, here), torques(params, there), atol=1e-8)


def test_a_belt_direction_off_the_quarter_turns_is_refused() -> None:
    with pytest.raises(InvalidParametersError, match=r"multiple of 90° in the robots' frames .* got 37°"):
        in_line_frame(THESIS, math.radians(37.0))
    assert in_line_frame(THESIS, math.pi / 2) is THESIS  # the default: the robot's own frame
