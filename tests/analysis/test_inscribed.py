"""The largest usable cylinder and square box: inside the workspace, filling the thesis box, maximal.

Every check uses the plain reference's membership (``reference_membership``, tests/analysis/conftest.py), which
shares no code with the library, on lattices offset from any the library samples.

Tolerances:

| check | tolerance | reason |
|---|---|---|
| cylinder / box optimum | cell/100 + cell/20 per side, 5° rays | the search's bisection tolerance and safety margins |
| maximal | 3 cells | a wider or longer solid by 3 cells must leave the workspace somewhere |
"""

import math

import numpy as np
import pytest


def cylinder_samples(radius, z0, z1, spacing):
    """A lattice filling the closed cylinder plus its surface, independent of the library's."""
    g = np.arange(-radius, radius + 1e-12, spacing) + 0.37 * spacing  # offset from any library lattice
    x, y, z = np.meshgrid(g, g, np.arange(z0, z1, spacing) + 0.41 * spacing)
    pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) <= radius]
    phi = np.linspace(0, 2 * np.pi, math.ceil(2 * np.pi * radius / (0.5 * spacing)), endpoint=False) + 0.013
    levels = np.linspace(z0, z1, math.ceil((z1 - z0) / (0.5 * spacing)) + 1)
    ring = np.column_stack([np.tile(radius * np.cos(phi), len(levels)), np.tile(radius * np.sin(phi), len(levels)),
                            np.repeat(levels, len(phi))])
    cx, cy = (a.ravel() for a in np.meshgrid(g, g))
    caps = np.vstack([np.column_stack([cx, cy, np.full(cx.size, zc)]) for zc in (z0, z1)])
    caps = caps[np.hypot(caps[:, 0], caps[:, 1]) <= radius]
    return np.vstack([pts, ring, caps])


def box_samples(half, z0, z1, spacing):
    g = np.linspace(-half, half, math.ceil(2 * half / spacing) + 1)
    x, y, z = np.meshgrid(g, g, np.linspace(z0, z1, math.ceil((z1 - z0) / spacing) + 1))
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


@pytest.mark.parametrize("which", ["thesis", "open"])
@pytest.mark.slow
def test_cylinder_and_box_lie_inside(which, thesis_result, open_result, reference_membership):
    result = thesis_result if which == "thesis" else open_result
    c, b = result.cylinder, result.box
    assert c.diameter_m > 0 and c.height_m > 0 and b.width_m > 0 and b.height_m > 0
    assert c.height_m == pytest.approx(c.z_max_m - c.z_min_m) and b.height_m == pytest.approx(b.z_max_m - b.z_min_m)
    assert np.all(reference_membership(result.params, cylinder_samples(c.radius_m, c.z_min_m, c.z_max_m, 0.013)))
    assert np.all(reference_membership(result.params, box_samples(b.width_m / 2, b.z_min_m, b.z_max_m, 0.011)))


def test_thesis_solids_fill_the_box(thesis_result):
    """The thesis workspace is the box (0.8 m × 0.8 m × 0.45 m), so both solids nearly reach it.

    They fall short of the open box by at most the documented margins: per side the bisection
    tolerance cell/100 and the safety margin cell/20, and across the section the 5° ray spacing.
    """
    cell = thesis_result.cell_m
    per_side = cell / 100 + cell / 20
    for width, solid in ((thesis_result.cylinder.diameter_m, thesis_result.cylinder),
                         (thesis_result.box.width_m, thesis_result.box)):
        assert 0.8 * math.cos(math.pi / 72) - 2 * per_side <= width < 0.8
        assert -0.75 < solid.z_min_m <= -0.75 + per_side and -0.30 - per_side <= solid.z_max_m < -0.30


@pytest.mark.slow
def test_open_box_solids_are_maximal(open_result, open_box, reference_membership):
    """Largest by volume ⇒ neither a wider section nor a longer z range still fits (by 3 cells)."""
    c, b = open_result.cylinder, open_result.box
    grow = 3 * open_result.cell_m
    assert not np.all(reference_membership(open_box, cylinder_samples(c.radius_m + grow, c.z_min_m, c.z_max_m, 0.013)))
    assert not np.all(reference_membership(open_box, cylinder_samples(c.radius_m, c.z_min_m - grow, c.z_max_m, 0.013)))
    assert not np.all(reference_membership(open_box, cylinder_samples(c.radius_m, c.z_min_m, c.z_max_m + grow, 0.013)))
    half = b.width_m / 2
    assert not np.all(reference_membership(open_box, box_samples(half + grow, b.z_min_m, b.z_max_m, 0.011)))
    assert not np.all(reference_membership(open_box, box_samples(half, b.z_min_m - grow, b.z_max_m, 0.011)))
    assert not np.all(reference_membership(open_box, box_samples(half, b.z_min_m, b.z_max_m + grow, 0.011)))
    # θ3 ∈ (45°, 135°) bounds |p·w_i| by L2·cos 45°: a hexagonal prism of that inradius caps the cylinder.
    assert c.radius_m <= open_box.L2 * math.cos(open_box.theta3_min) + 1e-9
