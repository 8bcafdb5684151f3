"""The per-leg geometry of one robot as read-only arrays, derived once per robot.

Every kinematic formula works leg by leg with (3,) arrays of the legs' lengths and the directions of their
azimuths. :class:`LegArrays` holds them for one robot; :attr:`DeltaParams.leg_arrays
<delta_pin.params.DeltaParams.leg_arrays>` makes it on first use and keeps it, so that a workspace check or a
planner's many kinematics calls derive them once instead of at every helper. The arrays are read-only: the
view is shared by every caller (and thread) of the robot.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from .legs_table import LEG_LENGTHS


@dataclasses.dataclass(frozen=True, eq=False)
class LegArrays:
    """One robot's per-leg geometry, each array (3,) in leg order (leg i = motor i + 1) or (3, 3) with row = leg.

    Attributes:
        L1, L2, RA, RB: leg i's arm and forearm lengths and base and platform radii [m]: the nominal scalar plus
            its deviation (``L1 + dL1[i]``), so exactly the scalar for a symmetric robot.
        azimuth: φ_i [rad] (``motor_azimuths``); encoder_offset: [rad] (``encoder_offsets``).
        cos_azimuth, sin_azimuth: cos φ_i, sin φ_i [1].
        u: (3, 3) outward unit vectors ``u_i = (cos φ_i, sin φ_i, 0)`` [1]; w: (3, 3) shaft directions
            ``w_i = ẑ × u_i = (−sin φ_i, cos φ_i, 0)`` [1] (the kinematics' frame, :mod:`delta_pin.kinematics`).
        lengths: per leg (L1, L2, RA, RB) as Python floats [m], for the scalar expressions of the formulas.

    Compared by identity (``eq=False``): a robot's equality is its fields', never its view.
    """

    L1: np.ndarray
    L2: np.ndarray
    RA: np.ndarray
    RB: np.ndarray
    azimuth: np.ndarray
    encoder_offset: np.ndarray
    cos_azimuth: np.ndarray
    sin_azimuth: np.ndarray
    u: np.ndarray
    w: np.ndarray
    lengths: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)  # shared by every caller of the robot

    @classmethod
    def from_fields(cls, p: Mapping[str, Any]) -> LegArrays:
        """The view of a robot's field values ``p`` (name → SI: the nominal lengths, their deviations ``dL1`` …,
        ``motor_azimuths``, ``encoder_offsets``; ``vars(params)`` will do)."""
        lengths = {name: np.array([p[name] + d for d in p["d" + name]]) for name in LEG_LENGTHS}
        azimuth = np.array(p["motor_azimuths"], dtype=float)
        cos, sin = np.cos(azimuth), np.sin(azimuth)
        u = np.stack([cos, sin, np.zeros(3)], axis=1)
        w = np.stack([-sin, cos, np.zeros(3)], axis=1)
        columns = [lengths[name].tolist() for name in LEG_LENGTHS]
        return cls(L1=lengths["L1"], L2=lengths["L2"], RA=lengths["RA"], RB=lengths["RB"], azimuth=azimuth,
                   encoder_offset=np.array(p["encoder_offsets"], dtype=float), cos_azimuth=cos, sin_azimuth=sin,
                   u=u, w=w, lengths=tuple(tuple(float(c[i]) for c in columns) for i in range(3)))
