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
from .kinematics import closure_terms, inverse_kinematics, solve_columns
from .params import DeltaParams

_Z = np.array([0.0, 0.0, 1.0])


def motor_rates(params: DeltaParams, p, v, a, theta=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """θ [rad], θ̇ [rad/s], θ̈ [rad/s²] of the motors, each (N, 3), from platform p, v, a (N, 3)."""
    p, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (p, v, a))
    theta = inverse_kinematics(params, p) if theta is None else theta
    return (theta, *_rates(params, v, a, *closure_terms(params, p, theta))[:2])


def _rates(params: DeltaParams, v, a, s, e1, e2):
    """θ̇, θ̈ and s_i·E'_i from the closure terms.

    J_x's rows are the unit forearm vectors f_i = s_i/L2 and J_θ = diag(f_i·E'_i) =
    diag(L1 sin θ2i sin θ3i) (:func:`delta_pin.kinematics.jacobians`, formed here from f directly).
    """
    s_e1 = np.einsum("nij,nij->ni", s, e1)  # L2·J_θ
    _require(np.abs(s_e1) > 1e-12 * params.L1 * params.L2, "J_θ", s_e1)
    theta_dot = np.einsum("nij,nj->ni", s, v) / s_e1  # θ̇ = J_θ⁻¹·J_x·v
    rel = v[:, None, :] - e1 * theta_dot[..., None]  # ṡ_i = v − E'_i·θ̇_i
    num = np.einsum("nij,nij->ni", rel, rel) + np.einsum("nij,nij->ni", s, a[:, None, :] - e2 * theta_dot[..., None] ** 2)
    return theta_dot, num / s_e1, s_e1


def torques(params: DeltaParams, p, v, a, f_ext=None, *, return_multipliers: bool = False):
    """Actuator torques τ [N·m], (N, 3), of the lumped model for platform motion p, v, a (N, 3).

    Args:
        f_ext: external force on the platform [N], (3,) or (N, 3) (default none).
        return_multipliers: also return the Lagrange multipliers λ (N, 3) [N/m].
    """
    p, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (p, v, a))
    theta = inverse_kinematics(params, p)
    s, e1, e2 = closure_terms(params, p, theta)
    _, theta_ddot, s_e1 = _rates(params, v, a, s, e1, e2)
    force = params.lumped_platform_mass * (a + params.g * _Z)
    if f_ext is not None:
        force = force - np.broadcast_to(np.asarray(f_ext, dtype=float), force.shape)
    lam, det = solve_columns(2.0 * s, force)  # Σ_i 2λ_i s_i = force; columns 2 s_i
    _require(np.abs(det) > 1e-12 * (2.0 * params.L2) ** 3, "J_x", det)
    tau = params.lumped_arm_inertia * theta_ddot - params.lumped_arm_gravity_moment * np.cos(theta) + 2.0 * lam * s_e1
    return (tau, lam) if return_multipliers else tau


def _require(ok: np.ndarray, name: str, values: np.ndarray) -> None:
    if not np.all(ok):
        k = int(np.argmax(~ok.reshape(ok.shape[0], -1).all(axis=1)))
        raise SingularConfigurationError(f"{name} is singular at sample {k} (value {np.ravel(values[k])[0]:.3g})",
                                         k, float(np.ravel(values[k])[0]))


def torques_reference(params: DeltaParams, p, v, a) -> list[list[float]]:
    """Method A one sample at a time in plain Python (``math`` only): a literal transcription.

    A readable reference for the vectorized :func:`torques` (a test checks they agree to 1e-12
    relative) and the benchmark's stand-in for a straightforward scalar implementation such as
    the thesis's. Args are sequences of (x, y, z) [m, m/s, m/s²]; returns one [τ1, τ2, τ3] per sample.
    """
    import math

    m_p, i_b, g_arm = params.lumped_platform_mass, params.lumped_arm_inertia, params.lumped_arm_gravity_moment
    out = []
    for (px, py, pz), (vx, vy, vz), (ax, ay, az) in zip(p, v, a):
        legs = []
        for phi in params.motor_azimuths:
            c, s = math.cos(phi), math.sin(phi)
            # inverse kinematics of this leg (elbow out)
            xl = px * c + py * s + params.RB - params.RA
            yl = -px * s + py * c
            aa, bb = -2.0 * params.L1 * xl, 2.0 * params.L1 * pz
            cc = params.L2**2 - params.L1**2 - xl**2 - yl**2 - pz**2
            disc = aa * aa + bb * bb - cc * cc
            if disc < 0.0:
                raise ValueError(f"unreachable platform position ({px}, {py}, {pz})")
            phi0, delta = math.atan2(bb, aa), math.atan2(math.sqrt(disc), cc)
            th = phi0 + delta if bb <= 0.0 else phi0 - delta
            ct, st = math.cos(th), math.sin(th)
            radial = params.RA + params.L1 * ct
            sv = (px + params.RB * c - radial * c, py + params.RB * s - radial * s, pz + params.L1 * st)
            e1 = (-params.L1 * st * c, -params.L1 * st * s, -params.L1 * ct)
            e2 = (-params.L1 * ct * c, -params.L1 * ct * s, params.L1 * st)
            legs.append((th, sv, e1, e2))
        rows, rhs_tau = [], []
        for th, sv, e1, e2 in legs:
            se1 = sv[0] * e1[0] + sv[1] * e1[1] + sv[2] * e1[2]
            thd = (sv[0] * vx + sv[1] * vy + sv[2] * vz) / se1
            rel = (vx - e1[0] * thd, vy - e1[1] * thd, vz - e1[2] * thd)
            num = rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2 + sum(
                si * (ai - ei * thd * thd) for si, ai, ei in zip(sv, (ax, ay, az), e2))
            rows.append(sv)
            rhs_tau.append((th, num / se1, se1))
        # platform: Σ 2 λ_i s_i = m (a + g ẑ)  → Cramer's rule on the 3 × 3 system
        f = (m_p * ax, m_p * ay, m_p * (az + params.g))
        cols = [[2.0 * rows[j][i] for j in range(3)] for i in range(3)]
        det = _det3(cols)
        lam = []
        for j in range(3):
            mod = [[f[i] if k == j else cols[i][k] for k in range(3)] for i in range(3)]
            lam.append(_det3(mod) / det)
        out.append([i_b * thdd - g_arm * math.cos(th) + 2.0 * lam_i * se1
                    for (th, thdd, se1), lam_i in zip(rhs_tau, lam)])
    return out


def _det3(m) -> float:
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
