"""Workspace analysis: counts against an independent recount, per-point re-checks, usable volumes.

The reference implementations below share no code with :mod:`delta_pin.analysis.workspace` or
:mod:`delta_pin.kinematics`: forward kinematics by the radical plane of the three spheres (a plain
loop, one combination at a time), inverse kinematics by intersecting the elbow circle with the
forearm sphere's trace on the arm plane, and the constraints from their definitions
(θ3 = arccos(f·w), θ2 the signed angle from the arm to the forearm's projection, det by LAPACK).

Tolerances:

| check | tolerance | reason |
|---|---|---|
| counts, flags | exact | every grid value is ≥ 1.4e-6 from its threshold (checked), far above rounding |
| positions, FK vs reference | 1e-12 m | two closed forms in double precision on well-separated spheres |
| joint vs Cartesian volume | 1 % | change of variables ∫|det J_θ / det J_x| dθ, 5° grid; box-boundary error ≈ 0.05 % |
| similarity scaling | 1e-9 relative | the same decisions on a scaled robot, up to rounding in the scaled lengths |
| dexterity vs SVD reference | decisions exact | closed form and SVD agree to ~1e-11, no grid value that near 0.2 |
| cylinder / box optimum | cell/100 + cell/20 per side, 5° rays | the search's bisection tolerance and safety margins |
"""

import io
import itertools
import json
import math
import multiprocessing
import re
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest
from helpers import REPO_ROOT, THESIS

from delta_pin import InvalidParametersError
from delta_pin.analysis.workspace import (
    analyze_workspace,
    estimate_volume,
    evaluate_grid,
    largest_cylinder,
    motor_angle_grid,
)
from delta_pin.cli import main
from delta_pin.workspace_limits import CHUNK, CONSTRAINT_BITS, CONSTRAINTS, in_effective_workspace

# The thesis box opened wide, so that the angle and singularity limits shape the workspace.
OPEN_BOX = THESIS.replace(x_min=-1.0, x_max=1.0, y_min=-1.0, y_max=1.0, z_min=-1.5, z_max=0.0)
# The thesis's singularity thresholds, to give with another geometry (in the same replace, so they are given).
THESIS_MARGINS = {"det_jx_min": 0.6, "det_jtheta_min": 4e-3, "dexterity_min": 0.0}
# The IRB 360-1/1600-sized geometry (Williams's published dimensions), limits derived from it.
IRB360 = THESIS.replace(L1=0.524, L2=1.244, RA=0.1637, RB=0.0439)


# ---------------------------------------------------------------------------- plain reference
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _det3(r0, r1, r2):
    return _dot(r0, _cross(r1, r2))


def _legs(params):
    """(u_i, w_i) per leg: outward and shaft directions."""
    return [((math.cos(a), math.sin(a), 0.0), (-math.sin(a), math.cos(a), 0.0)) for a in params.motor_azimuths]


def _elbow(params, u, theta):
    r = params.RA + params.L1 * math.cos(theta)
    return (r * u[0], r * u[1], -params.L1 * math.sin(theta))


def reference_fk(params, angles):
    """Lower intersection of the spheres |p − C_i| = L2, C_i = E_i − RB·u_i, or None.

    Subtracting sphere 1 from spheres 2 and 3 leaves two planes; with the plane of the centres
    they fix the foot p0 (Cramer's rule); p = p0 ± s·n along the normal n.
    """
    centres = []
    for (u, _), t in zip(_legs(params), angles, strict=True):
        e = _elbow(params, u, t)
        centres.append((e[0] - params.RB * u[0], e[1] - params.RB * u[1], e[2]))
    c1, c2, c3 = centres
    a1, a2 = _sub(c2, c1), _sub(c3, c1)
    n = _cross(a1, a2)
    rows = [tuple(2 * x for x in a1), tuple(2 * x for x in a2), n]
    rhs = [_dot(c2, c2) - _dot(c1, c1), _dot(c3, c3) - _dot(c1, c1), _dot(n, c1)]
    d = _det3(*rows)
    if abs(d) < 1e-15:
        return None
    cols = list(zip(*rows, strict=True))
    p0 = []
    for k in range(3):
        replaced = [list(c) for c in cols]
        replaced[k] = rhs
        p0.append(_det3(*zip(*replaced, strict=True)) / d)
    gap = _sub(p0, c1)
    s2 = (params.L2**2 - _dot(gap, gap)) / _dot(n, n)
    if s2 < 0.0:
        return None
    s = math.sqrt(s2) * (-1.0 if n[2] > 0.0 else 1.0)  # the lower of p0 ± s·n
    return (p0[0] + s * n[0], p0[1] + s * n[1], p0[2] + s * n[2])


