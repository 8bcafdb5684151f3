"""Method B: inverse dynamics by virtual work, ``τ = M(θ)·θ̈ + C(θ, θ̇)·θ̇ + G(θ)`` (the thesis's Method B).

Same lumped mass model as Method A. The closures ``|s_i|² = L2²`` give ``S·ṗ = D·θ̇`` with
``S`` the matrix of rows ``s_iᵀ`` and ``D = diag(s_i·E'_i)``; in the seed's notation
``J1 = S⁻¹``, ``J2 = diag(s_i·b_i)`` with ``b_i = −E'_i``, so ``ṗ = J·θ̇`` with ``J = −J1·J2``.
D'Alembert's principle with ``δp = J·δθ``:

* mass matrix ``M = I_b·𝟙 + m·JᵀJ``;
* Coriolis/centripetal ``C = m·JᵀJ̇`` with ``J̇ = S⁻¹(Ḋ − Ṡ·J)``;
* gravity and external load ``G = −Jᵀ(F_g + F_ext) − τ_Gb``, ``F_g = −m·g·ẑ``, ``τ_Gb,i = G_arm·cos θ_i``.

Everything is computed in joint space from θ, θ̇, θ̈, which come from Method B's own Jacobian
(``θ̇ = J⁻¹v``, ``θ̈ = J⁻¹(a − J̇θ̇)``), independently of Method A's route.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..conditioning import check_j_theta, check_jx_conditioning, jx_inverse_condition
from ..kinematics import inverse_kinematics
from ..params import DeltaParams
from .closure import ClosureTerms, closure_terms
from .friction import friction_torques, has_friction

_Z = np.array([0.0, 0.0, 1.0])


def jacobian_and_rate(params: DeltaParams, p: ArrayLike, v: ArrayLike,
                      theta: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J = −J1·J2 (N, 3, 3) [m/rad], θ̇ (N, 3) [rad/s] and J̇ (N, 3, 3) [m/(rad·s)] at platform state p, v."""
    p, v, theta = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (p, v, theta))
    jac, theta_dot, jac_dot, _, _ = _jacobian_and_rate(params, v, closure_terms(params, p, theta))
    return jac, theta_dot, jac_dot


def _jacobian_and_rate(params: DeltaParams, v: np.ndarray,
                       legs: ClosureTerms) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """J, θ̇, J̇ (as :func:`jacobian_and_rate`) and the forearm vectors s (N, 3, 3), d = s_i·E'_i (N, 3)."""
    s, e1, e2 = legs.vectors()
    d = np.einsum("nij,nij->ni", s, e1)  # −s_i·b_i, the diagonal of −J2: L2·J_θ
    check_j_theta(params, d, "J2", per_metre=params.leg_array("L2"))
    # S⁻¹ = J1 from cross products: its columns are (s_j × s_k)/det S
    cols = np.stack([np.cross(s[:, 1], s[:, 2]), np.cross(s[:, 2], s[:, 0]), np.cross(s[:, 0], s[:, 1])], axis=2)
    det_s = np.einsum("ij,ij->i", s[:, 0], cols[:, :, 0])  # L2³ det J_x
    check_jx_conditioning(jx_inverse_condition(params.leg_array("L2"), det_s, np.einsum("nij,nij->ni", s, s),
                                               np.einsum("nji,nji->ni", cols, cols)),
                          "J1 (the forearm matrix) is nearly singular")
    s_inv = cols / det_s[:, None, None]
    jac = s_inv * d[:, None, :]  # S⁻¹·diag(d)
    theta_dot = np.einsum("nij,nj->ni", s, v) / d  # J⁻¹ = diag(d)⁻¹·S
    s_dot = v[:, None, :] - e1 * theta_dot[..., None]
    d_dot = np.einsum("nij,nij->ni", s_dot, e1) + np.einsum("nij,nij->ni", s, e2) * theta_dot
    jac_dot = s_inv @ (d_dot[:, :, None] * np.eye(3) - s_dot @ jac)
    return jac, theta_dot, jac_dot, s, d


def torques(params: DeltaParams, p: ArrayLike, v: ArrayLike, a: ArrayLike,
            f_ext: ArrayLike | None = None) -> np.ndarray:
    """Actuator torques τ [N·m], (N, 3), of the lumped model for platform motion p, v, a (N, 3), with the
    motor friction at Method B's own motor rates (θ̇ = J⁻¹v).

    Args:
        f_ext: external force on the platform [N], (3,) or (N, 3) (default none).

    Raises:
        SingularConfigurationError: J2 (J_θ) or J1 (J_x) is too ill-conditioned, κ beyond the limits of
            :mod:`delta_pin.conditioning` (also when inverse kinematics refuses p: see there).
    """
    p, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (p, v, a))
    theta = inverse_kinematics(params, p)
    jac, theta_dot, jac_dot, s, d = _jacobian_and_rate(params, v, closure_terms(params, p, theta))
    # θ̈ = J⁻¹(a − J̇θ̇) with J⁻¹ = diag(d)⁻¹·S
    theta_ddot = np.einsum("nij,nj->ni", s, a - np.einsum("nij,nj->ni", jac_dot, theta_dot)) / d
    m = params.lumped_platform_mass
    jac_t = np.swapaxes(jac, 1, 2)
    mass = np.diag(params.lumped_arm_inertias) + m * jac_t @ jac
    coriolis = m * jac_t @ jac_dot
    load = np.broadcast_to(-m * params.g * _Z, p.shape)
    if f_ext is not None:
        load = load + np.broadcast_to(np.asarray(f_ext, dtype=float), p.shape)
    gravity = -np.einsum("nij,nj->ni", jac_t, load) - params.lumped_arm_gravity_moments * np.cos(theta)
    tau = np.einsum("nij,nj->ni", mass, theta_ddot) + np.einsum("nij,nj->ni", coriolis, theta_dot) + gravity
    return tau + friction_torques(params, theta_dot) if has_friction(params) else tau
