"""The product stream: seeded, regular gaps exact, Poisson gaps of the stated mean, lateral offsets on the belt."""

from __future__ import annotations

import numpy as np

from delta_pin.line.description import Stream
from delta_pin.line.stream import product_stream


def test_same_seed_same_stream_other_seed_other() -> None:
    a, b = (product_stream(Stream(count=50, seed=3), 0.2) for _ in range(2))
    assert np.array_equal(a.arrival, b.arrival) and np.array_equal(a.lateral, b.lateral)
    assert not np.array_equal(a.arrival, product_stream(Stream(count=50, seed=4), 0.2).arrival)


def test_regular_gaps_exact_and_given_offsets_in_turn() -> None:
    s = product_stream(Stream(rate_per_min=120.0, arrivals="regular", lateral="given",
                              lateral_positions=(-0.05, 0.0, 0.05), count=7), 0.2)
    assert np.allclose(np.diff(s.arrival), 0.5, rtol=0, atol=1e-15) and s.arrival[0] == 0.0
    assert list(s.lateral) == [-0.05, 0.0, 0.05, -0.05, 0.0, 0.05, -0.05]
    assert s.position(1, 1.5, 0.5) == 0.5  # 1 s on a 0.5 m/s belt


def test_poisson_mean_gap_and_uniform_offsets() -> None:
    n = 20000
    s = product_stream(Stream(rate_per_min=300.0, count=n, seed=7), 0.2)
    gaps = np.diff(np.concatenate([[0.0], s.arrival]))
    # exponential gaps: standard deviation = mean, so the sample mean is within 4 σ/√n of 0.2 s
    assert abs(gaps.mean() - 0.2) < 4 * 0.2 / np.sqrt(n)
    assert np.all(gaps >= 0) and np.all(np.abs(s.lateral) <= 0.1)
    assert abs(s.lateral.mean()) < 4 * (0.2 / np.sqrt(12)) / np.sqrt(n)  # uniform on ±0.1 m: σ = 0.2/√12
