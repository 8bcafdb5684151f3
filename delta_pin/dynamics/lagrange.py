"""Method A: inverse dynamics from Lagrange's equations with multipliers (the thesis's Method A).

Lumped mass model (see ``docs/concepts/mass-models.md``): each arm a uniform rod with the elbow mass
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

import math
from collections.abc import Iterable, Sequence
from typing import Literal, overload

import numpy as np
from numpy.typing import ArrayLike

from ..conditioning import check_j_theta, check_jx_conditioning, jx_inverse_condition
from ..errors import UnreachableError
from ..kinematics import inverse_kinematics
from ..params import DeltaParams
from .closure import ClosureTerms, closure_terms
from .friction import friction_torques, has_friction

_Z = np.array([0.0, 0.0, 1.0])


def _motor_rates(params: DeltaParams, legs: ClosureTerms, v: np.ndarray,
                 a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """θ̇ [rad/s], θ̈ [rad/s²] and s_i·E'_i [m²], each (N, 3), for platform v, a (N, 3).

    J_x's rows are the unit forearm vectors f_i = s_i/L2 and J_θ = diag(f_i·E'_i) =
    diag(L1 sin θ2i sin θ3i) (:func:`delta_pin.kinematics.jacobians`), so θ̇ = J_θ⁻¹·J_x·v =
    (s_i·v)/(s_i·E'_i); differentiating the closure rows s_i·(v − E'_i·θ̇_i) = 0 once more gives θ̈.
    """
    (sx, sy, sz), (e1x, e1y, e1z), (e2x, e2y, e2z) = legs.s, legs.e1, legs.e2
    vx, vy, vz = v[:, :1], v[:, 1:2], v[:, 2:3]
    s_e1 = sx * e1x + sy * e1y + sz * e1z  # L2_i·J_θ,i
    check_j_theta(params, s_e1, per_metre=params.leg_array("L2"))
    theta_dot = (sx * vx + sy * vy + sz * vz) / s_e1
    rx, ry, rz = vx - e1x * theta_dot, vy - e1y * theta_dot, vz - e1z * theta_dot  # ṡ_i
    td2 = theta_dot * theta_dot
    num = (rx * rx + ry * ry + rz * rz + sx * (a[:, :1] - e2x * td2) + sy * (a[:, 1:2] - e2y * td2)
           + sz * (a[:, 2:3] - e2z * td2))
    return theta_dot, num / s_e1, s_e1


@overload
def torques(params: DeltaParams, p: ArrayLike, v: ArrayLike, a: ArrayLike, f_ext: ArrayLike | None = None, *,
            return_multipliers: Literal[False] = False) -> np.ndarray: ...
@overload
def torques(params: DeltaParams, p: ArrayLike, v: ArrayLike, a: ArrayLike, f_ext: ArrayLike | None = None, *,
            return_multipliers: Literal[True]) -> tuple[np.ndarray, np.ndarray]: ...
def torques(params: DeltaParams, p: ArrayLike, v: ArrayLike, a: ArrayLike, f_ext: ArrayLike | None = None, *,
            return_multipliers: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Actuator torques τ [N·m], (N, 3), of the lumped model for platform motion p, v, a (N, 3), with the
    motor friction at Method A's own motor rates.

    Args:
        f_ext: external force on the platform [N], (3,) or (N, 3) (default none).
        return_multipliers: also return the Lagrange multipliers λ (N, 3) [N/m].

    Raises:
        SingularConfigurationError: J_θ or J_x is too ill-conditioned, κ beyond the limits of
            :mod:`delta_pin.conditioning` (also when inverse kinematics refuses p: see there).
    """
    p, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (p, v, a))
    legs = closure_terms(params, p, inverse_kinematics(params, p))
    theta_dot, theta_ddot, s_e1 = _motor_rates(params, legs, v, a)
    force = params.lumped_platform_mass * (a + params.g * _Z)
    if f_ext is not None:
        force = force - np.broadcast_to(np.asarray(f_ext, dtype=float), force.shape)
    # Σ_i 2λ_i s_i = force by Cramer's rule: λ_i = (s_j × s_k)·force / (2 s_i·(s_j × s_k))
    sx, sy, sz = legs.s
    j, k = [1, 2, 0], [2, 0, 1]  # column i of the result is s_j × s_k
    cx = sy[:, j] * sz[:, k] - sz[:, j] * sy[:, k]
    cy = sz[:, j] * sx[:, k] - sx[:, j] * sz[:, k]
    cz = sx[:, j] * sy[:, k] - sy[:, j] * sx[:, k]
    det = sx[:, :1] * cx[:, :1] + sy[:, :1] * cy[:, :1] + sz[:, :1] * cz[:, :1]  # det[s_0 s_1 s_2] = L2³ det J_x
    check_jx_conditioning(jx_inverse_condition(params.leg_array("L2"), det[:, 0], sx * sx + sy * sy + sz * sz,
                                               cx * cx + cy * cy + cz * cz))
    lam = (cx * force[:, :1] + cy * force[:, 1:2] + cz * force[:, 2:3]) / (2.0 * det)
    tau = (params.lumped_arm_inertias * theta_ddot - params.lumped_arm_gravity_moments * legs.cos
           + 2.0 * lam * s_e1)
    if has_friction(params):
        tau = tau + friction_torques(params, theta_dot)
    return (tau, lam) if return_multipliers else tau


