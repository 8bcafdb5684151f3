"""The Pinocchio closed-loop model against the closed-form kinematics.

Tolerances: positions 1e-12 m (double precision on lengths of ~1 m through a few products);
velocity/acceleration constraint 1e-11 (rates up to ~30 rad/s and ~10³ rad/s² in these samples).
"""

import numpy as np
import pinocchio as pin
import pytest
from helpers import THESIS, motor_angles, well_conditioned
from hypothesis import assume, given, settings

from delta_pin import DeltaModel, elbow_positions, forward_kinematics, joint_motion, leg_axes


def _sample_motion(params, theta, seed=0):
    rng = np.random.default_rng(seed)
    p = forward_kinematics(params, theta)
    return joint_motion(params, p, rng.normal(size=3) * 2.0, rng.normal(size=3) * 40.0)


@settings(max_examples=30, deadline=None)
@given(theta=motor_angles)
def test_constraints_hold_at_kinematic_states(any_model, theta):
    assume(well_conditioned(THESIS, theta))
    m = _sample_motion(THESIS, theta)
    q, v, a = (x[0] for x in any_model.to_generalized(m))
    assert np.max(np.abs(any_model.constraint_residual(q))) <= 1e-12
    jc = any_model.constraint_jacobian(q)
    assert jc.shape == (9, 12)
    assert np.linalg.matrix_rank(jc) == any_model.model.nv - 3
    assert np.max(np.abs(jc @ v)) <= 1e-11
    assert np.max(np.abs(jc @ a + any_model.constraint_drift(q, v))) <= 1e-9


def test_drift_is_the_derivative_of_the_jacobian(lumped_model):
    """J̇·v from a central difference of J along v (h = 1e-6: error ~1e-9)."""
    m = _sample_motion(THESIS, np.radians([20.0, 35.0, 5.0]))
    q, v, _ = (x[0] for x in lumped_model.to_generalized(m))
    h = 1e-6
    jdot_v = (lumped_model.constraint_jacobian(pin.integrate(lumped_model.model, q, v * h)) @ v
              - lumped_model.constraint_jacobian(pin.integrate(lumped_model.model, q, -v * h)) @ v) / (2 * h)
    np.testing.assert_allclose(lumped_model.constraint_drift(q, v), jdot_v, atol=1e-6)


def test_frames_match_the_closed_form_geometry(lumped_model):
    """Pinocchio's elbow and socket positions equal E_i and P_i of the kinematics module."""
    theta = np.radians([10.0, 40.0, -15.0])
    p = forward_kinematics(THESIS, theta)
    q = lumped_model.to_generalized(joint_motion(THESIS, p))[0][0]
    model, data = lumped_model.model, lumped_model.data
    pin.framesForwardKinematics(model, data, q)
    e = elbow_positions(THESIS, theta)
    u, _ = leg_axes(THESIS)
    for i in range(3):
        np.testing.assert_allclose(data.oMi[model.getJointId(f"leg{i + 1}_elbow_a")].translation, e[i], atol=1e-14)
        np.testing.assert_allclose(data.oMf[model.getFrameId(f"leg{i + 1}_loop_b")].translation,
                                   p + THESIS.RB * u[i], atol=1e-14)
        np.testing.assert_allclose(data.oMf[model.getFrameId(f"leg{i + 1}_loop_a")].translation,
                                   p + THESIS.RB * u[i], atol=1e-12)


def test_model_bookkeeping(lumped_model):
    assert lumped_model.constraint_dim == 9
    assert lumped_model.actuated_joint_names == ["leg1_motor", "leg2_motor", "leg3_motor"]
    names = [lumped_model.model.names[i] for i in range(1, lumped_model.model.njoints)]
    assert sorted(lumped_model.actuated_v) == sorted(
        lumped_model.model.idx_vs[lumped_model.model.getJointId(n)] for n in names if n.endswith("_motor"))


def test_random_geometry_model_closes():
    params = THESIS.replace(L1=0.4, L2=0.9, RA=0.15, RB=0.06, motor_azimuths_deg=(90.0, 210.0, 330.0))
    model = DeltaModel(params, "distributed")
    m = _sample_motion(params, np.radians([25.0, 30.0, 35.0]))
    q, v, a = (x[0] for x in model.to_generalized(m))
    assert np.max(np.abs(model.constraint_residual(q))) <= 1e-12
    assert np.max(np.abs(model.constraint_jacobian(q) @ v)) <= 1e-11
    assert np.max(np.abs(model.constraint_jacobian(q) @ a + model.constraint_drift(q, v))) <= 1e-9


@pytest.mark.parametrize("mass_model", ["foo", ""])
def test_bad_mass_model(mass_model):
    from delta_pin import InvalidParametersError

    with pytest.raises(InvalidParametersError, match="unknown mass model"):
        DeltaModel(THESIS, mass_model)
