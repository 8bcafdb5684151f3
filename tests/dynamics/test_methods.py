"""Inverse dynamics: three methods against each other, energy, the thesis and ADAMS.

| check | tolerance | reason |
|---|---|---|
| Pinocchio vs A vs B | 1e-9 of peak |τ| | issue requirement; observed ~1e-15 (same physics, exact algebra) |
| power balance | 1e-6 relative | central difference with h = 1e-6 s: O(h²) truncation, O(ε·E/h) ≈ 1e-8 rounding |
| stored Method A | 1e-12 N·m | issue requirement; observed ≤ 9e-13 (the slow trajectories add p0 ≈ 0.5 to a) |
| ADAMS RMS | 1.5 / 3.7 N·m (1–4), 0.5 N·m (5–8) | issue bounds (ADAMS is another model: point masses, its own solver) |
"""

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import THESIS, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from delta_pin import (
    InvalidParametersError,
    SingularConfigurationError,
    forward_kinematics,
    jacobians,
    joint_motion,
    thesis_ros,
)
from delta_pin.analysis.adams import compare_to_adams
from delta_pin.description import MASS_MODELS
from delta_pin.dynamics import delta_model, torques
from delta_pin.dynamics.lagrange import torques as method_a
from delta_pin.trajectory import builtin_trajectory, sample_line

METHODS_AB = ("lagrange", "virtual_work")


def peak_rel(x, ref):
    return np.max(np.abs(x - ref)) / np.max(np.abs(ref))


@pytest.mark.parametrize("n", range(1, 9))
def test_three_methods_agree_on_thesis_trajectories(n):
    traj = builtin_trajectory(n)
    ref = torques(THESIS, traj.joints, "pinocchio", "lumped")
    for method in METHODS_AB:
        assert peak_rel(torques(THESIS, traj.joints, method), ref) <= 1e-9


@settings(max_examples=40, deadline=None)
@given(params=geometries(), theta=motor_angles, payload=st.floats(0.0, 3.0), m_elbow=st.floats(0.0, 0.5),
       i_motor=st.floats(0.0, 0.05), r_mass=st.floats(0.0, 1.0), seed=st.integers(0, 2**16))
@pytest.mark.slow
def test_three_methods_agree_on_random_states(params, theta, payload, m_elbow, i_motor, r_mass, seed):
    assume(well_conditioned(params, theta))
    params = params.replace(payload=payload, m_elbow=m_elbow, I_motor=i_motor, r_mass=r_mass)
    rng = np.random.default_rng(seed)
    p = forward_kinematics(params, theta)
    motion = joint_motion(params, p, rng.normal(size=3) * 2 * params.L1, rng.normal(size=3) * 40 * params.L1)
    f_ext = rng.normal(size=3) * 20.0
    ref = torques(params, motion, "pinocchio", "lumped", f_ext=f_ext)
    for method in METHODS_AB:
        assert peak_rel(torques(params, motion, method, f_ext=f_ext), ref) <= 1e-9


def _energy(model, q, v):
    return pin.computeKineticEnergy(model.model, model.data, q, v) + pin.computePotentialEnergy(
        model.model, model.data, q)


@pytest.mark.parametrize("mass_model", MASS_MODELS)
@pytest.mark.parametrize("n", [1, 4, 7])
def test_power_balance(mass_model, n):
    """Σ τ_i θ̇_i = d/dt(kinetic + potential) at exact states, away from the LSPB switches."""
    params = THESIS.replace(payload=0.4, m_elbow=0.1, I_motor=0.002)
    model = delta_model(params, mass_model)
    traj = builtin_trajectory(n, params)
    prof = traj.profile
    h = 1e-6
    times = np.array([0.3, 0.5, 0.7]) * prof.blend_time  # accelerating
    times = np.concatenate([times, [0.5 * prof.duration, prof.duration - 0.4 * prof.blend_time]])
    for t in times:
        phase = prof.phase(np.array([t]))
        states = sample_line(params, traj.start, traj.end, prof, np.array([t - h, t, t + h]), np.repeat(phase, 3))
        q, v, _ = model.to_generalized(states.joints)
        de_dt = (_energy(model, q[2], v[2]) - _energy(model, q[0], v[0])) / (2 * h)
        tau = torques(params, states.joints, "pinocchio", mass_model)[1]
        power = tau @ states.joints.theta_dot[1]
        assert power == pytest.approx(de_dt, rel=1e-6, abs=1e-6 * np.abs(tau).max())


