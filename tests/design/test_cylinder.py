"""The required cylinder: usable points, dexterity, the sampling's covering radii, a hidden 1 cm bump.

Tolerances:

=====================================  =========  ==================================================
check                                  bound      why
=====================================  =========  ==================================================
closed-form dexterity vs an SVD         1e-9       the cubic's trigonometric solution loses a few
                                                   digits near repeated eigenvalues; 1e-9 ≪ any floor
surface covering radius                 3.6 mm     √2 · 2.5 mm = 3.54 mm by construction (+ rounding)
inside covering radius                  1.8 cm     √3 · 1 cm = 1.73 cm by construction
=====================================  =========  ==================================================
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from helpers import THESIS, geometries
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from delta_pin import inverse_kinematics, jacobians
from delta_pin.design.cylinder import (
    DEXTERITY,
    OK,
    certificate_count,
    certificate_samples,
    dexterity,
    disc_samples,
    place_cylinder,
    ring,
    sector_of,
    usable,
)
from delta_pin.workspace_limits import in_effective_workspace

D, H = 0.80, 0.30


def thesis_predicate(floor: float = 0.2):
    return functools.partial(usable, THESIS, floor)


@settings(max_examples=25, deadline=None)
@given(geometries(), st.integers(0, 2**31 - 1))
def test_dexterity_equals_the_svd_of_jx_inverse_jtheta(params, seed):
    """Closed form (no inverse) against numpy's SVD of the explicitly formed J = J_x⁻¹·diag(J_θ)."""
    rng = np.random.default_rng(seed)
    r = params.L1 + params.L2
    pts = np.column_stack([rng.uniform(-0.4, 0.4, 400) * r, rng.uniform(-0.4, 0.4, 400) * r,
                           rng.uniform(-0.9, -0.2, 400) * r])
    codes, dex = usable(params, 0.0, pts)
    reached = codes != 1
    if not np.any(reached):
        return
    q = pts[reached]
    theta = inverse_kinematics(params, q)
    j_x, j_theta = jacobians(params, q, theta)
    sv = np.linalg.svd(np.linalg.solve(j_x, j_theta[:, :, None] * np.eye(3)), compute_uv=False)
    assert np.allclose(dex[reached], sv[:, 2] / sv[:, 0], rtol=0, atol=1e-9)
    assert np.allclose(dexterity(params, q, theta), dex[reached], rtol=0, atol=1e-9)


def test_usable_agrees_with_the_effective_workspace_without_box_and_thresholds():
    """An independent implementation of reach + passive angles: the same verdict as limits' test."""
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(-0.7, 0.7, 20000), rng.uniform(-0.7, 0.7, 20000),
                           rng.uniform(-1.5, -0.1, 20000)])
    lifted = THESIS.replace(x_min=-5, x_max=5, y_min=-5, y_max=5, z_min=-5, z_max=1, det_jx_min=0, det_jtheta_min=0)
    codes, _ = usable(THESIS, 0.2, pts)
    assert np.array_equal((codes == OK) | (codes == DEXTERITY), in_effective_workspace(lifted, pts))
    assert 0.2 < np.mean(codes == OK) < 0.9  # both kinds present: the comparison means something


@pytest.mark.parametrize("sector", [2 * np.pi, 2 * np.pi / 3])
def test_covering_radii_of_the_certificate(sector):
    """Every point of the surface within 3.6 mm of a sample, every inside point within 1.8 cm (k-d tree)."""
    z0, z1 = -0.93, -0.63
    samples = certificate_samples(D, z0, z1, sector)
    tree = cKDTree(samples)
    rng = np.random.default_rng(0)
    n = 40000
    phi = rng.uniform(0, sector, n)
    lateral = np.column_stack([0.4 * np.cos(phi), 0.4 * np.sin(phi), rng.uniform(z0, z1, n)])
    r = 0.4 * np.sqrt(rng.uniform(0, 1, n))
    phi = rng.uniform(0, sector, n)
    caps = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.where(rng.uniform(size=n) < 0.5, z0, z1)])
    assert tree.query(np.concatenate([lateral, caps]))[0].max() <= 3.6e-3
    inside = np.column_stack([r * np.cos(phi), r * np.sin(phi), rng.uniform(z0, z1, n)])
    assert tree.query(inside)[0].max() <= 1.8e-2


def test_rings_and_discs_keep_their_spacing():
    pts = ring(0.4, 0.005, 2 * np.pi)
    gaps = np.linalg.norm(np.diff(np.vstack([pts, pts[:1]]), axis=0), axis=1)
    assert gaps.max() <= 0.005 and np.allclose(np.hypot(*pts.T), 0.4)
    disc = disc_samples(0.4, 0.005, 2 * np.pi)
    assert np.hypot(*disc.T).max() == pytest.approx(0.4) and len(disc) < 2 * math.pi * 0.4**2 / 0.005**2


@settings(max_examples=40, deadline=None)
@given(st.floats(0.01, 1.5), st.floats(0.0, 0.6), st.sampled_from([2 * np.pi / 3, np.pi, 2 * np.pi]))
def test_the_certificate_is_counted_exactly_without_making_it(diameter, height, sector):
    """The resource estimate of ``delta-pin design`` counts the certificate's samples without allocating them."""
    assert certificate_count(diameter, height, sector) == len(certificate_samples(diameter, -0.9, -0.9 + height,
                                                                                  sector))


