"""The controllers' model: one-tick closed-loop inverse dynamics, the reflected inertia, time-scaled motions.

Tolerances and why:

* tick dynamics against the vectorized structured solver 1e-12 of the peak torque: the same
  equations by another route (scalar closed forms, the virtual-work projection instead of solving
  for the closure forces), each a few hundred rounded operations on O(1) numbers; observed ~1e-14.
  FK and the joint state 1e-12 (m, rad, rad/s, rad/s²) for the same reason.
* the motor-space inertia against Method B's M = I_b + m·JᵀJ 1e-12 relative: two independent
  derivations of the lumped model; observed ~1e-15.
* the workspace minimum of the inertia within 1 % of 20,000 random points' (the lattice misses the
  exact minimum on the top face by 0.23 % at most, measured); the bound the gains rely on.
* time scaling 1e-12: r·t is exact in floating point only to rounding, so positions agree to the
  motion's sensitivity times ~1e-16 s; torques' split into r²·(inertial) + gravity 1e-12 of the peak.
"""

import math

import numpy as np
import pytest
from helpers import THESIS, asymmetric_geometries, asymmetric_robot, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from delta_pin import (
    InvalidParametersError,
    MotorParams,
    SingularConfigurationError,
    UnreachableError,
    builtin_trajectory,
    forward_kinematics,
    jacobians,
    joint_motion,
    torques,
)
from delta_pin.dynamics import delta_model, virtual_work
from delta_pin.dynamics.dispatch import motion_torques
from delta_pin.motion import check_motion
from delta_pin.sim.servo import motor_inertia, reflected_inertia
from delta_pin.sim.tick_dynamics import TickDynamics
from delta_pin.sim.time_scaled import TimeScaled
from delta_pin.workspace_limits import in_effective_workspace

LOADED = THESIS.replace(payload=0.3, m_elbow=0.05, I_motor=0.02, r_mass=0.3)
rates = st.tuples(*[st.floats(-4.0, 4.0)] * 3).map(np.array)
moving_rates = st.tuples(*[st.floats(0.01, 4.0).flatmap(lambda v: st.sampled_from([-v, v]))] * 3).map(np.array)
"""Rates of motors that all turn (|θ̇| ≥ 0.01 rad/s): the sign of Coulomb friction is then unambiguous."""
accelerations = st.tuples(*[st.floats(-80.0, 80.0)] * 3).map(np.array)


def _platform_motion(params, theta, theta_dot, theta_ddot):
    """The platform p, v, a of a motor state through the library's vectorized kinematics (the reference route).

    v from J_x·v = J_θ·θ̇; a from the motor acceleration being affine in the platform acceleration
    (joint_motion at a = 0 and at the unit vectors).
    """
    p = forward_kinematics(params, theta)
    j_x, j_theta = jacobians(params, p, theta)
    v = np.linalg.solve(j_x, j_theta * theta_dot)
    base = joint_motion(params, p[None], v[None]).theta_ddot[0]
    cols = [joint_motion(params, p[None], v[None], e[None]).theta_ddot[0] - base for e in np.eye(3)]
    a = np.linalg.solve(np.array(cols).T, theta_ddot - base)
    return joint_motion(params, p[None], v[None], a[None])


@pytest.mark.parametrize("mass_model", ["lumped", "distributed", "adams"])
@settings(max_examples=25, deadline=None)
@given(theta=motor_angles, theta_dot=rates, theta_ddot=accelerations, seed=st.integers(0, 2))
def test_tick_dynamics_equals_the_structured_solver(mass_model, theta, theta_dot, theta_ddot, seed):
    """τ of one motor state, in floats, equals the vectorized closed-loop inverse dynamics of the same motion."""
    params = [THESIS, LOADED, LOADED.replace(RB=0.08, L2=0.95)][seed]
    assume(well_conditioned(params, theta))
    motion = _platform_motion(params, theta, theta_dot, theta_ddot)
    model = delta_model(params, mass_model)
    tick = TickDynamics(model)
    tau = np.array(tick.torque(list(theta), list(theta_dot), list(theta_ddot)))
    reference = torques(params, motion, "pinocchio", mass_model)[0]
    assert np.max(np.abs(tau - reference)) <= 1e-12 * max(1.0, np.max(np.abs(reference)))
    q, v, a = model.to_generalized(motion)
    assert np.allclose(tick.p, motion.p[0], atol=1e-12, rtol=0)
    angle_gap = (tick.q - q[0] + np.pi) % (2 * np.pi) - np.pi  # the angles may differ by whole turns
    assert np.max(np.abs(angle_gap)) <= 1e-12
    assert np.allclose(tick.v, v[0], atol=1e-12, rtol=0) and np.allclose(tick.a, a[0], atol=1e-10, rtol=1e-12)


