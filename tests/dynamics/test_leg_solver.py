"""The per-leg structured solver against the generic dense one and against Pinocchio's Jacobians.

Tolerances (check — tolerance: reason):

* structured vs generic τ — 1e-12 of peak |τ|: the same exact linear system (12 unknowns, condition
  ~1e2 here) solved two ways in double precision: rounding only (observed ~3e-16).
* structured vs generic λ — 1e-10 of peak |λ|: λ also goes through the generic solver's SVD
  pseudo-inverse and a frame rotation.
* leg Jacobians vs Pinocchio — 1e-13 m/rad: closed form vs Pinocchio's kinematics of the same chain,
  entries ≤ ~2.5 m/rad.
* batched vs per-sample rnea, threads — bit for bit: the same C++ ``rnea`` on the same inputs per
  sample; threads only split the samples.
"""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pinocchio as pin
import pytest
from helpers import THESIS, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings

from delta_pin import DeltaModel, InvalidParametersError, builtin_trajectory, forward_kinematics, joint_motion
from delta_pin.description import MASS_MODELS
from delta_pin.dynamics import pinocchio_forces, torques
from delta_pin.dynamics.leg_solver import delta_rnea, forces, leg_jacobians


def rnea_loop(model: DeltaModel, q, v, a) -> np.ndarray:
    """One ``pin.rnea`` per sample from Python: the solver's previous implementation of this step."""
    return np.array([pin.rnea(model.model, model.data, q[k], v[k], a[k]) for k in range(q.shape[0])])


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
@pytest.mark.slow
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


@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_batched_rnea_is_bit_identical_to_the_per_sample_loop(mass_model):
    params = THESIS.replace(payload=0.3, m_elbow=0.05, I_motor=0.004)
    model = DeltaModel(params, mass_model)
    q, v, a = model.to_generalized(builtin_trajectory(1, params).joints)
    expected = rnea_loop(model, q, v, a)
    assert np.abs(expected).max() > 1.0  # a real load, not zeros on both sides
    for threads in (1, 2):
        assert np.array_equal(delta_rnea(model, q, v, a, num_threads=threads), expected)
    # one sample: rneaInParallel returns a vector then, the solver still gives (1, nv)
    assert np.array_equal(delta_rnea(model, q[:1], v[:1], a[:1]), expected[:1])


def test_batched_rnea_sees_later_model_edits():
    """A pool copies the model: one kept across calls would miss an edit such as replay's armature."""
    model = DeltaModel(THESIS, "lumped")
    motion = builtin_trajectory(3).joints
    q, v, a = model.to_generalized(motion)
    before = forces(model, motion)[0]
    passive = np.setdiff1d(np.arange(model.model.nv), model.actuated_v)
    armature = np.zeros(model.model.nv)
    armature[passive] = 1e-3  # kg·m²
    model.model.armature = armature
    assert np.array_equal(delta_rnea(model, q, v, a), rnea_loop(model, q, v, a))
    after = forces(model, motion)[0]
    # passive armature loads the motors through the loops: at 1e-3 kg·m² about 1e-3 N·m
    assert np.max(np.abs(after - before)) > 1e-5


def test_torques_from_eight_threads_at_once_equal_the_serial_result():
    params = THESIS.replace(payload=0.3)
    motions = [builtin_trajectory(n, params).joints for n in range(1, 9)]
    serial = [torques(params, m, "pinocchio", "distributed") for m in motions]
    with ThreadPoolExecutor(max_workers=8) as pool:
        threaded = list(pool.map(lambda m: torques(params, m, "pinocchio", "distributed"), motions * 3))
    for k, tau in enumerate(threaded):
        assert np.array_equal(tau, serial[k % 8])
    assert np.array_equal(torques(params, motions[0], "pinocchio", "distributed", num_threads=2), serial[0])


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_num_threads_must_be_a_positive_integer(bad):
    with pytest.raises(InvalidParametersError, match="num_threads must be an integer ≥ 1"):
        torques(THESIS, builtin_trajectory(1).joints, "pinocchio", num_threads=bad)