def reference_violations(params, angles, p):
    """The names of the constraints the configuration (angles, p) violates."""
    passive, forearms = [], []
    for (u, w), t in zip(_legs(params), angles, strict=True):
        e = _elbow(params, u, t)
        s = (p[0] + params.RB * u[0] - e[0], p[1] + params.RB * u[1] - e[1], p[2] - e[2])
        length = math.sqrt(_dot(s, s))
        f = tuple(x / length for x in s)
        theta3 = math.acos(max(-1.0, min(1.0, _dot(f, w))))
        g = (math.cos(t), math.sin(t))  # arm direction in the arm plane's (u, −z) axes
        q = (_dot(f, u), -f[2])  # forearm projected on that plane
        theta2 = math.atan2(g[0] * q[1] - g[1] * q[0], g[0] * q[0] + g[1] * q[1])
        passive.append((theta2, theta3))
        forearms.append(f)
    bad = set()
    j = np.linalg.solve(np.array(forearms), np.diag([params.L1 * math.sin(a) * math.sin(b) for a, b in passive]))
    sv = np.linalg.svd(j, compute_uv=False)
    if not sv[2] / sv[0] > params.dexterity_min:
        bad.add("dexterity")
    if not all(params.theta2_min < a < params.theta2_max for a, _ in passive):
        bad.add("theta2")
    if not all(params.theta3_min < b < params.theta3_max for _, b in passive):
        bad.add("theta3")
    if not abs(_det3(*forearms)) > params.det_jx_min:
        bad.add("det_jx")
    if not abs(math.prod(params.L1 * math.sin(a) * math.sin(b) for a, b in passive)) > params.det_jtheta_min:
        bad.add("det_jtheta")
    if not (params.x_min < p[0] < params.x_max and params.y_min < p[1] < params.y_max
            and params.z_min < p[2] < params.z_max):
        bad.add("box")
    return bad


def reference_recount(params):
    """Plain loop over the grid: {(i, j, k): (p, violated names)} of the reachable combinations."""
    n = round((params.theta1_max - params.theta1_min) / params.theta1_step) + 1
    values = [params.theta1_min + k * params.theta1_step for k in range(n)]
    out = {}
    for i, a in enumerate(values):
        for j, b in enumerate(values):
            for k, c in enumerate(values):
                p = reference_fk(params, (a, b, c))
                if p is not None:
                    out[(i, j, k)] = (p, reference_violations(params, (a, b, c), p))
    return out


def reference_membership(params, points):
    """Vectorized IK test of Cartesian points (N, 3) → (N,) bool, by circle intersection."""
    p = np.asarray(points, dtype=float)
    ok = np.ones(len(p), dtype=bool)
    thetas, forearms = [], []
    for u, w in _legs(params):
        u, w = np.array(u), np.array(w)
        joint = p + params.RB * u
        radial, side, height = joint @ u - params.RA, joint @ w, joint[:, 2]
        rho2 = params.L2**2 - side**2  # the forearm sphere meets the arm plane in a circle of radius ρ
        dist = np.hypot(radial, height)
        a = (params.L1**2 - rho2 + dist**2) / (2 * dist)
        h2 = params.L1**2 - a**2
        ok &= (rho2 >= 0) & (h2 >= 0)
        h = np.sqrt(np.where(ok, h2, 0.0))
        er = (a * radial + h * np.abs(height)) / dist  # the elbow farther out (elbow-out)
        ez = (a * height - h * radial * np.sign(height + (height == 0))) / dist
        theta = np.arctan2(-ez, er)
        elbow = params.RA * u + er[:, None] * u + ez[:, None] * np.array([0, 0, 1.0])
        f = joint - elbow
        forearms.append(f / np.linalg.norm(f, axis=1, keepdims=True))
        thetas.append(theta)
        ok &= (theta >= params.theta1_min - 1e-12) & (theta <= params.theta1_max + 1e-12)
    theta = np.column_stack(thetas)
    fs = np.stack(forearms, axis=1)  # (N, leg, xyz)
    # p must be the lower intersection of the three spheres: below the plane of their centres.
    centres = p[:, None, :] - params.L2 * fs
    normal = np.cross(centres[:, 1] - centres[:, 0], centres[:, 2] - centres[:, 0])
    normal *= np.sign(normal[:, 2:3] + (normal[:, 2:3] == 0))
    ok &= np.einsum("ij,ij->i", p - centres[:, 0], normal) <= 0
    us = np.array([u for u, _ in _legs(params)])
    ws = np.array([w for _, w in _legs(params)])
    theta3 = np.arccos(np.clip(np.einsum("nij,ij->ni", fs, ws), -1, 1))
    qu, qd = np.einsum("nij,ij->ni", fs, us), -fs[:, :, 2]
    theta2 = np.arctan2(np.cos(theta) * qd - np.sin(theta) * qu, np.cos(theta) * qu + np.sin(theta) * qd)
    ok &= np.all((theta2 > params.theta2_min) & (theta2 < params.theta2_max), axis=1)
    ok &= np.all((theta3 > params.theta3_min) & (theta3 < params.theta3_max), axis=1)
    ok &= np.abs(np.linalg.det(fs)) > params.det_jx_min
    j_theta = params.L1 * np.sin(theta2) * np.sin(theta3)
    ok &= np.abs(np.prod(j_theta, axis=1)) > params.det_jtheta_min
    ok &= np.abs(np.linalg.det(fs)) * np.abs(np.prod(j_theta, axis=1)) > 0.0  # σ_min/σ_max > 0: J invertible
    if params.dexterity_min > 0.0:  # the SVD only where a floor is set (it is the slow part)
        with np.errstate(all="ignore"):
            sv = np.zeros((len(p), 3))
            sv[ok] = np.linalg.svd(np.linalg.solve(fs[ok], j_theta[ok][:, :, None] * np.eye(3)), compute_uv=False)
        ok &= sv[:, 2] > params.dexterity_min * sv[:, 0]
    ok &= ((p[:, 0] > params.x_min) & (p[:, 0] < params.x_max) & (p[:, 1] > params.y_min)
           & (p[:, 1] < params.y_max) & (p[:, 2] > params.z_min) & (p[:, 2] < params.z_max))
    return ok


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def thesis_result():
    return analyze_workspace(THESIS)