@pytest.mark.parametrize("mass_model", ["lumped", "distributed", "adams"])
@settings(max_examples=25, deadline=None)
@given(params=asymmetric_geometries(), theta=motor_angles, theta_dot=moving_rates, theta_ddot=accelerations,
       friction=st.tuples(st.floats(0.0, 2.0), st.floats(0.0, 5.0)))
@pytest.mark.slow
def test_tick_dynamics_of_asymmetric_robots_with_friction_equals_the_dynamics(mass_model, params, theta, theta_dot,
                                                                             theta_ddot, friction):
    """Per-leg lengths, azimuths and encoder offsets (the tick takes arm angles, like the library) and motor
    friction b·θ̇ + c·sign θ̇ at the given rates: τ equals :func:`delta_pin.torques` of the same motion to 1e-12 of
    the peak (the brief asks 1e-9; the same equations leg by leg, observed ~1e-14)."""
    params = params.replace(viscous_friction=(friction[0], 0.5 * friction[0], 0.0),
                            coulomb_friction=(friction[1], 0.0, 0.7 * friction[1]))
    assume(well_conditioned(params, theta))
    motion = _platform_motion(params, theta, theta_dot, theta_ddot)
    tick = TickDynamics(delta_model(params, mass_model))
    tau = np.array(tick.torque(list(theta), list(theta_dot), list(theta_ddot)))
    reference = torques(params, motion, "pinocchio", mass_model)[0]
    assert np.max(np.abs(tau - reference)) <= 1e-12 * max(1.0, np.max(np.abs(reference)))
    assert np.allclose(tick.p, motion.p[0], atol=1e-12, rtol=0)
    # at rest the friction vanishes: the holding torque is the rigid mechanism's
    rest = np.array(tick.gravity(list(theta)))
    rigid = params.replace(viscous_friction=(0, 0, 0), coulomb_friction=(0, 0, 0))
    assert np.allclose(rest, TickDynamics(delta_model(rigid, mass_model)).gravity(list(theta)), atol=1e-12, rtol=0)


def test_tick_dynamics_of_the_asymmetric_example_robot_on_a_trajectory():
    """The shipped asymmetric robot (±5 mm, ±1°, offsets, friction) along thesis trajectory 1: every sample's
    tick torque equals the structured solver's with friction to 1e-12 of the peak."""
    robot = asymmetric_robot()
    traj = builtin_trajectory(1, robot, dt=0.01)
    reference = torques(robot, traj.joints, "pinocchio", "distributed")
    tick = TickDynamics(delta_model(robot, "distributed"))
    j = traj.joints
    tau = np.array([tick.torque(list(j.theta[k]), list(j.theta_dot[k]), list(j.theta_ddot[k])) for k in range(len(j))])
    assert np.max(np.abs(tau - reference)) <= 1e-12 * np.max(np.abs(reference))
    assert np.max(np.abs(reference - torques(robot.replace(viscous_friction=(0, 0, 0), coulomb_friction=(0, 0, 0)),
                                             j, "pinocchio", "distributed"))) > 1.0  # the friction is in it


