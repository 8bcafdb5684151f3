"""The closure algebra Methods A and B share (:mod:`delta_pin.dynamics.closure`) against its definitions."""

import numpy as np
from helpers import geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings

from delta_pin import elbow_positions, forward_kinematics
from delta_pin.dynamics.closure import closure_terms
from delta_pin.kinematics import forearm_vectors


@settings(max_examples=30, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_closure_terms_are_the_forearm_vectors_and_elbow_derivatives(params, theta):
    """Methods A and B's s = P − E, E′ and E″ against their definitions (E″ by a second difference,
    h = 1e-4 rad: truncation O(h²·L1) ≈ 1e-8·L1, rounding O(ε·L1/h²) ≈ 2e-8·L1)."""
    assume(well_conditioned(params, theta))
    p = forward_kinematics(params, theta)[None]
    terms = closure_terms(params, p, theta[None])
    s, e1, e2 = terms.vectors()
    np.testing.assert_allclose(s, forearm_vectors(params, p, theta[None]), atol=1e-15 * params.L2)
    np.testing.assert_allclose(np.linalg.norm(s, axis=-1), params.L2, rtol=1e-13)  # a closed loop
    for k, component in enumerate(terms.s):  # the component arrays are the stacks' columns
        assert np.array_equal(component, s[..., k])
    np.testing.assert_array_equal(terms.cos, np.cos(theta[None]))
    # E_i depends on θ_i only: perturb all three angles at once and read each leg's own column.
    h1, h2 = 1e-6, 1e-4
    e_fd = (elbow_positions(params, theta[None] + h1) - elbow_positions(params, theta[None] - h1)) / (2 * h1)
    np.testing.assert_allclose(e1, e_fd, atol=1e-9 * params.L1)
    e_dd = (elbow_positions(params, theta[None] + h2) - 2 * elbow_positions(params, theta[None])
            + elbow_positions(params, theta[None] - h2)) / h2**2
    np.testing.assert_allclose(e2, e_dd, atol=1e-7 * params.L1)
