"""Condition numbers of the small systems, the limits' tests and the assembly-branch geometry.

| check | tolerance | reason |
|---|---|---|
| κ_F against numpy's | 1e-12 relative | the same quantity by another route (an inverse), well-conditioned draws |
| mirror on the spheres | 1e-12 m | a reflection: |mirror − C_i| = |p − C_i| to rounding |
"""

import re

import numpy as np
import pytest
from helpers import THESIS, asymmetric_geometries, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from delta_pin import SingularConfigurationError, forward_kinematics
from delta_pin.conditioning import (
    COND_MAX,
    SERIAL_COND_MAX,
    check_j_theta,
    check_jx_conditioning,
    forearm_assembly,
    inverse_condition,
    solve_columns,
)
from delta_pin.errors import check_conditioned
from delta_pin.kinematics import assembly_branch, forearm_components, forearm_vectors, jacobians, sphere_centres


def test_the_limits_are_six_digits():
    """COND_MAX loses 6 of the 16 digits (κ·ε ≈ 2.2e-10 ≤ 1e-9); the serial limit is its square root (error κ²·ε)."""
    assert COND_MAX * np.finfo(float).eps == pytest.approx(2.22e-10, rel=1e-2)
    assert SERIAL_COND_MAX**2 == COND_MAX


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(1e-3, 1e3))
def test_inverse_condition_is_the_frobenius_one(seed, scale):
    """1/κ_F from the adjugate equals 1/(‖A‖_F·‖A⁻¹‖_F) (numpy's ``cond(A, "fro")``), for 3 × 3 stacks by
    columns (solve_columns, whose solution it accompanies) and for 2 × 2; any scale."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(20, 3, 3)) * scale
    rhs = rng.normal(size=(20, 3))
    x, det, rcond = solve_columns(a, rhs)  # a[n, j] is column j of A_n
    matrix = np.swapaxes(a, 1, 2)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", matrix, x), rhs, atol=1e-9 * np.abs(rhs).max())
    np.testing.assert_allclose(1.0 / rcond, np.linalg.cond(matrix, "fro"), rtol=1e-9)
    np.testing.assert_allclose(det, np.linalg.det(matrix), rtol=1e-9)
    g = rng.normal(size=(20, 2, 2)) * scale
    sq = np.einsum("nij,nij->n", g, g)
    np.testing.assert_allclose(1.0 / inverse_condition(np.linalg.det(g), sq, sq), np.linalg.cond(g, "fro"), rtol=1e-9)


def test_a_singular_or_zero_matrix_has_no_condition():
    assert inverse_condition(0.0, 2.0, 1.0) == 0.0
    assert np.isnan(inverse_condition(0.0, 0.0, 0.0))  # counted singular by the test (NaN never passes)
    with pytest.raises(SingularConfigurationError, match=r"^x at 1: inf$") as info:
        check_conditioned(np.array([0.5, 0.0]), COND_MAX, lambda k, _, kappa: f"x at {k}: {kappa:.3g}")
    assert info.value.index == 1 and info.value.value == np.inf


def test_the_checks_refuse_at_their_limits():
    """κ = limit is refused, just below it passes; the messages name the sample, leg, κ and the limit."""
    check_jx_conditioning(np.array([1.0, 1.0 / (COND_MAX * (1 - 1e-9))]))
    with pytest.raises(SingularConfigurationError, match=re.escape(
            "J_x is nearly singular at sample 1: a parallel singularity (condition number κ(J_x) = 1e+06 ≥ 1e+06, the "
            "limit")) as info:
        check_jx_conditioning(np.array([1.0, 1.0 / COND_MAX]))
    assert info.value.value == pytest.approx(COND_MAX)
    j_theta = np.full((2, 3), 0.3)
    j_theta[1, 2] = THESIS.L1 / SERIAL_COND_MAX * (1 + 1e-9)
    check_j_theta(THESIS, j_theta)
    check_j_theta(THESIS, THESIS.L2 * j_theta, per_metre=THESIS.L2)  # Methods A and B hold s·E′ = L2·J_θ
    j_theta[1, 2] = -THESIS.L1 / SERIAL_COND_MAX
    with pytest.raises(SingularConfigurationError, match=re.escape(
            "J2 is nearly singular at sample 1 (leg 3: a serial singularity") + r".*= 1e\+03 ≥ 1e\+03, the limit\)$"):
        check_j_theta(THESIS, THESIS.L2 * j_theta, "J2", per_metre=THESIS.L2)


@settings(max_examples=50, deadline=None)
@given(params=st.one_of(geometries(), asymmetric_geometries()), theta=motor_angles)
def test_the_assembly_geometry(params, theta):
    """forearm_assembly on a closed configuration: κ_F of J_x as numpy computes it from the Jacobian; the
    mirror on all three forearm spheres (the other branch's point for the same angles); FK's point below."""
    assume(well_conditioned(params, theta))
    p = forward_kinematics(params, theta)[None]
    s = forearm_vectors(params, p, theta[None])
    components = forearm_components(params, p, theta[None])
    for k in range(3):  # the component form of the forearm vectors
        np.testing.assert_allclose(components[k], s[..., k], atol=1e-15 * params.L2)
    branch = forearm_assembly(params.leg_array("L2"), p, components)
    j_x = jacobians(params, p, theta[None])[0]
    np.testing.assert_allclose(branch.condition, np.linalg.cond(j_x, "fro"), rtol=1e-12)
    radii = np.linalg.norm(branch.mirror[:, None, :] - sphere_centres(params, theta[None]), axis=-1)
    np.testing.assert_allclose(radii, params.leg_array("L2")[None], atol=1e-12)
    assert branch.height[0] < 0.0 and branch.mirror[0, 2] > p[0, 2]  # FK's point is the lower one
    np.testing.assert_allclose(assembly_branch(params, p, theta[None]).mirror, branch.mirror, atol=1e-14)
