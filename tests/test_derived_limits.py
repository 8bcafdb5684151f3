"""The limits a robot derives from its geometry (delta_pin/derived_limits.py): the box its θ3 limits imply.

Tolerances: the polygon's bounds against a brute-force lattice of spacing 1 % of L2, to two spacings (a
vertex falls between lattice points); membership of FK points exact (the box is widened by 1e-6 of the reach).
"""

import math

import numpy as np
import pytest
from helpers import geometries
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin.derived_limits import BOX_MARGIN, derived_limits
from delta_pin.kinematics import forward_kinematics_masked, leg_axes


@settings(max_examples=40, deadline=None)
@given(geometries(), st.floats(20.0, 60.0), st.floats(100.0, 160.0), st.integers(0, 2**31 - 1))
def test_the_derived_box_removes_nothing_the_theta3_limits_admit(params, lo_deg, hi_deg, seed):
    """Every reachable point below the base with θ3 inside the limits lies inside the derived box, and the box's
    x, y bounds are those of the polygon |p·w_i| limits cut out (brute force on a 2D lattice, 1 % of L2)."""

    p = params.replace(theta3_min_deg=lo_deg, theta3_max_deg=hi_deg)
    rng = np.random.default_rng(seed)
    pts, closes = forward_kinematics_masked(p, rng.uniform(-np.pi / 2, np.pi / 2, size=(4000, 3)))
    pts = pts[closes]
    _, w = leg_axes(p)
    s = pts @ w.T  # p·w_i = L2 cos θ3_i (the forearm meets the shaft direction at θ3)
    admitted = np.all((s > p.L2 * math.cos(p.theta3_max)) & (s < p.L2 * math.cos(p.theta3_min)), axis=1)
    admitted &= pts[:, 2] < 0.0
    q = pts[admitted]
    assert np.all((q[:, 0] > p.x_min) & (q[:, 0] < p.x_max) & (q[:, 1] > p.y_min) & (q[:, 1] < p.y_max))
    assert np.all((q[:, 2] > p.z_min) & (q[:, 2] < p.z_max))
    step = 0.01 * p.L2
    g = np.arange(-2 * p.L2, 2 * p.L2, step)
    xy = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    proj = xy @ w[:, :2].T
    inside = xy[np.all((proj > p.L2 * math.cos(p.theta3_max)) & (proj < p.L2 * math.cos(p.theta3_min)), axis=1)]
    assert inside.min(axis=0) == pytest.approx([p.x_min, p.y_min], abs=2 * step)
    assert inside.max(axis=0) == pytest.approx([p.x_max, p.y_max], abs=2 * step)


def test_theta3_limits_nothing_can_meet_leave_the_reach_as_the_box():
    """θ3 ∈ (100°, 135°) puts every p·w_i below 0, impossible when the motors are 120° apart (Σ w_i = 0): the
    polygon is empty, the box falls back to the reach, and the workspace is empty (θ3 removes every point)."""
    from helpers import THESIS

    from delta_pin.analysis.workspace import evaluate_grid
    from delta_pin.workspace_limits import CONSTRAINT_BITS

    p = THESIS.replace(L1=0.5, theta3_min_deg=100, theta1_step_deg=15)
    reach = max(abs(leg.RA - leg.RB) + leg.L1 + leg.L2 for leg in p.legs)
    margin = BOX_MARGIN * reach
    assert (p.x_min, p.x_max, p.y_min, p.y_max) == (-reach - margin, reach + margin, -reach - margin, reach + margin)
    assert derived_limits(vars(p)) == p.default_limits()
    _, _, flags = evaluate_grid(p)
    assert len(flags) > 0 and np.all(flags & CONSTRAINT_BITS["theta3"])
