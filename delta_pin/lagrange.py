"""Method A: inverse dynamics from Lagrange's equations with multipliers (the thesis's Method A).

Lumped mass model (see the README): each arm a uniform rod with the elbow mass
``m_elbow + 2r·m2`` rigid at its tip (inertia ``I_b`` about the shaft, gravity moment amplitude
``G``), and the platform a point mass ``m = mp + payload + 6(1 − r)m2``; forearms massless.

Coordinates ``(p, θ1, θ2, θ3)`` with the holonomic closures ``f_i = |s_i|² − L2² = 0``,
``s_i = P_i − E_i``. Lagrange's equations with multipliers λ_i, written in the project's global
frame (z up, θ > 0 arm down):

* platform: ``m·(a + g·ẑ) − F_ext = Σ_i λ_i ∂f_i/∂p = Σ_i 2λ_i·s_i`` (three equations for λ);
* arm i:    ``τ_i = I_b·θ̈_i − G·cos θ_i − λ_i ∂f_i/∂θ_i = I_b·θ̈_i − G·cos θ_i + 2λ_i·s_i·E'_i``.

The motor rates come from the Jacobian ``J = J_x⁻¹·J_θ`` (``θ̇ = J_θ⁻¹·J_x·v``) and its time
derivative, i.e. from differentiating the closure rows ``s_i·(v − E'_i·θ̇_i) = 0`` once more.
"""

from __future__ import annotations

import numpy as np

from .errors import SingularConfigurationError
from .kinematics import elbow_derivatives, forearm_vectors, inverse_kinematics, jacobians
from .params import DeltaParams

_Z = np.array([0.0, 0.0, 1.0])


def motor_rates(params: DeltaParams, p, v, a, theta=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """θ [rad], θ̇ [rad/s], θ̈ [rad/s²] of the motors, each (N, 3), from platform p, v, a (N, 3)."""
    p, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (p, v, a))
    theta = inverse_kinematics(params, p) if theta is None else theta
    j_x, j_theta = jacobians(params, p, theta)
    _require(np.abs(j_theta) > 1e-12 * params.L1, "J_θ", j_theta)
    theta_dot = np.einsum("nij,nj->ni", j_x, v) / j_theta
    s = forearm_vectors(params, p, theta)
    e1, e2 = elbow_derivatives(params, theta)
    rel = v[:, None, :] - e1 * theta_dot[..., None]  # ṡ_i = v − E'_i·θ̇_i
    num = np.einsum("nij,nij->ni", rel, rel) + np.einsum("nij,nij->ni", s, a[:, None, :] - e2 * theta_dot[..., None] ** 2)
    theta_ddot = num / np.einsum("nij,nij->ni", s, e1)
    return theta, theta_dot, theta_ddot


def torques(params: DeltaParams, p, v, a, f_ext=None, *, return_multipliers: bool = False):
    """Actuator torques τ [N·m], (N, 3), of the lumped model for platform motion p, v, a (N, 3).

    Args:
        f_ext: external force on the platform [N], (3,) or (N, 3) (default none).
        return_multipliers: also return the Lagrange multipliers λ (N, 3) [N/m].
    """
    p, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (p, v, a))
    theta, _, theta_ddot = motor_rates(params, p, v, a)
    s = forearm_vectors(params, p, theta)
    e1, _ = elbow_derivatives(params, theta)
    force = params.lumped_platform_mass * (a + params.g * _Z)
    if f_ext is not None:
        force = force - np.broadcast_to(np.asarray(f_ext, dtype=float), force.shape)
    columns = 2.0 * np.transpose(s, (0, 2, 1))  # (N, xyz, leg): Σ_i 2λ_i s_i
    det = np.linalg.det(columns)
    _require(np.abs(det) > 1e-12 * (2.0 * params.L2) ** 3, "J_x", det)
    lam = np.linalg.solve(columns, force[..., None])[..., 0]
    tau = (params.lumped_arm_inertia * theta_ddot - params.lumped_arm_gravity_moment * np.cos(theta)
           + 2.0 * lam * np.einsum("nij,nij->ni", s, e1))
    return (tau, lam) if return_multipliers else tau


def _require(ok: np.ndarray, name: str, values: np.ndarray) -> None:
    if not np.all(ok):
        k = int(np.argmax(~ok.reshape(ok.shape[0], -1).all(axis=1)))
        raise SingularConfigurationError(f"{name} is singular at sample {k} (value {np.ravel(values[k])[0]:.3g})",
                                         k, float(np.ravel(values[k])[0]))