@pytest.mark.parametrize("n", range(1, 9))
def test_reproduces_the_thesis_stored_method_a_with_its_documented_error(n):
    """The thesis added p0 to v and a; doing the same reproduces its stored torques (to 1e-12 N·m: the
    same formulas in double precision, observed ≤ 9e-13 on the slow ones, whose a carries p0 ≈ 0.5)."""
    traj = builtin_trajectory(n, grid="thesis")
    ros = thesis_ros(n)
    stored = np.column_stack([ros.tauA1_Nm, ros.tauA2_Nm, ros.tauA3_Nm])
    wrong = method_a(THESIS, traj.p, traj.v + traj.start, traj.a + traj.start)
    assert np.max(np.abs(wrong - stored)) <= 1e-12
    # … and the correct physics differs from them by several N·m on the fast trajectories and about
    # 1 N·m on the slow ones (reference README: up to 6.2–8.4 and about 1)
    correct = method_a(THESIS, traj.p, traj.v, traj.a)
    low, high = (3.0, 10.0) if n <= 4 else (0.5, 2.0)
    assert low < np.max(np.abs(correct - stored)) < high


@pytest.mark.parametrize("n, mass_model, bound", [(n, "adams", 1.5) for n in (1, 2, 3, 4)]
                         + [(n, "lumped", 3.7) for n in (1, 2, 3, 4)]
                         + [(n, mm, 0.5) for n in (5, 6, 7, 8) for mm in ("adams", "lumped")])
def test_against_adams(n, mass_model, bound):
    cmp = compare_to_adams(THESIS, n, mass_model)
    assert cmp.smooth.sum() > 900  # almost all of ADAMS's ~1000 samples are compared
    assert np.all(cmp.rms <= bound), cmp.rms


def test_adams_layout_is_closer_to_adams_than_lumped_on_the_fast_trajectories():
    """Where inertia matters (1–4) the point-mass layout wins clearly; on the slow ones gravity dominates
    and all models are within ~0.01 N·m of each other (not asserted: no model is meant to win there)."""
    for n in (1, 2, 3, 4):
        assert compare_to_adams(THESIS, n, "adams").rms.mean() < compare_to_adams(THESIS, n, "lumped").rms.mean()


def test_static_worked_examples():
    """Reference README: static torques of the lumped model at three points (3 decimals)."""
    expected = {(0.0, 0.0, -0.6): (-17.426, -17.426, -17.426), (0.3, -0.15, -0.45): (-7.616, -16.207, -16.448),
                (-0.3, 0.0, -0.45): (-16.770, -14.648, -9.597)}
    for p, tau in expected.items():
        motion = joint_motion(THESIS, [p])
        for method in ("pinocchio", *METHODS_AB):
            np.testing.assert_allclose(torques(THESIS, motion, method)[0], tau, atol=5e-4)


def test_external_force_equals_payload_weight():
    """A downward force m·g on the platform costs the same static torque as a payload m."""
    motion = joint_motion(THESIS, [[0.1, -0.05, -0.6]])
    heavy = torques(THESIS.replace(payload=1.0), motion)
    pushed = torques(THESIS, motion, f_ext=[0.0, 0.0, -THESIS.g])
    np.testing.assert_allclose(pushed, heavy, rtol=1e-13)


def test_method_errors():
    motion = joint_motion(THESIS, [[0.0, 0.0, -0.6]])
    with pytest.raises(InvalidParametersError, match="unknown method 'newton'"):
        torques(THESIS, motion, "newton")
    with pytest.raises(InvalidParametersError, match="only the lumped mass model"):
        torques(THESIS, motion, "lagrange", "adams")
    with pytest.raises(InvalidParametersError, match="unknown mass model"):
        torques(THESIS, motion, "pinocchio", "heavy")


