"""The duration tables: planned with the conveyor planner, interpolated, their error against direct plans."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from delta_pin.cycle.conveyor.plan import plan_conveyor
from delta_pin.errors import InvalidParametersError
from delta_pin.line.description import Line
from delta_pin.line.durations import DurationTable, direct_durations, station_robot, table_error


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
