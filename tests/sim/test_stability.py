"""Open-loop stability: the linearized closed-loop dynamics, growth fits, and trajectory 8's verdict.

Tolerances and why:

* linearization vs Method B's M and ∂G/∂θ, 1e-4 relative: the same rest dynamics by two routes —
  Pinocchio's ``constraintDynamics`` with a 1e-6 kg·m² passive armature (massless lumped forearms need
  it; it perturbs the reduced inertia of ~0.5 kg·m² by ~1e-6) and central differences (h = 1e-6,
  error ~1e-10); observed ~1e-7.
* hold torques hold: |θ̈| at rest ≤ 1e-9 rad/s² (rounding of a 12-DoF solve; observed ~1e-14).
* fitted vs linearized growth on trajectory 8, 25 % (the issue's bound): the error is linearized at
  the end state while the last second still moves 0.2 m along the path; observed ≤ 2 %.
"""

import numpy as np
import pytest
from helpers import THESIS, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings

from delta_pin import InvalidParametersError, forward_kinematics
from delta_pin.dynamics.virtual_work import jacobian_and_rate
from delta_pin.dynamics.virtual_work import torques as method_b
from delta_pin.sim.replay import DEFAULT_ARMATURE, replay
from delta_pin.sim.stability import fitted_growth_rate, linearize_at_rest
from delta_pin.straight_line import builtin_trajectory


def _method_b_rest_eigenvalues(params, point, h=1e-6):
    """Eigenvalues of ẍ = −M⁻¹·K·x at rest from Method B: M = I_b + m·JᵀJ, K = ∂G/∂θ (static torques)."""
    from delta_pin import inverse_kinematics

    theta = inverse_kinematics(params, point)
    zero = np.zeros((1, 3))
    jac = jacobian_and_rate(params, point[None], zero, theta[None])[0][0]
    mass = params.lumped_arm_inertia * np.eye(3) + params.lumped_platform_mass * jac.T @ jac

    def static(th):
        return method_b(params, forward_kinematics(params, th)[None], zero, zero)[0]

    stiffness = np.column_stack([(static(theta + h * e) - static(theta - h * e)) / (2 * h) for e in np.eye(3)])
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.linalg.solve(mass, stiffness), np.zeros((3, 3))]])
    eig = np.linalg.eigvals(a)
    return eig[np.argsort(-eig.real, kind="stable")]


def _ordered(eig):
    """Eigenvalues by real part, then imaginary part; real parts that are rounding noise (±1e-16 on the
    oscillatory pairs) count as equal, so that the pairs sort by frequency in both lists."""
    return eig[np.lexsort((eig.imag, np.round(eig.real, 6)))]


@pytest.mark.parametrize("n", [1, 4])
def test_linearization_equals_method_b_at_the_thesis_end_points(n):
    point = builtin_trajectory(n, dt=None, grid="thesis").end
    lin = linearize_at_rest(THESIS, "lumped", point, armature=DEFAULT_ARMATURE)
    assert lin.rest_acceleration <= 1e-9
    expected = _method_b_rest_eigenvalues(THESIS, point)
    assert lin.growth_rate > 0.5  # both end points are unstable rest states of the thesis robot
    np.testing.assert_allclose(_ordered(lin.eigenvalues), _ordered(expected), rtol=1e-4, atol=1e-6)


@settings(max_examples=10, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_linearization_equals_method_b_on_random_robots(params, theta):
    assume(well_conditioned(params, theta))
    point = forward_kinematics(params, theta)
    lin = linearize_at_rest(params, "lumped", point, armature=DEFAULT_ARMATURE)
    assert lin.rest_acceleration <= 1e-9
    expected = _method_b_rest_eigenvalues(params, point)
    assert lin.growth_rate == pytest.approx(expected[0].real, rel=1e-4, abs=1e-6)


def test_fitted_growth_rate_recovers_an_exponential():
    t = np.linspace(0.0, 4.0, 4001)
    error = 1e-12 * np.exp(3.7 * t) * (1 + 1e-3 * np.sin(50 * t))  # a wiggle, as a replay error has
    assert fitted_growth_rate(t, error) == pytest.approx(3.7, rel=1e-3)
    # a run shorter than the window: the whole run is fitted
    assert fitted_growth_rate(t[:400], error[:400]) == pytest.approx(3.7, rel=1e-2)
    error[0] = 0.0  # the exact initial state is skipped, not logged as −inf
    assert np.isfinite(fitted_growth_rate(t[:400], error[:400]))
    with pytest.raises(InvalidParametersError, match="two positive error samples"):
        fitted_growth_rate(t[:3], np.zeros(3))


def test_linearization_rejects_bad_options():
    with pytest.raises(InvalidParametersError, match="step"):
        linearize_at_rest(THESIS, "lumped", [0.0, 0.0, -0.6], step=0.0)
    with pytest.raises(InvalidParametersError, match="armature"):
        linearize_at_rest(THESIS, "lumped", [0.0, 0.0, -0.6], armature=-1.0)


@pytest.mark.slow
def test_trajectory_8_grows_at_the_rate_of_the_linearized_plant():
    """The open-loop error of trajectory 8 grows exponentially in both engines, at the rate the linearized
    dynamics at its end state predicts: the drift is the plant's instability, not a torque error."""
    from delta_pin.sim.mujoco_engine import replay as mujoco_replay

    traj = builtin_trajectory(8)
    rate = linearize_at_rest(THESIS, "distributed", traj.end).growth_rate
    assert np.exp(rate * traj.profile.duration) > 1e3  # the validation's "exponential" threshold
    for rp in (replay(THESIS, traj, "distributed"), mujoco_replay(THESIS, traj, "distributed")):
        assert fitted_growth_rate(rp.t, rp.error) == pytest.approx(rate, rel=0.25)
