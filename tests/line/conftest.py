"""The line tests' shared instances: a small line of thesis robots and its duration tables, planned once per
session on a coarse grid (the expensive part: 3 × 4 plans of both legs at 60 grid points each)."""

from __future__ import annotations

import dataclasses

import pytest

from delta_pin.line.description import Line
from delta_pin.line.durations import DurationTable, build_tables


@pytest.fixture(scope="session")
def small_line() -> Line:
    line = Line()
    return line.replace(stream=dataclasses.replace(line.stream, count=300),
                        simulation=dataclasses.replace(line.simulation, lateral_points=3, belt_points=4,
                                                       planner_points=60))


@pytest.fixture(scope="session")
def real_tables(small_line: Line) -> tuple[DurationTable, ...]:
    return build_tables(small_line)
