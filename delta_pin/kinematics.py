"""Closed-form kinematics of the rotary delta, vectorized over samples.

Conventions (the project's, see ``docs/concepts/conventions.md``):

* Global frame: origin at the centre of the base plane, z up; the platform works at z < 0.
* Leg i has the outward unit vector ``u_i = (cos φ_i, sin φ_i, 0)``, the shaft direction
  ``w_i = ẑ × u_i`` and the downward vector ``d = −ẑ``. Its arm turns about ``w_i``; the arm
  direction is ``g(θ1) = cos θ1·u_i + sin θ1·d``, so ``θ1 > 0`` moves the arm tip down.
* Elbow ``E_i = RA_i·u_i + L1_i·g(θ1i)``; platform joint ``P_i = p + RB_i·u_i``; closure ``|P_i − E_i| = L2_i``.
  Every length is leg i's own (``DeltaParams.leg_arrays``, the robot's per-leg arrays made once and read by
  every function here; the scalar field for a symmetric robot, where every result is bit for bit what the
  scalar formulas give: elementwise products with a (3,) array of equal values round like those with the scalar).
* Passive angles (Tsai's convention, as the thesis's Method A uses them): the forearm unit
  vector is ``f_i = sin θ3i·g(θ1i + θ2i) + cos θ3i·w_i``: θ3 is the forearm's angle to the
  shaft direction, θ2 the signed angle from the arm to the forearm's projection on the arm plane.
* Open-chain joints of a leg: the motor (θ1, about w), ``elbow_a`` (θ2, about w) and
  ``elbow_b`` (β = π/2 − θ3, about the arm-plane normal of the rotated frame): the exact
  equivalent of the parallelogram for a translating platform.

Shapes: a single point is ``(3,)``, a batch ``(N, 3)``; per-leg quantities are ``(N, 3)``
with the leg axis last, or ``(N, 3, 3)`` (sample, leg, xyz) for vectors.

Assembly branch: for given motor angles the platform centre is one of the two intersections of the
three forearm spheres (centres C_i = E_i − RB_i·u_i, radii L2_i), mirror images in the plane of the
centres. :func:`forward_kinematics` returns the lower one (the working branch, below that plane);
:func:`inverse_kinematics` returns the elbow-out motor angles and refuses a point that forward
kinematics would not give back for them: one on the upper branch (:class:`~delta_pin.errors.AssemblyBranchError`,
with its height above the plane and the mirror point) or one at the parallel singularity where the
branches meet. So every point inverse kinematics accepts comes back through forward kinematics (to
≤ κ(J_x)·ε·L2: below 1e-9 m for L2 ≤ 4 m; a property test checks it on random geometries).

Singularity tests: condition numbers, not determinants (:mod:`delta_pin.conditioning` has the table
and the measurements). A linear system with condition number κ is solved to a relative error of about
κ·ε, whatever the robot's size; the package refuses κ ≥ ``COND_MAX`` = 1e6 (it accepts losing 6 of
the 16 digits, so every answer keeps ≥ 9) for J_x, and κ ≥ ``SERIAL_COND_MAX`` = 1e3 (the same 6
digits: the error there is κ²·ε, the motor angles of inverse kinematics already carrying κ·ε) for
J_θ and the legs' Jacobians near a serial singularity. Two guards remain that are not conditioning
tests but keep a division defined: ``COLLINEAR_TOL`` (forward kinematics' frame needs the sphere
centres off a line) and ``DET_JX_TOL`` (the simulation's per-tick guard, :mod:`delta_pin.sim.tick_dynamics`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .conditioning import (
    COND_MAX,
    SERIAL_COND_MAX,
    AssemblyBranch,
    Components,
    check_j_theta,
    forearm_assembly,
    inverse_condition,
    solve_rows,
)
from .errors import (
    AssemblyBranchError,
    InvalidParametersError,
    SingularConfigurationError,
    UnreachableError,
    as_float_array,
    check_batch,
    check_conditioned,
    format_point,
    singular_mask,
)
from .params import DeltaParams

DET_JX_TOL = 1e-12
"""|det J_x| ≤ DET_JX_TOL: the simulation's per-tick division guard (the library's test is κ(J_x) ≥ COND_MAX)."""
COLLINEAR_TOL = 1e-12
"""The three sphere centres are collinear when the third is within COLLINEAR_TOL·L2 of the others' line."""


