"""Chunks, executors and progress: one result whatever runs the chunks, progress counted, arguments checked."""

import itertools
import math
import multiprocessing
import re
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest
from helpers import THESIS

from delta_pin import InvalidParametersError
from delta_pin.analysis.chunked import chunk_bounds, map_chunks
from delta_pin.analysis.volume import estimate_volume
from delta_pin.analysis.workspace import analyze_workspace, evaluate_grid
from delta_pin.workspace_limits import CHUNK


# ---------------------------------------------------------------------------- executors and progress
def _same_result(a, b):
    """Two analyses equal in every number: the point cloud, its flags, the volume and both solids."""
    assert np.array_equal(a.points_m, b.points_m) and np.array_equal(a.theta_rad, b.theta_rad)
    assert np.array_equal(a.violations, b.violations)
    assert a.summary() == b.summary()


@pytest.mark.slow
def test_workers_and_executors_give_the_same_workspace(thesis_result):
    """Inline, two threads, a caller's thread pool and the default pool: one result, bit for bit.

    The 5° grid is two chunks of the grid, two of the volume cells and several of the solids' rays,
    so every stage really is split across the pool."""
    assert thesis_result.grid_points > CHUNK and not math.isnan(thesis_result.cylinder.z_min_m)
    with ThreadPoolExecutor(3) as pool:
        for result in (analyze_workspace(THESIS, workers=1), analyze_workspace(THESIS, workers=2),
                       analyze_workspace(THESIS, executor=pool)):
            _same_result(result, thesis_result)
        assert pool.submit(int, "7").result() == 7  # the caller's pool is used, not shut down


@pytest.mark.slow
def test_a_process_pool_evaluates_the_grid_like_threads():
    """The chunk functions pickle: a process pool (fresh interpreters) gives the threads' numbers."""
    params = THESIS.replace(theta1_step_deg=4)  # 46³ ≈ 97 000 combinations: three chunks
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        points, theta, flags = evaluate_grid(params, executor=pool)
        volume = estimate_volume(params, 0.04, executor=pool)
    ref_points, ref_theta, ref_flags = evaluate_grid(params, workers=1)
    assert np.array_equal(points, ref_points) and np.array_equal(theta, ref_theta)
    assert np.array_equal(flags, ref_flags)
    assert volume == estimate_volume(params, 0.04, workers=1) > 0.0


def test_progress_counts_grid_points_up_to_the_total(capsys):
    params = THESIS.replace(theta1_step_deg=4)  # 46³ = 97 336 combinations: three chunks
    for run_on in ({"workers": 1}, {"workers": 2}):
        calls: list[tuple[int, int]] = []
        evaluate_grid(params, progress=lambda done, total, seen=calls: seen.append((done, total)), **run_on)
        done = [d for d, _ in calls]
        assert {t for _, t in calls} == {46**3}
        assert done[0] == 0 and done[-1] == 46**3 and len(done) == 1 + math.ceil(46**3 / CHUNK)
        assert all(b > a for a, b in itertools.pairwise(done))  # strictly increasing: one call per chunk
    assert capsys.readouterr().err == ""  # the library draws nothing itself


@pytest.mark.parametrize("kwargs, fragment", [
    ({"workers": 0}, "workers must be an integer ≥ 1, got 0"),
    ({"workers": 2.0}, "workers must be an integer ≥ 1, got 2.0"),
    ({"workers": True}, "workers must be an integer ≥ 1, got True"),
    ({"executor": 4}, "executor must be a concurrent.futures.Executor, got 4"),
    ({"progress": True}, "progress must be a callable progress(done, total) or None, got True"),
])
def test_bad_executor_arguments(kwargs, fragment):
    with pytest.raises(InvalidParametersError, match=re.escape(fragment)):
        evaluate_grid(THESIS.replace(theta1_step_deg=30), **kwargs)


def test_workers_and_executor_exclude_each_other():
    with ThreadPoolExecutor(1) as pool, pytest.raises(InvalidParametersError, match="workers or executor, not both"):
        estimate_volume(THESIS, 0.1, workers=2, executor=pool)



def test_map_chunks_keeps_chunk_order_and_counts_items():
    """On a pool that finishes the later chunks first, the results still come back in chunk order; ``rows``
    hands each chunk its slice; progress counts items once before the first chunk and once after each."""
    import time

    def slow_first(start, stop):
        time.sleep(0.02 if start == 0 else 0.0)
        return (start, stop)

    bounds = chunk_bounds(2 * CHUNK + 5)
    assert bounds == [(0, CHUNK), (CHUNK, 2 * CHUNK), (2 * CHUNK, 2 * CHUNK + 5)]
    calls: list[tuple[int, int]] = []
    with ThreadPoolExecutor(3) as pool:
        assert map_chunks(slow_first, bounds, pool, lambda d, t: calls.append((d, t))) == bounds
        rows = np.arange(2 * CHUNK + 5)
        assert map_chunks(len, bounds, pool, rows=rows) == [CHUNK, CHUNK, 5]
    assert calls == [(0, 2 * CHUNK + 5), (CHUNK, 2 * CHUNK + 5), (2 * CHUNK, 2 * CHUNK + 5),
                     (2 * CHUNK + 5, 2 * CHUNK + 5)]
    empty: list[tuple[int, int]] = []
    assert map_chunks(slow_first, chunk_bounds(0), None, lambda d, t: empty.append((d, t))) == []
    assert empty == [(0, 0)]
