"""The closure algebra Methods A and B share: forearm vectors s_i = P_i − E_i and the elbow's derivatives.

Built on :mod:`delta_pin.kinematics`' frames; each method then goes its own way
(:mod:`~delta_pin.dynamics.lagrange`, :mod:`~delta_pin.dynamics.virtual_work`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..conditioning import Components
from ..kinematics import arm_plane_components, leg_axes, leg_lengths
from ..params import DeltaParams


@dataclass(frozen=True)
class ClosureTerms:
    """The closure algebra of Methods A and B: s_i = P_i − E_i, E'_i = ∂E_i/∂θ_i and E''_i, N samples.

    Attributes:
        s: forearm vectors [m] (length L2 on a closed loop), as x, y, z components, each (N, 3).
        e1, e2: first and second derivatives of the elbow E_i with respect to θ_i [m/rad, m/rad²],
            the same way (E_i = RA·u_i + L1·g(θ_i), so E' = L1·g′ and E'' = −L1·g).
        cos: cos θ_i (N, 3), which the gravity moments need.

    Component arrays, not (N, 3, 3) stacks: Method A is all dot products of leg vectors, and
    elementwise products of (N, 3) arrays are its fastest form in numpy; :meth:`vectors` stacks
    them for Method B's matrix algebra. One cos/sin of θ for all of it (a hot path).
    """

    s: Components
    e1: Components
    e2: Components
    cos: np.ndarray

    def vectors(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, E', E'' as (N, 3, 3) stacks (sample, leg, xyz)."""
        s, e1, e2 = (np.stack(x, axis=-1) for x in (self.s, self.e1, self.e2))
        return s, e1, e2


def closure_terms(params: DeltaParams, p: np.ndarray, theta: np.ndarray) -> ClosureTerms:
    """:class:`ClosureTerms` at platform positions p (N, 3) [m] and motor angles θ (N, 3) [rad].

    Equal to :func:`forearm_vectors` and to the derivatives of :func:`elbow_positions` (tested),
    computed without their intermediate broadcasts.
    """
    u, _ = leg_axes(params)
    l1, _, ra, rb = leg_lengths(params)
    g_u, g_z, gp_u, gp_z = arm_plane_components(theta)
    lg_u, lg_z, lgp_u, lgp_z = (l1 * x for x in (g_u, g_z, gp_u, gp_z))
    radial = rb - ra - lg_u  # s along u_i: RB − (RA + L1 cos θ)
    return ClosureTerms(
        s=(p[:, :1] + radial * u[:, 0], p[:, 1:2] + radial * u[:, 1], p[:, 2:3] - lg_z),
        e1=(lgp_u * u[:, 0], lgp_u * u[:, 1], lgp_z),  # E' = L1·g′(θ)
        e2=(-lg_u * u[:, 0], -lg_u * u[:, 1], -lg_z),  # E'' = −L1·g(θ)
        cos=g_u,
    )
