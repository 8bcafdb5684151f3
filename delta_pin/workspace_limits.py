"""The workspace constraints of a delta, for any closed configuration or Cartesian point.

The thesis's discretization method (:mod:`delta_pin.analysis.workspace`) keeps a configuration
only if it satisfies six constraints, each with its limits in :class:`~delta_pin.params.DeltaParams`:

==============  ===============================================================
``theta2``      θ2i strictly inside (theta2_min, theta2_max) for all three legs
``theta3``      θ3i strictly inside (theta3_min, theta3_max) for all three legs
``det_jx``      |det J_x| > det_jx_min (J_x rows: unit forearm vectors, [1])
``det_jtheta``  |det J_θ| > det_jtheta_min, det J_θ = Π L1 sin θ2i sin θ3i [m³]
``box``         x ∈ (x_min, x_max), y ∈ (y_min, y_max), z ∈ (z_min, z_max) [m]
``dexterity``   σ_min/σ_max of J = J_x⁻¹·J_θ > dexterity_min [1] (:func:`inverse_condition`)
==============  ===============================================================

What the singularity margins mean (J_x·v = J_θ·θ̇, so J = J_x⁻¹·J_θ maps motor rates to the
platform velocity, both sides in metres):

* |det J_x| is the volume of the parallelepiped of the three unit forearm directions: 1 when they
  are mutually perpendicular, 0 when they are coplanar — the parallel singularity, where the
  forearms cannot resist a force normal to their plane. It has no unit, but how far from 1 a
  workable delta sits depends on its proportions (long forearms hang more nearly parallel).
* |det J_θ| / Π L1i = Π sin θ2i sin θ3i is 0 when an arm is stretched or folded against its
  forearm (θ2 = 0, π) or a forearm lies along the shaft (θ3 = 0, π) — the serial singularity, where
  a motor stops moving the platform. ``det_jtheta_min`` itself is in m³: the same number is a
  different margin for every size of robot.
* σ_min/σ_max of J (the inverse condition number, the *dexterity*): with every motor at the same
  speed, the fastest and slowest platform directions differ by the factor 1/dexterity, and by
  duality so do the forces the motors can exert; it is 0 at either singularity and 1 where the
  robot is isotropic. It is scale-free: similar robots of any size have the same dexterity at
  corresponding points, so one floor means one physical margin from a desktop delta to a palletizer.

Which limits apply is the parameters' rule (:data:`~delta_pin.derived_limits.ROBOT_LIMITS`): the thesis's
determinant thresholds and box on the thesis robot, derived from the geometry on any other
(:func:`limits_rule` states it in words). :data:`LIMIT_FIELDS` names the fields of each constraint.

:func:`constraint_violations` evaluates them on closed configurations (a bitmask per sample);
:func:`in_effective_workspace` decides membership of Cartesian points by inverse kinematics. Both
serve the workspace analysis, the pick-and-place paths and anything else that must stay inside
the usable workspace; they live in the core because they need nothing but kinematics.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ._config import format_number
from .errors import check_batch
from .kinematics import forearm_directions, inverse_kinematics_masked, jacobians, passive_angles, sphere_centres
from .params import DeltaParams

CONSTRAINTS = ("theta2", "theta3", "det_jx", "det_jtheta", "box", "dexterity")
"""The constraints, in the order of their bits in :func:`constraint_violations`'s mask (``dexterity``, added
last, keeps the older bits where they were)."""
CONSTRAINT_BITS = {name: np.uint8(1 << k) for k, name in enumerate(CONSTRAINTS)}
"""Constraint name → its bit in the mask."""
LIMIT_FIELDS = {"theta2": ("theta2_min", "theta2_max"), "theta3": ("theta3_min", "theta3_max"),
                "det_jx": ("det_jx_min",), "det_jtheta": ("det_jtheta_min",),
                "box": ("x_min", "x_max", "y_min", "y_max", "z_min", "z_max"), "dexterity": ("dexterity_min",)}
"""Constraint name → the :class:`~delta_pin.params.DeltaParams` fields that set its limits."""
CHUNK = 1 << 15
"""Samples per vectorized batch of the membership test: a few MB of temporaries, cache friendly."""


def constraint_violations(params: DeltaParams, p: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Which constraints each closed configuration violates, as a (N,) uint8 bitmask.

    Args:
        p: (N, 3) platform positions [m]; theta: (N, 3) motor angles [rad] that close the loops there.

    Each test is written as "the constraint holds", so a NaN counts as a violation.
    """
    theta2, theta3 = passive_angles(params, p, theta)
    det_jx, det_jtheta, dex = singularity_margins(params, p, theta, theta2, theta3)
    holds = {
        "theta2": np.all(_strictly_inside(theta2, params.theta2_min, params.theta2_max), axis=1),
        "theta3": np.all(_strictly_inside(theta3, params.theta3_min, params.theta3_max), axis=1),
        "det_jx": np.abs(det_jx) > params.det_jx_min,
        "det_jtheta": np.abs(det_jtheta) > params.det_jtheta_min,
        "box": _in_box(params, p),
        "dexterity": dex > params.dexterity_min,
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
    det_jtheta = np.prod(params.leg_arrays.L1 * np.sin(theta2) * np.sin(theta3), axis=1)
    return det_jx, det_jtheta


def singularity_margins(
    params: DeltaParams, p: np.ndarray, theta: np.ndarray, theta2: np.ndarray, theta3: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """det J_x [1], det J_θ [m³] and the dexterity σ_min/σ_max of J = J_x⁻¹·J_θ [1], each (N,), from one
    evaluation of the forearm directions (arguments as :func:`jacobian_determinants`)."""
    f = forearm_directions(params, p, theta)
    j_theta = params.leg_arrays.L1 * np.sin(theta2) * np.sin(theta3)
    det_jx = np.einsum("ij,ij->i", f[:, 0], np.cross(f[:, 1], f[:, 2]))
    return det_jx, np.prod(j_theta, axis=1), inverse_condition(f, j_theta)


def dexterity(params: DeltaParams, p: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """σ_min/σ_max of J = J_x⁻¹·J_θ (N,) [1] at closed configurations (p (N, 3) [m], θ (N, 3) [rad]).

    From :func:`~delta_pin.kinematics.jacobians`; see :func:`inverse_condition` for the arithmetic.
    """
    if len(p) == 0:
        return np.zeros(0)
    j_x, j_theta = jacobians(params, p, theta)
    return inverse_condition(j_x, j_theta)


def inverse_condition(f: np.ndarray, j_theta: np.ndarray) -> np.ndarray:
    """σ_min/σ_max of J_x⁻¹·diag(J_θ) from the unit forearm rows f (N, 3, 3) and J_θ (N, 3) [m]; 0 where singular.

    J⁻¹ = diag(1/J_θ)·J_x has the rows f_i/J_θ,i and cond(J) = cond(J⁻¹), so no inverse is formed: the
    squared singular values are the eigenvalues of the 3 × 3 Gram matrix G = J⁻¹·J⁻ᵀ, in closed form
    (the trigonometric solution of its characteristic cubic, batched; a test compares it with an SVD).
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        rows = f / j_theta[:, :, None]
        r0, r1, r2 = rows[:, 0], rows[:, 1], rows[:, 2]  # G's six distinct entries, not the (N, 3, 3) product
        a00, a11, a22 = (np.einsum("ij,ij->i", r, r) for r in (r0, r1, r2))
        a01, a02, a12 = (np.einsum("ij,ij->i", a, b) for a, b in ((r0, r1), (r0, r2), (r1, r2)))
        q = (a00 + a11 + a22) / 3.0
        p1 = a01**2 + a02**2 + a12**2
        p2 = (a00 - q) ** 2 + (a11 - q) ** 2 + (a22 - q) ** 2 + 2.0 * p1
        pp = np.sqrt(p2 / 6.0)
        inv = np.where(pp > 0.0, 1.0 / pp, 0.0)
        b00, b11, b22 = (a00 - q) * inv, (a11 - q) * inv, (a22 - q) * inv
        b01, b02, b12 = a01 * inv, a02 * inv, a12 * inv
        det = b00 * (b11 * b22 - b12**2) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02)
        phi = np.arccos(np.clip(0.5 * det, -1.0, 1.0)) / 3.0
        top = q + 2.0 * pp * np.cos(phi)
        low = q + 2.0 * pp * np.cos(phi + 2.0 * np.pi / 3.0)
        ratio = np.sqrt(np.clip(low, 0.0, None) / top)
    return np.where(np.isfinite(ratio), np.clip(ratio, 0.0, 1.0), 0.0)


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


# ---------------------------------------------------------------------------- which limits, and what binds
def limits_rule(params: DeltaParams) -> str:
    """Which limits apply to ``params`` and why, in one sentence (what ``delta-pin workspace`` prints).

    The rule (:data:`~delta_pin.derived_limits.ROBOT_LIMITS`): a limit not given is the robot's own — the thesis's
    on the thesis robot (nominal L1, L2, RA, RB the thesis's), derived from the geometry on any other; a
    value given otherwise is named as given.
    """
    p = params
    if p.is_thesis_geometry:
        source = "the thesis robot's own (L1, L2, RA, RB are the thesis's)"
    else:
        source = "derived from this robot's geometry (L1, L2, RA, RB are not the thesis's)"
    given = [name for name, kind in p.limit_sources().items() if kind == "given"]
    if given:
        source += " except " + ", ".join(given) + " (given)"

    def n(value: float) -> str:
        return format_number(value).replace("-", "−")

    return (f"{source}: |det J_x| > {n(p.det_jx_min)}, |det J_θ| > {n(p.det_jtheta_min)} m³, σ_min/σ_max > "
            f"{n(p.dexterity_min)}, box x ∈ ({n(p.x_min)}, {n(p.x_max)}), y ∈ ({n(p.y_min)}, {n(p.y_max)}), "
            f"z ∈ ({n(p.z_min)}, {n(p.z_max)}) m")


def most_removing(violations: np.ndarray) -> tuple[str, int, int] | None:
    """The constraint that removes the most points of a (N,) bitmask array (:func:`constraint_violations`):
    ``(name, removed, removed by it alone)``, or None when no point is removed. Ties: the first in
    :data:`CONSTRAINTS`."""
    v = np.asarray(violations, dtype=np.uint8)
    counts = {name: int(np.count_nonzero(v & bit)) for name, bit in CONSTRAINT_BITS.items()}
    name = max(counts, key=lambda c: counts[c])
    if counts[name] == 0:
        return None
    return name, counts[name], int(np.count_nonzero(v == CONSTRAINT_BITS[name]))
