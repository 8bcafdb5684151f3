"""Inverse dynamics: three methods against each other, energy, the thesis and ADAMS.

| check | tolerance | reason |
|---|---|---|
| Pinocchio vs A vs B | 1e-9 of peak |τ| | issue requirement; observed ~1e-15 (same physics, exact algebra) |
| power balance | 1e-6 relative | central difference with h = 1e-6 s: O(h²) truncation, O(ε·E/h) ≈ 1e-8 rounding |
| stored Method A | 1e-12 N·m | issue requirement; observed ≤ 9e-13 (the slow trajectories add p0 ≈ 0.5 to a) |
| ADAMS RMS | 1.5 / 3.7 N·m (1–4), 0.5 N·m (5–8) | issue bounds (ADAMS is another model: point masses, its own solver) |
| near a parallel singularity | 1e-9 relative | the conditioning limit's promise: κ_F(J_x) ≤ 1e6, error ≲ κ·ε ≈ 2e-10 |
"""

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import THESIS, fk_jacobian_differences, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from delta_pin import (
    InvalidParametersError,
    JointMotion,
    SingularConfigurationError,
    forward_kinematics,
    inverse_kinematics,
    jacobians,
    joint_motion,
    passive_angles,
    thesis_ros,
)
from delta_pin.analysis.adams import compare_to_adams
from delta_pin.description import MASS_MODELS
from delta_pin.dynamics import delta_model, lagrange, torques, virtual_work
from delta_pin.dynamics.lagrange import torques as method_a
from delta_pin.kinematics import forward_kinematics_masked
from delta_pin.straight_line import builtin_trajectory, sample_line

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
    j_fd = fk_jacobian_differences(params, theta, h)
    theta_dot = np.array([0.4, -0.3, 0.2])
    jac, td, jac_dot = jacobian_and_rate(params, p, j_fd @ theta_dot, theta)
    np.testing.assert_allclose(jac[0], j_fd, atol=1e-8 * params.L1)
    np.testing.assert_allclose(td[0], theta_dot, atol=1e-7)
    jp = jacobian_and_rate(params, forward_kinematics(params, theta + h * theta_dot), j_fd @ theta_dot,
                           theta + h * theta_dot)[0]
    jm = jacobian_and_rate(params, forward_kinematics(params, theta - h * theta_dot), j_fd @ theta_dot,
                           theta - h * theta_dot)[0]
    np.testing.assert_allclose(jac_dot[0], (jp[0] - jm[0]) / (2 * h), atol=1e-6 * params.L1)


def by_hand(params, p, theta) -> JointMotion:
    """A resting JointMotion at p (N, 3) with motor angles θ (N, 3), built without :func:`joint_motion`'s
    checks (as a simulation's state would come): the torque routes' own checks are what is tested."""
    t2, t3 = passive_angles(params, p, theta)
    zero = np.zeros((len(p), 3))
    return JointMotion(p=p, v=zero, a=zero, q=np.stack([theta, t2, 0.5 * np.pi - t3], axis=-1),
                       qd=np.zeros((len(p), 3, 3)), qdd=np.zeros((len(p), 3, 3)))


ROUTES = {
    ("pinocchio", "structured"): r"the forearm directions are nearly coplanar at sample 1: a parallel singularity "
                                 r"\(condition number κ\(J_x\) = .* ≥ 1e\+06, the limit",
    ("pinocchio", "generic"): r"actuation singularity at sample 1: .*condition number .* exceeds 1e\+06",
    ("lagrange", "structured"): r"J_x is nearly singular at sample 1: a parallel singularity \(condition number",
    ("virtual_work", "structured"): r"J1 \(the forearm matrix\) is nearly singular at sample 1: a parallel",
}


