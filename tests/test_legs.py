"""Per-leg geometry, encoder offsets, motor friction and rotor inertias in ``DeltaParams`` (issue 17, item 1;
issue 25, item 4: the per-motor rotor inertia ``dI_motor``).

Parameters: the per-leg values are stored as deviations from the nominal scalars; the tests check
that a ``[legs]`` table, :meth:`DeltaParams.with_legs` and :meth:`DeltaParams.to_toml` all give back
the very same object (bit for bit: exact equality, no tolerance), and that a symmetric robot is
unchanged by every route.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from helpers import THESIS, asymmetric_geometries, asymmetric_robot, motor_angles, well_conditioned
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from delta_pin import (
    METHODS,
    DeltaModel,
    DeltaParams,
    InvalidParametersError,
    LegGeometry,
    forward_kinematics,
    friction_torques,
    inverse_kinematics,
    jacobians,
    joint_motion,
    line_trajectory,
    motor_velocity,
    replay,
    torques,
    urdf_text,
)
from delta_pin.kinematics import closure_gaps, forearm_vectors


# ---------------------------------------------------------------------------- parameters
def test_the_thesis_robot_is_symmetric_and_its_legs_are_the_scalar_fields():
    assert THESIS.is_symmetric
    for i, leg in enumerate(THESIS.legs):
        assert (leg.L1, leg.L2, leg.RA, leg.RB) == (THESIS.L1, THESIS.L2, THESIS.RA, THESIS.RB)
        assert leg.azimuth == THESIS.motor_azimuths[i] and leg.encoder_offset == 0.0
    for name in ("L1", "L2", "RA", "RB"):
        assert THESIS.leg_array(name).tolist() == [getattr(THESIS, name)] * 3
    # a scalar override keeps the robot symmetric (the legs follow the nominal)
    assert THESIS.replace(L1=0.5).is_symmetric and THESIS.replace(L1=0.5).legs[2].L1 == 0.5


def test_the_example_file_is_the_documented_asymmetric_robot():
    p = asymmetric_robot()
    assert not p.is_symmetric
    assert p.leg_array("L1").tolist() == [0.625, 0.615, 0.6235]  # exact: read back from absolute values
    assert p.leg_array("RB").tolist() == [0.046, 0.055, 0.052]
    assert np.degrees(p.leg_array("azimuth")) == pytest.approx([151.0, 269.0, 30.6], abs=1e-12)
    assert np.degrees(p.leg_array("encoder_offset")) == pytest.approx([0.5, -0.4, 0.3], abs=1e-12)
    assert p.viscous_friction == (0.5, 0.4, 0.6) and p.coulomb_friction == (1.5, 2.0, 1.0)
    assert (p.L1, p.L2, p.RA, p.RB) == (THESIS.L1, THESIS.L2, THESIS.RA, THESIS.RB)  # the nominals


@settings(max_examples=60, deadline=None)
@given(asymmetric_geometries())
def test_to_toml_and_with_legs_round_trip_bit_for_bit(p):
    assert DeltaParams.from_toml_text(p.to_toml()) == p
    assert THESIS.replace(L1=p.L1, L2=p.L2, RA=p.RA, RB=p.RB).with_legs(p.legs) == p
    back = DeltaParams.from_toml_text(p.to_toml())
    assert back.legs == p.legs and repr(back) == repr(p)


def test_to_toml_writes_legs_only_for_an_asymmetric_robot(tmp_path):
    assert "[legs]" not in THESIS.to_toml()
    assert DeltaParams.from_toml_text(THESIS.to_toml()) == THESIS
    text = asymmetric_robot().to_toml()
    assert "[legs]" in text and "dL1" not in text
    f = tmp_path / "robot.toml"
    f.write_text(text)
    assert DeltaParams.from_toml(f) == asymmetric_robot()


def test_legs_table_keys_left_out_take_the_scalar_fields(tmp_path):
    f = tmp_path / "r.toml"
    f.write_text("L1 = 0.5\n[legs]\nL2 = [0.9, 0.88, 0.87]\nencoder_offset_deg = [1, 0, 0]\n")
    p = DeltaParams.from_toml(f)
    assert p.leg_array("L1").tolist() == [0.5] * 3 and p.leg_array("L2").tolist() == [0.9, 0.88, 0.87]
    assert p.leg_array("RA").tolist() == [THESIS.RA] * 3 and p.motor_azimuths == THESIS.motor_azimuths
    assert p.encoder_offsets == (math.radians(1), 0.0, 0.0)
    f.write_text("[robot]\nL1 = 0.5\n[legs]\nazimuth_deg = [90, 210, 330]\n")
    assert DeltaParams.from_toml(f).motor_azimuths == THESIS.replace(motor_azimuths_deg=(90, 210, 330)).motor_azimuths


@pytest.mark.parametrize("text, fragment", [
    ("[legs]\nL1 = [0.62, 0.62]\n", "three values"),
    ("[legs]\nRB = [0.05, nan, 0.05]\n", "finite"),
    ("[legs]\nL1 = [0.62, 0.62, 0.62]\nfoo = 1\n", "unknown [legs] key 'foo'"),
    ("motor_azimuths_deg = [150, 270, 30]\n[legs]\nazimuth_deg = [150, 270, 31]\n", "both set motor_azimuths"),
    ("[legs]\nazimuth_deg = [150, 270, 150]\n", "coincide"),
    ("[legs]\nRA = [0.21, 2.0, 0.21]\nL1 = [0.62, 0.62, 0.4]\n", "factor 2"),
    ("L1 = 0.1\nL2 = 0.1\nRA = 0.6\nRB = 0.42\n[legs]\nRB = [0.42, 0.42, 0.25]\n", "leg 3's loop cannot close"),
    ("[legs]\nL2 = [0.88, 0.88, -0.1]\n", "leg 3's L2"),
])
def test_bad_legs_tables_are_refused_naming_the_value(tmp_path, text, fragment):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(InvalidParametersError, match=None) as info:
        DeltaParams.from_toml(f)
    assert fragment in str(info.value)


def test_with_legs_validates_each_leg():
    legs = list(THESIS.legs)
    legs[1] = LegGeometry(0.62, 0.88, 0.21, 0.05, legs[1].azimuth, encoder_offset=4.0)
    with pytest.raises(InvalidParametersError, match="encoder_offsets"):
        THESIS.with_legs(legs)
    legs[1] = LegGeometry(0.62, 0.88, 0.21, 0.05, legs[0].azimuth)
    with pytest.raises(InvalidParametersError, match="coincide"):
        THESIS.with_legs(legs)


@settings(max_examples=40, deadline=None)
@given(asymmetric_geometries())
def test_encoder_and_arm_angles_are_inverse(p):
    enc = np.array([[0.1, -0.2, 0.3], [1.0, 0.5, -0.7]])
    arm = p.arm_angles(enc)
    # one rounding of |θ| ≤ 1 rad each way: half an ulp of 1 (1.1e-16), twice
    assert np.max(np.abs(arm - enc - np.array(p.encoder_offsets))) <= 2.3e-16
    assert np.max(np.abs(p.encoder_angles(arm) - enc)) <= 2.3e-16


def test_an_unknown_leg_array_name_lists_the_known():
    with pytest.raises(InvalidParametersError, match="known: L1, L2, RA, RB, azimuth, encoder_offset"):
        THESIS.leg_array("L3")


# ---------------------------------------------------------------------------- kinematics
@st.composite
def asymmetric_states(draw):
    """An asymmetric robot and motor angles where its FK exists and is well conditioned."""
    p = draw(asymmetric_geometries())
    theta = draw(motor_angles)
    assume(well_conditioned(p, theta))
    return p, theta


@settings(max_examples=80, deadline=None)
@given(asymmetric_states())
def test_fk_of_ik_and_ik_of_fk_round_trip_on_asymmetric_robots(state):
    """Three different forearm radii: the trilateration is exact (and Newton-polished), so both round trips
    hold to 1e-12 (relative to L1 for positions; well-conditioned states, see helpers.well_conditioned)."""
    p, theta = state
    x = forward_kinematics(p, theta)
    assert np.max(np.abs(inverse_kinematics(p, x) - theta)) <= 1e-12
    assert np.max(np.abs(forward_kinematics(p, inverse_kinematics(p, x)) - x)) <= 1e-12 * p.L1
    # the loops close with each leg's own lengths: |P_i − E_i| = L2_i
    s = np.linalg.norm(forearm_vectors(p, x, theta), axis=-1)
    assert np.max(np.abs(s - p.leg_array("L2"))) <= 1e-12 * p.L1


@settings(max_examples=30, deadline=None)
@given(asymmetric_states(), st.tuples(*[st.floats(-1.0, 1.0)] * 3), st.tuples(*[st.floats(-10.0, 10.0)] * 3))
def test_jacobians_and_joint_motion_match_finite_differences(state, v, acc):
    """The motor rates (J_θ⁻¹·J_x·v), every leg joint's rate and acceleration (joint_motion) and the closure
    gaps against central differences of the closed-form IK along the motion p(t) = p + v t + a t²/2.

    h = 1e-5 s. Rates: Richardson's combination of the central differences at h and h/2, whose truncation is
    O(h⁴·q⁽⁵⁾) and rounding ~1e-16·|q|/h ≈ 1e-10; the plain central difference's h²·q‴/6 reached 1.2e-7 rad/s on a
    0.25 m robot moving at 1 m/s (q‴ ≈ 7e3 rad/s³), so it is not used. Accelerations: the second difference at h,
    rounding ~1e-16/h² ≈ 1e-6. The bounds 1e-7 (rates) and 1e-4 (accelerations, relative to their scale) leave a
    margin.
    """
    p, theta = state
    v, acc = np.array(v), np.array(acc)
    x = forward_kinematics(p, theta)
    h = 1e-5
    t = np.array([-h, -h / 2, 0.0, h / 2, h])
    path = x + np.outer(t, v) + 0.5 * np.outer(t * t, acc)
    motions = joint_motion(p, path)
    central_h = (motions.q[4] - motions.q[0]) / (2 * h)
    central_half = (motions.q[3] - motions.q[1]) / h
    qd_fd = (4.0 * central_half - central_h) / 3.0
    qdd_fd = (motions.q[4] - 2 * motions.q[2] + motions.q[0]) / h**2
    jm = joint_motion(p, x[None], v[None], acc[None])
    assert np.max(np.abs(jm.qd[0] - qd_fd)) <= 1e-7
    assert np.max(np.abs(jm.qdd[0] - qdd_fd)) <= 1e-4 * (1.0 + np.max(np.abs(jm.qdd[0])))
    assert np.max(np.abs(motor_velocity(p, x, theta, v) - qd_fd[:, 0])) <= 1e-7
    j_x, j_theta = jacobians(p, x, theta)
    assert np.max(np.abs(j_x @ v - j_theta * jm.theta_dot[0])) <= 1e-12 * (1.0 + np.max(np.abs(v)))
    assert np.max(np.abs(closure_gaps(p, motions.q, path))) <= 1e-12 * p.L1


def test_the_asymmetric_urdf_closes_its_loops_in_pinocchio():
    """Pinocchio's forward kinematics of the rendered URDF (every mass model) at the closed-form joint angles
    puts each forearm tip on its socket (the brief's bound, 1e-9 m; observed ~1e-16)."""
    p = asymmetric_robot()
    motion = joint_motion(p, [[0.0, 0.0, -0.6], [0.2, -0.15, -0.75], [-0.25, 0.1, -0.45]])
    for mass_model in ("lumped", "distributed", "adams"):
        model = DeltaModel(p, mass_model)
        q, _, _ = model.to_generalized(motion)
        for qk in q:
            assert np.max(np.abs(model.constraint_residual(qk))) <= 1e-9
    # and it differs from the nominal robot's: the legs' lengths are in it
    assert urdf_text(p) != urdf_text(THESIS.replace(motor_azimuths=p.motor_azimuths))


# ---------------------------------------------------------------------------- dynamics with friction
@pytest.fixture(scope="module")
def asym_line():
    p = asymmetric_robot()
    return p, line_trajectory(p, [-0.2, 0.1, -0.55], [0.25, -0.1, -0.75], 2.0, 20.0, dt=2e-3)


def test_friction_torques_are_viscous_plus_coulomb_with_sign_zero_at_rest():
    p = asymmetric_robot()
    rate = np.array([[1.5, 0.0, -2.0]])
    assert friction_torques(p, rate).tolist() == [[0.5 * 1.5 + 1.5, 0.0, 0.6 * -2.0 - 1.0]]
    assert friction_torques(THESIS, rate).tolist() == [[0.0, 0.0, 0.0]]


def test_every_method_agrees_on_the_asymmetric_robot_with_friction(asym_line):
    """Pinocchio (structured and generic), Methods A and B and MuJoCo's rigid inverse on a robot with legs
    ±5 mm, azimuths ±1°, encoder offsets and friction: ≤ 1e-9 of the peak torque (the brief's bound;
    observed ≤ 5e-15), and each method's friction is b·θ̇ + c·sign θ̇ at its own rates."""
    p, tr = asym_line
    j = tr.joints
    reference = torques(p, j)
    peak = np.max(np.abs(reference))
    for tau in (torques(p, j, solver="generic"), torques(p, j, "lagrange"), torques(p, j, "virtual_work")):
        assert np.max(np.abs(tau - reference)) <= 1e-9 * peak
    frictionless = p.replace(viscous_friction=(0, 0, 0), coulomb_friction=(0, 0, 0))
    for method in METHODS:
        added = torques(p, j, method) - torques(frictionless, j, method)
        assert np.max(np.abs(added - friction_torques(p, j.theta_dot))) <= 1e-9 * peak
    pytest.importorskip("mujoco")
    from delta_pin.sim import mujoco_engine

    for mass_model in ("lumped", "distributed", "adams"):
        pin_tau = torques(p, j, "pinocchio", mass_model)
        mj_tau = mujoco_engine.inverse_torques(p, j, mass_model).tau
        assert np.max(np.abs(mj_tau - pin_tau)) <= 1e-9 * np.max(np.abs(pin_tau)), mass_model


def test_power_balance_with_friction(asym_line):
    """Motor power Σ τ_i·θ̇_i = d/dt(kinetic + potential energy) + friction dissipation Σ (b θ̇² + c|θ̇|), the
    energy from Pinocchio's own energy functions of the distributed model along the closed-loop motion, its
    rate by central differences (h = 1e-5 s inside a phase: truncation ~h²·E‴ and rounding ~1e-16·E/h, both
    ≲ 1e-8 of the peak power; bound 1e-6)."""
    import pinocchio as pin

    p, tr = asym_line
    model = DeltaModel(p, "distributed")
    switches = tr.switch_times
    t = np.concatenate([np.linspace(a + 0.01, b - 0.01, 7) for a, b in itertools.pairwise(switches)])
    h = 1e-5

    def energy(times):
        q, v, _ = model.to_generalized(tr.evaluate(times))
        m, d = model.model, model.data
        return np.array([pin.computeKineticEnergy(m, d, qk, vk) + pin.computePotentialEnergy(m, d, qk)
                         for qk, vk in zip(q, v, strict=True)])

    rate = (energy(t + h) - energy(t - h)) / (2 * h)
    j = tr.evaluate(t)
    motor_power = np.sum(torques(p, j, "pinocchio", "distributed") * j.theta_dot, axis=1)
    dissipation = np.sum(friction_torques(p, j.theta_dot) * j.theta_dot, axis=1)
    assert np.all(dissipation > 0.0)  # the arms move in every phase sampled: friction takes power
    assert np.max(np.abs(motor_power - rate - dissipation)) <= 1e-6 * np.max(np.abs(motor_power))


def test_replays_with_friction_follow_the_plan(asym_line):
    """The torques with friction drive the frictional plants to the plan: Pinocchio's replay (friction at the
    plant's rates in every RK4 stage) to 1e-9 m (observed 9e-12 m), MuJoCo's with viscous friction (joint
    damping) to 1e-7 m (observed 4e-9 m). MuJoCo's Coulomb friction is its soft dry-friction constraint, not
    c·sign θ̇ exactly: the docs state the 1.8e-5 m it leaves; bound 1e-4 m. Without the friction in the
    torques the plan is missed by millimetres."""
    p, tr = asym_line
    assert replay(p, tr, "distributed").end_error <= 1e-9
    frictionless_feed = p.replace(viscous_friction=(0, 0, 0), coulomb_friction=(0, 0, 0))
    assert replay(p, tr, "distributed", torque_params=frictionless_feed).end_error >= 1e-3
    pytest.importorskip("mujoco")
    from delta_pin.sim import mujoco_engine

    viscous = p.replace(coulomb_friction=(0, 0, 0))
    line = line_trajectory(viscous, tr.start, tr.end, 2.0, 20.0, dt=2e-3)
    assert mujoco_engine.replay(viscous, line, "distributed").end_error <= 1e-7
    assert mujoco_engine.replay(p, tr, "distributed").end_error <= 1e-4


def test_the_asymmetric_mjcf_sites_sit_on_the_closures():
    """MuJoCo's model of the asymmetric robot at the IK configuration: every leg<i>_loop_a site on its
    leg<i>_loop_b partner within 1e-9 m (the brief's bound), and the motor joints carry the friction."""
    pytest.importorskip("mujoco")
    from delta_pin.sim.mujoco_engine import MujocoDelta

    p = asymmetric_robot()
    motion = joint_motion(p, [[0.0, 0.0, -0.6], [0.2, -0.15, -0.75]])
    for mass_model in ("lumped", "distributed", "adams"):
        eng = MujocoDelta(p, mass_model)
        q, _, _ = eng.to_generalized(motion)
        for qk in q:
            eng.set_state(qk)
            assert np.max(np.abs(eng.equality_residual())) <= 1e-9
        assert eng.model.dof_damping[eng.actuated_v].tolist() == list(p.viscous_friction)
        assert eng.model.dof_frictionloss[eng.actuated_v].tolist() == list(p.coulomb_friction)


# ---------------------------------------------------------------------------- per-motor rotor inertia
ROTORS = (0.02, -0.03, 0.045)
"""dI_motor of the rotor tests [kg·m²]: around I_motor = 0.117 (the example motor's, reflected), every one different."""


def test_per_motor_rotor_inertias_round_trip_and_add_to_each_arm():
    """dI_motor through TOML (bit for bit) and ``--set``; each motor's rotor is I_motor + dI_motor[i], a motor file's
    reflected inertia adds to every one; the lumped arm inertia per leg carries its own, and the scalar refuses."""
    from delta_pin import MotorParams

    p = asymmetric_robot().replace(I_motor=0.117, dI_motor=ROTORS)
    assert DeltaParams.from_toml_text(p.to_toml()) == p
    assert THESIS.with_assignments(["dI_motor=0.02,-0.03,0.045", "I_motor=0.117"]).dI_motor == ROTORS
    with pytest.raises(InvalidParametersError, match=r"motor 2's rotor inertia .* = -0.03 kg·m²"):
        THESIS.with_assignments(["dI_motor=0.02,-0.03,0.045"])  # I_motor 0: motor 2's would be negative
    assert p.motor_inertias.tolist() == [0.117 + d for d in ROTORS]
    motor = MotorParams.example()
    assert motor.apply_to(p).motor_inertias == pytest.approx(p.motor_inertias + motor.reflected_inertia, rel=1e-15)
    elbow = p.lumped_elbow_mass
    assert p.lumped_arm_inertias.tolist() == [r + l1**2 * (p.m1 / 3 + elbow)
                                              for r, l1 in zip(p.motor_inertias, p.leg_array("L1"), strict=True)]
    with pytest.raises(InvalidParametersError, match=r"rotor inertias differ.*lumped_arm_inertias"):
        _ = p.lumped_arm_inertia
    assert THESIS.replace(dI_motor=(0.1, 0.1, 0.1)).lumped_arm_inertia == pytest.approx(
        THESIS.replace(I_motor=0.1).lumped_arm_inertia, rel=1e-15)


def test_every_method_honours_each_motors_rotor(asym_line):
    """A rotor about a fixed shaft adds I_i·θ̈_i to motor i's torque and nothing else: Pinocchio (structured and
    generic, the URDF's per-motor inertia), Methods A and B (their per-leg arm inertia) and MuJoCo's rigid inverse
    (the MJCF's per-motor armature) each add exactly that to the rotorless robot's torques, to 1e-9 of the peak
    (the methods' agreement bound above; observed ≤ 1e-14)."""
    p, tr = asym_line
    j = tr.joints
    rotors = p.replace(I_motor=0.117, dI_motor=ROTORS)
    added = rotors.motor_inertias * j.theta_ddot
    peak = np.max(np.abs(torques(rotors, j)))
    for method, kwargs in [(m, {}) for m in METHODS] + [("pinocchio", {"solver": "generic"})]:
        got = torques(rotors, j, method, **kwargs) - torques(p, j, method, **kwargs)
        assert np.max(np.abs(got - added)) <= 1e-9 * peak, method
    pytest.importorskip("mujoco")
    from delta_pin.sim import mujoco_engine
    from delta_pin.sim.mujoco_engine import MujocoDelta

    for mass_model in ("lumped", "distributed", "adams"):
        got = mujoco_engine.inverse_torques(rotors, j, mass_model).tau - mujoco_engine.inverse_torques(p, j,
                                                                                                     mass_model).tau
        assert np.max(np.abs(got - added)) <= 1e-9 * peak, mass_model
        eng = MujocoDelta(rotors, mass_model)
        assert eng.model.dof_armature[eng.actuated_v].tolist() == rotors.motor_inertias.tolist()
