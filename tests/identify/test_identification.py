"""Dynamic identification (``delta_pin.identify``): the regressor, base parameters, the fit, excitations.

Tolerances and their reasons:

| check | tolerance | reason |
|---|---|---|
| Y_c·π against the inverse dynamics | 1e-12 of the peak | the same rnea, projected two ways (observed 5e-16) |
| base parameters reproduce W·π | 1e-10 of its peak | β from a least-squares solve of exact columns (observed 1e-13) |
| noise-free identification | 1e-9 relative | exact data of a representable model: rounding only (observed 1e-14) |
| rotors, friction: held out vs the truth | σ/4 (σ = 0.2 N·m) | 11 parameters, 1244 samples (observed ≤ 0.14σ) |
| rotors, friction: held out vs the data | σ ± 15 % | RMS of ≥ 250 samples spreads 1/√500 = 4.5 % |
| identified rotors, friction vs the truth | 3 standard errors | white noise, a model of the data's layout |
| written file's regressor = Φ·θ̂ + τ₀ | 1e-12 of the peak | the same numbers through TOML (repr floats) and Pinocchio |
| MuJoCo plant, held out (stored study) | 2 × the 0.2 N·m noise RMS per motor | the issue's bound; soft closures |
| MuJoCo study re-run | 1e-6 relative | deterministic plant and seeds: BLAS threading only |
| MuJoCo plant's friction | 0.1 N·m·s/rad, 0.2 N·m | MuJoCo's dry friction is a soft constraint (observed 0.06, 0.02) |
| ADAMS, held out | pooled RMS ≤ the best hand-built model's | the issue's criterion |
| motor-state kinematics | 1e-9 (SI) | 3 × 3 solves, well conditioned here (observed 4e-14) |
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import THESIS
from helpers import REPO_ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin import DeltaParams, InvalidParametersError
from delta_pin.dynamics import delta_model, friction_torques, torques
from delta_pin.identify import (
    FREE,
    FREE_NO_ROTOR,
    FourierExcitation,
    base_parameters,
    closed_loop_regressor,
    delta_base_parameters,
    friction_regressor,
    identification_regressor,
    identify,
    mass_family,
    model_torques,
    motion_from_motors,
    optimize_excitation,
    standard_parameters,
)
from delta_pin.identify.regressor import STANDARD
from delta_pin.kinematics import JointMotion, joint_motion
from delta_pin.motion import take
from delta_pin.straight_line import builtin_trajectory
from delta_pin.workspace_limits import effective_mask

MASS_MODELS = ("lumped", "distributed", "adams")
LOADED = THESIS.replace(payload=0.3, I_motor=0.02, m_elbow=0.1, r_mass=0.4)


def concat(motions: list[JointMotion]) -> JointMotion:
    return JointMotion(*[np.concatenate([getattr(m, f) for m in motions]) for f in ("p", "v", "a", "q", "qd", "qdd")])


def random_states(params: DeltaParams, n: int, seed: int) -> JointMotion:
    rng = np.random.default_rng(seed)
    p = rng.uniform([-0.3, -0.3, -0.7], [0.3, 0.3, -0.4], size=(4 * n, 3))
    p = p[effective_mask(params, p)][:n]
    return joint_motion(params, p, rng.uniform(-1, 1, (len(p), 3)), rng.uniform(-20, 20, (len(p), 3)))


# ---------------------------------------------------------------------------- the regressor
@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_the_regressor_reproduces_the_closed_loop_torques(mass_model):
    """Y_c·π of a model's own standard parameters is its inverse dynamics (an independent route: the
    per-leg structured solver, not the virtual-work projection), on a thesis trajectory and random states."""
    model = delta_model(LOADED, mass_model)
    for joints in (builtin_trajectory(1, LOADED, dt=5e-3).joints, random_states(LOADED, 60, 1)):
        tau = torques(LOADED, joints, mass_model=mass_model)
        tau = tau - friction_torques(LOADED, joints.theta_dot)  # the inverse dynamics may add the robot's friction
        pred = closed_loop_regressor(model, joints) @ standard_parameters(model)
        assert np.abs(pred - tau).max() <= 1e-12 * np.abs(tau).max()


def test_the_regressor_holds_for_an_asymmetric_robot():
    from helpers import asymmetric_robot

    robot = asymmetric_robot().replace(viscous_friction=(0, 0, 0), coulomb_friction=(0, 0, 0))
    model = delta_model(robot, "distributed")
    joints = random_states(robot, 40, 2)
    tau = torques(robot, joints, mass_model="distributed")
    assert np.abs(closed_loop_regressor(model, joints) @ standard_parameters(model) - tau).max() \
        <= 1e-12 * np.abs(tau).max()


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3), st.lists(st.floats(0, 3), min_size=6, max_size=6))
def test_friction_columns_are_the_friction_torques(rate, coeffs):
    robot = THESIS.replace(viscous_friction=tuple(coeffs[:3]), coulomb_friction=tuple(coeffs[3:]))
    theta_dot = np.array([rate, [0.0, 0.0, 0.0]])
    pred = friction_regressor(theta_dot) @ np.array(coeffs)
    assert np.allclose(pred, friction_torques(robot, theta_dot), rtol=1e-15, atol=1e-15)


def test_motor_states_give_the_joint_motion_back():
    """motion_from_motors(θ, θ̇, θ̈) of a joint motion is that joint motion (a round trip through FK)."""
    joints = random_states(THESIS, 50, 3)
    back = motion_from_motors(THESIS, joints.theta, joints.theta_dot, joints.theta_ddot)
    for f in ("p", "v", "a", "q", "qd", "qdd"):
        assert np.abs(getattr(back, f) - getattr(joints, f)).max() <= 1e-9


# ---------------------------------------------------------------------------- base parameters
def test_base_parameters_reproduce_the_torques_of_every_layout():
    """37 base parameters for the thesis robot; W_I·K·π = W·π on states the base was not found on, for every
    mass model's π; the arm's shaft inertia collects L1² of the elbow's and the forearm's mass."""
    base = delta_base_parameters(THESIS)
    assert base.rank == 37
    joints = random_states(THESIS, 80, 4)
    w = closed_loop_regressor(delta_model(THESIS), joints).reshape(-1, len(STANDARD))
    for mass_model in MASS_MODELS:
        pi = standard_parameters(delta_model(LOADED, mass_model))
        full = w @ pi
        assert np.abs(w[:, base.independent] @ base.values(pi) - full).max() <= 1e-10 * np.abs(full).max()
    j = base.labels.index("arm1.Iyy")
    row = base.combination[j]
    assert row[STANDARD.index("elbow1.m")] == pytest.approx(THESIS.L1**2, rel=1e-9)
    assert "inertia about its shaft" in base.description(j)
    # the platform's inertia and first moments are invisible: it only translates
    for name in ("platform.Ixx", "platform.mcx", "platform.Izz"):
        assert np.all(base.combination[:, STANDARD.index(name)] == 0.0)


def test_base_parameters_of_a_random_rank_deficient_matrix():
    """A matrix with known dependencies: 5 columns, two of them combinations of the others."""
    rng = np.random.default_rng(0)
    w = rng.normal(size=(40, 3))
    w = np.column_stack([w, 2.0 * w[:, 0] - w[:, 2], 0.5 * w[:, 1]])
    names = ["platform.m", "a", "b", "c", "d"]
    base = base_parameters(w, names)
    assert base.rank == 3
    pi = rng.normal(size=5)
    assert np.allclose(w[:, base.independent] @ base.values(pi), w @ pi, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------- identification
@pytest.mark.slow
def test_the_mass_family_is_the_models_standard_parameters():
    """π(ξ) of the robot's own free fields is its model's standard parameters, with the rotor (per motor: a robot
    whose three rotors differ) and without; a rotor moves only its own arm's inertia about the shaft."""
    robot = LOADED.replace(dI_motor=(0.01, -0.015, 0.03))
    expected = {m: standard_parameters(delta_model(robot, m)) for m in MASS_MODELS}
    for mass_model in MASS_MODELS:
        for rotor, names in ((True, FREE), (False, FREE_NO_ROTOR)):
            family = mass_family(robot, mass_model, rotor)
            assert family.names == names
            assert np.abs(family.standard(family.given) - expected[mass_model]).max() \
                <= 1e-14 * np.abs(expected[mass_model]).max()
        family = mass_family(robot, mass_model)
        column = family.D[:, FREE.index("rotor2")]
        assert column[STANDARD.index("arm2.Iyy")] == pytest.approx(1.0, abs=1e-12)
        assert np.abs(np.delete(column, STANDARD.index("arm2.Iyy"))).max() <= 1e-12