def torques_reference(params: DeltaParams, p: Iterable[Sequence[float]], v: Iterable[Sequence[float]],
                      a: Iterable[Sequence[float]]) -> list[list[float]]:
    """Method A one sample at a time in plain Python (``math`` only): a literal transcription.

    A readable reference for the vectorized :func:`torques` (a test checks they agree to 1e-12
    relative) and the benchmark's stand-in for a straightforward scalar implementation such as
    the thesis's. Args are sequences of (x, y, z) [m, m/s, m/s²]; returns one [τ1, τ2, τ3] per sample.
    """
    m_p = params.lumped_platform_mass
    i_bs, g_arms = params.lumped_arm_inertias.tolist(), params.lumped_arm_gravity_moments.tolist()
    out = []
    for (px, py, pz), (vx, vy, vz), (ax, ay, az) in zip(p, v, a, strict=True):
        legs = []
        for leg in params.legs:
            l1, l2, ra, rb = leg.L1, leg.L2, leg.RA, leg.RB
            c, s = math.cos(leg.azimuth), math.sin(leg.azimuth)
            # inverse kinematics of this leg (elbow out)
            xl = px * c + py * s + rb - ra
            yl = -px * s + py * c
            aa, bb = -2.0 * l1 * xl, 2.0 * l1 * pz
            cc = l2**2 - l1**2 - xl**2 - yl**2 - pz**2
            disc = aa * aa + bb * bb - cc * cc
            if disc < 0.0:
                raise UnreachableError(f"unreachable platform position ({px}, {py}, {pz})", np.array([px, py, pz]))
            phi0, delta = math.atan2(bb, aa), math.atan2(math.sqrt(disc), cc)
            th = phi0 + delta if bb <= 0.0 else phi0 - delta
            ct, st = math.cos(th), math.sin(th)
            radial = ra + l1 * ct
            sv = (px + rb * c - radial * c, py + rb * s - radial * s, pz + l1 * st)
            e1 = (-l1 * st * c, -l1 * st * s, -l1 * ct)
            e2 = (-l1 * ct * c, -l1 * ct * s, l1 * st)
            legs.append((th, sv, e1, e2))
        rows, rhs_tau = [], []
        for th, sv, e1, e2 in legs:
            se1 = sv[0] * e1[0] + sv[1] * e1[1] + sv[2] * e1[2]
            thd = (sv[0] * vx + sv[1] * vy + sv[2] * vz) / se1
            rel = (vx - e1[0] * thd, vy - e1[1] * thd, vz - e1[2] * thd)
            num = rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2 + sum(
                si * (ai - ei * thd * thd) for si, ai, ei in zip(sv, (ax, ay, az), e2, strict=True))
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
                    for (th, thdd, se1), lam_i, i_b, g_arm in zip(rhs_tau, lam, i_bs, g_arms, strict=True)])
    return out


def _det3(m: list[list[float]]) -> float:
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
