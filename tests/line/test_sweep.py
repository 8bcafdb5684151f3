"""The sweep: its points in order, each the simulation it names; a robot count outside the line refused; on Dask
(an existing scheduler's two local workers, and ``delta-pin line --workers 2``, the LocalCluster the sweep starts)
the points of the in-process sweep; a worker count or a scheduler that cannot serve refused in one line.

The Dask points are compared exactly, field by field, except ``products_per_second`` (the simulation's wall-clock
speed, different on every run): the workers run the same code on the same line and tables, pickled, so every other
number is the same bit for bit.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from helpers import ran, refused

from delta_pin.commands._parallel import available_cpus
from delta_pin.errors import InvalidParametersError
from delta_pin.line.description import Line
from delta_pin.line.durations import DurationTable
from delta_pin.line.simulate import simulate_line
from delta_pin.line.sweep import SweepPoint, line_sweep

WALL_CLOCK = "products_per_second"
"""The one field of a :class:`SweepPoint` (and of a run's JSON row) that two runs of the same point need not share."""

SMALL = ("[stream]\ncount = 100\nrate_per_min = 400.0\n"
         "[simulation]\nlateral_points = 2\nbelt_points = 3\nplanner_points = 60\n")
"""A line file whose duration tables plan fast (one robot kind × 2 × 3 plans on 60 points) and whose runs are short."""

UNREACHABLE = "tcp://127.0.0.1:9"  # the discard port: nothing listens there, the connection is refused
CONNECT_S = 0.5  # the scheduler's wait, shortened from its 10 s: the refusal is what is tested, not the wait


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


def same_numbers(point: SweepPoint | dict[str, Any]) -> dict[str, Any]:
    """Every field of a point (or of a run's JSON row) but its wall-clock speed."""
    fields = dataclasses.asdict(point) if isinstance(point, SweepPoint) else dict(point)
    assert WALL_CLOCK in fields and fields.pop(WALL_CLOCK) > 0.0
    return fields


@pytest.fixture(scope="module")
def scheduler() -> Iterator[tuple[str, Any]]:
    """A LocalCluster of two one-thread worker processes, as a user would start one, and a client to it:
    (address, client)."""
    distributed = pytest.importorskip("distributed")
    env = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=40,
                                  scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}, env=env) as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        yield cluster.scheduler_address, client


def executed(client: Any) -> dict[str, int]:
    """The sweep points each worker of the cluster has simulated (its transition log)."""
    # a lambda is sent by value: a function of this module could not be unpickled on a worker
    return client.run(lambda dask_worker: sum(1 for key, start, finish, *_ in dask_worker.state.log
                                              if str(key).startswith("_run") and start == "executing"
                                              and finish == "memory"))


@pytest.mark.slow
@pytest.mark.xdist_group("dask")  # one pytest worker starts the Dask clusters, one at a time
@pytest.mark.skipif(available_cpus() < 2, reason="two Dask workers need two CPUs")
def test_a_scheduler_s_two_workers_give_the_points_of_one_process(
        scheduler: tuple[str, Any], small_line: Line, real_tables: tuple[DurationTable, ...]) -> None:
    """Two rates × two robot counts × two strategies on an existing scheduler's two workers, each point simulated
    on one of them: the in-process sweep's points, in its order."""
    address, client = scheduler
    line = small_line.replace(stream=dataclasses.replace(small_line.stream, count=120))
    grid: dict[str, Any] = {"rates": [250.0, 500.0], "robots": [1, 3], "strategies": ["first-come", "look-ahead"]}
    here = line_sweep(line, real_tables, **grid)
    before = sum(executed(client).values())
    seen: list[tuple[int, int]] = []
    there = line_sweep(line, real_tables, **grid, scheduler=address, progress=lambda *p: seen.append(p))
    counts = executed(client)
    assert len(counts) == 2 and sum(counts.values()) - before == len(here) == 8, counts
    assert all(n >= 1 for n in counts.values()), counts  # both workers simulated
    assert [same_numbers(p) for p in there] == [same_numbers(p) for p in here]
    assert seen == [(8, 8)]


@pytest.mark.slow  # the wait for the scheduler
def test_a_bad_worker_count_or_an_unreachable_scheduler_is_refused(
        small_line: Line, real_tables: tuple[DurationTable, ...], monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("distributed")
    import delta_pin.design.parallel as parallel

    for workers in (0, -1, 2.5):
        with pytest.raises(InvalidParametersError, match=rf"workers must be an integer ≥ 1, got {workers}"):
            line_sweep(small_line, real_tables, robots=[1], strategies=["share"], workers=workers)  # type: ignore
    monkeypatch.setattr(parallel.DaskEvaluator.__init__, "__defaults__", (2, None, CONNECT_S))
    with pytest.raises(InvalidParametersError,
                       match=rf"cannot reach the Dask scheduler at {UNREACHABLE} within {CONNECT_S:g} s"):
        line_sweep(small_line, real_tables, robots=[1], strategies=["share"], scheduler=UNREACHABLE)


@pytest.fixture
def line_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "small.toml").write_text(SMALL, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.slow
@pytest.mark.xdist_group("dask")  # one pytest worker starts the Dask clusters, one at a time
@pytest.mark.skipif(available_cpus() < 2, reason="two Dask workers need two CPUs (--workers is capped by them)")
def test_the_command_s_sweep_on_two_workers_is_the_sweep_in_process(
        line_file: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """``delta-pin line --sweep arrival=LO:HI:N --workers 2 --json``: the LocalCluster of two workers the sweep
    starts simulates its runs, and its JSON is the one without ``--workers`` but for the wall-clock speeds."""
    pytest.importorskip("distributed")
    import delta_pin.line.sweep as sweep

    clusters: list[int] = []
    run = sweep._DaskMap.run

    def counted(self: Any, fn: Any, jobs: list[Any]) -> list[SweepPoint]:
        clusters.append(self.workers)  # the cluster's registered workers, counted by its scheduler
        return run(self, fn, jobs)

    monkeypatch.setattr(sweep._DaskMap, "run", counted)
    argv = ["line", "small.toml", "--sweep", "arrival=200:500:3", "--strategy", "all", "--json"]
    here = json.loads(ran(argv, capsys)[0])
    assert clusters == []
    there = json.loads(ran([*argv, "--workers", "2"], capsys)[0])
    assert clusters == [2]
    assert len(there["runs"]) == 9  # three rates × the three strategies
    assert [same_numbers(r) for r in there["runs"]] == [same_numbers(r) for r in here["runs"]]
    assert {k: v for k, v in there.items() if k != "runs"} == {k: v for k, v in here.items() if k != "runs"}


@pytest.mark.slow
def test_the_command_refuses_a_bad_worker_count_or_an_unreachable_scheduler(
        line_file: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("distributed")
    import delta_pin.design.parallel as parallel

    sweep = ["line", "small.toml", "--sweep", "arrival=200:300:2", "-o", "runs.csv"]
    refused([*sweep, "--workers", "0"], line_file, capsys, "--workers must be at least 1, got 0")
    refused([*sweep, "--workers", f"{available_cpus() + 1}"], line_file, capsys,
            f"at most {available_cpus()}, the CPUs available to this process; for more, name a cluster with "
            "--scheduler")
    monkeypatch.setattr(parallel.DaskEvaluator.__init__, "__defaults__", (2, None, CONNECT_S))
    refused([*sweep, "--scheduler", UNREACHABLE], line_file, capsys,
            f"cannot reach the Dask scheduler at {UNREACHABLE} within {CONNECT_S:g} s")
    assert os.listdir(line_file) == ["small.toml"]  # no runs.csv begun