ROTOR_TRUTH = THESIS.replace(I_motor=0.117, dI_motor=(0.0, 0.02, -0.015), viscous_friction=(0.5, 0.6, 0.4),
                             coulomb_friction=(2.0, 1.5, 1.8))
"""A robot with geared motors of three different rotors (the example motor's 0.117 kg·m² at the arm, ±0.02) and
friction."""


@pytest.fixture(scope="module")
def exact_data():
    """ADAMS-layout torques with the rotors and friction of :data:`ROTOR_TRUTH` on four thesis trajectories, no
    noise."""
    truth = ROTOR_TRUTH
    joints = concat([builtin_trajectory(n, THESIS, dt=4e-3).joints for n in (1, 2, 3, 6)])
    tau = torques(truth.replace(viscous_friction=(0, 0, 0), coulomb_friction=(0, 0, 0)), joints,
                  mass_model="adams") + friction_torques(truth, joints.theta_dot)
    return truth, joints, tau


@pytest.mark.slow
def test_noise_free_identification_recovers_the_layout_the_rotors_and_the_friction(exact_data):
    """Identified with the ADAMS layout from a robot whose rotor is unknown (I_motor = 0): the masses, each motor's
    rotor and the friction come back; with the rotor known (``rotor=False``) the three masses do; with the lumped
    layout (the same base parameters) the torques still come back exactly."""
    truth, joints, tau = exact_data
    res = identify(THESIS, joints, tau, "adams", min_speed=0.0)
    expected = [truth.m1, truth.mp, *truth.motor_inertias, *truth.viscous_friction, *truth.coulomb_friction]
    assert res.names[:5] == FREE and np.allclose(res.values, expected, rtol=1e-9, atol=0)
    assert np.allclose(res.params.motor_inertias, truth.motor_inertias, rtol=1e-9, atol=0)
    known = identify(truth.replace(m1=1.0, m2=1.0, mp=1.0), joints, tau, "adams", rotor=False, min_speed=0.0)
    expected = [truth.m1, truth.m2, truth.mp, *truth.viscous_friction, *truth.coulomb_friction]
    assert known.names[:3] == FREE_NO_ROTOR and np.allclose(known.values, expected, rtol=1e-9, atol=0)
    lumped = identify(THESIS, joints, tau, "lumped", min_speed=0.0)
    assert np.abs(lumped.predict(joints) - tau).max() <= 1e-9 * np.abs(tau).max()
    # the base parameters of the two identified models agree: the platform-side mass, each arm's shaft inertia
    # (the ADAMS model's 0.468 kg·m² and the motor's rotor) and first moment
    assert np.allclose(lumped.base_values, res.base_values, rtol=1e-9)
    labels = [res.base.labels[j] for j in res.base_rows]
    assert res.base_values[labels.index("platform.m")] == pytest.approx(truth.mp + 3 * truth.m2, rel=1e-12)
    for i in (1, 2, 3):
        assert res.base_values[labels.index(f"arm{i}.Iyy")] == pytest.approx(0.468 + truth.motor_inertias[i - 1],
                                                                             abs=5e-4)


