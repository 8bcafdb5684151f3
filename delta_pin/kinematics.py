"""Closed-form kinematics of the rotary delta, vectorized over samples.

Conventions (the project's, see the README):

* Global frame: origin at the centre of the base plane, z up; the platform works at z < 0.
* Leg i has the outward unit vector ``u_i = (cos φ_i, sin φ_i, 0)``, the shaft direction
  ``w_i = ẑ × u_i`` and the downward vector ``d = −ẑ``. Its arm turns about ``w_i``; the arm
  direction is ``g(θ1) = cos θ1·u_i + sin θ1·d``, so ``θ1 > 0`` moves the arm tip down.
* Elbow ``E_i = RA_i·u_i + L1_i·g(θ1i)``; platform joint ``P_i = p + RB_i·u_i``; closure ``|P_i − E_i| = L2_i``.
  Every length is leg i's own (``DeltaParams.leg_array``; the scalar field for a symmetric robot, where
  every result is bit for bit what the scalar formulas give: elementwise products with a (3,) array of
  equal values round like those with the scalar).
* Passive angles (Tsai's convention, as the thesis's Method A uses them): the forearm unit
  vector is ``f_i = sin θ3i·g(θ1i + θ2i) + cos θ3i·w_i``: θ3 is the forearm's angle to the
  shaft direction, θ2 the signed angle from the arm to the forearm's projection on the arm plane.
* Open-chain joints of a leg: the motor (θ1, about w), ``elbow_a`` (θ2, about w) and
  ``elbow_b`` (β = π/2 − θ3, about the arm-plane normal of the rotated frame): the exact
  equivalent of the parallelogram for a translating platform.

Shapes: a single point is ``(3,)``, a batch ``(N, 3)``; per-leg quantities are ``(N, 3)``
with the leg axis last, or ``(N, 3, 3)`` (sample, leg, xyz) for vectors.

Singularity tolerances
----------------------
Every singularity check of the package runs one test, :func:`delta_pin.errors.check_nonsingular`
(``|value| ≤ tolerance``, NaN included), with one tolerance per quantity, relative to the
quantity's natural scale so that it means the same on any robot size:

====================  ==========================  ============  =====  ====================================
constant              quantity                    scale         rel.   checked by
====================  ==========================  ============  =====  ====================================
``J_THETA_TOL``       J_θ,i = L1 sin θ2 sin θ3    L1 [m]        1e-12  :func:`motor_velocity`; Methods A, B
                      (= s_i·E'_i / L2)                                (their s_i·E'_i, against it × L2)
``DET_JX_TOL``        det J_x (rows: the unit     1             1e-12  the structured solver; Methods A, B
                      forearm vectors f_i)                             (det[s_i] = L2³ det J_x)
``DET_JLEG_TOL``      det J_leg, the columns      L1·L2² [m³]   1e-9   :func:`joint_motion`
                      ∂P_tip/∂(θ1, ψ, β)
``PASSIVE_GRAM_TOL``  Gram determinant of a       L2⁴ [m⁴]      1e-12  the structured solver
                      leg's passive columns
``COLLINEAR_TOL``     the third sphere centre's   L2 [m], the   1e-12  :func:`forward_kinematics`
                      distance from the line of   spheres'
                      the first two               radius
====================  ==========================  ============  =====  ====================================

Why these values: each check is meant to catch configurations that are singular to working
precision, where the solution is no longer determined (a division by a rounding residue), not
near-singular ones; keeping clear of those is the workspace limits' job (``det_jx_min``,
``det_jtheta_min``, the passive-angle limits). A relative 1e-12 is about 4500 ulps of the scale:
below it the quantity is rounding noise. ``DET_JLEG_TOL`` is looser, 1e-9, because
:func:`joint_motion` solves with det J_leg twice (the rates, then the accelerations from a drift
quadratic in the rates), each solve amplifying rounding by about scale/det: at 1e-9 the rates
already carry relative errors of order 1e9·ε ≈ 2e-7, and the accelerations more. The generic
solver (:mod:`delta_pin.dynamics.closed_loop`) serves any model, so its limits are its own
parameters (``rank_tol``, and ``cond_max``, which it checks by the same test).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .errors import (
    InvalidParametersError,
    UnreachableError,
    as_float_array,
    check_batch,
    check_nonsingular,
    format_point,
    singular_mask,
)
from .params import DeltaParams

J_THETA_TOL = 1e-12
"""|J_θ,i| ≤ J_THETA_TOL·L1 is singular (see the module's table)."""
DET_JX_TOL = 1e-12
"""|det J_x| ≤ DET_JX_TOL is singular (J_x's rows are unit vectors: no scale)."""
DET_JLEG_TOL = 1e-9
"""|det J_leg| ≤ DET_JLEG_TOL·L1·L2² is a serial singularity of the leg."""
PASSIVE_GRAM_TOL = 1e-12
"""A leg's passive columns are singular when the determinant of their Gram matrix is ≤ PASSIVE_GRAM_TOL·L2⁴."""
COLLINEAR_TOL = 1e-12
"""The three sphere centres are collinear when the third is within COLLINEAR_TOL·L2 of the others' line."""


# ---------------------------------------------------------------------------- frames
def leg_lengths(params: DeltaParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-leg L1, L2, RA, RB [m], each (3,) (leg order): what every formula here uses."""
    return (params.leg_array("L1"), params.leg_array("L2"), params.leg_array("RA"), params.leg_array("RB"))


def _leg_floats(params: DeltaParams) -> list[tuple[float, float, float, float]]:
    """(L1, L2, RA, RB) of each leg as Python floats, for the scalar expressions that must round as before."""
    return [(leg.L1, leg.L2, leg.RA, leg.RB) for leg in params.legs]


def forearm_length_product(params: DeltaParams) -> float:
    """L2_1·L2_2·L2_3 [m³]: det[s_1 s_2 s_3] = (Π L2_i)·det J_x for the forearm vectors s_i (L2³ for a symmetric
    robot), the scale of Methods A and B's det J_x check."""
    l2 = params.leg_array("L2").tolist()
    return params.L2**3 if params.is_symmetric else l2[0] * l2[1] * l2[2]


def _lengths_text(values: np.ndarray) -> str:
    """One length [m] if the legs share it, else the three."""
    items = [f"{v:.6g}" for v in values.tolist()]
    return items[0] if len(set(items)) == 1 else "/".join(items)


def leg_axes(params: DeltaParams) -> tuple[np.ndarray, np.ndarray]:
    """Outward vectors ``u`` and shaft directions ``w`` of the three legs, each (3, 3) [row = leg]."""
    phi = np.asarray(params.motor_azimuths, dtype=float)
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=1)
    w = np.stack([-np.sin(phi), np.cos(phi), np.zeros(3)], axis=1)
    return u, w


def arm_plane_components(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Leg-frame components of the arm-plane direction g(angle) = cos·u + sin·d (d = −ẑ) and of g′ = dg/d(angle).

    In the leg frame (u_i, w_i, ẑ) neither has a w component: g = (cos, 0, −sin), g′ = (−sin, 0, −cos).
    The one definition of g and g′: the arm is L1·g(θ1), the forearm's arm-plane part g(θ1 + θ2).

    Returns:
        g_u, g_z, g′_u, g′_z [1], each shaped like ``angle`` [rad].
    """
    c, s = np.cos(angle), np.sin(angle)
    return c, -s, -s, -c


def arm_plane_vectors(params: DeltaParams, angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """g(angle) and g′(angle) of :func:`arm_plane_components` as world vectors [1]: (..., 3 legs) → 2 × (..., 3, 3)."""
    u, _ = leg_axes(params)
    g_u, g_z, gp_u, gp_z = arm_plane_components(angle)
    g, gp = g_u[..., None] * u, gp_u[..., None] * u  # u has no z component: the z column is g_z alone
    g[..., 2], gp[..., 2] = g_z, gp_z
    return g, gp


def _batch(x: object, name: str, samples: int | None = None) -> tuple[np.ndarray, bool]:
    """``x`` (3,) or (N, 3) as an (N, 3) float array and whether it was a single sample.

    Args:
        samples: the N another argument of the call has, which ``x`` must match (``None``: any N).

    Raises:
        InvalidParametersError: not an array of real numbers, another shape, or another N.
        UnreachableError: a NaN or ±inf, naming the first such sample (no configuration is there).
    """
    arr, single = check_batch(x, name, samples=samples, finite=False)
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise UnreachableError(f"{name} has a non-finite value at sample {bad}: {arr[bad]}", arr[bad], None, bad)
    return arr, single


def _sample_times(times: object, samples: int) -> np.ndarray | None:
    """Optional sample times [s] (N,) for error messages, checked against the N samples."""
    if times is None:
        return None
    t = as_float_array(times, "times")
    if t.shape != (samples,):
        raise InvalidParametersError(f"times must have shape ({samples},) like the samples, got {t.shape}",
                                     "times", times)
    return t


def _out(x: np.ndarray, single: bool) -> np.ndarray:
    return x[0] if single else x


def elbow_positions(params: DeltaParams, theta: ArrayLike) -> np.ndarray:
    """Elbow centres ``E_i`` [m] for motor angles ``theta`` [rad]: (N, 3) → (N, 3, 3)."""
    theta, single = _batch(theta, "theta")
    u, _ = leg_axes(params)
    l1, _, ra, _ = leg_lengths(params)
    radial = ra + l1 * np.cos(theta)  # (N, 3)
    e = radial[:, :, None] * u[None, :, :]
    e[:, :, 2] -= l1 * np.sin(theta)
    return _out(e, single)


Components = tuple[np.ndarray, np.ndarray, np.ndarray]
"""A stack of leg vectors as its x, y, z components, each (N, 3) (sample, leg)."""


@dataclass(frozen=True)
class ClosureTerms:
    """The closure algebra of Methods A and B: s_i = P_i − E_i, E'_i = ∂E_i/∂θ_i and E''_i, N samples.

    Attributes:
        s: forearm vectors [m] (length L2 on a closed loop), as x, y, z components, each (N, 3).
        e1, e2: first and second derivatives of the elbow E_i with respect to θ_i [m/rad, m/rad²],
            the same way (E_i = RA·u_i + L1·g(θ_i), so E' = L1·g′ and E'' = −L1·g).
        cos: cos θ_i (N, 3), which the gravity moments need.

    Component arrays, not (N, 3, 3) stacks: Method A is all dot products of leg vectors, and
    elementwise products of (N, 3) arrays are its fastest form in numpy; :meth:`vectors` stacks
    them for Method B's matrix algebra. One cos/sin of θ for all of it (a hot path).
    """

    s: Components
    e1: Components
    e2: Components
    cos: np.ndarray

    def vectors(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, E', E'' as (N, 3, 3) stacks (sample, leg, xyz)."""
        s, e1, e2 = (np.stack(x, axis=-1) for x in (self.s, self.e1, self.e2))
        return s, e1, e2


def closure_terms(params: DeltaParams, p: np.ndarray, theta: np.ndarray) -> ClosureTerms:
    """:class:`ClosureTerms` at platform positions p (N, 3) [m] and motor angles θ (N, 3) [rad].

    Equal to :func:`forearm_vectors` and to the derivatives of :func:`elbow_positions` (tested),
    computed without their intermediate broadcasts.
    """
    u, _ = leg_axes(params)
    l1, _, ra, rb = leg_lengths(params)
    g_u, g_z, gp_u, gp_z = arm_plane_components(theta)
    lg_u, lg_z, lgp_u, lgp_z = (l1 * x for x in (g_u, g_z, gp_u, gp_z))
    radial = rb - ra - lg_u  # s along u_i: RB − (RA + L1 cos θ)
    return ClosureTerms(
        s=(p[:, :1] + radial * u[:, 0], p[:, 1:2] + radial * u[:, 1], p[:, 2:3] - lg_z),
        e1=(lgp_u * u[:, 0], lgp_u * u[:, 1], lgp_z),  # E' = L1·g′(θ)
        e2=(-lg_u * u[:, 0], -lg_u * u[:, 1], -lg_z),  # E'' = −L1·g(θ)
        cos=g_u,
    )


def solve_columns(c: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``[c_0 c_1 c_2]·x = rhs`` for stacks of 3 × 3 systems given by their columns, (N, 3, 3) × (N, 3).

    Cramer's rule with cross products (rows of the inverse are c_j × c_k / det): several times
    faster than a batched LU for 3 × 3, and exact to rounding for the well-conditioned systems here.

    Returns:
        x (N, 3) and det (N,).
    """
    r0, r1, r2 = np.cross(c[:, 1], c[:, 2]), np.cross(c[:, 2], c[:, 0]), np.cross(c[:, 0], c[:, 1])
    det = np.einsum("ij,ij->i", c[:, 0], r0)
    x = np.stack([np.einsum("ij,ij->i", r, rhs) for r in (r0, r1, r2)], axis=1) / det[:, None]
    return x, det


def solve_rows(rows: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``A·x = rhs`` for stacks of 3 × 3 matrices given by their rows a_i, (N, 3, 3) × (N, 3).

    The columns of A⁻¹ are (a_j × a_k)/det A, so x = Σ_i rhs_i·(a_j × a_k)/det A.

    Returns:
        x (N, 3) and det (N,); rows of x with det = 0 are not finite.
    """
    c0, c1, c2 = np.cross(rows[:, 1], rows[:, 2]), np.cross(rows[:, 2], rows[:, 0]), np.cross(rows[:, 0], rows[:, 1])
    det = np.einsum("ij,ij->i", rows[:, 0], c0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (rhs[:, :1] * c0 + rhs[:, 1:2] * c1 + rhs[:, 2:3] * c2) / det[:, None]
    return x, det


# ---------------------------------------------------------------------------- IK / FK
def inverse_kinematics(params: DeltaParams, p: ArrayLike, *, times: ArrayLike | None = None) -> np.ndarray:
    """Motor angles θ [rad] (elbow-out branch) for platform positions ``p`` [m].

    Args:
        p: (3,) or (N, 3) platform centre positions [m].
        times: optional (N,) sample times [s], only used to name the offending time in errors.

    Returns:
        (3,) or (N, 3) motor angles in (−π, π].

    Raises:
        UnreachableError: naming the first unreachable point and its leg.
    """
    p, single = _batch(p, "platform position")
    times = _sample_times(times, len(p))
    theta, closes = inverse_kinematics_masked(params, p)
    if not np.all(closes):
        i, leg = np.argwhere(~closes)[0]
        when = "" if times is None else f" at t = {float(np.asarray(times)[i]):.6g} s"
        raise UnreachableError(
            f"platform position {format_point(p[i])} m{when} is out of reach of leg {leg + 1}: "
            f"the forearm (L2 = {params.legs[leg].L2} m) cannot span the gap to the elbow circle",
            p[i], int(leg) + 1, int(i), None if times is None else float(np.asarray(times)[i]),
        )
    return _out(theta, single)


def inverse_kinematics_masked(params: DeltaParams, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elbow-out IK of a batch that flags unreachable legs instead of raising (the one IK implementation).

    :func:`inverse_kinematics` is this plus the error; callers that expect unreachable points
    (workspace membership, error messages) use the mask directly.

    Args:
        p: (N, 3) platform centre positions [m] (a batch: a single point is ``p[None]``).

    Returns:
        theta: (N, 3) motor angles [rad] in (−π, π], NaN where a leg cannot close.
        closes: (N, 3) bool, True where leg i's loop closes at sample n.
    """
    u, w = leg_axes(params)
    legs = _leg_floats(params)
    l1, _, ra, rb = leg_lengths(params)
    # A point farther from the base than every joint can reach (|P − A| ≤ L1 + L2) closes no loop: left
    # out before any squaring, so that a huge coordinate (1e300 m) cannot overflow; NaN counts as far.
    reach = max(ra_ + rb_ + l1_ + l2_ for l1_, l2_, ra_, rb_ in legs)
    far = ~(np.max(np.abs(p), axis=1, initial=0.0) <= 2.0 * reach)
    if np.any(far):
        p = np.where(far[:, None], 0.0, p)
    # Leg-local coordinates of P_i − A_i: c along u, y along w, z vertical.
    c = p @ u.T + (rb - ra)  # (N, 3)
    y = p @ w.T
    z = p[:, 2:3]
    a = -2.0 * l1 * c
    b = 2.0 * l1 * np.broadcast_to(z, c.shape)
    rhs = np.array([l2_**2 - l1_**2 for l1_, l2_, _, _ in legs]) - c**2 - y**2 - z**2
    disc = a**2 + b**2 - rhs**2
    closes = disc >= 0.0
    phi0 = np.arctan2(b, a)
    delta = np.arctan2(np.sqrt(np.where(closes, disc, np.nan)), rhs)
    # Of θ = φ0 ± δ the elbow-out solution has the larger cos θ (elbow farther from the axis);
    # cos(φ0 + δ) − cos(φ0 − δ) = −2 sin φ0 sin δ with sin δ ≥ 0 and sign(sin φ0) = sign(b).
    theta = np.where(b <= 0.0, phi0 + delta, phi0 - delta)
    if np.any(far):
        closes &= ~far[:, None]
        theta = np.where(far[:, None], np.nan, theta)
    return _wrap(theta), closes


def forward_kinematics(params: DeltaParams, theta: ArrayLike) -> np.ndarray:
    """Platform position p [m] for motor angles θ [rad]: the three-sphere intersection below the base.

    Args:
        theta: (3,) or (N, 3) motor angles [rad].

    Returns:
        (3,) or (N, 3) platform positions [m].

    Raises:
        UnreachableError: the three spheres do not meet (the loops cannot close).
        SingularConfigurationError: the sphere centres are collinear.
    """
    theta, single = _batch(theta, "motor angles")
    p, _, apart, spread, limit = trilaterate(sphere_centres(params, theta), params.leg_array("L2"))
    check_nonsingular(spread, limit, lambda k, _, value: (
        f"motor angles {format_point(theta[k])} rad put the three sphere centres on a line; forward kinematics "
        f"is singular (the third centre is {value:.3g} m from the line of the others, limit {limit:.3g} m)"))
    if np.any(apart):
        k = int(np.argmax(apart))
        raise UnreachableError(
            f"motor angles {format_point(theta[k])} rad cannot close the loops: the forearm spheres "
            f"(radius {_lengths_text(params.leg_array('L2'))} m) do not meet",
            theta[k], None, k,
        )
    return _out(p, single)


def forward_kinematics_masked(params: DeltaParams, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """FK of a batch that flags instead of raising (same implementation as :func:`forward_kinematics`).

    Args:
        theta: (N, 3) motor angles [rad] (a batch: a single set is ``theta[None]``).

    Returns:
        p: (N, 3) platform positions [m], NaN where the loops cannot close.
        closes: (N,) bool, True where the three spheres meet (and their centres are not collinear).
    """
    p, collinear, apart, _, _ = trilaterate(sphere_centres(params, theta), params.leg_array("L2"))
    return p, ~(collinear | apart)


def sphere_centres(params: DeltaParams, theta: np.ndarray) -> np.ndarray:
    """Centres ``C_i = E_i − RB_i·u_i`` [m] of the spheres (radius L2_i) the platform centre lies on.

    Args:
        theta: (N, 3) motor angles [rad].

    Returns:
        (N, 3, 3) centres [m] (sample, leg, xyz).
    """
    u, _ = leg_axes(params)
    return elbow_positions(params, theta) - (params.leg_array("RB")[:, None] * u)[None]


class Trilateration(NamedTuple):
    """The lower intersection of three spheres (:func:`trilaterate`)."""

    p: np.ndarray  # (N, 3) [m], NaN rows where there is no solution
    collinear: np.ndarray  # (N,) bool: the centres are on a line (singular_mask(spread, limit))
    apart: np.ndarray  # (N,) bool: the spheres do not meet
    spread: np.ndarray  # (N,) [m] the third centre's distance from the line of the first two (0 if those coincide)
    limit: float  # [m] COLLINEAR_TOL × the spheres' largest radius (L2)


def trilaterate(centres: np.ndarray, radii: np.ndarray) -> Trilateration:
    """Lower intersection of three spheres of radii ``radii`` (3,) [m] about ``centres`` (N, 3, 3).

    In the frame of the centres (C1 at the origin, C2 on x at distance d, C3 in the xy plane at (i, j)):
    x = (d² + r1² − r2²)/(2d), y = (r1² − r3² + i² + j² − 2ix)/(2j), z = ±√(r1² − x² − y²), exact for any
    radii; with equal radii (a symmetric robot) x = d/2 and the r² terms drop, the formulas as before.
    """
    r1, r2, r3 = (float(r) for r in radii)
    radius = max(r1, r2, r3)
    equal = r1 == r2 == r3
    c1, c2, c3 = centres[:, 0], centres[:, 1], centres[:, 2]
    d12 = c2 - c1
    d = np.linalg.norm(d12, axis=1)
    d13 = c3 - c1
    ex = d12 / np.where(d > 0.0, d, 1.0)[:, None]
    i = np.einsum("ij,ij->i", ex, d13)
    ey_raw = d13 - i[:, None] * ex
    j = np.linalg.norm(ey_raw, axis=1)
    limit = COLLINEAR_TOL * radius
    spread = np.where(singular_mask(d, limit), 0.0, j)  # two coincident centres are on a line with any third
    collinear = singular_mask(spread, limit)
    ey = ey_raw / np.where(collinear, 1.0, j)[:, None]
    ez = np.cross(ex, ey)
    if equal:
        x = d / 2.0
        y = (i**2 + j**2 - 2.0 * i * x) / (2.0 * np.where(collinear, 1.0, j))
    else:
        x = (d**2 + (r1**2 - r2**2)) / (2.0 * np.where(d > 0.0, d, 1.0))
        y = ((r1**2 - r3**2) + i**2 + j**2 - 2.0 * i * x) / (2.0 * np.where(collinear, 1.0, j))
    h2 = r1**2 - x**2 - y**2
    apart = ~collinear & (h2 < 0.0)
    h = np.sqrt(np.where(collinear | apart, np.nan, h2))
    side = np.where(ez[:, 2] > 0.0, -1.0, 1.0)  # the intersection with the lower z
    p = c1 + x[:, None] * ex + y[:, None] * ey + (side * h)[:, None] * ez
    # One Newton step on |p − C_i|² = r² recovers the digits the algebra above loses.
    solved = np.flatnonzero(~(collinear | apart))
    diff = p[solved, None, :] - centres[solved]
    resid = np.einsum("nij,nij->ni", diff, diff) - (radius**2 if equal else np.array([r1**2, r2**2, r3**2]))
    step, det = solve_rows(2.0 * diff, resid)
    # Not a singularity check (nothing is rejected): near det = 0 the step is unreliable, so it is skipped.
    ok = np.abs(det) > 1e-9 * radius**3
    p[solved[ok]] -= step[ok]
    return Trilateration(p, collinear, apart, spread, limit)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Wrap angles to (−π, π]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


# ---------------------------------------------------------------------------- passive angles, Jacobians
def forearm_vectors(params: DeltaParams, p: ArrayLike, theta: ArrayLike) -> np.ndarray:
    """Forearm vectors ``s_i = P_i − E_i`` [m] (length L2 on a closed loop): (N, 3) × (N, 3) → (N, 3, 3)."""
    p, single = _batch(p, "platform position")
    theta, _ = _batch(theta, "motor angles", len(p))
    u, _ = leg_axes(params)
    return _out(p[:, None, :] + (params.leg_array("RB")[:, None] * u)[None] - elbow_positions(params, theta), single)


def forearm_directions(params: DeltaParams, p: ArrayLike, theta: ArrayLike) -> np.ndarray:
    """Unit forearm vectors ``f_i = s_i/|s_i|``: (N, 3) × (N, 3) → (N, 3, 3)."""
    s = forearm_vectors(params, p, theta)
    return s / np.linalg.norm(s, axis=-1, keepdims=True)


def passive_angles(params: DeltaParams, p: ArrayLike, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Passive angles θ2 (signed elbow angle) and θ3 (forearm to shaft), each (N, 3) [rad].

    θ2 ∈ (−π, π] is measured from the arm to the forearm's projection on the arm plane, positive
    in the sense of θ1; θ3 ∈ [0, π] is the angle between the forearm and the shaft direction w.
    """
    p, single = _batch(p, "platform position")
    theta, _ = _batch(theta, "motor angles", len(p))
    u, w = leg_axes(params)
    f = forearm_directions(params, p, theta)
    fu = np.einsum("nij,ij->ni", f, u)
    fw = np.einsum("nij,ij->ni", f, w)
    fd = -f[:, :, 2]
    theta3 = np.arctan2(np.hypot(fu, fd), fw)
    theta2 = _wrap(np.arctan2(fd, fu) - theta)
    return _out(theta2, single), _out(theta3, single)


def jacobians(params: DeltaParams, p: ArrayLike, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Method A's Jacobians of ``J_x·v = J_θ·θ̇``.

    Returns:
        J_x: (N, 3, 3) [1], row i the unit forearm vector f_i (the thesis's rows in the global frame).
        J_theta: (N, 3) [m], the diagonal ``L1_i·sin θ2i·sin θ3i``.
    """
    p, single = _batch(p, "platform position")
    theta, _ = _batch(theta, "motor angles", len(p))
    theta2, theta3 = passive_angles(params, p, theta)
    f = forearm_directions(params, p, theta)
    j_theta = params.leg_array("L1") * np.sin(theta2) * np.sin(theta3)
    return _out(f, single), _out(j_theta, single)


def motor_velocity(params: DeltaParams, p: ArrayLike, theta: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Motor rates θ̇ = J_θ⁻¹·J_x·v [rad/s] for platform velocity v [m/s], (N, 3)."""
    v, single = _batch(v, "platform velocity")
    j_x, j_theta = jacobians(params, _batch(p, "platform position", len(v))[0], theta)
    check_j_theta(params, j_theta)
    return _out(np.einsum("nij,nj->ni", j_x, v) / j_theta, single)


def check_j_theta(params: DeltaParams, j_theta: np.ndarray, name: str = "J_θ",
                  per_metre: float | np.ndarray = 1.0) -> None:
    """Raise :class:`SingularConfigurationError` where a J_θ diagonal entry is singular (``J_THETA_TOL``).

    Args:
        j_theta: (N, 3) values proportional to J_θ's diagonal, ``per_metre`` × J_θ [m] (Methods A and
            B check s_i·E'_i = L2_i·J_θ,i directly: ``per_metre`` = the legs' L2, (3,)).
        name: the matrix named in the message.
    """
    limit = J_THETA_TOL * params.leg_array("L1")  # per leg (3,)
    scale = np.broadcast_to(np.asarray(per_metre, dtype=float), (3,))

    def message(k: int, leg: int | None, value: float) -> str:
        i = leg or 0
        where = "" if leg is None else f"leg {leg + 1}: "
        return f"{name} is singular at sample {k} ({where}|J_θ| = {abs(value) / scale[i]:.3g} m ≤ {limit[i]:.3g} m)"

    check_nonsingular(j_theta, limit * scale, message)


def check_det_jx(det_jx: np.ndarray, subject: str = "J_x is singular", per_unit: float = 1.0) -> None:
    """Raise :class:`SingularConfigurationError` where det J_x (N,) is singular (``DET_JX_TOL``).

    Args:
        det_jx: (N,) values proportional to det J_x, ``per_unit`` × det J_x (Methods A and B check
            det[s_i] = L2³·det J_x: ``per_unit = L2³``).
        subject: the message's opening (the structured solver's: "the forearm directions are coplanar").
    """
    check_nonsingular(det_jx, DET_JX_TOL * per_unit, lambda k, _, value: (
        f"{subject} at sample {k} (det J_x = {value / per_unit:.3g}, |det J_x| ≤ {DET_JX_TOL:.3g})"))


# ---------------------------------------------------------------------------- full joint motion
@dataclass(frozen=True)
class JointMotion:
    """Positions, velocities and accelerations of every joint of the open-chain model.

    Attributes (N samples):
        p, v, a: (N, 3) platform position [m], velocity [m/s], acceleration [m/s²].
        q, qd, qdd: (N, 3, 3) leg joints [rad, rad/s, rad/s²], indexed (sample, leg, joint) with
            joint 0 = motor θ1, 1 = elbow_a θ2, 2 = elbow_b β = π/2 − θ3.
    """

    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @property
    def theta(self) -> np.ndarray:
        """Motor angles θ1i [rad], (N, 3)."""
        return self.q[:, :, 0]

    @property
    def theta_dot(self) -> np.ndarray:
        """Motor rates [rad/s], (N, 3)."""
        return self.qd[:, :, 0]

    @property
    def theta_ddot(self) -> np.ndarray:
        """Motor accelerations [rad/s²], (N, 3)."""
        return self.qdd[:, :, 0]

    def __len__(self) -> int:
        return self.p.shape[0]


def joint_motion(params: DeltaParams, p: ArrayLike, v: ArrayLike | None = None, a: ArrayLike | None = None, *,
                 times: ArrayLike | None = None) -> JointMotion:
    """All joint positions, velocities and accelerations for a platform motion.

    Velocities and accelerations satisfy the closure constraints exactly: each leg's tip moves
    with the platform (``J_leg·q̇_leg = v`` and ``J_leg·q̈_leg + J̇_leg·q̇_leg = a``).

    Args:
        p, v, a: (N, 3) platform position [m], velocity [m/s] (default 0), acceleration [m/s²] (default 0).
        times: optional (N,) sample times [s] for error messages.

    Raises:
        UnreachableError: a point is out of reach.
        SingularConfigurationError: a leg is at a serial singularity (its 3×3 Jacobian is singular).
    """
    p, _ = _batch(p, "platform position")
    # v and a must have p's samples: a single (3,) v or a is not broadcast over a batch of p
    v = np.zeros_like(p) if v is None else _batch(v, "platform velocity", len(p))[0]
    a = np.zeros_like(p) if a is None else _batch(a, "platform acceleration", len(p))[0]
    theta1 = inverse_kinematics(params, p, times=times)
    theta2, theta3 = passive_angles(params, p, theta1)
    beta = 0.5 * np.pi - theta3
    psi = theta1 + theta2
    _, w = leg_axes(params)
    l1, l2 = params.leg_array("L1")[:, None], params.leg_array("L2")[:, None]  # (leg, 1) against (N, leg, xyz)
    cb, sb = np.cos(beta)[..., None], np.sin(beta)[..., None]
    g_theta1, gp_theta1 = arm_plane_vectors(params, theta1)  # (N, leg, xyz)
    g_psi, gp_psi = arm_plane_vectors(params, psi)
    f = cb * g_psi + sb * w[None]
    # Tip position relative to the shaft in reduced coordinates r = (θ1, ψ, β); columns ∂P/∂r.
    # Columns of the leg's Jacobian ∂P/∂r, each (N, leg, xyz). The 3 × 3 systems are solved by Cramer's
    # rule: the rows of the inverse are (c_j × c_k)/det, several times cheaper than a batched LU.
    c0, c1, c2 = l1 * gp_theta1, l2 * cb * gp_psi, l2 * (-sb * g_psi + cb * w[None])
    inv_rows = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=-2)  # (N, leg, r, xyz)·det
    det = np.einsum("nlx,nlx->nl", c0, inv_rows[..., 0, :])
    limit = np.array([DET_JLEG_TOL * l1_ * l2_**2 for l1_, l2_, _, _ in _leg_floats(params)])
    check_nonsingular(det, limit, lambda k, leg, value: (
        f"leg {(leg or 0) + 1} is at a serial singularity at platform position {format_point(p[k])} m "
        f"(|det J_leg| = {abs(value):.3g} m³ ≤ {limit[leg or 0]:.3g} m³)"))
    rd = np.einsum("nlrx,nx->nlr", inv_rows, v) / det[..., None]
    t1d, psid, bd = rd[..., 0, None], rd[..., 1, None], rd[..., 2, None]
    drift = (-l1 * t1d**2 * g_theta1
             + l2 * (-cb * g_psi * psid**2 - 2.0 * sb * gp_psi * psid * bd - f * bd**2))
    rdd = np.einsum("nlrx,nlx->nlr", inv_rows, a[:, None, :] - drift) / det[..., None]
    q = np.stack([theta1, theta2, beta], axis=-1)
    qd = np.stack([rd[..., 0], rd[..., 1] - rd[..., 0], rd[..., 2]], axis=-1)
    qdd = np.stack([rdd[..., 0], rdd[..., 1] - rdd[..., 0], rdd[..., 2]], axis=-1)
    return JointMotion(p=p, v=v, a=a, q=q, qd=qd, qdd=qdd)


def forearm_tips(params: DeltaParams, q: np.ndarray) -> np.ndarray:
    """Forearm tip positions [m] of the open chains for leg joint angles ``q`` (N, leg, joint) → (N, 3, 3).

    The chain the URDF and the MJCF build: shaft ``A_i = RA·u_i``, arm ``L1·g(θ1)``, forearm
    ``L2·(cos β·g(ψ) + sin β·w_i)`` with ψ = θ1 + θ2 (joint order as in :class:`JointMotion`). On a
    closed loop the tip sits on its platform socket; for a simulated state :func:`closure_gaps` is
    the closure error, evaluated for a whole run at once instead of one engine call per step.
    """
    q = np.asarray(q, dtype=float)
    u, w = leg_axes(params)
    theta1, psi, beta = q[..., 0], q[..., 0] + q[..., 1], q[..., 2]
    g_theta1, g_psi = arm_plane_vectors(params, theta1)[0], arm_plane_vectors(params, psi)[0]
    l1, l2, ra, _ = (x[:, None] for x in leg_lengths(params))
    return (ra * u + l1 * g_theta1
            + l2 * (np.cos(beta)[..., None] * g_psi + np.sin(beta)[..., None] * w))


def closure_gaps(params: DeltaParams, q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Forearm tip minus platform socket ``P_tip,i − (p + RB_i·u_i)`` [m], (N, leg, xyz).

    Args:
        q: (N, 3, 3) leg joint angles [rad] (sample, leg, joint); p: (N, 3) platform positions [m].
    """
    u, _ = leg_axes(params)
    return forearm_tips(params, q) - (np.asarray(p, dtype=float)[:, None, :] + params.leg_array("RB")[:, None] * u)