@pytest.fixture(scope="module")
def open_result():
    return analyze_workspace(OPEN_BOX)


@pytest.fixture(scope="module")
def irb_result():
    return analyze_workspace(IRB360, cell_m=0.04)


@pytest.fixture(scope="module")
def thesis_reference():
    return reference_recount(THESIS)


def _grid_keys(result):
    """(i, j, k) grid indices of each reachable point of a result."""
    idx = np.rint((result.theta_rad - result.params.theta1_min) / result.params.theta1_step).astype(int)
    return [tuple(row) for row in idx]


# ---------------------------------------------------------------------------- counts
def test_default_counts_are_stable(thesis_result):
    """The default 5° grid, to the last point (confirmed by the independent recount below)."""
    assert thesis_result.summary()["grid_points"] == 37**3
    assert (thesis_result.reachable, thesis_result.effective) == (50653, 9181)
    assert thesis_result.removed == {"theta2": 11465, "theta3": 3384, "det_jx": 6426, "det_jtheta": 15220,
                                     "box": 41472, "dexterity": 0}


def test_the_thesis_robot_s_other_counts_are_unchanged():
    """The 3° grid (42365 effective) and the thesis robot calibrated or turned: its own limits, its own counts."""
    _, _, flags = evaluate_grid(THESIS.replace(theta1_step_deg=3))
    assert (len(flags), np.count_nonzero(flags == 0)) == (61**3, 42365)
    _, _, flags = evaluate_grid(THESIS.replace(m1=3.0, payload=2.0))  # masses are not the workspace's
    assert np.count_nonzero(flags == 0) == 9181


@pytest.mark.slow
def test_counts_match_the_plain_loop(thesis_result, thesis_reference):
    ref = thesis_reference
    assert thesis_result.reachable == len(ref)
    for name in CONSTRAINTS:
        assert thesis_result.removed[name] == sum(name in bad for _, bad in ref.values()), name
    assert thesis_result.effective == sum(not bad for _, bad in ref.values())


def test_every_point_rechecked_from_its_own_angles(thesis_result, thesis_reference):
    """Effective points satisfy every constraint; a point counted under c violates c, and only those."""
    for key, p, flags in zip(_grid_keys(thesis_result), thesis_result.points_m, thesis_result.violations, strict=True):
        p_ref, bad = thesis_reference[key]
        assert max(abs(a - b) for a, b in zip(p, p_ref, strict=True)) <= 1e-12
        counted = {name for k, name in enumerate(CONSTRAINTS) if flags & (1 << k)}
        assert counted == bad, key


def test_thresholds_are_far_from_every_grid_value(thesis_result):
    """Why exact counts are meaningful: no grid value sits within rounding of a limit."""
    from delta_pin.kinematics import passive_angles
    from delta_pin.workspace_limits import dexterity, jacobian_determinants

    r, prm = thesis_result, THESIS
    t2, t3 = passive_angles(prm, r.points_m, r.theta_rad)
    djx, djt = jacobian_determinants(prm, r.points_m, r.theta_rad, t2, t3)
    gaps = [np.abs(t2 - prm.theta2_min), np.abs(t2 - prm.theta2_max), np.abs(t3 - prm.theta3_min),
            np.abs(t3 - prm.theta3_max), np.abs(np.abs(djx) - prm.det_jx_min),
            np.abs(np.abs(djt) - prm.det_jtheta_min), dexterity(prm, r.points_m, r.theta_rad) - prm.dexterity_min]
    for axis, (lo, hi) in enumerate([(prm.x_min, prm.x_max), (prm.y_min, prm.y_max), (prm.z_min, prm.z_max)]):
        gaps += [np.abs(r.points_m[:, axis] - lo), np.abs(r.points_m[:, axis] - hi)]
    assert min(float(g.min()) for g in gaps) > 1e-6


