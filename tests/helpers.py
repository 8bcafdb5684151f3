"""Shared test helpers: the thesis robot, hypothesis strategies and a conditioning filter.

Imported by the test modules (``from helpers import …``); ``conftest.py`` keeps only fixtures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import strategies as st

from delta_pin import DeltaParams, forward_kinematics, passive_angles

THESIS = DeltaParams()
REPO_ROOT = Path(__file__).resolve().parent.parent  # the repository: README.md, scripts/, docs/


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


def asymmetric_robot() -> DeltaParams:
    """The shipped illustrative asymmetric robot (``data/robots/asymmetric_example.toml``): legs ±5 mm,
    azimuths ±1°, encoder offsets ~0.5°, non-zero friction."""
    from importlib import resources

    return DeltaParams.from_toml(str(resources.files("delta_pin").joinpath("data/robots/asymmetric_example.toml")))


@st.composite
def asymmetric_geometries(draw) -> DeltaParams:
    """Random asymmetric robots: a random symmetric geometry (:func:`geometries`) with every leg's L1, L2,
    RA, RB off by up to ±2 % of L1 (±12 mm on the thesis robot; at most ±40 % of the nominal, within the
    factor 2 DeltaParams requires), azimuths off by up to ±2°, encoder offsets up to ±1°."""
    base = draw(geometries())
    dev = st.floats(-0.02, 0.02)
    values = {}
    for name in ("L1", "L2", "RA", "RB"):
        cap = 0.4 * getattr(base, name)
        values[f"d{name}"] = tuple(float(np.clip(draw(dev) * base.L1, -cap, cap)) for _ in range(3))
    values["motor_azimuths"] = tuple(a + np.radians(draw(st.floats(-2.0, 2.0))) for a in base.motor_azimuths)
    values["encoder_offsets"] = tuple(np.radians(draw(st.floats(-1.0, 1.0))) for _ in range(3))
    return base.replace(**values)
