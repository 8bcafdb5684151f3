"""The sweep: its points in order, each the simulation it names; a robot count outside the line refused."""

from __future__ import annotations

import dataclasses

import pytest

from delta_pin.errors import InvalidParametersError
from delta_pin.line.description import Line
from delta_pin.line.durations import DurationTable
from delta_pin.line.simulate import simulate_line
from delta_pin.line.sweep import line_sweep


def test_sweep_points_are_their_simulations(small_line: Line, real_tables: tuple[DurationTable, ...]) -> None:
    line = small_line.replace(stream=dataclasses.replace(small_line.stream, count=120))
    seen = []
    points = line_sweep(line, real_tables, rates=[200.0, 500.0], robots=[1, 3], strategies=["first-come"],
                        progress=lambda done, total: seen.append((done, total)))
    assert [(p.rate_per_min, p.robots) for p in points] == [(200.0, 1), (200.0, 3), (500.0, 1), (500.0, 3)]
    assert seen[-1] == (4, 4)
    one = simulate_line(line.with_robots(1).with_rate(500.0), real_tables[:1], strategy="first-come")
    assert points[2].missed_fraction == one.missed_fraction and len(points[2].utilization) == 1
    assert points[3].missed_fraction < points[2].missed_fraction  # three robots miss less than one
    with pytest.raises(InvalidParametersError, match=r"robot count must lie in \[1, 3\]"):
        line_sweep(line, real_tables, robots=[4])