def test_counting_semantics(thesis_result):
    """Removed counts are per constraint over the reachable points, so they overlap."""
    r = thesis_result
    assert not r.points_m.flags.writeable  # a frozen result
    violates_any = np.count_nonzero(r.violations)
    assert r.effective == r.reachable - violates_any
    assert sum(r.removed.values()) > violates_any  # overlaps exist on the thesis grid
    assert np.array_equal(r.effective_points_m, r.points_m[r.violations == 0])
    assert r.effective_theta_rad.shape == r.effective_points_m.shape == (r.effective, 3)


def test_unreachable_combinations_on_a_sub_grid():
    """A short forearm leaves combinations whose spheres do not meet; a coarse sub-range recount."""
    params = THESIS.replace(L2=0.7, theta1_min_deg=-60, theta1_max_deg=80, theta1_step_deg=10)
    ref = reference_recount(params)
    points, _, flags = evaluate_grid(params)
    assert 0 < len(ref) < 15**3
    assert len(points) == len(ref)
    assert np.count_nonzero(flags == 0) == sum(not bad for _, bad in ref.values())
    for name, bit in zip(CONSTRAINTS, range(6), strict=True):
        assert np.count_nonzero(flags & (1 << bit)) == sum(name in bad for _, bad in ref.values())


def test_changing_one_limit_changes_only_its_count(thesis_result):
    """Counted separately: a stricter |det J_x| limit flags more points under det_jx and no others."""
    _, _, flags = evaluate_grid(THESIS.replace(det_jx_min=0.7))
    for bit, name in enumerate(CONSTRAINTS):
        count = np.count_nonzero(flags & (1 << bit))
        if name == "det_jx":
            assert count > thesis_result.removed[name]
        else:
            assert count == thesis_result.removed[name]
    assert np.all(flags | thesis_result.violations == flags)  # every old flag is kept


# ---------------------------------------------------------------------------- the grid
def test_grid_values():
    grid = motor_angle_grid(THESIS)
    assert len(grid) == 37 and grid[0] == THESIS.theta1_min and grid[-1] == THESIS.theta1_max
    np.testing.assert_allclose(np.diff(grid), THESIS.theta1_step, rtol=1e-12)
    assert len(motor_angle_grid(THESIS.replace(theta1_step_deg=2.5))) == 73


@pytest.mark.parametrize("overrides", [{"theta1_step_deg": 7}, {"theta1_step_deg": 200},
                                       {"theta1_min_deg": -90, "theta1_max_deg": 91, "theta1_step_deg": 2}])
def test_step_must_divide_the_range(overrides):
    with pytest.raises(InvalidParametersError, match=r"is not a whole number of .*° steps"):
        motor_angle_grid(THESIS.replace(**overrides))


# ---------------------------------------------------------------------------- IK membership, volume
@pytest.mark.slow
def test_membership_agrees_with_the_grid(open_result):
    """Effective grid points pass the IK test, and the IK angles are the grid's own (elbow-out)."""
    from delta_pin import inverse_kinematics

    eff = open_result.effective_points_m
    assert np.all(in_effective_workspace(OPEN_BOX, eff))
    assert np.all(reference_membership(OPEN_BOX, eff))
    np.testing.assert_allclose(inverse_kinematics(OPEN_BOX, eff), open_result.effective_theta_rad, atol=1e-12)


def test_membership_matches_the_reference_on_random_points():
    rng = np.random.default_rng(7)
    pts = rng.uniform([-1.0, -1.0, -1.5], [1.0, 1.0, 0.0], size=(20000, 3))
    inside = in_effective_workspace(OPEN_BOX, pts)
    assert 0.1 < inside.mean() < 0.9  # both outcomes are exercised
    assert np.array_equal(inside, reference_membership(OPEN_BOX, pts))
    assert in_effective_workspace(THESIS, [0.0, 0.0, -0.5]) is True


def test_membership_matches_the_reference_on_a_robot_given_by_its_geometry():
    """The IRB 360-sized robot's derived limits (dexterity margin, θ3-implied box) against the SVD reference."""
    rng = np.random.default_rng(11)
    p = IRB360
    pts = rng.uniform([p.x_min, p.y_min, p.z_min], [p.x_max, p.y_max, p.z_max], size=(20000, 3))
    inside = in_effective_workspace(p, pts)
    assert 0.1 < inside.mean() < 0.9
    assert np.array_equal(inside, reference_membership(p, pts))


