"""The frames an animation draws: uniform frame times through the motion's end, the motion's own time
law at them, and configurations whose loops close."""

from __future__ import annotations

import math

import numpy as np
import pytest
from viewer_helpers import closure_gaps

from delta_pin import InvalidParametersError, UnreachableError
from delta_pin.viz.frame_sampling import animation_samples, configurations, frame_times


def test_frame_times_cover_the_motion_at_the_frame_rate():
    t = frame_times(0.41742346141747666, 30.0)
    assert t[0] == 0.0 and t[-1] == 0.41742346141747666
    assert np.all(np.diff(t) <= 1.0 / 30.0 + 1e-15) and np.allclose(np.diff(t), np.diff(t)[0])
    assert len(t) == math.ceil(0.41742346141747666 * 30.0) + 1
    assert len(frame_times(1.0, 30.0)) == 31  # an exact multiple gets no extra frame
    for bad in (0.0, -5.0, float("nan"), float("inf")):
        with pytest.raises(InvalidParametersError, match="frame rate must be > 0"):
            frame_times(1.0, bad)


def test_animation_samples_follow_the_trajectory_time_law(model, t3):
    samples = animation_samples(model, t3, 60.0)
    assert np.allclose(samples.p[0], t3.start, atol=1e-15) and np.allclose(samples.p[-1], t3.end, atol=1e-12)
    # same time law as the 1 ms trajectory: compare at the common end points and one interior time
    k = np.argmin(np.abs(t3.t - samples.t[7]))
    assert abs(t3.t[k] - samples.t[7]) < 5e-4
    assert np.linalg.norm(samples.p[7] - t3.p[k]) < 5e-4 * np.max(np.linalg.norm(t3.v, axis=1))


def test_configurations_close_the_loops(model):
    points = np.array([[0.0, 0.0, -0.6], [0.3, -0.15, -0.45], [-0.35, 0.2, -0.72]])
    q = configurations(model, points)
    assert q.shape == (3, model.nq)
    assert closure_gaps(model, q).max() <= 1e-9
    with pytest.raises(UnreachableError, match="out of reach"):
        configurations(model, [0.0, 0.0, -0.1])
