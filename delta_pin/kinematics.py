"""Closed-form kinematics of the rotary delta, vectorized over samples.

Conventions (the project's, see the README):

* Global frame: origin at the centre of the base plane, z up; the platform works at z < 0.
* Leg i has the outward unit vector ``u_i = (cos φ_i, sin φ_i, 0)``, the shaft direction
  ``w_i = ẑ × u_i`` and the downward vector ``d = −ẑ``. Its arm turns about ``w_i``; the arm
  direction is ``g(θ1) = cos θ1·u_i + sin θ1·d``, so ``θ1 > 0`` moves the arm tip down.
* Elbow ``E_i = RA·u_i + L1·g(θ1i)``; platform joint ``P_i = p + RB·u_i``; closure ``|P_i − E_i| = L2``.
* Passive angles (Tsai's convention, as the thesis's Method A uses them): the forearm unit
  vector is ``f_i = sin θ3i·g(θ1i + θ2i) + cos θ3i·w_i``: θ3 is the forearm's angle to the
  shaft direction, θ2 the signed angle from the arm to the forearm's projection on the arm plane.
* Open-chain joints of a leg: the motor (θ1, about w), ``elbow_a`` (θ2, about w) and
  ``elbow_b`` (β = π/2 − θ3, about the arm-plane normal of the rotated frame): the exact
  equivalent of the parallelogram for a translating platform.

Shapes: a single point is ``(3,)``, a batch ``(N, 3)``; per-leg quantities are ``(N, 3)``
with the leg axis last, or ``(N, 3, 3)`` (sample, leg, xyz) for vectors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import (
    InvalidParametersError,
    SingularConfigurationError,
    UnreachableError,
    as_float_array,
    check_batch,
    format_point,
)
from .params import DeltaParams

_Z = np.array([0.0, 0.0, 1.0])


# ---------------------------------------------------------------------------- frames
def leg_axes(params: DeltaParams) -> tuple[np.ndarray, np.ndarray]:
    """Outward vectors ``u`` and shaft directions ``w`` of the three legs, each (3, 3) [row = leg]."""
    phi = np.asarray(params.motor_azimuths, dtype=float)
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=1)
    w = np.stack([-np.sin(phi), np.cos(phi), np.zeros(3)], axis=1)
    return u, w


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


def elbow_positions(params: DeltaParams, theta) -> np.ndarray:
    """Elbow centres ``E_i`` [m] for motor angles ``theta`` [rad]: (N, 3) → (N, 3, 3)."""
    theta, single = _batch(theta, "theta")
    u, _ = leg_axes(params)
    radial = params.RA + params.L1 * np.cos(theta)  # (N, 3)
    e = radial[:, :, None] * u[None, :, :]
    e[:, :, 2] -= params.L1 * np.sin(theta)
    return _out(e, single)


def elbow_derivatives(params: DeltaParams, theta) -> tuple[np.ndarray, np.ndarray]:
    """First and second derivatives of ``E_i`` with respect to θ1i [m/rad, m/rad²]: (N, 3) → 2 × (N, 3, 3)."""
    theta, single = _batch(theta, "theta")
    u, _ = leg_axes(params)
    c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
    down = -_Z
    first = params.L1 * (-s * u[None] + c * down)
    second = params.L1 * (-c * u[None] - s * down)
    return _out(first, single), _out(second, single)


def closure_terms(params: DeltaParams, p: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forearm vectors s_i = P_i − E_i, E'_i and E''_i in one pass (one cos/sin of θ), each (N, 3, 3).

    The building blocks of Methods A and B; equal to :func:`forearm_vectors` and
    :func:`elbow_derivatives`, computed without their intermediate broadcasts (hot path).
    """
    u, _ = leg_axes(params)
    c, s = np.cos(theta), np.sin(theta)
    radial = params.RB - params.RA - params.L1 * c  # along u_i: RB − (RA + L1 cos θ)
    n = theta.shape[0]
    vec, d1, d2 = np.empty((n, 3, 3)), np.empty((n, 3, 3)), np.empty((n, 3, 3))
    for k in range(2):  # x and y components scale with u_i
        vec[:, :, k] = p[:, k:k + 1] + radial * u[:, k]
        d1[:, :, k] = -params.L1 * s * u[:, k]
        d2[:, :, k] = -params.L1 * c * u[:, k]
    vec[:, :, 2] = p[:, 2:3] + params.L1 * s
    d1[:, :, 2] = -params.L1 * c
    d2[:, :, 2] = params.L1 * s
    return vec, d1, d2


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
def inverse_kinematics(params: DeltaParams, p, *, times=None) -> np.ndarray:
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
            f"the forearm (L2 = {params.L2} m) cannot span the gap to the elbow circle",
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
    # Leg-local coordinates of P_i − A_i: c along u, y along w, z vertical.
    c = p @ u.T + (params.RB - params.RA)  # (N, 3)
    y = p @ w.T
    z = p[:, 2:3]
    a = -2.0 * params.L1 * c
    b = 2.0 * params.L1 * np.broadcast_to(z, c.shape)
    rhs = params.L2**2 - params.L1**2 - c**2 - y**2 - z**2
    disc = a**2 + b**2 - rhs**2
    closes = disc >= 0.0
    phi0 = np.arctan2(b, a)
    delta = np.arctan2(np.sqrt(np.where(closes, disc, np.nan)), rhs)
    # Of θ = φ0 ± δ the elbow-out solution has the larger cos θ (elbow farther from the axis);
    # cos(φ0 + δ) − cos(φ0 − δ) = −2 sin φ0 sin δ with sin δ ≥ 0 and sign(sin φ0) = sign(b).
    theta = np.where(b <= 0.0, phi0 + delta, phi0 - delta)
    return _wrap(theta), closes