def test_the_dexterity_counts_match_the_plain_loop():
    """The IRB 360-sized robot on a 15° grid: every constraint, dexterity by an SVD, recounted point by point."""
    params = IRB360.replace(theta1_step_deg=15)
    ref = reference_recount(params)
    points, _, flags = evaluate_grid(params)
    assert len(points) == len(ref)
    counted = [{name for name in CONSTRAINTS if f & CONSTRAINT_BITS[name]} for f in flags]
    assert counted == [bad for _, bad in ref.values()]
    assert 0 < sum("dexterity" in bad for _, bad in ref.values()) < len(ref)


def test_volume_by_change_of_variables(thesis_result, open_result):
    """∫ dV = ∫ |det ∂p/∂θ| dθ with ∂p/∂θ = J_x⁻¹ J_θ, summed over the effective grid points."""
    from delta_pin.kinematics import passive_angles
    from delta_pin.workspace_limits import jacobian_determinants

    for result in (thesis_result, open_result):
        p, th, prm = result.effective_points_m, result.effective_theta_rad, result.params
        t2, t3 = passive_angles(prm, p, th)
        djx, djt = jacobian_determinants(prm, p, th, t2, t3)
        joint_space = float(np.sum(np.abs(djt / djx))) * prm.theta1_step**3
        assert joint_space == pytest.approx(result.volume_m3, rel=0.01)


def test_thesis_box_lies_inside_the_admissible_region(thesis_result):
    """For the thesis robot the imposed box is the binding limit: all of it is effective."""
    box_volume = 0.8 * 0.8 * 0.45
    assert thesis_result.volume_m3 == pytest.approx(box_volume, rel=1e-12)
    g = np.linspace(-0.399, 0.399, 41)
    x, y, z = np.meshgrid(g, g, np.linspace(-0.749, -0.301, 31))
    assert np.all(reference_membership(THESIS, np.column_stack([x.ravel(), y.ravel(), z.ravel()])))


# ---------------------------------------------------------------------------- cylinder and box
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
def test_cylinder_and_box_lie_inside(which, thesis_result, open_result):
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
def test_open_box_solids_are_maximal(open_result):
    """Largest by volume ⇒ neither a wider section nor a longer z range still fits (by 3 cells)."""
    c, b = open_result.cylinder, open_result.box
    grow = 3 * open_result.cell_m
    assert not np.all(reference_membership(OPEN_BOX, cylinder_samples(c.radius_m + grow, c.z_min_m, c.z_max_m, 0.013)))
    assert not np.all(reference_membership(OPEN_BOX, cylinder_samples(c.radius_m, c.z_min_m - grow, c.z_max_m, 0.013)))
    assert not np.all(reference_membership(OPEN_BOX, cylinder_samples(c.radius_m, c.z_min_m, c.z_max_m + grow, 0.013)))
    half = b.width_m / 2
    assert not np.all(reference_membership(OPEN_BOX, box_samples(half + grow, b.z_min_m, b.z_max_m, 0.011)))
    assert not np.all(reference_membership(OPEN_BOX, box_samples(half, b.z_min_m - grow, b.z_max_m, 0.011)))
    assert not np.all(reference_membership(OPEN_BOX, box_samples(half, b.z_min_m, b.z_max_m + grow, 0.011)))
    # θ3 ∈ (45°, 135°) bounds |p·w_i| by L2·cos 45°: a hexagonal prism of that inradius caps the cylinder.
    assert c.radius_m <= OPEN_BOX.L2 * math.cos(OPEN_BOX.theta3_min) + 1e-9


# ---------------------------------------------------------------------------- geometry
def test_longer_forearm_reaches_lower():
    lows = []
    for l2 in (0.80, 0.88, 1.00):
        points, _, flags = evaluate_grid(OPEN_BOX.replace(L2=l2, theta1_step_deg=10, **THESIS_MARGINS))
        lows.append((points[:, 2].min(), points[flags == 0, 2].min()))
    reach, effective = zip(*lows, strict=True)
    assert reach[0] > reach[1] > reach[2] and effective[0] > effective[1] > effective[2]
    # All arms straight down (θ = 90°) is the lowest reachable pose: z = −L1 − √(L2² − (RA − RB)²).
    assert reach[1] == pytest.approx(-THESIS.L1 - math.sqrt(0.88**2 - (THESIS.RA - THESIS.RB) ** 2), abs=1e-12)


