"""The camera and the encoder: frames, latency, noise, counts; the failure probability's closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from delta_pin.line.camera import detect, failure_probability
from delta_pin.line.description import Camera, Stream
from delta_pin.line.stream import product_stream


def test_frames_latency_and_exact_positions() -> None:
    products = product_stream(Stream(count=200, seed=2), 0.2)
    cam = Camera(position=0.2, frame_rate=25.0, latency=0.04)
    seen = detect(cam, products, 0.5, np.random.default_rng(0))
    cross = products.arrival + 0.2 / 0.5
    assert np.all(seen.frame_time >= cross - 1e-12) and np.all(seen.frame_time < cross + 1 / 25 + 1e-12)
    assert np.allclose(np.round(seen.frame_time * 25.0), seen.frame_time * 25.0, atol=1e-9)  # on the frame clock
    assert np.allclose(seen.known_time, seen.frame_time + 0.04, atol=1e-15)
    # σ = 0: the measured position is where the product is at its frame, in the field of view
    assert np.allclose(seen.position, 0.5 * (seen.frame_time - products.arrival), atol=1e-12)
    assert np.all((seen.position >= 0.2 - 1e-12) & (seen.position <= 0.2 + 0.3))
    assert np.array_equal(seen.lateral, products.lateral)


def test_encoder_counts_round_the_travel() -> None:
    products = product_stream(Stream(count=3, seed=2), 0.2)
    seen = detect(Camera(), products, 0.5, np.random.default_rng(0))
    for t in np.linspace(seen.frame_time[0], seen.frame_time[0] + 2.0, 57):
        exact = seen.tracked(0, float(t), 0.5, 0.0)
        counted = seen.tracked(0, float(t), 0.5, 0.004)
        assert abs(counted - exact) <= 0.002 + 1e-12  # a rounded count: within half a count
        assert exact == pytest.approx(0.5 * (t - products.arrival[0]), abs=1e-12)


def test_noise_has_the_stated_sigma() -> None:
    n = 20000
    products = product_stream(Stream(count=n, seed=5), 0.2)
    seen = detect(Camera(noise=0.002), products, 0.5, np.random.default_rng(1))
    err = seen.lateral - products.lateral
    # the sample standard deviation of n normal draws is within 4·σ/√(2n) of σ
    assert abs(err.std() - 0.002) < 4 * 0.002 / math.sqrt(2 * n)


def test_failure_probability_closed_form() -> None:
    assert failure_probability(0.005, 0.0) == 0.0
    assert failure_probability(0.005, 0.005) == pytest.approx(math.exp(-0.5), rel=1e-15)
    rng = np.random.default_rng(3)
    e = rng.standard_normal((200000, 2)) * 0.003
    p = failure_probability(0.005, 0.003)
    frac = float(np.mean(np.hypot(e[:, 0], e[:, 1]) > 0.005))
    assert abs(frac - p) < 4 * math.sqrt(p * (1 - p) / len(e))  # a binomial fraction: 4 σ
