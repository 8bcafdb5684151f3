"""Closed-loop inverse dynamics of the delta, exploiting its per-leg block structure.

The generic solver (:mod:`delta_pin.dynamics.closed_loop`) treats ``Sᵀτ + J_cᵀλ = b`` as a dense
12 × 12 problem per sample. For the delta it decouples. With λ_i the force (world frame) that
closure i exerts, the closure Jacobian is ``[J_i | −𝟙]`` on (leg i's joints, platform), where the
columns of J_i are ∂P_tip/∂(θ1, θ2, β). Then, per sample:

* the two passive rows of leg i, ``J_i[:, 1:]ᵀ·λ_i = b_i[1:]``, fix λ_i up to a multiple μ_i of
  their common normal — the forearm direction f_i (both passive columns are perpendicular to it);
* the platform rows, ``−Σ λ_i = b_p``, give μ from the 3 × 3 system with columns f_i;
* the motor rows give ``τ_i = b_i[0] − J_i[:, 0]·λ_i``.

Pinocchio is called once per batch (``rneaInParallel``, :func:`closed_loop.batched_rnea`); the
Jacobians are the closed-form ones of :mod:`delta_pin.kinematics` (tests check them against
Pinocchio's ``getConstraintsJacobian``), and the small systems are solved in closed form (the 2 × 2
Gram matrices by their adjugate, the 3 × 3 one by Cramer's rule), batched over samples. The result
equals the generic solver's to rounding error.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..conditioning import COND_MAX, check_jx_conditioning, inverse_condition, solve_columns
from ..errors import check_conditioned
from ..kinematics import JointMotion, arm_plane_components, leg_axes
from ..pinocchio_model import DeltaModel
from .closed_loop import batched_rnea


def _leg_columns(model: DeltaModel, q: np.ndarray) -> tuple[np.ndarray, ...]:
    """The columns ∂P_tip/∂(θ1, θ2, β) of each leg in its own frame (u_i, w_i, ẑ) [m/rad].

    In that frame the motor and elbow_a columns have no w component, which is what makes the
    per-leg algebra short. Args: q (N, leg, joint) [rad]. Returns the components, each (N, 3)
    (sample, leg): ``t1u, t1z`` (θ1 column), ``pu, pz`` (θ2 column), ``bu, bw, bz`` (β column).
    """
    params = model.params
    l1, l2 = params.leg_array("L1"), params.leg_array("L2")
    theta1, psi, beta = q[..., 0], q[..., 0] + q[..., 1], q[..., 2]
    g_u, g_z, gp_u, gp_z = arm_plane_components(psi)
    l2_cb, l2_sb = l2 * np.cos(beta), l2 * np.sin(beta)
    # ∂/∂θ2 = L2 cos β·g′(ψ) and ∂/∂β = L2(−sin β·g(ψ) + cos β·w); ψ = θ1 + θ2 moves with the motor
    # too, hence θ1's column L1·g′(θ1) + ∂/∂θ2.
    pu, pz = l2_cb * gp_u, l2_cb * gp_z
    bu, bw, bz = -l2_sb * g_u, l2_cb, -l2_sb * g_z
    _, _, arm_u, arm_z = arm_plane_components(theta1)
    t1u, t1z = pu + l1 * arm_u, pz + l1 * arm_z
    return t1u, t1z, pu, pz, bu, bw, bz


def _to_world(model: DeltaModel, cu: np.ndarray, cw: np.ndarray | float, cz: np.ndarray) -> np.ndarray:
    """Leg-frame components (each (N, 3), sample × leg) → world vectors (N, leg, xyz); ``cw`` may be 0."""
    u, w = leg_axes(model.params)
    out = np.empty((*cu.shape, 3))
    out[..., 0] = cu * u[:, 0] + cw * w[:, 0]
    out[..., 1] = cu * u[:, 1] + cw * w[:, 1]
    out[..., 2] = cz
    return out


def leg_jacobians(model: DeltaModel, motion: JointMotion) -> np.ndarray:
    """∂P_tip,i/∂(θ1, θ2, β) of each leg in the world frame [m/rad], (N, leg, xyz, joint)."""
    t1u, t1z, pu, pz, bu, bw, bz = _leg_columns(model, motion.q)
    return np.stack([_to_world(model, t1u, 0.0, t1z), _to_world(model, pu, 0.0, pz), _to_world(model, bu, bw, bz)],
                    axis=-1)


def delta_rnea(model: DeltaModel, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, num_threads: int = 1) -> np.ndarray:
    """The delta's open-chain ``rnea`` of every sample, (N, nv): the fast path's only Pinocchio call (one, batched).

    External platform forces are not passed to Pinocchio: :func:`forces` subtracts them from the
    platform rows, which is what ``rnea(…, fext)`` would do for a force at the world-aligned platform joint.
    """
    return batched_rnea(model.model, q, v, a, num_threads)


def forces(model: DeltaModel, motion: JointMotion, f_ext: ArrayLike | None = None, *,
           num_threads: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Motor torques τ (N, 3) [N·m] and closure forces λ (N, 3 legs, 3) [N, world frame].

    Args:
        f_ext: external force on the platform [N], (3,) or (N, 3).
        num_threads: threads of the batched ``rnea`` (default 1: the callers parallelize).

    Raises:
        SingularConfigurationError: a leg's passive joints or the forearm directions are nearly degenerate
            (κ ≥ ``COND_MAX`` of :mod:`delta_pin.conditioning`).
    """
    q, v, a = model.to_generalized(motion)
    b = delta_rnea(model, q, v, a, num_threads=num_threads)
    b_leg = b[:, model.leg_q]  # (N, leg, joint): idx_v = idx_q for these 1-DoF joints
    b_plat = b[:, model.platform_q]
    if f_ext is not None:
        b_plat = b_plat - np.broadcast_to(np.asarray(f_ext, dtype=float), b_plat.shape)
    t1u, t1z, pu, pz, bu, bw, bz = _leg_columns(model, motion.q)
    # Gram matrix of the passive columns c_θ2, c_β and its determinant (rotation-invariant, so the
    # leg frame gives the world frame's values).
    g11, g12, g22 = pu * pu + pz * pz, pu * bu + pz * bz, bu * bu + bw * bw + bz * bz
    det = g11 * g22 - g12 * g12
    gram_sq = g11 * g11 + 2.0 * g12 * g12 + g22 * g22  # ‖G‖_F² = ‖adj G‖_F² for a 2 × 2
    check_conditioned(inverse_condition(det, gram_sq, gram_sq), COND_MAX, lambda k, leg, kappa: (
        f"leg {(leg or 0) + 1}'s passive joints are nearly singular at sample {k} (the forearm nearly along the "
        f"shaft: condition number of their Gram matrix κ = {kappa:.3g} ≥ {COND_MAX:.3g}, the limit)"))
    # minimum-norm particular solution λ⁰_i = Aᵀ(AAᵀ)⁻¹·b_i[1:], the 2 × 2 inverse by its adjugate
    r1, r2 = b_leg[..., 1], b_leg[..., 2]
    x1, x2 = (g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det
    lam0_u, lam0_w, lam0_z = x1 * pu + x2 * bu, x2 * bw, x1 * pz + x2 * bz
    # common normal of the passive columns, c_θ2 × c_β (∥ forearm direction)
    nu, nw, nz = -pz * bw, pz * bu - pu * bz, pu * bw
    norm = np.sqrt(nu * nu + nw * nw + nz * nz)
    nu, nw, nz = nu / norm, nw / norm, nz / norm
    normal = _to_world(model, nu, nw, nz)
    rhs = -b_plat - _to_world(model, lam0_u, lam0_w, lam0_z).sum(axis=1)
    mu, _, rcond = solve_columns(normal, rhs)
    check_jx_conditioning(rcond, "the forearm directions are nearly coplanar")  # the normals: the unit forearm vectors
    lam_u, lam_w, lam_z = lam0_u + mu * nu, lam0_w + mu * nw, lam0_z + mu * nz
    tau = b_leg[..., 0] - (t1u * lam_u + t1z * lam_z)  # the motor column has no w component
    return tau, _to_world(model, lam_u, lam_w, lam_z)