def test_similar_robot_has_a_similar_workspace(thesis_result):
    """Scaling every length by k (det J_θ's threshold by k³) scales points by k and volumes by k³."""
    k = 1.7
    lengths = ("L1", "L2", "RA", "RB", "x_min", "x_max", "y_min", "y_max", "z_min", "z_max")
    scaled_params = THESIS.replace(**{n: getattr(THESIS, n) * k for n in lengths},
                                   **{**THESIS_MARGINS, "det_jtheta_min": THESIS.det_jtheta_min * k**3})
    scaled = analyze_workspace(scaled_params, cell_m=thesis_result.cell_m * k)
    assert scaled.removed == thesis_result.removed and scaled.effective == thesis_result.effective
    np.testing.assert_allclose(scaled.points_m, k * thesis_result.points_m, rtol=0, atol=1e-12 * k)
    assert scaled.volume_m3 == pytest.approx(k**3 * thesis_result.volume_m3, rel=1e-9)
    assert scaled.cylinder.diameter_m == pytest.approx(k * thesis_result.cylinder.diameter_m, rel=1e-9)


@pytest.mark.parametrize("k", [0.19, 1.7])  # the IRB 360 at a 10 cm arm and at a 0.9 m arm
def test_derived_limits_are_the_same_physical_margin_at_every_size(k, irb_result):
    """Nothing given: a similar robot k times the size gets the same decisions (scale-free margins, a box that
    scales with the robot): the same counts, points ×k, volume ×k³, cylinder ×k (cells ×k)."""
    scaled = analyze_workspace(IRB360.replace(**{n: getattr(IRB360, n) * k for n in ("L1", "L2", "RA", "RB")}),
                               cell_m=irb_result.cell_m * k)
    assert set(scaled.params.limit_sources().values()) == {"derived"}
    assert scaled.removed == irb_result.removed and scaled.effective == irb_result.effective
    np.testing.assert_allclose(scaled.points_m, k * irb_result.points_m, rtol=0, atol=1e-12 * k)
    assert scaled.volume_m3 == pytest.approx(k**3 * irb_result.volume_m3, rel=1e-9)
    assert scaled.cylinder.diameter_m == pytest.approx(k * irb_result.cylinder.diameter_m, rel=1e-9)
    # the thesis's det J_θ threshold, 4e-3 m³, is no such margin: the same robot at another size keeps another set
    _, _, fixed = evaluate_grid(scaled.params.replace(det_jtheta_min=4e-3))
    _, _, base = evaluate_grid(IRB360.replace(det_jtheta_min=4e-3))
    bit = CONSTRAINT_BITS["det_jtheta"]
    assert np.count_nonzero(fixed & bit) != np.count_nonzero(base & bit)


@pytest.mark.slow
@pytest.mark.readme
def test_the_readme_s_irb360_figures():
    """README "Workspace": the IRB 360-sized robot with its derived limits, at the default 2 cm cells."""
    r = analyze_workspace(IRB360)
    assert (r.reachable, r.effective) == (50653, 29187)
    assert r.removed == {"theta2": 1147, "theta3": 15006, "det_jx": 0, "det_jtheta": 0, "box": 7158,
                         "dexterity": 12034}
    c = r.cylinder
    figures = [f"{r.volume_m3:.3f} m³", f"⌀ {c.diameter_m:.3f} m × {c.height_m:.3f} m",
               f"z from\n−{-c.z_min_m:.3f} to −{-c.z_max_m:.3f} m"]
    assert figures == ["2.161 m³", "⌀ 1.605 m × 0.510 m", "z from\n−1.243 to −0.732 m"]
    readme = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
    section = " ".join(readme.split("## Workspace", 1)[1].split("\n## ", 1)[0].split())
    for text in [*figures, "29187 of the 50653", "50210", "1147", "15006", "12034", "7158", "3.452 m³"]:
        assert " ".join(text.split()) in section, text
    reach = IRB360.replace(theta2_min=0.0, theta2_max=math.pi, theta3_min=0.0, theta3_max=math.pi,
                           dexterity_min=0.0)
    _, _, flags = evaluate_grid(reach)
    assert np.count_nonzero(flags == 0) == 50210
    assert f"{estimate_volume(reach):.3f}" == "3.452"
    rc = largest_cylinder(reach)
    assert f"⌀ {rc.diameter_m:.3f} m × {rc.height_m:.3f} m" == "⌀ 1.730 m × 0.562 m"
    from delta_pin.commands.workspace import emptiness_notes

    given = IRB360.replace(det_jx_min=0.6, det_jtheta_min=4e-3, x_min=-0.4, x_max=0.4, y_min=-0.4, y_max=0.4,
                           z_min=-0.75, z_max=-0.3)
    (note,) = emptiness_notes(analyze_workspace(given))
    quoted = ("det_jx removes the most reachable grid points (50653 of 50653, 1576 of them by it alone); its limit "
              "det_jx_min = 0.6, given in the parameters, changes with --set det_jx_min=VALUE")
    assert quoted in note and quoted in section


