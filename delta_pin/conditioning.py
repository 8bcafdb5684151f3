"""Small linear systems (3 × 3 stacks by Cramer's rule), their condition numbers and the package's limits.

Also the assembly branch of a delta's platform, which is the sign of the same determinant (det J_x)
whose size relative to its cofactors is J_x's conditioning: :func:`forearm_assembly`.

Every linear system the package solves for a robot state is refused, rather than solved, when it is
too ill-conditioned to give the answer to working precision: a :class:`~delta_pin.errors.SingularConfigurationError`
naming the first sample (and leg), the condition number and the limit (:func:`delta_pin.errors.check_conditioned`,
the conditioning form of the package's one singularity test).

Why a condition number, and why these limits
--------------------------------------------
Solving A·x = b in double precision gives x with a relative error up to about κ(A)·ε
(ε = 2.2e-16). The condition number κ is scale-free, the same for a 10 cm desktop delta and a 2 m
palletizer, in any unit, so one limit serves every robot; an absolute determinant threshold does
not (at det J_x = −4.6e-8, far above a threshold of 1e-12, κ(J_x) is 4e7 and the torques are
1.97e8 N·m with a relative error of 1e-8).

``COND_MAX`` = 1e6: a result may lose 6 of its 16 significant digits, so every torque, rate and
position the package returns keeps at least 9 (relative error ≤ 1e6·ε ≈ 2.2e-10): within the 1e-9
its round-trip and cross-method tests ask of every answer. Measured near the forearms-horizontal
(parallel) singularity of an L1 0.5, L2 0.4, RA 0.2, RB 0.05 m robot, against numpy's extended
precision (θ = 60° + δ, δ from 0.1 to 1e-15 rad, 2-norm κ(J_x) from 1.4 to 1.5e7): Methods A, B and
Pinocchio's torques err by (0.3–1.6)·κ·ε, forward kinematics by ≤ κ·ε·L2; and inverse kinematics
followed by forward kinematics, without the limit, errs by 2.9e-9 m at κ = 4e7 (6.6e-11 m at 4e5).

``SERIAL_COND_MAX`` = √COND_MAX = 1e3, the same 6 digits where the matrix is built from inverse
kinematics near a serial singularity (an arm and its forearm aligned, or a forearm along its shaft):
there inverse kinematics solves a quadratic whose two roots merge, so the motor angles already carry
an error κ·ε, and the rates that divide by the matrix err by κ²·ε (measured on the thesis robot, 24
directions to its reach boundary: the motor rates err by ≤ 2.5·κ_θ²·ε for κ_θ from 5 to 5e6).

=========================  ==========================================  ===============  ================================
matrix                     condition number                            limit            checked by
=========================  ==========================================  ===============  ================================
J_x (rows: unit forearm    κ_F(J_x)                                    ``COND_MAX``     inverse and forward kinematics,
vectors f_i)                                                                            Methods A and B, the structured
                                                                                        solver (its platform system)
J_θ,i = L1 sin θ2 sin θ3   κ_θ,i = L1/|J_θ,i| = L1·L2/|s_i·E′_i|       ``SERIAL_…``     :func:`~delta_pin.kinematics.
                           = 1/|sin θ2 sin θ3| (the dot product's)                      motor_velocity`, Methods A and B
J_leg = ∂P_tip/∂(θ1, ψ, β) κ_F(J_leg): det J_leg = L1·L2²·sin θ2·sin²θ3,  ``SERIAL_…``     :func:`~delta_pin.kinematics.
                           so near the singularity κ_F ≈ 2.7–5.2·κ_θ                    joint_motion`
a leg's passive Gram       κ_F(G) (≈ κ(A)² of its passive columns A)   ``COND_MAX``     the structured solver
matrix G = AᵀA
NᵀSᵀ; J_c                  σ_max/σ_min (2-norm, its SVD); of J_c's     ``cond_max`` =   the generic solver
                           nonzero singular values                     ``COND_MAX``
=========================  ==========================================  ===============  ================================

κ_F(A) = ‖A‖_F·‖A⁻¹‖_F = ‖A‖_F·‖adj A‖_F/|det A| is the Frobenius-norm condition number: exact from
the adjugate the Cramer solvers here form anyway (no SVD in the hot paths) and within a factor n of
the 2-norm one (κ₂ ≤ κ_F ≤ n·κ₂). These are numerical limits: a configuration that passes them is
solved to 9 digits, however large its torques. Keeping clear of singularities physically (torques,
stiffness, accuracy) is the workspace limits' job (:mod:`delta_pin.workspace_limits`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .errors import check_conditioned
from .params import DeltaParams

Components = tuple[np.ndarray, np.ndarray, np.ndarray]
"""A stack of leg vectors as its x, y, z components, each (N, 3) (sample, leg)."""

COND_MAX = 1e6
"""Largest accepted condition number of a linear system: κ·ε ≤ 2.2e-10, at least 9 significant digits kept."""
SERIAL_COND_MAX = 1e3
"""√COND_MAX: the limit where the matrix comes from inverse kinematics near a serial singularity (error κ²·ε)."""


def inverse_condition(det: ArrayLike, norm_sq: ArrayLike, adjugate_norm_sq: ArrayLike) -> np.ndarray:
    """1/κ_F(A) = |det A|/(‖A‖_F·‖adj A‖_F) ∈ [0, 1] of square matrices (any size, any scale).

    Args:
        det: det A, (N,) or (N, L); norm_sq: ‖A‖_F², the sum of its squared entries; adjugate_norm_sq:
            ‖adj A‖_F² (for a 3 × 3 matrix, the squared cofactor vectors a_j × a_k summed; for a 2 × 2, ‖A‖_F²).

    Returns:
        The reciprocal condition numbers: 0 where A is singular, NaN where A (or its adjugate) is 0,
        which the singularity test counts as singular.
    """
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return np.abs(np.asarray(det, dtype=float)) / np.sqrt(np.asarray(norm_sq) * np.asarray(adjugate_norm_sq))


def solve_columns(c: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve ``[c_0 c_1 c_2]·x = rhs`` for stacks of 3 × 3 systems given by their columns, (N, 3, 3) × (N, 3).

    Cramer's rule with cross products (rows of the inverse are c_j × c_k / det): several times
    faster than a batched LU for 3 × 3, and exact to rounding for the well-conditioned systems here.

    Returns:
        x (N, 3), det (N,) and the reciprocal condition number 1/κ_F (N,) of the matrix; rows of x
        with det = 0 are not finite (check the conditioning before using them).
    """
    r0, r1, r2 = np.cross(c[:, 1], c[:, 2]), np.cross(c[:, 2], c[:, 0]), np.cross(c[:, 0], c[:, 1])
    det = np.einsum("ij,ij->i", c[:, 0], r0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.stack([np.einsum("ij,ij->i", r, rhs) for r in (r0, r1, r2)], axis=1) / det[:, None]
    adjugate_sq = sum(np.einsum("ij,ij->i", r, r) for r in (r0, r1, r2))
    rcond = inverse_condition(det, np.einsum("nij,nij->n", c, c), adjugate_sq)
    return x, det, rcond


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


def jx_inverse_condition(l2: np.ndarray, det_s: np.ndarray, row_sq: np.ndarray, cofactor_sq: np.ndarray) -> np.ndarray:
    """1/κ_F(J_x) from the forearm matrix S (rows s_i = L2_i·f_i) as Methods A and B and the kinematics hold it.

    J_x = diag(1/L2)·S, so det J_x = det S/ΠL2 and J_x's cofactor vectors are c_i·L2_i/ΠL2, with
    c_i = s_j × s_k (i, j, k cyclic) S's.

    Args:
        l2: (3,) forearm lengths [m]; det_s: (N,) det S [m³]; row_sq: (N, 3) |s_i|² [m²];
            cofactor_sq: (N, 3) |c_i|² [m⁴].
    """
    prod = float(l2[0] * l2[1] * l2[2])
    return inverse_condition(det_s / prod, np.sum(row_sq / l2**2, axis=1),
                             np.sum(cofactor_sq * l2**2, axis=1) / prod**2)


def check_jx_conditioning(inverse_cond: np.ndarray, subject: str = "J_x is nearly singular") -> None:
    """Raise :class:`~delta_pin.errors.SingularConfigurationError` where κ_F(J_x) ≥ ``COND_MAX``.

    Args:
        inverse_cond: (N,) 1/κ_F(J_x) (:func:`jx_inverse_condition`).
        subject: the message's opening (the structured solver's: "the forearm directions are nearly coplanar").
    """
    check_conditioned(inverse_cond, COND_MAX, lambda k, _, kappa: (
        f"{subject} at sample {k}: a parallel singularity (condition number κ(J_x) = {kappa:.3g} ≥ {COND_MAX:.3g}, "
        "the limit: beyond it rounding costs more than 6 of the 16 digits)"))


def check_j_theta(params: DeltaParams, j_theta: np.ndarray, name: str = "J_θ",
                  per_metre: float | np.ndarray = 1.0) -> None:
    """Raise :class:`~delta_pin.errors.SingularConfigurationError` where κ_θ,i = L1_i/|J_θ,i| ≥ ``SERIAL_COND_MAX``.

    κ_θ,i = 1/|sin θ2 sin θ3| is the condition number of the dot product f_i·E′_i/L1 that J_θ,i is
    (its cancellation factor): a serial singularity of leg i when it is large.

    Args:
        j_theta: (N, 3) values proportional to J_θ's diagonal, ``per_metre`` × J_θ [m] (Methods A and
            B check s_i·E'_i = L2_i·J_θ,i directly: ``per_metre`` = the legs' L2, (3,)).
        name: the matrix named in the message.
    """
    scale = params.leg_arrays.L1 * np.broadcast_to(np.asarray(per_metre, dtype=float), (3,))
    check_conditioned(np.abs(j_theta) / scale, SERIAL_COND_MAX, lambda k, leg, kappa: (
        f"{name} is nearly singular at sample {k} (leg {(leg or 0) + 1}: a serial singularity, arm and forearm "
        f"nearly aligned or the forearm along the shaft; κ_θ = L1/|J_θ| = 1/|sin θ2 sin θ3| = {kappa:.3g} ≥ "
        f"{SERIAL_COND_MAX:.3g}, the limit)"))


class AssemblyBranch(NamedTuple):
    """Where platform positions lie relative to the assembly branch forward kinematics returns, N samples
    (:func:`forearm_assembly`, :func:`delta_pin.kinematics.assembly_branch`)."""

    inverse_condition: np.ndarray  # (N,) 1/κ_F(J_x) [1] ∈ [0, 1], 0 at a parallel singularity
    height: np.ndarray  # (N,) [m] signed distance from the plane of the sphere centres, < 0 on the lower branch
    mirror: np.ndarray  # (N, 3) [m] the reflection in that plane: the other branch's point for the same angles

    @property
    def condition(self) -> np.ndarray:
        """κ_F(J_x) (N,) [1], ``inf`` where J_x is singular."""
        with np.errstate(divide="ignore"):
            return 1.0 / self.inverse_condition


def forearm_assembly(l2: np.ndarray, p: np.ndarray, s: Components) -> AssemblyBranch:
    """The assembly branch and κ_F(J_x) of platform positions p (N, 3) [m] with forearm vectors s [m].

    The sphere centres are C_i = p − s_i; with n = (C_2 − C_1) × (C_3 − C_1) = Σ_i s_j × s_k (i, j, k
    cyclic), det S = s_1·(s_2 × s_3) = (p − C_1)·n: the branch is its sign, J_x's conditioning its size.
    "Up" is the side of n with n_z > 0 (n_z = 0: the other side), the choice forward kinematics makes.

    Args:
        l2: (3,) forearm lengths [m] (the rows of J_x are s_i/L2_i).
        s: the forearm vectors s_i = p − C_i as x, y, z components, each (N, 3) (sample, leg): component
            arithmetic, the fastest form of these 3 × 3 algebra in numpy (inverse kinematics runs it).
    """
    sx, sy, sz = s
    j, k = [1, 2, 0], [2, 0, 1]  # column i: the cofactor vector c_i = s_j × s_k
    cx = sy[:, j] * sz[:, k] - sz[:, j] * sy[:, k]
    cy = sz[:, j] * sx[:, k] - sx[:, j] * sz[:, k]
    cz = sx[:, j] * sy[:, k] - sy[:, j] * sx[:, k]
    det = sx[:, 0] * cx[:, 0] + sy[:, 0] * cy[:, 0] + sz[:, 0] * cz[:, 0]
    rcond = jx_inverse_condition(l2, det, sx * sx + sy * sy + sz * sz, cx * cx + cy * cy + cz * cz)
    n = np.stack([cx.sum(axis=1), cy.sum(axis=1), cz.sum(axis=1)], axis=1)
    nn = np.einsum("nj,nj->n", n, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        offset = det / nn  # (p − C_1)·n/|n|²
        height = np.where(n[:, 2] > 0.0, 1.0, -1.0) * det / np.sqrt(nn)
    return AssemblyBranch(rcond, height, p - 2.0 * offset[:, None] * n)
