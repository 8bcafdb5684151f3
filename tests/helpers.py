"""Shared test helpers: the thesis robot, hypothesis strategies and a conditioning filter.

Imported by the test modules (``from helpers import …``); ``conftest.py`` keeps only fixtures.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from delta_pin import DeltaParams, forward_kinematics, passive_angles

THESIS = DeltaParams()


@st.composite
def geometries(draw) -> DeltaParams:
    """Random valid rotary-delta geometries around realistic proportions (SI)."""
    l1 = draw(st.floats(0.15, 1.0))
    l2 = draw(st.floats(1.2, 2.5)) * l1
    ra = draw(st.floats(0.1, 0.5)) * l1
    rb = draw(st.floats(0.05, 0.9)) * ra
    return THESIS.replace(L1=l1, L2=l2, RA=ra, RB=rb)


def well_conditioned(params: DeltaParams, theta: np.ndarray) -> bool:
    """Motor angles whose FK exists and whose legs stay away from singularities.

    Round-trip tolerances of 1e-12 only make sense where the IK/FK maps are well conditioned:
    passive angles inside the thesis's joint limits, with a margin.
    """
    try:
        p = forward_kinematics(params, theta)
    except Exception:
        return False
    t2, t3 = passive_angles(params, p, theta)
    return bool(np.all((t2 > np.radians(20)) & (t2 < np.radians(160)) & (t3 > np.radians(55)) & (t3 < np.radians(125))))


motor_angles = st.tuples(*[st.floats(-np.radians(60), np.radians(85))] * 3).map(np.array)