@settings(max_examples=25, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_tick_forward_kinematics_on_random_geometries(params, theta):
    assume(well_conditioned(params, theta))
    p = TickDynamics(delta_model(params, "lumped")).forward(list(theta))
    assert np.allclose(p, forward_kinematics(params, theta), atol=1e-12 * params.L2, rtol=0)


def test_tick_dynamics_raises_the_package_errors():
    tick = TickDynamics(delta_model(THESIS, "lumped"))
    with pytest.raises(UnreachableError, match="do not meet"):
        tick.forward([math.pi, 0.0, 0.0])  # arm 1 folded back over the base: its sphere is out of the others' reach
    # all three sphere centres on one vertical line: a robot with RA = RB puts every centre on the axis at θ = ±90°
    axis = TickDynamics(delta_model(THESIS.replace(RA=0.05, RB=0.05), "lumped"))
    with pytest.raises(SingularConfigurationError, match="on a line"):
        axis.forward([math.pi / 2] * 3)


def test_gravity_is_the_holding_torque():
    rest = joint_motion(THESIS, np.array([0.1, -0.05, -0.6]))
    tick = TickDynamics(delta_model(THESIS, "adams"))
    assert np.allclose(tick.gravity(list(rest.theta[0])), torques(THESIS, rest, "pinocchio", "adams")[0],
                       atol=1e-12, rtol=0)


def test_motor_inertia_equals_method_b_and_the_tick_dynamics():
    """M(θ) three ways: differences of the closed-loop inverse dynamics (vectorized), Method B's I_b + m·JᵀJ
    (independent, lumped model) and the one-tick dynamics' τ(e_k) − τ_g."""
    params = LOADED.replace(r_mass=0.5, m_elbow=0.0)
    rng = np.random.default_rng(4)
    p = rng.uniform([-0.3, -0.3, -0.7], [0.3, 0.3, -0.35], (50, 3))
    p = p[in_effective_workspace(params, p)]
    m = motor_inertia(params, "lumped", p)
    rest = joint_motion(params, p)
    jac, _, _ = virtual_work.jacobian_and_rate(params, p, np.zeros_like(p), rest.theta)
    method_b = params.lumped_arm_inertia * np.eye(3) + params.lumped_platform_mass * np.swapaxes(jac, 1, 2) @ jac
    assert np.max(np.abs(m - method_b)) <= 1e-12 * np.max(np.abs(method_b))
    assert np.allclose(m, np.swapaxes(m, 1, 2), atol=1e-12)  # symmetric, as a mass matrix is
    tick = TickDynamics(delta_model(params, "distributed"))
    m_d = motor_inertia(params, "distributed", p[:5])
    for k in range(5):
        theta = list(rest.theta[k])
        g = np.array(tick.gravity(theta))
        cols = [np.array(tick.torque(theta, [0.0] * 3, list(e))) - g for e in np.eye(3)]
        assert np.allclose(np.array(cols).T, m_d[k], atol=1e-12, rtol=0)


def test_the_workspace_minimum_of_the_reflected_inertia_bounds_the_box():
    """The gains' M̂ is the smallest diagonal of M(θ) over the box: random points of the box lie above it
    (to the lattice's resolution), and its maximum is at least the largest seen."""
    params = MotorParams.example().apply_to(THESIS)
    bound = reflected_inertia(params, "lumped")
    rng = np.random.default_rng(0)
    p = rng.uniform([params.x_min, params.y_min, params.z_min], [params.x_max, params.y_max, params.z_max],
                    (20000, 3))
    diag = np.diagonal(motor_inertia(params, "lumped", p[in_effective_workspace(params, p)]), axis1=1, axis2=2)
    assert np.all(diag.min(axis=0) >= 0.99 * bound.minimum)
    assert np.all(diag.max(axis=0) <= bound.maximum * (1 + 1e-12))
    assert bound.minimum.min() > 0.6 and bound.maximum.max() / bound.minimum.min() > 2.0  # the range the docs state


@pytest.mark.parametrize("fraction", [0.9, 0.5])
def test_time_scaled_motion(fraction):
    """The same path at r of the speed: p(t) = p₀(r·t), v = r·v₀, a = r²·a₀ (and every joint), switches and
    segments at t/r; finite differences of p give v; the torques split into r²·(inertial) + gravity."""
    line = builtin_trajectory(1, THESIS)
    slow = check_motion(TimeScaled(line, fraction))
    assert slow.duration == pytest.approx(line.duration / fraction, rel=1e-15)
    assert np.allclose(slow.switch_times * fraction, line.switch_times, rtol=1e-15, atol=0)
    assert slow.segments[-1].end == slow.duration
    t = np.linspace(0.0, slow.duration, 501)
    a, b = slow.evaluate(t), line.evaluate(fraction * t)
    assert np.allclose(a.p, b.p, atol=1e-12, rtol=0) and np.allclose(a.q, b.q, atol=1e-12, rtol=0)
    assert np.allclose(a.v, fraction * b.v, atol=1e-12, rtol=0)
    assert np.allclose(a.qdd, fraction**2 * b.qdd, atol=1e-9, rtol=1e-12)
    h = 1e-6
    mid = np.linspace(0.05, slow.duration - 0.05, 50)
    fd = (slow.evaluate(mid + h).p - slow.evaluate(mid - h).p) / (2 * h)
    assert np.allclose(fd, slow.evaluate(mid).v, atol=1e-6)
    # exactly on a switch, both sides follow the original's sides
    switch = slow.switch_times[1]
    for side in ("left", "right"):
        original = line.evaluate([line.switch_times[1]], side)
        assert np.array_equal(slow.evaluate([switch], side).a, fraction**2 * original.a)
    tau_slow = motion_torques(slow, t)
    tau, gravity = motion_torques(line, fraction * t), torques(THESIS, joint_motion(THESIS, b.p), "pinocchio")
    assert np.max(np.abs(tau_slow - (gravity + fraction**2 * (tau - gravity)))) <= 1e-12 * np.max(np.abs(tau))


@pytest.mark.parametrize("fraction", [0.0, -0.5, 1.5, float("nan"), "0.9", True])
def test_time_scaling_refuses_a_bad_fraction(fraction):
    with pytest.raises(InvalidParametersError, match="rate fraction"):
        TimeScaled(builtin_trajectory(1, THESIS), fraction)