def forward_kinematics(params: DeltaParams, theta) -> np.ndarray:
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
    p, collinear, apart, spread = _trilaterate(sphere_centres(params, theta), params.L2)
    if np.any(collinear):
        k = int(np.argmax(collinear))
        raise SingularConfigurationError(
            f"motor angles {format_point(theta[k])} rad put the three sphere centres on a line; "
            "forward kinematics is singular",
            k, float(spread[k]),
        )
    if np.any(apart):
        k = int(np.argmax(apart))
        raise UnreachableError(
            f"motor angles {format_point(theta[k])} rad cannot close the loops: the forearm spheres "
            f"(radius {params.L2} m) do not meet",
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
    p, collinear, apart, _ = _trilaterate(sphere_centres(params, theta), params.L2)
    return p, ~(collinear | apart)


def sphere_centres(params: DeltaParams, theta: np.ndarray) -> np.ndarray:
    """Centres ``C_i = E_i − RB·u_i`` [m] of the spheres (radius L2) the platform centre lies on.

    Args:
        theta: (N, 3) motor angles [rad].

    Returns:
        (N, 3, 3) centres [m] (sample, leg, xyz).
    """
    u, _ = leg_axes(params)
    return elbow_positions(params, theta) - params.RB * u[None]


def _trilaterate(centres: np.ndarray, radius: float):
    """Lower intersection of three spheres of equal ``radius`` about ``centres`` (N, 3, 3).

    Returns ``(p, collinear, apart, spread)``: p (N, 3) [m] (NaN rows where there is no
    solution), the (N,) masks of collinear centres and of spheres that do not meet, and the
    distance [m] of the third centre from the line through the first two.
    """
    c1, c2, c3 = centres[:, 0], centres[:, 1], centres[:, 2]
    d12 = c2 - c1
    d = np.linalg.norm(d12, axis=1)
    d13 = c3 - c1
    ex = d12 / np.where(d > 0.0, d, 1.0)[:, None]
    i = np.einsum("ij,ij->i", ex, d13)
    ey_raw = d13 - i[:, None] * ex
    j = np.linalg.norm(ey_raw, axis=1)
    scale = np.maximum(np.linalg.norm(d13, axis=1), d)
    collinear = (j <= 1e-12 * scale) | (d <= 1e-12)
    ey = ey_raw / np.where(collinear, 1.0, j)[:, None]
    ez = np.cross(ex, ey)
    x = d / 2.0  # equal radii
    y = (i**2 + j**2 - 2.0 * i * x) / (2.0 * np.where(collinear, 1.0, j))
    h2 = radius**2 - x**2 - y**2
    apart = ~collinear & (h2 < 0.0)
    h = np.sqrt(np.where(collinear | apart, np.nan, h2))
    side = np.where(ez[:, 2] > 0.0, -1.0, 1.0)  # the intersection with the lower z
    p = c1 + x[:, None] * ex + y[:, None] * ey + (side * h)[:, None] * ez
    # One Newton step on |p − C_i|² = r² recovers the digits the algebra above loses.
    solved = np.flatnonzero(~(collinear | apart))
    diff = p[solved, None, :] - centres[solved]
    resid = np.einsum("nij,nij->ni", diff, diff) - radius**2
    step, det = solve_rows(2.0 * diff, resid)
    ok = np.abs(det) > 1e-9 * radius**3
    p[solved[ok]] -= step[ok]
    return p, collinear, apart, j


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Wrap angles to (−π, π]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


# ---------------------------------------------------------------------------- passive angles, Jacobians
def forearm_vectors(params: DeltaParams, p, theta) -> np.ndarray:
    """Forearm vectors ``s_i = P_i − E_i`` [m] (length L2 on a closed loop): (N, 3) × (N, 3) → (N, 3, 3)."""
    p, single = _batch(p, "platform position")
    theta, _ = _batch(theta, "motor angles", len(p))
    u, _ = leg_axes(params)
    return _out(p[:, None, :] + params.RB * u[None] - elbow_positions(params, theta), single)


def forearm_directions(params: DeltaParams, p, theta) -> np.ndarray:
    """Unit forearm vectors ``f_i = s_i/|s_i|``: (N, 3) × (N, 3) → (N, 3, 3)."""
    s = forearm_vectors(params, p, theta)
    return s / np.linalg.norm(s, axis=-1, keepdims=True)


def passive_angles(params: DeltaParams, p, theta) -> tuple[np.ndarray, np.ndarray]:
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


def jacobians(params: DeltaParams, p, theta) -> tuple[np.ndarray, np.ndarray]:
    """Method A's Jacobians of ``J_x·v = J_θ·θ̇``.

    Returns:
        J_x: (N, 3, 3) [1], row i the unit forearm vector f_i (the thesis's rows in the global frame).
        J_theta: (N, 3) [m], the diagonal ``L1·sin θ2i·sin θ3i``.
    """
    p, single = _batch(p, "platform position")
    theta, _ = _batch(theta, "motor angles", len(p))
    theta2, theta3 = passive_angles(params, p, theta)
    f = forearm_directions(params, p, theta)
    j_theta = params.L1 * np.sin(theta2) * np.sin(theta3)
    return _out(f, single), _out(j_theta, single)


def motor_velocity(params: DeltaParams, p, theta, v) -> np.ndarray:
    """Motor rates θ̇ = J_θ⁻¹·J_x·v [rad/s] for platform velocity v [m/s], (N, 3)."""
    v, single = _batch(v, "platform velocity")
    j_x, j_theta = jacobians(params, _batch(p, "platform position", len(v))[0], theta)
    _check_nonsingular(j_theta, "J_θ")
    return _out(np.einsum("nij,nj->ni", j_x, v) / j_theta, single)


def _check_nonsingular(diag: np.ndarray, name: str) -> None:
    bad = np.abs(diag) < 1e-12
    if np.any(bad):
        k, leg = np.argwhere(bad)[0]
        raise SingularConfigurationError(
            f"{name} is singular at sample {k} (leg {leg + 1}: {diag[k, leg]:.3g})", int(k), float(diag[k, leg])
        )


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


def joint_motion(params: DeltaParams, p, v=None, a=None, *, times=None) -> JointMotion:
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
    u, w = leg_axes(params)
    down = -_Z

    def g(angle):  # (N, 3) → (N, 3, 3): cos·u + sin·d
        return np.cos(angle)[..., None] * u[None] + np.sin(angle)[..., None] * down

    def g_prime(angle):
        return -np.sin(angle)[..., None] * u[None] + np.cos(angle)[..., None] * down

    cb, sb = np.cos(beta)[..., None], np.sin(beta)[..., None]
    g_psi, gp_psi = g(psi), g_prime(psi)
    f = cb * g_psi + sb * w[None]
    # Tip position relative to the shaft in reduced coordinates r = (θ1, ψ, β); columns ∂P/∂r.
    # Columns of the leg's Jacobian ∂P/∂r, each (N, leg, xyz). The 3 × 3 systems are solved by Cramer's
    # rule: the rows of the inverse are (c_j × c_k)/det, several times cheaper than a batched LU.
    c0, c1, c2 = params.L1 * g_prime(theta1), params.L2 * cb * gp_psi, params.L2 * (-sb * g_psi + cb * w[None])
    inv_rows = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=-2)  # (N, leg, r, xyz)·det
    det = np.einsum("nlx,nlx->nl", c0, inv_rows[..., 0, :])
    tol = 1e-9 * params.L1 * params.L2**2
    if np.any(np.abs(det) < tol):
        k, leg = np.argwhere(np.abs(det) < tol)[0]
        raise SingularConfigurationError(
            f"leg {leg + 1} is at a serial singularity at platform position {format_point(p[k])} m "
            f"(|det J_leg| = {abs(det[k, leg]):.3g} m³)", int(k), float(det[k, leg]),
        )
    rd = np.einsum("nlrx,nx->nlr", inv_rows, v) / det[..., None]
    t1d, psid, bd = rd[..., 0, None], rd[..., 1, None], rd[..., 2, None]
    drift = (-params.L1 * t1d**2 * g(theta1)
             + params.L2 * (-cb * g_psi * psid**2 - 2.0 * sb * gp_psi * psid * bd - f * bd**2))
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

    def g(angle):
        return np.cos(angle)[..., None] * u + np.sin(angle)[..., None] * -_Z

    return (params.RA * u + params.L1 * g(theta1)
            + params.L2 * (np.cos(beta)[..., None] * g(psi) + np.sin(beta)[..., None] * w))


def closure_gaps(params: DeltaParams, q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Forearm tip minus platform socket ``P_tip,i − (p + RB·u_i)`` [m], (N, leg, xyz).

    Args:
        q: (N, 3, 3) leg joint angles [rad] (sample, leg, joint); p: (N, 3) platform positions [m].
    """
    u, _ = leg_axes(params)
    return forearm_tips(params, q) - (np.asarray(p, dtype=float)[:, None, :] + params.RB * u)