def test_the_written_file_reproduces_the_identified_parameters(exact_data, tmp_path):
    """IDENTIFIED.toml read back: its regressor times its standard parameters (and friction) is Φ·θ̂ + τ₀, its
    three rotors (through dI_motor and the URDF's per-motor inertia) included."""
    _, joints, tau = exact_data
    rng = np.random.default_rng(5)
    res = identify(THESIS, joints, tau + rng.normal(0, 0.2, tau.shape), "lumped")
    assert len(set(res.params.motor_inertias.tolist())) == 3
    path = tmp_path / "identified.toml"
    path.write_text(res.params.to_toml())
    written = DeltaParams.from_toml(path)
    assert written == res.params
    phi, offset = identification_regressor(mass_family(THESIS, "lumped"), joints, True)
    expected = phi @ res.values + offset
    model = delta_model(written, "lumped")
    got = closed_loop_regressor(model, joints) @ standard_parameters(model) + friction_torques(written,
                                                                                               joints.theta_dot)
    assert np.abs(got - expected).max() <= 1e-12 * np.abs(expected).max()
    assert np.abs(model_torques(written, "lumped", joints) - expected).max() <= 1e-12 * np.abs(expected).max()
    base = res.base.values(standard_parameters(model))[res.base_rows]
    assert np.allclose(base, res.base_values, rtol=1e-12)


