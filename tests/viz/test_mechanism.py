"""The drawn mechanism's geometry: the platform path's tube."""

from __future__ import annotations

import numpy as np

from delta_pin.viz.mechanism import tube_mesh


def test_tube_vertices_ring_the_path_at_its_radius():
    rng = np.random.default_rng(3)
    points = np.cumsum(rng.normal(size=(40, 3)) * 0.05, axis=0)
    points = np.vstack([points[:5], points[4:5], points[5:]])  # a repeated point is merged, not a NaN ring
    vertices, faces = tube_mesh(points, 0.01, sides=8)
    distinct = np.vstack([points[:5], points[6:]])
    rings = vertices.reshape(len(distinct), 8, 3)
    np.testing.assert_allclose(np.linalg.norm(rings - distinct[:, None], axis=2), 0.01, rtol=1e-12)
    tangent = np.diff(distinct, axis=0)
    # each ring lies across the path: ⟂ the bisector of its two segments (the ends: their one segment)
    assert np.all(np.isfinite(vertices)) and faces.max() == len(vertices) - 1
    centred = rings[0] - distinct[0]
    np.testing.assert_allclose(centred @ (tangent[0] / np.linalg.norm(tangent[0])), 0.0, atol=1e-14)
    assert tube_mesh(np.zeros((3, 3)), 0.01)[0].shape == (0, 3)  # a resting platform: no tube
