"""The effective workspace's volume: against the joint-space integral, and the thesis box filled.

Tolerances:

| check | tolerance | reason |
|---|---|---|
| joint vs Cartesian volume | 1 % | change of variables ∫|det J_θ / det J_x| dθ, 5° grid; box-boundary error ≈ 0.05 % |
| the thesis box's volume | 1e-12 relative | the box is all effective: every cell counts, exact but for rounding |
"""

import numpy as np
import pytest
from helpers import THESIS

from delta_pin.analysis.volume import cartesian_domain, cell_centres


def test_volume_by_change_of_variables(thesis_result, open_result):
    """∫ dV = ∫ |det ∂p/∂θ| dθ with ∂p/∂θ = J_x⁻¹ J_θ, summed over the effective grid points."""
    from delta_pin.kinematics import passive_angles
    from delta_pin.workspace_limits import jacobian_determinants

    for result in (thesis_result, open_result):
        p, th, prm = result.effective_points_m, result.effective_theta_rad, result.params
        t2, t3 = passive_angles(prm, p, th)
        djx, djt = jacobian_determinants(prm, p, th, t2, t3)
        joint_space = float(np.sum(np.abs(djt / djx))) * prm.theta1_step**3
        assert joint_space == pytest.approx(result.volume_m3, rel=0.01)


def test_thesis_box_lies_inside_the_admissible_region(thesis_result, reference_membership):
    """For the thesis robot the imposed box is the binding limit: all of it is effective."""
    box_volume = 0.8 * 0.8 * 0.45
    assert thesis_result.volume_m3 == pytest.approx(box_volume, rel=1e-12)
    g = np.linspace(-0.399, 0.399, 41)
    x, y, z = np.meshgrid(g, g, np.linspace(-0.749, -0.301, 31))
    assert np.all(reference_membership(THESIS, np.column_stack([x.ravel(), y.ravel(), z.ravel()])))


def test_the_cells_tile_the_box_within_the_reach(open_box):
    """The domain is the box clipped to the reach (|x|, |y| ≤ |RA − RB| + L1 + L2, |z| ≤ L1 + L2), and a whole
    number of equal cells of at most ``cell_m`` tiles each side: centres half a cell in from either end."""
    reach_z = THESIS.L1 + THESIS.L2  # 1.5 m: the open box reaches 1.5 m down, exactly the reach
    assert cartesian_domain(THESIS) == [(-0.4, 0.4), (-0.4, 0.4), (-0.75, -0.3)]  # the thesis box lies within
    assert cartesian_domain(open_box) == [(-1.0, 1.0), (-1.0, 1.0), (-reach_z, 0.0)]
    assert cartesian_domain(THESIS.replace(z_min=-3.0))[2] == (-reach_z, -0.3)
    centres, side = cell_centres(-0.75, -0.3, 0.02)
    assert len(centres) == 23 and side == pytest.approx(0.45 / 23, rel=1e-15) and side <= 0.02
    assert centres[0] == pytest.approx(-0.75 + side / 2, abs=1e-15)
    assert centres[-1] == pytest.approx(-0.3 - side / 2, abs=1e-15)