def test_every_route_refuses_coplanar_forearms(monkeypatch):
    """A parallel (type-2) singularity inside the workspace: every torque route raises, naming the sample.

    On a robot with L1 = 1 m, L2 = 0.5 m, RA − RB = 0.2 m and all arms at θ = arccos 0.3, the platform
    at (0, 0, −sin θ) has its three forearms horizontal (f_i = −u_i): det J_x = 0 exactly, while each
    leg alone is regular (J_θ ≈ 0.95 m). No force along z can be balanced there. Methods A and B meet it
    in their inverse kinematics first (which refuses the point: forward kinematics cannot return it);
    given the angles past it, their own checks refuse it too.
    """
    params = THESIS.replace(L1=1.0, L2=0.5, RA=0.3, RB=0.1)
    theta = math.acos(0.3)
    singular = [0.0, 0.0, -math.sin(theta)]
    p = np.array([[0.0, 0.0, -math.sin(theta) - 0.05], singular])  # regular, then singular
    assert abs(np.linalg.det(jacobians(params, singular, [theta] * 3)[0])) <= 1e-15
    through_ik = (r"\(sample 1\) is at a parallel singularity, where the two assembly branches meet.*"
                  r"κ\(J_x\) = .* ≥ 1e\+06")
    with pytest.raises(SingularConfigurationError, match=through_ik):
        joint_motion(params, p)
    angles = np.vstack([inverse_kinematics(params, p[:1]), [theta] * 3])
    motion = by_hand(params, p, angles)
    regular = joint_motion(params, p[:1])
    for method, solver in ROUTES:
        assert np.all(np.isfinite(torques(params, regular, method, solver=solver)))  # 5 cm above: solved
    for method in METHODS_AB:
        with pytest.raises(SingularConfigurationError, match=through_ik):
            torques(params, motion, method)
    for module in (lagrange, virtual_work):  # past the inverse kinematics: the methods' own checks
        monkeypatch.setattr(module, "inverse_kinematics", lambda _params, _p: angles)
    for (method, solver), message in ROUTES.items():
        with pytest.raises(SingularConfigurationError, match=message) as info:
            torques(params, motion, method, solver=solver)
        assert info.value.index == 1


ISSUE_ROBOT = THESIS.replace(L1=0.5, L2=0.4, RA=0.2, RB=0.05)
"""θ = 60° on all three arms puts its forearms horizontal: RA + L1 cos 60° − RB = L2 (a parallel singularity)."""


def test_the_forearms_horizontal_case_is_refused_with_its_condition_number():
    """The issue's case: θ = 60° + 1 ulp on all arms of the L1 0.5, L2 0.4, RA 0.2, RB 0.05 m robot. Forward
    kinematics lands 7e-9 m off the exact point, det J_x = −4.6e-8 is far above an absolute 1e-12, and all
    three routes gave −1.97e8 N·m; κ_F(J_x) = 5.6e7 ≥ 1e6 refuses it everywhere, naming the number."""
    theta = np.full(3, np.nextafter(np.pi / 3, 2.0))
    kappa = r"κ\(J_x\) = 5\.6e\+07 ≥ 1e\+06, the limit"
    with pytest.raises(SingularConfigurationError, match=r"^motor angles \(1\.0472, 1\.0472, 1\.0472\) rad are at a "
                                                         r"parallel singularity.*" + kappa) as info:
        forward_kinematics(ISSUE_ROBOT, theta)
    assert info.value.index == 0 and info.value.value == pytest.approx(5.596e7, rel=1e-3)
    p = forward_kinematics_masked(ISSUE_ROBOT, theta[None])[0]
    assert abs(p[0, 2] + 0.5 * math.sin(math.pi / 3)) == pytest.approx(7.1e-9, rel=0.05)  # the 7e-9 m
    assert np.linalg.det(jacobians(ISSUE_ROBOT, p[0], theta)[0]) == pytest.approx(-4.64e-8, rel=1e-2)
    for call in (lambda: inverse_kinematics(ISSUE_ROBOT, p), lambda: joint_motion(ISSUE_ROBOT, p),
                 *(lambda m=m: torques(ISSUE_ROBOT, by_hand(ISSUE_ROBOT, p, theta[None]), m) for m in METHODS_AB)):
        with pytest.raises(SingularConfigurationError, match=r"is at a parallel singularity, where the two assembly "
                                                             r"branches meet.*" + kappa):
            call()
    motion = by_hand(ISSUE_ROBOT, p, theta[None])
    with pytest.raises(SingularConfigurationError, match=r"forearm directions are nearly coplanar at sample 0.*"
                                                         r"κ\(J_x\) = 5\.6e\+07 ≥ 1e\+06"):
        torques(ISSUE_ROBOT, motion, "pinocchio")
    with pytest.raises(SingularConfigurationError, match=r"actuation singularity at sample 0: .*condition number "
                                                         r"3\.98e\+07 exceeds 1e\+06"):  # the 2-norm κ of NᵀSᵀ
        torques(ISSUE_ROBOT, motion, "pinocchio", solver="generic")


