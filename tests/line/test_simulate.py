"""The simulation's promises (issue #30, item 5): conservation, one product per robot at a time, picks where the
product is, no misses below capacity, throughput bounds, the one-robot closed form, failed picks against the normal
distribution, and the look-ahead's advantage at high load."""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

import numpy as np
import pytest

from delta_pin.errors import InvalidParametersError
from delta_pin.line.camera import failure_probability
from delta_pin.line.description import STRATEGIES, Line, Station
from delta_pin.line.durations import DurationTable
from delta_pin.line.results import EVENTS, LineResult, one_robot_missed_fraction
from delta_pin.line.simulate import simulate_line


def _line(line: Line, **stream: Any) -> Line:
    return line.replace(stream=dataclasses.replace(line.stream, **stream))


def _check_conservation(res: LineResult) -> None:
    ev = res.events
    picks = ev[ev[:, 3] == EVENTS.index("pick")]
    misses = ev[ev[:, 3] == EVENTS.index("miss")]
    picked = picks[:, 1].astype(int)
    assert len(np.unique(picked)) == len(picked)  # nobody picked twice
    assert set(picked) | set(misses[:, 1].astype(int)) == set(range(res.products))
    assert not set(picked) & set(misses[:, 1].astype(int))
    assert res.picked + res.missed == res.products == len(res.picked_by)
    assert np.array_equal(np.sort(np.flatnonzero(res.picked_by >= 0)), np.sort(picked))


def _check_one_at_a_time(res: LineResult, robots: int) -> None:
    for k in range(robots):
        spans = sorted((a.launch, a.place) for a in res.attempts if a.robot == k)
        for (_, end), (start, _) in itertools.pairwise(spans):
            assert start >= end - 1e-12  # it leaves for the next only once back at its place


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_conservation_and_picks_where_the_product_is(small_line: Line, real_tables: tuple[DurationTable, ...],
                                                     strategy: str) -> None:
    line = _line(small_line, rate_per_min=420.0, count=250)
    res = simulate_line(line, real_tables, strategy=strategy)
    assert 0 < res.missed < res.products  # the check holds on a run with both outcomes
    _check_conservation(res)
    _check_one_at_a_time(res, 3)
    arrival = np.cumsum(np.random.default_rng(line.stream.seed).exponential(60 / 420.0, 250))
    for a in res.attempts:
        # where the belt has carried the product, from its arrival alone, in the robot's frame
        y = line.belt.speed * (a.pick - arrival[a.product]) - line.robots[a.robot].position
        assert abs(a.gripper_y - y) <= 1e-6 and abs(a.gripper_u - a.product_u) <= 1e-6
        # …and the robot gets there by the leg planned to that very point: the return leg's table time at the pick
        assert abs(a.pick - a.launch - real_tables[a.robot].return_time(a.gripper_u, a.gripper_y)) <= 1e-9
        lo, hi = real_tables[a.robot].window
        assert lo - 1e-12 <= a.gripper_y <= hi + 1e-12  # inside the robot's pick window
        assert a.success


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_regular_arrivals_below_capacity_miss_nothing(small_line: Line, real_tables: tuple[DurationTable, ...],
                                                      strategy: str) -> None:
    slowest = float(np.max(real_tables[0].ret + real_tables[0].after))
    rate = 0.9 * 3 * 60.0 / slowest  # 90 % of what three robots pick at their slowest cycle
    res = simulate_line(_line(small_line, rate_per_min=rate, arrivals="regular", count=200), real_tables,
                   strategy=strategy)
    assert res.missed == 0
    broken = simulate_line(_line(small_line, rate_per_min=1.3 * 3 * 60.0 / real_tables[0].min_cycle, arrivals="regular",
                            count=200), real_tables, strategy=strategy)
    assert broken.missed > 0  # above what the line can do, some are missed


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_throughput_bounded_by_arrivals_and_capacity(small_line: Line, real_tables: tuple[DurationTable, ...],
                                                     strategy: str) -> None:
    for rate in (200.0, 900.0):
        res = simulate_line(_line(small_line, rate_per_min=rate, count=200), real_tables, strategy=strategy)
        capacity = sum(r.highest_rate_per_min for r in res.robots)
        assert res.throughput_per_min <= min(res.arrival_rate_per_min, capacity) + 1e-9
        assert all(0.0 <= r.utilization <= 1.0 for r in res.robots)
        assert res.binding_robot == int(np.argmax([r.utilization for r in res.robots]))


