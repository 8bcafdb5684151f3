"""Chunked evaluation of the workspace analysis: chunks, the executor that runs them, progress.

Every stage of :mod:`delta_pin.analysis.workspace` (the grid, the volume's cells, the solids' rays) evaluates
its points in chunks of :data:`~delta_pin.workspace_limits.CHUNK` (:func:`chunk_bounds`). NumPy releases the
GIL in its array loops, so by default the chunks run on a thread pool with one thread per core, made for the call
(:func:`chunk_runner`); ``workers=1`` runs them inline, and a caller's own
:class:`concurrent.futures.Executor` is used as it is (not shut down; the chunk functions pickle, so a process
pool works too). :func:`map_chunks` returns the results in chunk order whatever runs them, so the numbers do
not depend on the choice, and reports ``progress(done, total)`` from the calling thread.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from contextlib import contextmanager
from typing import TypeVar

import numpy as np

from ..errors import InvalidParametersError
from ..workspace_limits import CHUNK

Progress = Callable[[int, int], None]
"""A progress callback: ``progress(done, total)`` with the points evaluated so far and their total."""

_T = TypeVar("_T")


def chunk_bounds(n_items: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of each chunk of ``range(n_items)``, :data:`~delta_pin.workspace_limits.CHUNK` items each."""
    return [(a, min(a + CHUNK, n_items)) for a in range(0, n_items, CHUNK)]


def map_chunks(fn: Callable[..., _T], bounds: Sequence[tuple[int, int]], pool: Executor | None,
               progress: Progress | None = None, *, rows: np.ndarray | None = None) -> list[_T]:
    """``[fn(start, stop) for each chunk]`` (or ``fn(rows[start:stop])``), on ``pool``, in chunk order.

    ``pool`` ``None`` runs inline, and so does a single chunk (a pool would only add its overhead).
    Given ``rows``, each chunk's slice is the argument: a view for threads, and only that slice is
    pickled for a process pool. ``progress(done, total)`` counts items, once before the first chunk
    and once after each.
    """
    total, done = (bounds[-1][1] if bounds else 0), 0
    if progress is not None:
        progress(0, total)
    if not bounds:
        return []
    columns = ([rows[a:b] for a, b in bounds],) if rows is not None else tuple(zip(*bounds, strict=True))
    outputs = map(fn, *columns) if pool is None or len(bounds) <= 1 else pool.map(fn, *columns)
    results = []
    for (a, b), out in zip(bounds, outputs, strict=True):  # in chunk order, as each completes
        results.append(out)
        done += b - a
        if progress is not None:
            progress(done, total)
    return results


@contextmanager
def chunk_runner(workers: int | None, executor: Executor | None) -> Iterator[Executor | None]:
    """The executor the chunks run on (``None``: inline), from a public function's arguments.

    The caller's ``executor`` is used as it is; otherwise a thread pool of ``workers`` threads (by
    default one per core) is made for the call and shut down after it; ``workers=1`` means inline.

    Raises:
        InvalidParametersError: both given, ``workers`` not an integer ≥ 1, or ``executor`` not a
            :class:`concurrent.futures.Executor`.
    """
    if executor is not None:
        if workers is not None:
            raise InvalidParametersError(f"pass workers or executor, not both (got workers={workers!r} and an "
                                         "executor)", "workers", workers)
        if not isinstance(executor, Executor):
            raise InvalidParametersError(f"executor must be a concurrent.futures.Executor, got {executor!r}",
                                         "executor", executor)
        yield executor
        return
    check_workers(workers)
    threads = cores() if workers is None else int(workers)
    if threads == 1:
        yield None
        return
    with ThreadPoolExecutor(threads) as pool:
        yield pool


def check_progress(progress: object) -> Progress | None:
    """``progress`` itself if it is None or a callable ``progress(done, total)``.

    Raises:
        InvalidParametersError: anything else.
    """
    if progress is not None and not callable(progress):
        raise InvalidParametersError(f"progress must be a callable progress(done, total) or None, got {progress!r}",
                                     "progress", progress)
    return progress


def cores() -> int:
    """The CPU cores this process may run on (its affinity where the platform says), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def check_workers(workers: object) -> None:
    """Raise :class:`InvalidParametersError` unless ``workers`` is None or an integer ≥ 1."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                or workers < 1):
        raise InvalidParametersError(f"workers must be an integer ≥ 1, got {workers!r}", "workers", workers)
