"""Closed-loop inverse dynamics of the delta, exploiting its per-leg block structure.

The generic solver (:mod:`delta_pin.closed_loop`) treats ``Sᵀτ + J_cᵀλ = b`` as a dense
12 × 12 problem per sample. For the delta it decouples. With λ_i the force (world frame) that
closure i exerts, the closure Jacobian is ``[J_i | −𝟙]`` on (leg i's joints, platform), where the
columns of J_i are ∂P_tip/∂(θ1, θ2, β). Then, per sample:

* the two passive rows of leg i, ``J_i[:, 1:]ᵀ·λ_i = b_i[1:]``, fix λ_i up to a multiple μ_i of
  their common normal — the forearm direction f_i (both passive columns are perpendicular to it);
* the platform rows, ``−Σ λ_i = b_p``, give μ from the 3 × 3 system with columns f_i;
* the motor rows give ``τ_i = b_i[0] − J_i[:, 0]·λ_i``.

Only ``rnea`` is called per sample; the Jacobians are the closed-form ones of
:mod:`delta_pin.kinematics` (tests check them against Pinocchio's ``getConstraintsJacobian``),
and everything else is batched numpy. The result equals the generic solver's to rounding error.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .errors import SingularConfigurationError
from .kinematics import JointMotion, leg_axes
from .model import DeltaModel


def leg_jacobians(model: DeltaModel, motion: JointMotion) -> np.ndarray:
    """∂P_tip,i/∂(θ1, θ2, β) of each leg in the world frame [m/rad], (N, leg, xyz, joint)."""
    params = model.params
    u, w = leg_axes(params)
    down = np.array([0.0, 0.0, -1.0])
    theta1, theta2, beta = motion.q[..., 0], motion.q[..., 1], motion.q[..., 2]
    psi = theta1 + theta2

    def g_prime(angle):
        return -np.sin(angle)[..., None] * u[None] + np.cos(angle)[..., None] * down

    g_psi = np.cos(psi)[..., None] * u[None] + np.sin(psi)[..., None] * down
    d_psi = params.L2 * np.cos(beta)[..., None] * g_prime(psi)
    d_beta = params.L2 * (-np.sin(beta)[..., None] * g_psi + np.cos(beta)[..., None] * w[None])
    d_theta1 = params.L1 * g_prime(theta1) + d_psi  # ψ = θ1 + θ2 moves with the motor too
    return np.stack([d_theta1, d_psi, d_beta], axis=-1)


def generalized_forces(model: DeltaModel, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``rnea`` per sample, (N, nv): the only per-sample Pinocchio call of the fast path."""
    m, d = model.model, model.data
    return np.array([pin.rnea(m, d, q[k], v[k], a[k]) for k in range(q.shape[0])])


def forces(model: DeltaModel, motion: JointMotion, f_ext=None) -> tuple[np.ndarray, np.ndarray]:
    """Motor torques τ (N, 3) [N·m] and closure forces λ (N, 3 legs, 3) [N, world frame].

    Args:
        f_ext: external force on the platform [N], (3,) or (N, 3).

    Raises:
        SingularConfigurationError: a leg's passive joints or the forearm directions are degenerate.
    """
    q, v, a = model.to_generalized(motion)
    b = generalized_forces(model, q, v, a)
    b_leg = b[:, model.leg_q]  # (N, leg, joint): idx_v = idx_q for these 1-DoF joints
    b_plat = b[:, model.platform_q]
    if f_ext is not None:
        b_plat = b_plat - np.broadcast_to(np.asarray(f_ext, dtype=float), b_plat.shape)
    jac = leg_jacobians(model, motion)
    passive = np.swapaxes(jac[..., 1:], -1, -2)  # (N, leg, 2, 3): rows J_i[:, 1:]ᵀ
    gram = passive @ np.swapaxes(passive, -1, -2)  # (N, leg, 2, 2)
    det = np.linalg.det(gram)
    scale = (model.params.L2**2) ** 2
    if np.any(det <= 1e-12 * scale):
        k, leg = np.argwhere(det <= 1e-12 * scale)[0]
        raise SingularConfigurationError(f"leg {leg + 1}'s passive joints are singular at sample {k}", int(k),
                                         float(det[k, leg]))
    # minimum-norm particular solution λ⁰_i = Aᵀ(AAᵀ)⁻¹·b_i[1:]
    lam0 = (np.swapaxes(passive, -1, -2) @ np.linalg.solve(gram, b_leg[..., 1:, None]))[..., 0]
    normal = np.cross(jac[..., 1], jac[..., 2])  # ∥ forearm direction
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    columns = np.swapaxes(normal, -1, -2)  # (N, xyz, leg)
    det_f = np.linalg.det(columns)
    if np.any(np.abs(det_f) <= 1e-12):
        k = int(np.argmax(np.abs(det_f) <= 1e-12))
        raise SingularConfigurationError(f"the forearm directions are coplanar at sample {k} (det J_x = "
                                         f"{det_f[k]:.3g})", k, float(det_f[k]))
    mu = np.linalg.solve(columns, (-b_plat - lam0.sum(axis=1))[..., None])[..., 0]
    lam = lam0 + mu[..., None] * normal
    tau = b_leg[..., 0] - np.einsum("nlx,nlx->nl", jac[..., 0], lam)
    return tau, lam