@pytest.mark.parametrize(("cycle", "gap", "window"), [(0.5, 0.3, 1.2), (0.63, 0.3, 0.1)])
def test_one_robot_regular_arrivals_closed_form(cycle: float, gap: float, window: float) -> None:
    n = 600
    speed = 0.5
    # a constant table whose launch window lasts `window` seconds: its pick window is speed·window long
    table = DurationTable.constant(0.2, cycle - 0.2, speed, (0.0, speed * window))
    line = Line(robots=(Station(position=1.0),))
    line = _line(line, rate_per_min=60.0 / gap, arrivals="regular", count=n)
    res = simulate_line(line, [table], strategy="first-come")
    expected = one_robot_missed_fraction(cycle, window, gap)
    # the run starts with an idle robot and ends with the products still in reach picked: at most one period's
    # products (9 here) plus one differ from the long run
    assert abs(res.missed_fraction - expected) <= 10 / n
    assert expected > 0.3


def test_failed_picks_match_the_normal_distribution() -> None:
    n, sigma, tol = 1500, 0.003, 0.005
    table = DurationTable.constant(0.2, 0.2, 0.5, (-0.3, 0.3))
    line = Line(robots=(Station(position=1.0),))
    exact = _line(line, rate_per_min=60.0, count=n, arrivals="regular")
    res = simulate_line(exact.replace(camera=dataclasses.replace(exact.camera, latency=0.0)), [table])
    assert res.failed == 0 and res.missed == 0  # σ = 0 and no latency: no pick fails
    assert simulate_line(exact, [table]).failed == 0  # latency delays what is known, not where
    noisy = exact.replace(camera=dataclasses.replace(exact.camera, noise=sigma),
                          gripper=dataclasses.replace(exact.gripper, tolerance=tol))
    res = simulate_line(noisy, [table])
    p = failure_probability(tol, sigma)
    attempts = len(res.attempts)
    # one robot, one product per 1 s ≫ its 0.4 s cycle: every product is tried once (a failed one is past its
    # reach by the time the robot is back); the failed fraction is binomial: within 4 σ of p
    assert attempts == n
    assert abs(res.failed / attempts - p) < 4 * math.sqrt(p * (1 - p) / attempts)
    assert res.missed == res.failed


@pytest.mark.slow
def test_look_ahead_misses_fewest_at_high_load(small_line: Line, real_tables: tuple[DurationTable, ...]) -> None:
    missed: dict[str, list[float]] = {s: [] for s in STRATEGIES}
    for seed in (1, 2, 3):
        line = _line(small_line, rate_per_min=520.0, count=400, seed=seed)
        for s in STRATEGIES:
            missed[s].append(simulate_line(line, real_tables, strategy=s).missed_fraction)
    mean = {s: float(np.mean(v)) for s, v in missed.items()}
    # measured on these seeds (missed 0.18, 0.22, 0.12 with look-ahead): 0.003 … 0.048 fewer than share and
    # 0.05 … 0.07 fewer than first-come, while each strategy's spread over the seeds is 0.10 … 0.15: so the paired
    # difference on the same stream is what is held, not the means' gap alone
    diffs = [min(missed["first-come"][i], missed["share"][i]) - missed["look-ahead"][i] for i in range(3)]
    assert mean["look-ahead"] < min(mean["first-come"], mean["share"])
    assert all(d > 0 for d in diffs)


def test_refusals(small_line: Line, real_tables: tuple[DurationTable, ...]) -> None:
    with pytest.raises(InvalidParametersError, match="one duration table per robot: 3 robots, 1 tables"):
        simulate_line(small_line, real_tables[:1])
    with pytest.raises(InvalidParametersError, match="strategy must be one of"):
        simulate_line(small_line, real_tables, strategy="random")
    with pytest.raises(InvalidParametersError, match=r"a duration table for 0\.3 m/s on a 0\.5 m/s belt"):
        simulate_line(small_line, [DurationTable.constant(0.2, 0.2, 0.3, (-0.3, 0.3))] * 3)


def _two_place_table(ret: tuple[float, float], after: tuple[float, float], window: tuple[float, float]
                     ) -> DurationTable:
    """A table of constant durations per place point: return legs ``ret`` from, loaded legs ``after`` to [s]."""
    grid = np.ones((2, 2))
    return DurationTable(np.array([-0.1, 0.1]), np.array(window), np.stack([r * grid for r in ret]),
                         np.stack([a * grid for a in after]), 0.5, window)