def test_a_static_pose_cannot_be_identified_and_the_message_says_what_it_misses():
    joints = joint_motion(THESIS, np.tile([0.05, 0.02, -0.6], (30, 1)))
    tau = torques(THESIS, joints)
    with pytest.raises(InvalidParametersError, match="inertia about their shafts") as info:
        identify(THESIS, joints, tau, min_speed=0.0)
    assert "viscous1" in str(info.value) and "rank" in str(info.value)
    with pytest.raises(InvalidParametersError, match="at least 11"):
        identify(THESIS, joints, tau)  # by default the samples at rest are left out: none remain
    with pytest.raises(InvalidParametersError, match="at least 11 samples"):
        identify(THESIS, take(joints, np.arange(4)), tau[:4], min_speed=0.0)
    with pytest.raises(InvalidParametersError, match="at least 9 samples"):
        identify(THESIS, take(joints, np.arange(4)), tau[:4], rotor=False, min_speed=0.0)


# ---------------------------------------------------------------------------- excitation
def test_an_excitation_starts_and_ends_at_rest_inside_the_limits():
    res = optimize_excitation(THESIS, iterations=40, seed=1)
    exc = res.excitation
    assert isinstance(exc, FourierExcitation)
    assert res.condition_number <= res.start_condition_number
    _, rate, accel = exc.motor_states([0.0, exc.duration])
    assert np.abs(rate).max() <= 1e-12 and np.abs(accel).max() <= 1e-9
    t = np.linspace(0, exc.duration, 2001)
    joints = exc.evaluate(t)
    assert np.all(effective_mask(THESIS, joints.p))
    # the series' own derivatives against central differences of its angles (h = 1e-5 s: error ~1e-9 rad/s)
    theta, rate, accel = exc.motor_states(t[1:-1])
    h = 1e-5
    plus, minus = exc.motor_states(t[1:-1] + h)[0], exc.motor_states(t[1:-1] - h)[0]
    assert np.abs((plus - minus) / (2 * h) - rate).max() <= 1e-6
    assert np.abs((plus - 2 * theta + minus) / h**2 - accel).max() <= 1e-2 * np.abs(accel).max()


# ---------------------------------------------------------------------------- the studies
STUDY = REPO_ROOT / "docs" / "identify" / "mujoco.json"