def test_a_derived_box_removes_nothing_the_theta3_limits_keep(irb_result):
    """The IRB 360-sized robot's box (derived) removes grid points (those across the θ3 polygon), but each of
    them violates θ3 too: the box names the region, the joint limits shape it."""
    box, theta3 = irb_result.violates("box"), irb_result.violates("theta3")
    assert np.count_nonzero(box) > 0 and not np.any(box & ~theta3)


def test_rotated_motors_rotate_the_workspace(thesis_result):
    """Turning every motor azimuth by α turns the workspace by α about z: same counts, rotated points."""
    alpha = math.radians(40)
    rotated = THESIS.replace(motor_azimuths=tuple(a + alpha for a in THESIS.motor_azimuths),
                             x_min=-5.0, x_max=5.0, y_min=-5.0, y_max=5.0)  # a box that does not turn
    points, _, flags = evaluate_grid(rotated)
    base_points, _, base_flags = evaluate_grid(THESIS.replace(x_min=-5.0, x_max=5.0, y_min=-5.0, y_max=5.0))
    c, s = math.cos(alpha), math.sin(alpha)
    turned = base_points @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(points, turned, atol=1e-12)
    assert np.array_equal(flags, base_flags)


# ---------------------------------------------------------------------------- outputs and CLI
def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json(capsys, thesis_result):
    code, out, err = run(["workspace", "--json"], capsys)
    assert code == 0 and err == ""  # no progress bar off a terminal
    assert out.count("\n") == 1
    data = json.loads(out)
    for key in ("grid_points", "reachable", "removed", "effective", "volume_m3", "cylinder"):
        assert key in data
    assert set(data["removed"]) == {"theta2", "theta3", "det_jx", "det_jtheta", "box", "dexterity"}
    assert set(data["cylinder"]) >= {"diameter_m", "height_m", "z_min_m", "z_max_m"}
    assert data["removed"] == thesis_result.removed and data["effective"] == thesis_result.effective
    assert data["cylinder"]["diameter_m"] == thesis_result.cylinder.diameter_m


@pytest.mark.slow
def test_cli_step_params_and_set(tmp_path, capsys):
    code, out, _ = run(["workspace", "--json", "--step-deg", "10", "--set", "L2=0.7"], capsys)
    data = json.loads(out)
    assert code == 0 and data["grid_points"] == 19**3 and data["reachable"] < 19**3
    robot = tmp_path / "robot.toml"
    robot.write_text("theta1_step_deg = 15\nz_min = -0.6\n")
    code, out, _ = run(["workspace", "--json", "--params", str(robot)], capsys)
    data = json.loads(out)
    assert code == 0 and data["grid_points"] == 13**3 and data["cylinder"]["z_min_m"] > -0.6


def test_cli_table(capsys):
    code, out, _ = run(["workspace", "--step-deg", "15"], capsys)
    assert code == 0 and "effective" in out and "removed by det_jtheta" in out and "cylinder" in out


@pytest.mark.slow
def test_cli_writes_npz_and_png(tmp_path, capsys):
    npz, png = tmp_path / "ws.npz", tmp_path / "ws.png"
    code, _, err = run(["workspace", "--step-deg", "10", "-o", str(npz), "--plot", str(png)], capsys)
    assert code == 0 and err == ""
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    with np.load(npz) as data:
        points, flags = data["points_m"], data["violations"]
        assert points.shape == data["theta_rad"].shape == (19**3, 3)
        assert int(data["effective"]) == np.count_nonzero(flags == 0)
        assert list(data["constraints"]) == list(CONSTRAINTS)


IRB_SET = ["--set", "L1=0.524", "--set", "L2=1.244", "--set", "RA=0.1637", "--set", "RB=0.0439"]
THESIS_LIMITS_SET = [f"{k}={v}" for k, v in {"det_jx_min": 0.6, "det_jtheta_min": 0.004, "x_min": -0.4, "x_max": 0.4,
                                             "y_min": -0.4, "y_max": 0.4, "z_min": -0.75, "z_max": -0.3}.items()]


def test_cli_states_the_rule_that_chose_the_limits(capsys):
    """The thesis robot: its own limits, its counts; other lengths: derived limits, a workspace, no note."""
    code, out, _ = run(["workspace", "--step-deg", "10", "--cell-m", "0.05"], capsys)
    assert code == 0 and "limits                the thesis robot's own (L1, L2, RA, RB are the thesis's): " \
                          "|det J_x| > 0.6, |det J_θ| > 0.004 m³" in out and "note:" not in out
    code, out, _ = run(["workspace", "--step-deg", "10", "--cell-m", "0.05", "--json", *IRB_SET], capsys)
    data = json.loads(out)
    assert code == 0 and data["notes"] == [] and data["effective"] > 0.3 * data["reachable"]
    assert data["limits"]["rule"].startswith("derived from this robot's geometry (L1, L2, RA, RB are not the "
                                             "thesis's): |det J_x| > 0, |det J_θ| > 0 m³, σ_min/σ_max > 0.2")
    assert set(data["limits"]["sources"].values()) == {"derived"} and data["limits"]["thesis_geometry"] is False


