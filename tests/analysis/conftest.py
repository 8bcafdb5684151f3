"""What the workspace analysis's tests share (test_workspace, test_volume, test_inscribed, test_chunked): the
robots analysed, their analyses (made once per session: each takes about a second), and the plain reference.

The reference implementations below share no code with :mod:`delta_pin.analysis` or :mod:`delta_pin.kinematics`:
forward kinematics by the radical plane of the three spheres (a plain loop, one combination at a time), inverse
kinematics by intersecting the elbow circle with the forearm sphere's trace on the arm plane, and the constraints
from their definitions (θ3 = arccos(f·w), θ2 the signed angle from the arm to the forearm's projection, det by
LAPACK). The tests take them as fixtures (``reference_recount``, ``reference_membership``).
"""

import math

import numpy as np
import pytest
from helpers import THESIS

from delta_pin.analysis.workspace import analyze_workspace

# The thesis box opened wide, so that the angle and singularity limits shape the workspace.
OPEN_BOX = THESIS.replace(x_min=-1.0, x_max=1.0, y_min=-1.0, y_max=1.0, z_min=-1.5, z_max=0.0)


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
@pytest.fixture(scope="session")
def open_box():
    """The thesis robot with its box opened wide (:data:`OPEN_BOX`)."""
    return OPEN_BOX


@pytest.fixture(scope="session")
def thesis_result():
    return analyze_workspace(THESIS)


@pytest.fixture(scope="session")
def open_result():
    return analyze_workspace(OPEN_BOX)


@pytest.fixture(scope="session", name="reference_recount")
def _reference_recount_fixture():
    """:func:`reference_recount`: the grid recounted by the plain loop."""
    return reference_recount


@pytest.fixture(scope="session", name="reference_membership")
def _reference_membership_fixture():
    """:func:`reference_membership`: the IK test of Cartesian points by circle intersection."""
    return reference_membership