def _synthetic(bump: np.ndarray | None, z0: float, z1: float):
    """A workspace that is exactly a cylinder Ø (D + 2 mm) over z0 … z1, less a 1 cm ball at ``bump``."""

    def predicate(pts: np.ndarray):
        ok = (np.hypot(pts[:, 0], pts[:, 1]) <= 0.5 * D + 1e-3) & (pts[:, 2] >= z0) & (pts[:, 2] <= z1)
        if bump is not None:
            ok &= np.linalg.norm(pts - bump, axis=1) > 0.005
        return np.where(ok, OK, 1).astype(np.uint8), np.ones(len(pts))

    return predicate


@settings(max_examples=30, deadline=None)
@given(st.floats(0, 2 * np.pi), st.floats(0, 1), st.sampled_from(["lateral", "top", "bottom"]))
def test_a_1cm_bump_on_the_surface_cannot_hide(phi, t, where):
    """The only room for the cylinder is a column 2 mm taller than it; a 1 cm infeasible ball centred
    anywhere on the cylinder's surface there makes it infeasible, without it the cylinder fits."""
    z0 = -0.8
    z1 = z0 + H + 0.002
    free = place_cylinder(_synthetic(None, z0, z1), D, H, -1.2)
    assert free.feasible
    zb, zt = free.z_bottom, free.z_top
    assert z0 <= zb and zt <= z1
    if where == "lateral":
        centre = np.array([0.4 * math.cos(phi), 0.4 * math.sin(phi), zb + t * H])
    else:
        r = 0.4 * math.sqrt(t)
        centre = np.array([r * math.cos(phi), r * math.sin(phi), zt if where == "top" else zb])
    bumped = place_cylinder(_synthetic(centre, z0, z1), D, H, -1.2)
    assert not bumped.feasible and bumped.shortfall_m > 0.0


def test_a_4cm_hole_inside_cannot_hide():
    z0, z1 = -0.8, -0.8 + H + 0.002
    rng = np.random.default_rng(5)
    for _ in range(10):
        r, phi = 0.36 * math.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        centre = np.array([r * math.cos(phi), r * math.sin(phi), rng.uniform(z0 + 0.02, z1 - 0.02)])

        def predicate(pts, c=centre):
            codes, dex = _synthetic(None, z0, z1)(pts)
            codes[np.linalg.norm(pts - c, axis=1) <= 0.02] = 1
            return codes, dex

        assert not place_cylinder(predicate, D, H, -1.2).feasible


def test_thesis_robot_holds_the_default_cylinder():
    placement = place_cylinder(thesis_predicate(), D, H, -(THESIS.L1 + THESIS.L2), sector_of(THESIS))
    assert placement.feasible and placement.z_top - placement.z_bottom == pytest.approx(H)
    assert placement.min_dexterity >= 0.2
    # independent re-check: random points of the placed cylinder are usable
    rng = np.random.default_rng(1)
    r, phi = 0.4 * np.sqrt(rng.uniform(size=5000)), rng.uniform(0, 2 * np.pi, 5000)
    pts = np.column_stack([r * np.cos(phi), r * np.sin(phi), rng.uniform(placement.z_bottom, placement.z_top, 5000)])
    codes, dex = usable(THESIS, 0.2, pts)
    assert np.all(codes == OK) and dex.min() >= placement.min_dexterity - 1e-3


def test_the_sector_shortcut_gives_the_full_circle_verdict():
    """With motors 120° apart a third of each ring suffices: the same placement as sampling all of it."""
    full = place_cylinder(thesis_predicate(), D, H, -1.5, 2 * np.pi)
    third = place_cylinder(thesis_predicate(), D, H, -1.5, sector_of(THESIS))
    assert sector_of(THESIS) == pytest.approx(2 * np.pi / 3)
    assert (full.feasible, full.z_bottom, full.z_top) == (third.feasible, third.z_bottom, third.z_top)
    assert full.min_dexterity == pytest.approx(third.min_dexterity, abs=5e-3)  # different samples, same field
    assert sector_of(THESIS.replace(motor_azimuths_deg=(0.0, 100.0, 230.0))) == pytest.approx(2 * np.pi)


def test_too_wide_a_cylinder_is_refused_with_the_constraint_and_the_shortfall():
    wide = place_cylinder(thesis_predicate(), 2.4, H, -1.5, sector_of(THESIS))
    assert not wide.feasible and wide.constraint in ("reach", "theta2", "theta3", "dexterity")
    assert wide.shortfall_m > 0.0 and "limited by the" in wide.reason and wide.point is not None
    tall = place_cylinder(thesis_predicate(), D, 1.4, -1.5, sector_of(THESIS))
    assert not tall.feasible and 0.0 < tall.shortfall_m < 1.4 and "usable over" in tall.reason
    # a stricter dexterity floor can only shrink the workspace
    strict = place_cylinder(thesis_predicate(0.8), D, H, -1.5, sector_of(THESIS))
    assert not strict.feasible and strict.constraint == "dexterity"