def test_cli_never_leaves_an_empty_workspace_unexplained(capsys):
    """The issue's case: the thesis's limits imposed on the IRB 360-sized robot remove every point; the note
    names det_jx (it removes the most) and the option; given a looser det_jx_min, the box empties the cylinder."""
    argv = ["workspace", "--step-deg", "10", "--cell-m", "0.05", *IRB_SET,
            *itertools.chain.from_iterable(("--set", a) for a in THESIS_LIMITS_SET)]
    code, out, _ = run(argv, capsys)
    assert code == 0 and re.search(r"effective +0 ", out)
    note = ("note: the effective workspace is empty: det_jx removes the most reachable grid points (6859 of 6859, "
            "192 of them by it alone); its limit det_jx_min = 0.6, given in the parameters, changes with --set "
            "det_jx_min=VALUE or in the --params file (leave it out for this robot's own value)")
    assert note in out, out
    assert "except det_jx_min, det_jtheta_min, x_min, x_max, y_min, y_max, z_min, z_max (given)" in out
    code, out, _ = run([*argv, "--json"], capsys)
    assert ["note: " + n for n in json.loads(out)["notes"]] == [note]
    code, out, _ = run([*argv, "--set", "det_jx_min=0.3", "--json"], capsys)
    data = json.loads(out)
    assert data["effective"] > 0.01 * data["reachable"] and data["cylinder"]["diameter_m"] == 0.0
    assert data["notes"] == ["no usable cylinder fits in the effective workspace: box removes the most reachable "
                             "grid points (6234 of 6859, 3400 of them by it alone); its limits x_min = -0.4, x_max = "
                             "0.4, y_min = -0.4, y_max = 0.4, z_min = -0.75, z_max = -0.3, given in the parameters, "
                             "change with --set x_min=VALUE or in the --params file (leave it out for this robot's own "
                             "value)"]


def test_cli_names_a_nearly_empty_workspace(capsys):
    code, out, _ = run(["workspace", "--step-deg", "10", "--cell-m", "0.05", "--set", "dexterity_min=0.8", "--json"],
                       capsys)
    data = json.loads(out)
    assert code == 0 and 0 < data["effective"] < 0.01 * data["reachable"]
    removed = data["removed"]["dexterity"]
    assert data["notes"] == [f"the effective workspace is nearly empty ({data['effective']} of 6859 reachable grid "
                             f"points): dexterity removes the most reachable grid points ({removed}"
                             f" of 6859, 1104 of them by it alone); its limit dexterity_min = 0.8, given in the "
                             "parameters, changes with --set dexterity_min=VALUE or in the --params file (leave it out "
                             "for this robot's own value)"]


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--step-deg", "7"],
         "theta1 range 180° (theta1_min -90° to theta1_max 90°) is not a whole number of 7° steps"),
        (["--step-deg", "0"], "--step-deg must lie in (0°, 360°], got 0°"),
        (["--step-deg", "-5"], "--step-deg must lie in (0°, 360°], got -5°"),
        (["--set", "theta1_min_deg=30", "--set", "theta1_max_deg=30"], "theta1_min"),
        (["--set", "theta1_step_deg=-1"], "theta1_step_deg must lie in (0°, 360°], got -1°"),
        (["--cell-m", "0"], "--cell-m must lie in (0, 10] m, got 0 m"),
        (["--step-deg", "abc"], "invalid float value"),
    ],
)
def test_cli_bad_input(argv, fragment, capsys):
    code, out, err = run(["workspace", *argv], capsys)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert fragment in lines[0]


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


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.slow
def test_cli_draws_a_bar_on_a_terminal_for_long_runs_only(monkeypatch, capsys):
    """The bar is the command's: on a terminal, and only once the run has taken PROGRESS_DELAY_S; it counts
    every stage (grid, volume, cylinder, box) up to the estimate's total."""
    from delta_pin.commands import _progress

    for delay, drawn in ((0.0, True), (3600.0, False)):
        monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", delay)
        terminal = _Terminal()
        monkeypatch.setattr(sys, "stderr", terminal)
        assert main(["workspace", "--json", "--step-deg", "10"]) == 0
        assert ("workspace" in terminal.getvalue()) is drawn
        assert json.loads(capsys.readouterr().out)["grid_points"] == 19**3
