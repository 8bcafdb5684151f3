"""The workspace constraints of a delta, for any closed configuration or Cartesian point.

The thesis's discretization method (:mod:`delta_pin.analysis.workspace`) keeps a configuration
only if it satisfies five constraints, each with its limits in :class:`~delta_pin.params.DeltaParams`:

============  ===============================================================
``theta2``    θ2i strictly inside (theta2_min, theta2_max) for all three legs
``theta3``    θ3i strictly inside (theta3_min, theta3_max) for all three legs
``det_jx``    |det J_x| > det_jx_min (J_x rows: unit forearm vectors, [1])
``det_jtheta``  |det J_θ| > det_jtheta_min, det J_θ = Π L1 sin θ2i sin θ3i [m³]
``box``       x ∈ (x_min, x_max), y ∈ (y_min, y_max), z ∈ (z_min, z_max) [m]
============  ===============================================================

:func:`constraint_violations` evaluates them on closed configurations (a bitmask per sample);
:func:`in_effective_workspace` decides membership of Cartesian points by inverse kinematics. Both
serve the workspace analysis, the pick-and-place paths and anything else that must stay inside
the usable workspace; they live in the core because they need nothing but kinematics.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .errors import check_batch
from .kinematics import forearm_directions, inverse_kinematics_masked, passive_angles, sphere_centres
from .params import DeltaParams

CONSTRAINTS = ("theta2", "theta3", "det_jx", "det_jtheta", "box")
"""The constraints, in the order of their bits in :func:`constraint_violations`'s mask."""
CONSTRAINT_BITS = {name: np.uint8(1 << k) for k, name in enumerate(CONSTRAINTS)}
"""Constraint name → its bit in the mask."""
CHUNK = 1 << 15
"""Samples per vectorized batch of the membership test: a few MB of temporaries, cache friendly."""


def constraint_violations(params: DeltaParams, p: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Which constraints each closed configuration violates, as a (N,) uint8 bitmask.

    Args:
        p: (N, 3) platform positions [m]; theta: (N, 3) motor angles [rad] that close the loops there.

    Each test is written as "the constraint holds", so a NaN counts as a violation.
    """
    theta2, theta3 = passive_angles(params, p, theta)
    det_jx, det_jtheta = jacobian_determinants(params, p, theta, theta2, theta3)
    holds = {
        "theta2": np.all(_strictly_inside(theta2, params.theta2_min, params.theta2_max), axis=1),
        "theta3": np.all(_strictly_inside(theta3, params.theta3_min, params.theta3_max), axis=1),
        "det_jx": np.abs(det_jx) > params.det_jx_min,
        "det_jtheta": np.abs(det_jtheta) > params.det_jtheta_min,
        "box": _in_box(params, p),
    }
    flags = np.zeros(len(p), dtype=np.uint8)
    for name, ok in holds.items():
        flags[~ok] |= CONSTRAINT_BITS[name]
    return flags


def jacobian_determinants(
    params: DeltaParams, p: np.ndarray, theta: np.ndarray, theta2: np.ndarray, theta3: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """det J_x [1] and det J_θ [m³] of Method A (see :func:`~delta_pin.kinematics.jacobians`), each (N,).

    J_x's rows are the unit forearm vectors, so det J_x = f1·(f2 × f3); J_θ = diag(L1 sin θ2i sin θ3i),
    so det J_θ is the product of its diagonal. Taking the passive angles the caller already has
    avoids computing them twice, which matters on millions of grid points.

    Args:
        p: (N, 3) platform positions [m]; theta: (N, 3) motor angles [rad] closing the loops there;
        theta2, theta3: (N, 3) passive angles [rad] of that configuration (:func:`passive_angles`).
    """
    f = forearm_directions(params, p, theta)
    det_jx = np.einsum("ij,ij->i", f[:, 0], np.cross(f[:, 1], f[:, 2]))
    det_jtheta = np.prod(params.leg_array("L1") * np.sin(theta2) * np.sin(theta3), axis=1)
    return det_jx, det_jtheta


def _strictly_inside(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return (x > lo) & (x < hi)


def _in_box(params: DeltaParams, p: np.ndarray) -> np.ndarray:
    return (_strictly_inside(p[:, 0], params.x_min, params.x_max)
            & _strictly_inside(p[:, 1], params.y_min, params.y_max)
            & _strictly_inside(p[:, 2], params.z_min, params.z_max))


# ---------------------------------------------------------------------------- IK-based membership
def in_effective_workspace(params: DeltaParams, points: npt.ArrayLike) -> bool | np.ndarray:
    """Whether Cartesian points belong to the effective workspace, by inverse kinematics.

    A point belongs iff its elbow-out IK exists, every θ1i lies in [theta1_min, theta1_max]
    (the grid's closed range), the point is the sphere intersection FK gives for those angles
    (the lower one; the upper one is not part of the grid's workspace), and every
    constraint of :func:`constraint_violations` holds — the same tests the grid applies.

    Args:
        points: (3,) or (N, 3) platform positions [m].

    Returns:
        bool, or (N,) bool array (empty for an empty (0, 3) batch).

    Raises:
        InvalidParametersError: not a (3,) or (N, 3) array of finite real numbers.
    """
    pts, single = check_batch(points, "points")  # a NaN is refused, not silently "outside"
    # In chunks, so that millions of points need only a few MB of temporaries at a time.
    inside = np.concatenate([effective_mask(params, pts[a:a + CHUNK]) for a in range(0, len(pts), CHUNK)]
                            or [np.zeros(0, dtype=bool)])
    return bool(inside[0]) if single else inside


def effective_mask(params: DeltaParams, p: np.ndarray) -> np.ndarray:
    """Membership of an (N, 3) batch of points [m] in the effective workspace, (N,) bool (no chunking)."""
    inside = _in_box(params, p)  # the cheapest test first: it settles most samples of a bounding grid
    idx = np.flatnonzero(inside)
    theta, closes = inverse_kinematics_masked(params, p[idx])
    ok = np.all(closes, axis=1) & np.all(_in_angle_range(theta, params.theta1_min, params.theta1_max), axis=1)
    idx, theta = idx[ok], theta[ok]
    lower = _is_lower_intersection(params, p[idx], theta)
    idx, theta = idx[lower], theta[lower]
    inside[:] = False
    inside[idx] = constraint_violations(params, p[idx], theta) == 0
    return inside


def _is_lower_intersection(params: DeltaParams, p: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Whether p is the sphere intersection FK returns for θ: the lower one, (N,) bool.

    The two intersections mirror each other in the plane of the three sphere centres; FK takes
    the one below it. (On the plane both coincide and the forearms are coplanar, det J_x = 0.)
    """
    c = sphere_centres(params, theta)
    normal = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    normal *= np.where(normal[:, 2] < 0.0, -1.0, 1.0)[:, None]  # pointing up
    return np.einsum("ij,ij->i", p - c[:, 0], normal) <= 0.0


def _in_angle_range(theta: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """θ (in (−π, π]) equals some angle of [lo, hi] modulo 2π.

    A margin of 1e-12 rad each side: IK returns a grid angle to ~1e-15 rad, and the grid's end
    angles θmin and θmax belong to the range.
    """
    return np.mod(theta - (lo - 1e-12), 2.0 * np.pi) <= hi - lo + 2e-12


# ---------------------------------------------------------------------------- volume
