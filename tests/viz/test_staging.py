"""The stage: a floor grid under the workspace, and a camera as close as it can be with everything in view."""

from __future__ import annotations

import numpy as np
import pytest
from viewer_helpers import WINDOW, project

from delta_pin.viz.frame_sampling import configurations
from delta_pin.viz.staging import VIEW_FILL, floor_grid, robot_extent, view_point


def test_floor_grid_is_square_and_covers_the_half_width():
    ends = floor_grid(0.95, 0.1, -0.9)
    assert ends.shape == (2 * 2 * 21, 3) and np.all(ends[:, 2] == -0.9)
    assert np.isclose(np.abs(ends[:, :2]).max(), 1.0)  # 0.95 rounded up to whole cells


def test_the_camera_frames_everything_shown(model):
    """Every point of the robot's extent projects inside the view, and the extreme one reaches the fill
    fraction: the camera is as close as it can be (perspective projection with meshcat's 75° field of view)."""
    q = configurations(model, [[0.3, -0.2, -0.7], [-0.3, 0.3, -0.35]])
    extent = robot_extent(model, q)
    view = view_point(model.params, extent)
    px = project(model.params, extent, view)
    half = np.array(WINDOW) / 2.0
    reach = np.abs(px - half) / half
    assert reach.max() == pytest.approx(VIEW_FILL, abs=1e-9)
    assert np.all(reach <= VIEW_FILL + 1e-9)
