"""Missed fraction against arrival rate and robot count: one simulation per (rate, robots, strategy), in this
process or on Dask distributed (the design study's cluster plumbing, :mod:`delta_pin.design.parallel`: a
LocalCluster of ``workers`` processes, or an existing scheduler's address).

Each point runs the line's seeded stream at that rate on its first ``robots`` robots (their shares made equal), so
two points differ only in what the sweep varies; the duration tables are planned once, before the sweep.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design.parallel import DaskEvaluator
from .description import STRATEGIES, Line
from .durations import DurationTable
from .simulate import simulate_line


@dataclass(frozen=True)
class SweepPoint:
    """One simulation of a sweep: the arrival rate [1/min], robots, strategy; its missed and failed fractions [1],
    throughput [1/min], per-robot utilization [1] and the simulation's products per second."""

    rate_per_min: float
    robots: int
    strategy: str
    missed_fraction: float
    failed_fraction: float
    throughput_per_min: float
    utilization: tuple[float, ...]
    products_per_second: float

    def as_dict(self) -> dict[str, Any]:
        return {"rate_per_min": self.rate_per_min, "robots": self.robots, "strategy": self.strategy,
                "missed_fraction": self.missed_fraction, "failed_fraction": self.failed_fraction,
                "throughput_per_min": self.throughput_per_min, "utilization": list(self.utilization),
                "products_per_second": self.products_per_second}


def run_point(line: Line, tables: Sequence[DurationTable], rate: float, robots: int, strategy: str) -> SweepPoint:
    """One sweep point (module doc)."""
    sub = line.with_robots(robots).with_rate(rate)
    res = simulate_line(sub, tables[:robots], strategy=strategy)
    return SweepPoint(rate, robots, strategy, res.missed_fraction, res.failed_fraction, res.throughput_per_min,
                      tuple(r.utilization for r in res.robots), res.products_per_second)


def _run(job: tuple[Line, Sequence[DurationTable], float, int, str]) -> SweepPoint:
    return run_point(*job)


class _DaskMap(DaskEvaluator):
    """The design study's Dask evaluator, mapping any picklable function (the line's simulations)."""

    def run(self, fn: Callable[[Any], SweepPoint], jobs: list[Any]) -> list[SweepPoint]:
        futures = self._client.map(fn, jobs, pure=False)
        results: list[SweepPoint] = self._client.gather(futures)
        return results


def line_sweep(line: Line, tables: Sequence[DurationTable], rates: Sequence[float] | None = None,
               robots: Sequence[int] | None = None, strategies: Sequence[str] = STRATEGIES, *, workers: int = 1,
               scheduler: str | None = None, progress: Callable[[int, int], None] | None = None
               ) -> list[SweepPoint]:
    """Every (rate, robots, strategy) of ``rates`` [1/min] (default the line's) × ``robots`` (default all) ×
    ``strategies``, in that nesting order; ``workers`` > 1 or a ``scheduler`` runs them on Dask.

    Raises:
        MissingDependencyError: Dask distributed is needed and not installed.
        InvalidParametersError: a robot count outside 1 … the line's robots, a scheduler that does not answer.
    """
    from ..errors import InvalidParametersError, as_count, as_float_array

    if not isinstance(line, Line):
        raise InvalidParametersError(f"line must be a Line, got {type(line).__name__}", "line", line)
    if rates is None:
        rates = [line.stream.rate_per_min]
    else:
        given = as_float_array(rates, "rates")
        if given.ndim != 1 or given.size == 0 or not np.all(np.isfinite(given)) or np.any(given <= 0.0):
            raise InvalidParametersError(f"rates must be a non-empty sequence of arrival rates > 0 per minute, got "
                                         f"{rates!r}", "rates", rates)
        rates = given.tolist()
    counts = [len(line.robots)] if robots is None else [as_count(n, "robots") for n in robots]
    for n in counts:
        if not 1 <= n <= len(line.robots):
            raise InvalidParametersError(f"a sweep's robot count must lie in [1, {len(line.robots)}] (the line's "
                                         f"robots), got {n}", "robots", n)
    for r in rates:  # every point's line is checked here, not on a worker (the stream's span, above all)
        line.with_rate(float(r))
    workers = as_count(workers, "workers")  # a bool or 2.5 is refused, not read as 1 or 2
    jobs = [(line, tuple(tables), float(r), int(n), s) for r in rates for n in counts for s in strategies]
    if scheduler is None and workers == 1:
        out = []
        for i, job in enumerate(jobs):
            out.append(_run(job))
            if progress is not None:
                progress(i + 1, len(jobs))
        return out
    with _DaskMap(workers, scheduler) as cluster:
        points = cluster.run(_run, jobs)  # type: ignore[attr-defined]  # __enter__ is typed as the base's
    if progress is not None:
        progress(len(jobs), len(jobs))
    return points
