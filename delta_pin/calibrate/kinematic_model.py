"""The calibration model: encoder angles and 18 per-leg parameters → platform position, and its Jacobian.

The parameters, six per leg (leg i = motor i), in the order of :data:`LEG_FIELDS`:

=================  =====  ==============================================================
``L1``             m      arm length, shaft axis to elbow
``L2``             m      forearm length, elbow to platform joint
``RA``             m      base radius of the motor shaft
``RB``             m      platform radius of the platform joint
``azimuth``        rad    azimuth φ_i of the leg (motor and platform joint share it)
``encoder_offset`` rad    the arm angle is θ = θ_encoder + offset
=================  =====  ==============================================================

stacked leg by leg into a vector π of 18 (``pi[6*i + k]`` is field k of leg i+1). With
u_i = (cos φ_i, sin φ_i, 0) and ϑ_i = θ_enc,i + offset_i the platform centre p lies on three spheres

    |p − C_i|² = L2_i²,   C_i = (RA_i − RB_i + L1_i cos ϑ_i)·u_i − L1_i sin ϑ_i·ẑ,

(the closure |P_i − E_i| = L2_i with P_i = p + RB_i·u_i, E_i = (RA_i + L1_i cos ϑ_i)·u_i − L1_i sin ϑ_i·ẑ).
:func:`platform_positions` solves them with the library's FK solver
(:func:`delta_pin.kinematics.trilaterate`: closed form with unequal radii, then Newton on the closures);
:func:`identification_jacobian` is ∂p/∂π by the implicit function theorem on the
closure equations F(p, π) = 0: ∂p/∂π = −(∂F/∂p)⁻¹·∂F/∂π, with ∂F_i/∂p = 2(p − C_i)ᵀ.

Everything is vectorized over N poses for one parameter vector; nothing here needs a
:class:`~delta_pin.params.DeltaParams` (the conversion is :mod:`delta_pin.calibrate.legs`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..kinematics import trilaterate

LEG_FIELDS = ("L1", "L2", "RA", "RB", "azimuth", "encoder_offset")
"""The six parameters of one leg, in the order of the parameter vector."""
LENGTH_FIELDS = ("L1", "L2", "RA", "RB")
"""The fields in metres (the others are angles in rad)."""
N_PARAMS = 3 * len(LEG_FIELDS)
"""Length of the parameter vector π."""

def parameter_names() -> tuple[str, ...]:
    """``leg1.L1``, ``leg1.L2``, … ``leg3.encoder_offset``: the names of π's entries."""
    return tuple(f"leg{i + 1}.{name}" for i in range(3) for name in LEG_FIELDS)


def field_index(leg: int, name: str) -> int:
    """Index in π of field ``name`` of leg ``leg`` (1, 2 or 3)."""
    return 6 * (leg - 1) + LEG_FIELDS.index(name)


def unpack(pi: np.ndarray) -> dict[str, np.ndarray]:
    """π (18,) → field name → (3,) per-leg values."""
    table = np.asarray(pi, dtype=float).reshape(3, len(LEG_FIELDS))
    return {name: table[:, k] for k, name in enumerate(LEG_FIELDS)}


class Closure(NamedTuple):
    """The sphere centres of N poses and what their derivatives need.

    Attributes:
        centres: (N, 3, 3) C_i [m] (pose, leg, xyz); radii: (3,) L2_i [m].
        u, w: (3, 3) outward and shaft unit vectors of the legs (row = leg).
        cos, sin: (N, 3) cos ϑ_i, sin ϑ_i of the arm angles ϑ = θ_enc + offset.
    """

    centres: np.ndarray
    radii: np.ndarray
    u: np.ndarray
    w: np.ndarray
    cos: np.ndarray
    sin: np.ndarray


def closure(pi: np.ndarray, theta_enc: np.ndarray) -> Closure:
    """The sphere centres C_i for encoder angles ``theta_enc`` (N, 3) [rad] and parameters π (18,)."""
    f = unpack(pi)
    phi = f["azimuth"]
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=1)
    w = np.stack([-np.sin(phi), np.cos(phi), np.zeros(3)], axis=1)
    arm = np.asarray(theta_enc, dtype=float) + f["encoder_offset"]
    cos, sin = np.cos(arm), np.sin(arm)
    radial = f["RA"] - f["RB"] + f["L1"] * cos  # (N, 3)
    centres = radial[:, :, None] * u[None]
    centres[:, :, 2] = -f["L1"] * sin
    return Closure(centres, f["L2"], u, w, cos, sin)


def platform_positions(pi: np.ndarray, theta_enc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics of the per-leg model: the lower intersection of the three spheres.

    Args:
        pi: (18,) parameters (see the module's table); theta_enc: (N, 3) encoder angles [rad].

    Returns:
        p: (N, 3) platform positions [m], NaN where the loops cannot close;
        closes: (N,) bool, True where the spheres meet and their centres are not collinear.
    """
    c = closure(pi, theta_enc)
    solution = trilaterate(c.centres, c.radii)
    return solution.p, ~(solution.collinear | solution.apart)


def identification_jacobian(pi: np.ndarray, theta_enc: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
    """∂p/∂π [m per unit of each parameter] at N poses, by the implicit function theorem.

    Args:
        pi: (18,) parameters; theta_enc: (N, 3) encoder angles [rad];
        p: (N, 3) the model's platform positions there (default: :func:`platform_positions`).

    Returns:
        (N, 3, 18): column k of pose n is the platform's displacement per unit change of π_k
        (m/m for lengths, m/rad for angles). ∂p/∂θ_enc,i equals the encoder-offset column of leg i.
    """
    c = closure(pi, theta_enc)
    if p is None:
        p = trilaterate(c.centres, c.radii).p
    f = unpack(pi)
    n = len(p)
    s = p[:, None, :] - c.centres  # (N, leg, xyz)
    su = np.einsum("nlx,lx->nl", s, c.u)
    sw = np.einsum("nlx,lx->nl", s, c.w)
    sz = s[:, :, 2]
    b = np.zeros((n, 3, N_PARAMS))  # ∂F/∂π: row i depends on leg i's parameters only
    radial = f["RA"] - f["RB"] + f["L1"] * c.cos
    dfd = {  # ∂F_i/∂(field of leg i) = −2 s_i·∂C_i/∂field, (N, 3)
        "L1": -2.0 * (su * c.cos - sz * c.sin),
        "L2": np.broadcast_to(-2.0 * c.radii, (n, 3)),
        "RA": -2.0 * su,
        "RB": 2.0 * su,
        "azimuth": -2.0 * sw * radial,
        "encoder_offset": -2.0 * f["L1"] * (-su * c.sin - sz * c.cos),
    }
    for leg in range(3):
        for k, name in enumerate(LEG_FIELDS):
            b[:, leg, 6 * leg + k] = dfd[name][:, leg]
    return np.linalg.solve(2.0 * s, -b)
