"""The per-leg structured solver against the generic dense one and against Pinocchio's Jacobians.

Tolerance 1e-12 relative: both solve the same exact linear system in double precision (12
unknowns, condition numbers ~1e2 on these trajectories), so they differ by rounding only.
"""

import numpy as np
import pytest
from hypothesis import assume, given, settings

from conftest import THESIS, geometries, motor_angles, well_conditioned
from delta_pin import DeltaModel, builtin_trajectory, forward_kinematics, joint_motion
from delta_pin.description import MASS_MODELS
from delta_pin.dynamics import pinocchio_forces
from delta_pin.leg_solver import forces, leg_jacobians


@pytest.mark.parametrize("mass_model", MASS_MODELS)
@pytest.mark.parametrize("n", [2, 8])
def test_structured_equals_generic(mass_model, n):
    params = THESIS.replace(payload=0.3, m_elbow=0.05, I_motor=0.004)
    model = DeltaModel(params, mass_model)
    motion = builtin_trajectory(n, params).joints
    f_ext = np.array([4.0, -3.0, 12.0])
    generic = pinocchio_forces(model, motion, f_ext)
    tau, lam = forces(model, motion, f_ext)
    assert np.max(np.abs(tau - generic.tau)) <= 1e-12 * np.max(np.abs(generic.tau))
    # the closure forces agree too: generic λ is in each closure's LOCAL frame, ours in the world frame
    q = model.to_generalized(motion)[0]
    for k in (0, len(motion) // 2, len(motion) - 1):
        model.constraint_residual(q[k])  # refreshes oMc1
        rotations = [cd.oMc1.rotation for cd in model.constraint_datas]
        world = np.concatenate([r @ generic.constraint_forces[k, 3 * i: 3 * i + 3] for i, r in enumerate(rotations)])
        np.testing.assert_allclose(lam[k].ravel(), world, atol=1e-10 * np.abs(world).max())


@settings(max_examples=25, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_leg_jacobians_equal_pinocchios_constraint_jacobian(params, theta):
    assume(well_conditioned(params, theta))
    model = DeltaModel(params, "distributed")
    motion = joint_motion(params, forward_kinematics(params, theta))
    q = model.to_generalized(motion)[0][0]
    jc = model.constraint_jacobian(q)  # LOCAL frame of each tip
    jac = leg_jacobians(model, motion)[0]
    for i, cd in enumerate(model.constraint_datas):
        world = cd.oMc1.rotation @ jc[3 * i: 3 * i + 3]
        np.testing.assert_allclose(world[:, model.leg_q[i]], jac[i], atol=1e-13)
        np.testing.assert_allclose(world[:, model.platform_q], -np.eye(3), atol=1e-13)