# ---------------------------------------------------------------------------- frames
def leg_lengths(params: DeltaParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-leg L1, L2, RA, RB [m], each (3,) (leg order, read-only: :attr:`DeltaParams.leg_arrays`)."""
    legs = params.leg_arrays
    return legs.L1, legs.L2, legs.RA, legs.RB


def _lengths_text(values: np.ndarray) -> str:
    """One length [m] if the legs share it, else the three."""
    items = [f"{v:.6g}" for v in values.tolist()]
    return items[0] if len(set(items)) == 1 else "/".join(items)


def leg_axes(params: DeltaParams) -> tuple[np.ndarray, np.ndarray]:
    """Outward vectors ``u`` and shaft directions ``w`` of the three legs, each (3, 3) [row = leg] (read-only:
    :attr:`DeltaParams.leg_arrays`)."""
    legs = params.leg_arrays
    return legs.u, legs.w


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
    u = params.leg_arrays.u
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
    legs = params.leg_arrays
    radial = legs.RA + legs.L1 * np.cos(theta)  # (N, 3)
    e = radial[:, :, None] * legs.u[None, :, :]
    e[:, :, 2] -= legs.L1 * np.sin(theta)
    return _out(e, single)


# ---------------------------------------------------------------------------- IK / FK
def inverse_kinematics(params: DeltaParams, p: ArrayLike, *, times: ArrayLike | None = None) -> np.ndarray:
    """Motor angles θ [rad] (elbow-out) for platform positions ``p`` [m] that forward kinematics returns.

    Args:
        p: (3,) or (N, 3) platform centre positions [m].
        times: optional (N,) sample times [s], only used to name the offending time in errors.

    Returns:
        (3,) or (N, 3) motor angles in (−π, π]; :func:`forward_kinematics` of them gives ``p`` back.

    Raises (naming the first refused sample):
        UnreachableError: a leg cannot close its loop at the point (naming the leg).
        AssemblyBranchError: the point is on the upper assembly branch (above the plane of the sphere
            centres of its motor angles): forward kinematics would return its mirror image.
        SingularConfigurationError: the point is at the parallel singularity where the two branches
            meet, κ(J_x) ≥ ``COND_MAX`` (see the module docstring).
    """
    p, single = _batch(p, "platform position")
    times = _sample_times(times, len(p))
    theta, closes = inverse_kinematics_masked(params, p)
    refused = inverse_kinematics_refusals(params, p, theta, closes)
    bad = refused.unreachable | refused.singular | refused.upper
    if np.any(bad):
        i = int(np.argmax(bad))
        t_i = None if times is None else float(times[i])
        when = f" at t = {t_i:.6g} s" if t_i is not None else f" (sample {i})" if len(p) > 1 else ""
        where = f"platform position {format_point(p[i])} m{when}"
        if refused.unreachable[i]:
            leg = int(np.argmax(~closes[i]))
            raise UnreachableError(
                f"{where} is out of reach of leg {leg + 1}: the forearm (L2 = {params.legs[leg].L2} m) cannot span "
                "the gap to the elbow circle", p[i], leg + 1, i, t_i)
        branch = refused.branch
        if refused.singular[i]:
            raise SingularConfigurationError(
                f"{where} is at a parallel singularity, where the two assembly branches meet: the forearm "
                f"directions are nearly coplanar (condition number κ(J_x) = {branch.condition[i]:.3g} ≥ "
                f"{COND_MAX:.3g}, the limit)", i, float(branch.condition[i]))
        raise AssemblyBranchError(
            f"{where} is on the upper assembly branch: {branch.height[i]:.6g} m above the plane of the sphere "
            f"centres of its motor angles (the working, lower branch is below it, height < 0), so forward "
            f"kinematics returns its mirror {format_point(branch.mirror[i])} m", p[i], i, t_i,
            float(branch.height[i]), branch.mirror[i])
    return _out(theta, single)


def assembly_branch(params: DeltaParams, p: ArrayLike, theta: ArrayLike) -> AssemblyBranch:
    """The assembly branch of platform positions p (N, 3) [m] with motor angles θ (N, 3) [rad] on closed loops.

    ``height`` < 0: the lower branch, which :func:`forward_kinematics` returns; for ``height`` > 0 it
    returns ``mirror``. det J_x ∝ height, so the branches meet where J_x is singular;
    ``inverse_condition`` = 1/κ_F(J_x) says how near (see :func:`delta_pin.conditioning.forearm_assembly`).
    """
    p, _ = _batch(p, "platform position")
    theta, _ = _batch(theta, "motor angles", len(p))
    return forearm_assembly(params.leg_arrays.L2, p, forearm_components(params, p, theta))


def forearm_components(params: DeltaParams, p: np.ndarray, theta: np.ndarray) -> Components:
    """The forearm vectors s_i = P_i − E_i [m] (:func:`forearm_vectors`) as x, y, z components, each (N, 3)
    (sample, leg), for (N, 3) p [m] and θ [rad]: without the (N, 3, 3) broadcasts (inverse kinematics runs it)."""
    legs = params.leg_arrays
    u, l1 = legs.u, legs.L1
    radial = legs.RB - legs.RA - l1 * np.cos(theta)  # along u_i: RB − (RA + L1 cos θ)
    return p[:, :1] + radial * u[:, 0], p[:, 1:2] + radial * u[:, 1], p[:, 2:3] + l1 * np.sin(theta)


class Refusals(NamedTuple):
    """Why :func:`inverse_kinematics` refuses positions (:func:`inverse_kinematics_refusals`), each (N,) bool."""

    unreachable: np.ndarray  # a leg cannot close its loop
    singular: np.ndarray  # closes, but at the parallel singularity between the branches (κ(J_x) ≥ COND_MAX)
    upper: np.ndarray  # closes, regular, on the upper assembly branch
    branch: AssemblyBranch  # of every sample (meaningless where unreachable)


def inverse_kinematics_refusals(params: DeltaParams, p: np.ndarray, theta: np.ndarray,
                                closes: np.ndarray) -> Refusals:
    """The positions :func:`inverse_kinematics` refuses, from :func:`inverse_kinematics_masked`'s result on p (N, 3)."""
    unreachable = ~np.all(closes, axis=1)
    keep = ~unreachable[:, None]
    p_ok = np.where(keep, p, 0.0)  # the unreachable rows (NaN angles, maybe huge positions) stay out of the algebra
    branch = forearm_assembly(params.leg_arrays.L2, p_ok,
                              forearm_components(params, p_ok, np.where(keep, theta, 0.0)))
    singular = ~unreachable & singular_mask(branch.inverse_condition, 1.0 / COND_MAX)
    return Refusals(unreachable, singular, ~unreachable & ~singular & ~(branch.height < 0.0), branch)


def inverse_kinematics_masked(params: DeltaParams, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elbow-out IK of a batch that flags unreachable legs instead of raising (the one IK implementation).

    :func:`inverse_kinematics` is this plus :func:`inverse_kinematics_refusals` and the errors; callers that
    expect unreachable points (workspace membership, error messages) use the mask directly.

    Args:
        p: (N, 3) platform centre positions [m] (a batch: a single point is ``p[None]``).

    Returns:
        theta: (N, 3) motor angles [rad] in (−π, π], NaN where a leg cannot close.
        closes: (N, 3) bool, True where leg i's loop closes at sample n.
    """
    leg_arrays = params.leg_arrays
    u, w, legs = leg_arrays.u, leg_arrays.w, leg_arrays.lengths
    l1, ra, rb = leg_arrays.L1, leg_arrays.RA, leg_arrays.RB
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
        (3,) or (N, 3) platform positions [m], the lower assembly branch (see the module docstring).

    Raises (naming the first refused sample):
        UnreachableError: the three spheres do not meet (the loops cannot close).
        SingularConfigurationError: the sphere centres are collinear, or the position is at a parallel
            singularity, κ(J_x) ≥ ``COND_MAX`` (rounding would cost more than 6 of its 16 digits).
    """
    theta, single = _batch(theta, "motor angles")
    l2 = params.leg_arrays.L2
    p, collinear, apart, spread, limit = trilaterate(sphere_centres(params, theta), l2)
    solved = ~(collinear | apart)
    rcond = np.zeros(len(p))
    rcond[solved] = forearm_assembly(l2, p[solved],
                                     forearm_components(params, p[solved], theta[solved])).inverse_condition
    ill = solved & singular_mask(rcond, 1.0 / COND_MAX)
    bad = collinear | apart | ill
    if np.any(bad):
        k = int(np.argmax(bad))
        angles = f"motor angles {format_point(theta[k])} rad"
        if collinear[k]:
            raise SingularConfigurationError(
                f"{angles} put the three sphere centres on a line; forward kinematics is singular (the third centre "
                f"is {spread[k]:.3g} m from the line of the others, limit {limit:.3g} m)", k, float(spread[k]))
        if apart[k]:
            raise UnreachableError(f"{angles} cannot close the loops: the forearm spheres (radius "
                                   f"{_lengths_text(l2)} m) do not meet", theta[k], None, k)
        kappa = 1.0 / rcond[k]
        raise SingularConfigurationError(
            f"{angles} are at a parallel singularity: the forearm directions are nearly coplanar (condition number "
            f"κ(J_x) = {kappa:.3g} ≥ {COND_MAX:.3g}, the limit), so the platform position is not determined to "
            "working precision", k, float(kappa))
    return _out(p, single)


def forward_kinematics_masked(params: DeltaParams, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """FK of a batch that flags instead of raising (same implementation as :func:`forward_kinematics`).

    Args:
        theta: (N, 3) motor angles [rad] (a batch: a single set is ``theta[None]``).

    Returns:
        p: (N, 3) platform positions [m], NaN where the loops cannot close.
        closes: (N,) bool, True where the three spheres meet (and their centres are not collinear).
    """
    p, collinear, apart, _, _ = trilaterate(sphere_centres(params, theta), params.leg_arrays.L2)
    return p, ~(collinear | apart)


def sphere_centres(params: DeltaParams, theta: np.ndarray) -> np.ndarray:
    """Centres ``C_i = E_i − RB_i·u_i`` [m] of the spheres (radius L2_i) the platform centre lies on.

    Args:
        theta: (N, 3) motor angles [rad].

    Returns:
        (N, 3, 3) centres [m] (sample, leg, xyz).
    """
    legs = params.leg_arrays
    return elbow_positions(params, theta) - (legs.RB[:, None] * legs.u)[None]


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
    legs = params.leg_arrays
    return _out(p[:, None, :] + (legs.RB[:, None] * legs.u)[None] - elbow_positions(params, theta), single)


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
    j_theta = params.leg_arrays.L1 * np.sin(theta2) * np.sin(theta3)
    return _out(f, single), _out(j_theta, single)


def motor_velocity(params: DeltaParams, p: ArrayLike, theta: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Motor rates θ̇ = J_θ⁻¹·J_x·v [rad/s] for platform velocity v [m/s], (N, 3).

    Raises:
        SingularConfigurationError: a leg near a serial singularity, κ_θ = L1/|J_θ| ≥ ``SERIAL_COND_MAX``.
    """
    v, single = _batch(v, "platform velocity")
    j_x, j_theta = jacobians(params, _batch(p, "platform position", len(v))[0], theta)
    check_j_theta(params, j_theta)
    return _out(np.einsum("nij,nj->ni", j_x, v) / j_theta, single)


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
        UnreachableError: a point is out of reach, or on the upper assembly branch (:func:`inverse_kinematics`).
        SingularConfigurationError: a point at a parallel singularity (:func:`inverse_kinematics`), or a leg
            at a serial singularity: its 3 × 3 Jacobian J_leg has κ_F ≥ ``SERIAL_COND_MAX``.
    """
    p, _ = _batch(p, "platform position")
    # v and a must have p's samples: a single (3,) v or a is not broadcast over a batch of p
    v = np.zeros_like(p) if v is None else _batch(v, "platform velocity", len(p))[0]
    a = np.zeros_like(p) if a is None else _batch(a, "platform acceleration", len(p))[0]
    theta1 = inverse_kinematics(params, p, times=times)
    theta2, theta3 = passive_angles(params, p, theta1)
    beta = 0.5 * np.pi - theta3
    psi = theta1 + theta2
    legs = params.leg_arrays
    w, l1, l2 = legs.w, legs.L1[:, None], legs.L2[:, None]  # (leg, 1) against (N, leg, xyz)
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
    rcond = inverse_condition(det, sum(np.einsum("nlx,nlx->nl", c, c) for c in (c0, c1, c2)),
                              np.einsum("nlrx,nlrx->nl", inv_rows, inv_rows))
    check_conditioned(rcond, SERIAL_COND_MAX, lambda k, leg, kappa: (
        f"leg {(leg or 0) + 1} is at a serial singularity at platform position {format_point(p[k])} m (sample {k}: "
        f"condition number κ(J_leg) = {kappa:.3g} ≥ {SERIAL_COND_MAX:.3g}, the limit)"))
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
    legs = params.leg_arrays
    return forearm_tips(params, q) - (np.asarray(p, dtype=float)[:, None, :] + legs.RB[:, None] * legs.u)