def test_scalar_reference_equals_vectorized_method_a():
    """The plain-Python transcription and the vectorized Method A agree to 1e-12 relative."""
    from delta_pin.dynamics.lagrange import torques_reference

    traj = builtin_trajectory(3, dt=5e-3)
    fast = method_a(THESIS, traj.p, traj.v, traj.a)
    slow = np.array(torques_reference(THESIS, traj.p.tolist(), traj.v.tolist(), traj.a.tolist()))
    assert np.max(np.abs(slow - fast)) <= 1e-12 * np.max(np.abs(fast))


@settings(max_examples=25, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_method_b_jacobian_and_its_rate(params, theta):
    """J = −J1·J2 equals ∂p/∂θ of FK (central differences, h = 1e-6 rad), and J̇ equals d/dt J."""
    from delta_pin.dynamics.virtual_work import jacobian_and_rate

    assume(well_conditioned(params, theta))
    p = forward_kinematics(params, theta)
    h = 1e-6
    j_fd = np.column_stack([(forward_kinematics(params, theta + h * e) - forward_kinematics(params, theta - h * e))
                            / (2 * h) for e in np.eye(3)])
    theta_dot = np.array([0.4, -0.3, 0.2])
    jac, td, jac_dot = jacobian_and_rate(params, p, j_fd @ theta_dot, theta)
    np.testing.assert_allclose(jac[0], j_fd, atol=1e-8 * params.L1)
    np.testing.assert_allclose(td[0], theta_dot, atol=1e-7)
    jp = jacobian_and_rate(params, forward_kinematics(params, theta + h * theta_dot), j_fd @ theta_dot,
                           theta + h * theta_dot)[0]
    jm = jacobian_and_rate(params, forward_kinematics(params, theta - h * theta_dot), j_fd @ theta_dot,
                           theta - h * theta_dot)[0]
    np.testing.assert_allclose(jac_dot[0], (jp[0] - jm[0]) / (2 * h), atol=1e-6 * params.L1)


def test_every_route_refuses_coplanar_forearms():
    """A parallel (type-2) singularity inside the workspace: every torque route raises, naming the sample.

    On a robot with L1 = 1 m, L2 = 0.5 m, RA − RB = 0.2 m and all arms at θ = arccos 0.3, the platform
    at (0, 0, −sin θ) has its three forearms horizontal (f_i = −u_i): det J_x = 0 exactly, while each
    leg alone is regular (J_θ ≈ 0.95 m). No force along z can be balanced there.
    """
    params = THESIS.replace(L1=1.0, L2=0.5, RA=0.3, RB=0.1)
    theta = math.acos(0.3)
    singular = [0.0, 0.0, -math.sin(theta)]
    motion = joint_motion(params, [[0.0, 0.0, -math.sin(theta) - 0.05], singular])  # regular, then singular
    assert abs(np.linalg.det(jacobians(params, singular, motion.theta[1])[0])) <= 1e-15
    expected = {
        ("pinocchio", "structured"): r"forearm directions are coplanar at sample 1 \(det J_x = .*, \|det J_x\| ≤ 1e-12",
        ("pinocchio", "generic"): r"actuation singularity at sample 1: .*condition number .* exceeds 1e\+10",
        ("lagrange", "structured"): r"J_x is singular at sample 1 \(det J_x = ",
        ("virtual_work", "structured"): r"J1 \(the forearm matrix\) is singular at sample 1 \(det J_x = ",
    }
    regular = joint_motion(params, motion.p[:1])
    for (method, solver), message in expected.items():
        with pytest.raises(SingularConfigurationError, match=message) as info:
            torques(params, motion, method, solver=solver)
        assert info.value.index == 1
        assert np.all(np.isfinite(torques(params, regular, method, solver=solver)))  # 5 cm above: solved