def holding_torques_reference(params, p, theta):
    """The lumped model's static torques at p (3,) [m], θ (3,) [rad] in numpy's long double (64-bit mantissa on
    x86: 3 digits beyond double), Cramer's rule: τ_i = −G_i cos θ_i + 2λ_i·s_i·E′_i with Σ 2λ_i s_i = m·g·ẑ."""
    ld = np.longdouble
    l1, ra, rb = (ld(x) for x in (params.L1, params.RA, params.RB))
    phi = np.asarray(params.motor_azimuths, dtype=ld)
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3, ld)], axis=1)
    th, pp = np.asarray(theta, dtype=ld), np.asarray(p, dtype=ld)
    e = (ra + l1 * np.cos(th))[:, None] * u
    e[:, 2] -= l1 * np.sin(th)
    s = pp[None] + rb * u - e
    e1 = (-l1 * np.sin(th))[:, None] * u
    e1[:, 2] = -l1 * np.cos(th)
    cols = 2 * s.T
    det = np.dot(cols[:, 0], np.cross(cols[:, 1], cols[:, 2]))
    force = np.array([0, 0, ld(params.lumped_platform_mass) * ld(params.g)], dtype=ld)
    lam = np.array([np.dot(force, np.cross(cols[:, (j + 1) % 3], cols[:, (j + 2) % 3])) for j in range(3)]) / det
    return (-np.asarray(params.lumped_arm_gravity_moments, dtype=ld) * np.cos(th)
            + 2 * lam * np.einsum("ij,ij->i", s, e1))


@pytest.mark.skipif(np.finfo(np.longdouble).eps > 1e-18, reason="needs numpy's extended-precision long double (x86)")
def test_torques_keep_nine_digits_up_to_the_parallel_limit():
    """The limit's reason, measured: at θ = 60° + δ on the issue's robot (κ_F(J_x) from 3 at δ = 0.1 rad to
    6.8e5 at 1e-12 rad, growing as δ^-1/2) every route's holding torques agree with an extended-precision
    reference to ≤ κ·ε (observed ≤ 1.6 κε): within 1e-9 relative wherever the package answers; from
    δ = 1e-13 (κ = 2.2e6) it refuses."""
    worst = 0.0
    for k in range(1, 13):
        theta = np.full(3, np.pi / 3 + 10.0**-k)
        p = forward_kinematics(ISSUE_ROBOT, theta)
        reference = holding_torques_reference(ISSUE_ROBOT, p, theta)
        motion = joint_motion(ISSUE_ROBOT, p[None])
        for method in ("pinocchio", *METHODS_AB):
            error = np.max(np.abs((torques(ISSUE_ROBOT, motion, method)[0] - reference) / reference))
            worst = max(worst, float(error))
    assert worst <= 1e-9
    for k in (13, 14, 15):
        with pytest.raises(SingularConfigurationError, match="parallel singularity"):
            forward_kinematics(ISSUE_ROBOT, np.full(3, np.pi / 3 + 10.0**-k))