def load_mujoco_study():
    """``scripts/identify_mujoco.py`` as a module (the study's code, re-run here on one trajectory)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("identify_mujoco", REPO_ROOT / "scripts" / "identify_mujoco.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return script


def test_the_stored_mujoco_plant_study_meets_its_bounds():
    """The MuJoCo plant study (``python scripts/identify_mujoco.py --write docs/identify/mujoco.json``: the ADAMS
    layout with viscous 0.5 N·m·s/rad and Coulomb 2 N·m on every motor under computed torque, its torques plus
    0.2 N·m noise identify the lumped model): every held-out thesis trajectory predicted within 2 × the noise RMS
    per motor, and the friction back within 0.1 N·m·s/rad and 0.2 N·m (MuJoCo's dry friction is a soft constraint
    whose force builds up after each reversal, which the model's c·sign θ̇ is not), and each arm's inertia about
    its shaft (the ADAMS arm's and the reflected rotor) within 2 %."""
    import json

    stored = json.loads(STUDY.read_text(encoding="utf-8"))
    assert sorted(stored["held_out_rms_Nm"], key=int) == [str(n) for n in range(1, 9)]
    for n, rms in stored["held_out_rms_Nm"].items():
        assert len(rms) == 3 and all(stored["noise_Nm"] * 0.9 <= v <= 2 * stored["noise_Nm"] for v in rms), (n, rms)
    assert np.allclose(stored["viscous"], stored["plant_viscous"], atol=0.1)
    assert np.allclose(stored["coulomb"], stored["plant_coulomb"], atol=0.2)
    # each arm's inertia about its shaft: the ADAMS arm's and the motor's reflected rotor, within 2 %
    assert np.allclose(stored["arm_shaft_inertia_kg_m2"], stored["plant_arm_shaft_inertia_kg_m2"], rtol=0.02)


@pytest.mark.slow
def test_the_mujoco_plant_study_re_runs_to_its_stored_numbers():
    """A small real instance of the study: the identification from the plant's excitation run and held-out
    trajectory 5, by the study's own code, give the stored numbers (each run's noise has its own seed; 1e-6
    relative leaves room for nothing but a change of BLAS threading in the least squares)."""
    pytest.importorskip("mujoco")
    import json

    stored = json.loads(STUDY.read_text(encoding="utf-8"))
    script = load_mujoco_study()
    fit = script.identified()
    found = script.identified_values(fit)
    for key in ("viscous", "coulomb", "arm_shaft_inertia_kg_m2"):
        assert found[key] == pytest.approx(stored[key], rel=1e-6), key
    assert script.held_out_rms(fit, 5) == pytest.approx(stored["held_out_rms_Nm"]["5"], rel=1e-6)


def test_identification_on_the_adams_runs_beats_the_hand_built_models():
    """Identified on ADAMS trajectories 1–4, 6, 7 (smooth region; the rotor fixed at ADAMS's 0), the lumped model
    predicts held-out 5 and 8 with a pooled RMS no larger than the best hand-built mass model's (numbers in the
    README)."""
    from delta_pin.analysis.adams import adams_run

    runs = {n: adams_run(THESIS, n) for n in range(1, 9)}

    def smooth(ns):
        return (concat([take(runs[n].motion, np.flatnonzero(runs[n].smooth)) for n in ns]),
                np.concatenate([runs[n].tau[runs[n].smooth] for n in ns]))

    res = identify(THESIS, *smooth([1, 2, 3, 4, 6, 7]), "lumped", rotor=False)  # ADAMS has no rotor: 0, known
    joints, adams = smooth([5, 8])
    pooled = float(np.sqrt(np.mean((res.predict(joints) - adams) ** 2)))
    hand = {m: float(np.sqrt(np.mean((torques(THESIS, joints, mass_model=m) - adams) ** 2))) for m in MASS_MODELS}
    assert pooled <= min(hand.values()), (pooled, hand)


@pytest.mark.slow
def test_identification_with_rotors_and_friction_predicts_held_out_torques_to_the_noise(tmp_path):
    """A robot with three different geared-motor rotors and friction (:data:`ROTOR_TRUTH`), its torques from the
    closed-loop inverse dynamics (the structured solver, not the regressor) of the ADAMS layout plus 0.2 N·m of
    noise on thesis trajectories 1, 2, 3, 6, identified from the nominal robot (rotor unknown: I_motor = 0) with
    the lumped layout: the file written and read back predicts held-out trajectories 4, 5, 7, 8 through
    ``torques`` to within a quarter of the noise of the truth, so the noisy data within the noise; with the ADAMS
    layout the rotors and the friction come back within 3 standard errors. With the rotor fixed at the nominal 0
    (``rotor=False``, the only choice before) the held-out error is 2–5 × the noise."""
    sigma = 0.2
    rng = np.random.default_rng(11)
    train = concat([builtin_trajectory(n, THESIS, dt=4e-3).joints for n in (1, 2, 3, 6)])
    noisy = torques(ROTOR_TRUTH, train, mass_model="adams") + rng.normal(0.0, sigma, (len(train), 3))
    res = identify(THESIS, train, noisy, "lumped")
    path = tmp_path / "identified.toml"
    path.write_text(res.params.to_toml())
    written = DeltaParams.from_toml(path)
    fixed = identify(THESIS, train, noisy, "lumped", rotor=False)
    worst_fixed = 0.0
    for n in (4, 5, 7, 8):
        joints = builtin_trajectory(n, THESIS, dt=4e-3).joints
        truth = torques(ROTOR_TRUTH, joints, mass_model="adams")
        measured = truth + rng.normal(0.0, sigma, truth.shape)
        predicted = torques(written, joints, mass_model="lumped")
        against_truth = np.sqrt(np.mean((predicted - truth) ** 2, axis=0))
        against_data = np.sqrt(np.mean((predicted - measured) ** 2, axis=0))
        assert np.all(against_truth <= 0.25 * sigma), (n, against_truth)
        assert np.all(np.abs(against_data / sigma - 1.0) <= 0.15), (n, against_data)
        worst_fixed = max(worst_fixed, float(np.sqrt(np.mean((fixed.predict(joints) - truth) ** 2, axis=0)).max()))
    assert worst_fixed >= 2 * sigma, worst_fixed
    adams = identify(THESIS, train, noisy, "adams")
    expected = np.array([*ROTOR_TRUTH.motor_inertias, *ROTOR_TRUTH.viscous_friction, *ROTOR_TRUTH.coulomb_friction])
    assert np.all(np.abs(adams.values[2:] - expected) <= 3 * adams.se[2:]), (adams.values[2:], adams.se[2:])