@pytest.mark.parametrize(("order", "cycle"), [("alternate", 0.5 * (0.2 + 0.45 + 0.3 + 0.3)), ("nearest", 0.2 + 0.3)])
def test_two_trays_closed_form(order: str, cycle: float) -> None:
    """One saturated robot, two trays: alternating, the cycles 0 → 1 and 1 → 0 take turns, so its mean cycle is
    (T_ret(0) + T_ret(1) + T_after(0) + T_after(1))/2; nearest, it always goes to tray 0 (the shorter loaded leg)
    and every cycle is T_ret(0) + T_after(0). With a product always in reach the missed fraction is 1 − Δ/C̄."""
    table = _two_place_table((0.2, 0.45), (0.3, 0.3 + (0.0 if order == "alternate" else 0.1)), (0.0, 2.0))
    places = ((0.15, -0.1, -0.6), (0.15, 0.1, -0.6))
    line = _line(Line(robots=(Station(position=1.0, places=places, place_order=order),)), rate_per_min=60.0 / 0.3,
                 arrivals="regular", count=900)
    res = simulate_line(line, [table], strategy="first-come")
    # the run's first and last few cycles (a product always waits, τ = 4 s ≫ Δ) differ from the long run
    assert abs(res.missed_fraction - (1.0 - 0.3 / cycle)) <= 15 / 900
    tos = [a.place_to for a in res.attempts]
    assert tos == ([k % 2 for k in range(len(tos))] if order == "alternate" else [0] * len(tos))
    assert res.robots[0].placed == (tos.count(0), tos.count(1))


@pytest.fixture(scope="module")
def trays(small_line: Line) -> tuple[Line, tuple[DurationTable, ...]]:
    """Two robots with the same two trays, the first the thesis robot placing in turn, the second the shipped
    asymmetric robot placing at the nearest (so two tables, each planned over both trays): 2 × 2 × 2 × 3 plans."""
    from importlib import resources

    from delta_pin.line.durations import build_tables

    # the far tray first: from the near one the return leg to the window's start is the shorter, so a robot
    # launching by the far tray's reach while at the near one would meet its product before the window
    places = ((0.1525, 0.2, -0.6), (0.1525, -0.15, -0.6))
    asymmetric = str(resources.files("delta_pin").joinpath("data/robots/asymmetric_example.toml"))
    line = small_line.replace(
        simulation=dataclasses.replace(small_line.simulation, lateral_points=2, belt_points=3),
        robots=(Station(position=1.0, places=places),
                Station(position=2.0, places=places, place_order="nearest", params=asymmetric)))
    return line, build_tables(line)


@pytest.mark.slow
@pytest.mark.xdist_group("line_trays")  # one worker plans the trays' tables once
@pytest.mark.parametrize("strategy", STRATEGIES)
def test_trays_each_cycle_is_planned_from_and_to_its_places(trays: tuple[Line, tuple[DurationTable, ...]],
                                                            strategy: str) -> None:
    from delta_pin.line.durations import direct_durations, station_robot

    line, tables = trays
    assert tables[0] is not tables[1] and tables[0].places == 2
    robot = station_robot(line, line.robots[1])
    for b in (0, 1):  # each tray's slice holds that tray's plans (a spline interpolates its knots)
        ret, after = direct_durations(robot, float(tables[1].u[1]), float(tables[1].y[2]), b)
        assert tables[1].return_time(tables[1].u[1], tables[1].y[2], b) == pytest.approx(ret, abs=1e-12)
        assert tables[1].after_time(tables[1].u[1], tables[1].y[2], b) == pytest.approx(after, abs=1e-12)
    res = simulate_line(_line(line, rate_per_min=300.0, count=150), tables, strategy=strategy)
    _check_conservation(res)
    _check_one_at_a_time(res, 2)
    for k in (0, 1):
        mine = [a for a in res.attempts if a.robot == k]
        assert mine[0].place_from == 0 and all(b.place_from == a.place_to for a, b in itertools.pairwise(mine))
        table = tables[k]
        for a in mine:  # the return leg from where it was, the loaded leg to where it goes, both from the table
            assert abs(a.pick - a.launch - table.return_time(a.gripper_u, a.gripper_y, a.place_from)) <= 1e-9
            assert abs(a.place - a.pick - table.after_time(a.gripper_u, a.gripper_y, a.place_to)) <= 1e-9
            assert table.window[0] - 1e-12 <= a.gripper_y <= table.window[1] + 1e-12
        if k == 0:
            assert [a.place_to for a in mine] == [i % 2 for i in range(len(mine))]  # every pick succeeds here
        else:
            assert all(a.place_to == table.nearest_place(a.gripper_u, a.gripper_y) for a in mine)
            assert {a.place_to for a in mine} == {0, 1}  # the nearest tray depends on the pick: both are used
        assert sum(res.robots[k].placed) == res.robots[k].picks
