"""MuJoCo as a second engine: the MJCF, the rigid inverse cross-check, the forward replay, the CLI.

Tolerances and why:

* geometry 1e-12 m: the same closed-form angles through two engines' forward kinematics on ~1 m
  links (a few products of rounded sines); observed ~1e-15 m.
* mass matrices 1e-12 relative: the same inertias assembled by two codes; the only modelled
  difference is the forearm's axial moment floor (1e-12 of the forearm's largest moment, entering
  with cos²θ3 < 1), observed ≤ 1e-13.
* inverse torques 1e-9 of the peak (the issue's bound); observed ~1e-14 for every mass model.
* replay end error 5e-6 m (the issue's bound for RK4 at 1e-4 s, open loop); observed ~5e-9 m on
  trajectory 1 and ~5e-7 m on trajectory 5. Closure violation 1e-9 m ("sub-nanometre"): MuJoCo's
  soft closures at solref = 2·dt, solimp 0.9999 deflect ~5e-10 m.
* PD contribution with correct torques 1e-2 N·m (the issue's bound); observed ~1e-4 N·m.
"""

import math
import sys

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from helpers import THESIS, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings

from delta_pin import DeltaModel, DeltaPinError, builtin_trajectory, forward_kinematics, jacobians, joint_motion
from delta_pin.cli import main
from delta_pin.description import MASS_MODELS, total_mass, urdf_text
from delta_pin.export import mjcf as mjcf_module
from delta_pin.export.mjcf import SOLIMP, body_inertials, mjcf_text
from delta_pin.sim.mujoco_engine import (
    DEFAULT_PD_GAINS,
    MujocoDelta,
    inverse_agreement,
    inverse_torques,
    replay,
    require_mujoco,
    soft_inverse,
    step_schedule,
)

LOADED = THESIS.replace(payload=0.3, m_elbow=0.05, I_motor=0.02, r_mass=0.3)
"""Payload, elbow mass, rotor inertia and an unequal forearm split: every term of the mass models."""
PD_GAINS = DEFAULT_PD_GAINS  # 1e4 N·m/rad, 200 N·m·s/rad


@pytest.fixture(scope="module")
def engines():
    return {mm: MujocoDelta(LOADED, mm) for mm in MASS_MODELS}


@pytest.fixture(scope="module")
def pin_models():
    return {mm: DeltaModel(LOADED, mm) for mm in MASS_MODELS}


def _motion(params, theta, seed=0):
    rng = np.random.default_rng(seed)
    p = forward_kinematics(params, theta)
    return joint_motion(params, p, rng.normal(size=3) * 2.0, rng.normal(size=3) * 40.0)


def _permutation(eng: MujocoDelta, dm: DeltaModel) -> np.ndarray:
    """perm[k] = Pinocchio's velocity index of MuJoCo's DoF k."""
    perm = np.empty(eng.nv, dtype=int)
    perm[eng.leg_v.ravel()] = dm.leg_q.ravel()
    perm[eng.platform_v] = dm.platform_q
    return perm


def _motor_basis(params, motion):
    """T (N, 12, 3) in Pinocchio's order: all joint rates per unit motor rate (closed-form kinematics)."""
    dm = DeltaModel(params, "lumped")
    jx, jt = jacobians(params, motion.p, motion.theta)
    cols = []
    for k in range(3):
        v = np.linalg.solve(jx, (jt * np.eye(3)[k])[..., None])[..., 0]  # platform velocity for θ̇ = e_k
        cols.append(dm.to_generalized(joint_motion(params, motion.p, v))[1])
    return np.stack(cols, axis=-1)


# ---------------------------------------------------------------------------- the MJCF
def test_mjcf_structure():
    eng = MujocoDelta(THESIS, "lumped")
    m = eng.model
    assert (m.nq, m.nv, m.nu, m.neq) == (12, 12, 3, 3)
    pin_model = pin.buildModelFromXML(urdf_text(THESIS, "lumped"))
    assert sorted(m.joint(i).name for i in range(m.njnt)) == sorted(pin_model.names[1:])
    for i in range(3):
        assert m.eq_type[i] == mujoco.mjtEq.mjEQ_CONNECT and m.eq_objtype[i] == mujoco.mjtObj.mjOBJ_SITE
        assert (m.eq_obj1id[i], m.eq_obj2id[i]) == (eng.site_a[i], eng.site_b[i])
        assert m.actuator_trnid[eng.actuators[i], 0] == m.joint(f"leg{i + 1}_motor").id
        assert m.actuator_gear[eng.actuators[i], 0] == 1.0
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and m.opt.timestep == 1e-4
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    np.testing.assert_array_equal(m.opt.gravity, [0.0, 0.0, -THESIS.g])
    np.testing.assert_allclose(m.eq_solref[:, 0], 2e-4, rtol=1e-15)
    np.testing.assert_allclose(m.eq_solimp[:, :2], SOLIMP[0], rtol=1e-15)
    assert not np.any(m.jnt_limited)  # workspace ranges are recorded, never enforced


@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_total_mass_equals_the_urdf(mass_model):
    m = mujoco.MjModel.from_xml_string(mjcf_text(LOADED, mass_model))
    assert mujoco.mj_getTotalmass(m) == pytest.approx(total_mass(urdf_text(LOADED, mass_model)), rel=1e-14)


def test_lumped_forearm_is_two_point_masses():
    """Mass 2m2, centre at (1 − r)·L2, the two points' inertia across the axis, (almost) none along it."""
    fa = body_inertials(LOADED, "lumped").forearm
    near, far = 2 * LOADED.r_mass * LOADED.m2, 2 * (1 - LOADED.r_mass) * LOADED.m2
    assert fa.mass == pytest.approx(2 * LOADED.m2, rel=1e-15)
    assert fa.com[0] == pytest.approx(far * LOADED.L2 / fa.mass, rel=1e-15)
    perp = near * far / (near + far) * LOADED.L2**2
    np.testing.assert_allclose(np.diag(fa.inertia), [0.0, perp, perp], rtol=1e-14, atol=0)
    m = mujoco.MjModel.from_xml_string(mjcf_text(LOADED, "lumped"))
    body = m.body("leg1_forearm")
    axial = np.min(m.body_inertia[body.id])
    assert 0.0 < axial <= mjcf_module.INERTIA_FLOOR * perp * (1 + 1e-12)


def test_home_keyframe_is_assembled():
    eng = MujocoDelta(THESIS, "distributed")
    eng.set_state(eng.model.key("home").qpos)
    assert np.max(np.abs(eng.equality_residual())) <= 1e-12


@settings(max_examples=25, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_sites_are_pinocchios_frames(params, theta):
    """At closed-form configurations of random geometries both sites sit on Pinocchio's closure frames."""
    assume(well_conditioned(params, theta))
    motion = _motion(params, theta)
    eng, dm = MujocoDelta(params, "distributed"), DeltaModel(params, "distributed")
    q_mj, v_mj, _ = (x[0] for x in eng.to_generalized(motion))
    q_pin = dm.to_generalized(motion)[0][0]
    eng.set_state(q_mj, v_mj)
    pin.framesForwardKinematics(dm.model, dm.data, q_pin)
    for i in range(3):
        for site, suffix in ((eng.site_a[i], "a"), (eng.site_b[i], "b")):
            frame = dm.model.getFrameId(f"leg{i + 1}_loop_{suffix}")
            np.testing.assert_allclose(eng.data.site_xpos[site], dm.data.oMf[frame].translation, rtol=0, atol=1e-12)
    assert np.max(np.abs(eng.equality_residual())) <= 1e-12
    assert np.max(np.abs(eng.equality_jacobian() @ v_mj)) <= 1e-12


def test_site_jacobian_is_mujocos_equality_rows():
    """J_eq from mj_jacSite equals the rows MuJoCo builds for its connect constraints (with equalities on)."""
    eng = MujocoDelta(THESIS, "adams")
    motion = _motion(THESIS, np.radians([20.0, 35.0, 5.0]))
    q, v, _ = (x[0] for x in eng.to_generalized(motion))
    eng.set_state(q, v)
    m, d = eng.model, eng.data
    rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    efc_j = np.zeros((d.nefc, m.nv))
    if mujoco.mj_isSparse(m):
        mujoco.mju_sparse2dense(efc_j, d.efc_J, d.efc_J_rownnz, d.efc_J_rowadr, d.efc_J_colind)
    else:
        efc_j[:] = d.efc_J.reshape(d.nefc, m.nv)
    np.testing.assert_allclose(efc_j[rows], eng.equality_jacobian(), rtol=0, atol=1e-14)
    np.testing.assert_allclose(d.efc_pos[rows], eng.equality_residual(), rtol=0, atol=1e-14)


@pytest.mark.parametrize("theta_deg", [(0.0, 0.0, 0.0), (20.0, 35.0, 5.0), (60.0, -10.0, 30.0)])
def test_distributed_mass_matrix_is_pinocchios(engines, pin_models, theta_deg):
    """The distributed MJCF carries the URDF's bodies: the open-chain mass matrices agree entry by entry."""
    eng, dm = engines["distributed"], pin_models["distributed"]
    motion = _motion(LOADED, np.radians(theta_deg))
    eng.set_state(eng.to_generalized(motion)[0][0])
    m_pin = pin.crba(dm.model, dm.data, dm.to_generalized(motion)[0][0])
    m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
    perm = _permutation(eng, dm)
    m_mj = eng.mass_matrix()
    assert np.max(np.abs(m_mj - m_pin[np.ix_(perm, perm)])) <= 1e-12 * np.max(np.abs(m_pin))


@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_closed_loop_mass_matrix_and_gravity_are_pinocchios(engines, pin_models, mass_model):
    """Every mass model: the mass matrix and gravity reduced to the motor coordinates agree.

    For lumped and adams the MJCF moves point masses from the arm and the platform onto the forearm
    (MuJoCo rejects massless bodies), so the open-chain matrices differ by design (checked); the
    closed-loop ones, which alone set the torques, do not.
    """
    eng, dm = engines[mass_model], pin_models[mass_model]
    for theta_deg in ([20.0, 35.0, 5.0], [60.0, -10.0, 30.0], [-20.0, 10.0, 45.0]):
        motion = _motion(LOADED, np.radians(theta_deg))
        t_pin = _motor_basis(LOADED, motion)[0]
        perm = _permutation(eng, dm)
        t_mj = t_pin[perm]
        q_pin = dm.to_generalized(motion)[0][0]
        m_pin = pin.crba(dm.model, dm.data, q_pin)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        g_pin = pin.computeGeneralizedGravity(dm.model, dm.data, q_pin)
        eng.set_state(eng.to_generalized(motion)[0][0])  # zero velocity: qfrc_bias is gravity alone
        m_mj, g_mj = eng.mass_matrix(), eng.data.qfrc_bias.copy()
        red_pin, red_mj = t_pin.T @ m_pin @ t_pin, t_mj.T @ m_mj @ t_mj
        assert np.max(np.abs(red_mj - red_pin)) <= 1e-12 * np.max(np.abs(red_pin))
        assert np.max(np.abs(t_mj.T @ g_mj - t_pin.T @ g_pin)) <= 1e-12 * np.max(np.abs(t_pin.T @ g_pin))
        open_chain_gap = np.max(np.abs(m_mj - m_pin[np.ix_(perm, perm)])) / np.max(np.abs(m_pin))
        if mass_model == "distributed":
            assert open_chain_gap <= 1e-12
        else:
            assert open_chain_gap > 1e-3  # the masses really ride on other bodies


# ---------------------------------------------------------------------------- rigid inverse dynamics
@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_inverse_torques_equal_pinocchios_on_all_thesis_trajectories(engines, mass_model):
    for n in range(1, 9):
        traj = builtin_trajectory(n, LOADED)
        agreement = inverse_agreement(LOADED, traj, mass_model, engine=engines[mass_model])
        assert agreement["rel"] <= 1e-9, (n, agreement)
        assert agreement["equality_violation_m"] <= 1e-12 and agreement["equality_velocity_m_s"] <= 1e-12


def test_axial_inertia_floor_is_negligible(monkeypatch):
    """The forearm's axial moment (MuJoCo needs > 0) changes the torques linearly in the floor: ~nothing."""
    traj = builtin_trajectory(1, LOADED)
    base = inverse_torques(LOADED, traj.joints, "lumped").tau
    monkeypatch.setattr(mjcf_module, "INERTIA_FLOOR", 1e-6)
    raised = inverse_torques(LOADED, traj.joints, "lumped").tau
    peak = np.max(np.abs(base))
    effect_per_unit_floor = np.max(np.abs(raised - base)) / peak / 1e-6
    assert 0.0 < effect_per_unit_floor <= 0.1  # real (observed ~4e-3), at the default 1e-12 floor ≤ 1e-13 of the peak


def test_soft_inverse_is_not_the_actuator_torque():
    """With the equalities enabled, mj_inverse's constraint force answers an acceleration residual.

    MuJoCo's soft model infers f = −D·(J·q̈ − a_ref) with D = 1/R set by solimp (and a_ref from solref,
    including −J̇·q̇). At the rigidly consistent state J·q̈ = a_ref, so it infers (almost) no closure
    force at all and charges the whole open-chain force M·q̈ + c to the joints, passive elbows and
    platform slides included; the motor entries are not the actuator torques. Recovering the rigid λ
    would need an acceleration that violates the closures by R·λ, an amount set by solimp.
    """
    traj = builtin_trajectory(1, THESIS)
    k = len(traj) // 2
    eng = MujocoDelta(THESIS, "distributed")
    q, v, a = (x[k] for x in eng.to_generalized(traj.joints))
    rigid = inverse_torques(THESIS, traj.joints, "distributed", engine=eng)
    tau, lam = rigid.tau[k], rigid.constraint_forces[k]
    soft = soft_inverse(eng, q, v, a)
    d = eng.data
    rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    jac, force = eng.equality_jacobian(), d.efc_force[rows].copy()
    # exactly what mj_inverse did: the open-chain forces minus the soft model's constraint force
    np.testing.assert_allclose(soft, rigid.qfrc_inverse[k] - jac.T @ force, rtol=0, atol=1e-9 * np.max(np.abs(soft)))
    assert np.max(np.abs(force)) <= 1e-3 * np.max(np.abs(lam))  # no closure force where the rigid one is λ
    passive = np.setdiff1d(np.arange(eng.nv), eng.actuated_v)
    assert np.max(np.abs(soft[passive])) > 1.0  # passive joints "need" N·m-level forces
    assert np.max(np.abs(soft[eng.actuated_v] - tau)) > 1.0
    # the inferred force follows the closure-acceleration residual with MuJoCo's gain D = 1/R ...
    residual = 1e-6 * np.ones(9)
    soft_off = soft_inverse(eng, q, v, a + np.linalg.pinv(jac) @ residual)
    d_gain = d.efc_D[rows].copy()
    np.testing.assert_allclose(d.efc_force[rows] - force, -d_gain * residual, rtol=1e-6)
    # ... and that gain is solimp's: a softer impedance infers a different force from the same motion
    eng.model.eq_solimp[:, :2] = 0.99
    soft_softer = soft_inverse(eng, q, v, a + np.linalg.pinv(jac) @ residual)
    assert np.all(d.efc_D[rows] < 0.02 * d_gain)
    assert np.max(np.abs(soft_softer - soft_off)) > 0.5 * np.max(np.abs(soft_off - soft))


# ---------------------------------------------------------------------------- forward replay
@pytest.fixture(scope="module")
def fast():
    traj = builtin_trajectory(1)
    return traj, step_schedule(traj)


@pytest.fixture(scope="module")
def slow():
    traj = builtin_trajectory(5)
    return traj, step_schedule(traj)


def test_schedule_is_aligned_and_fine(fast):
    traj, sched = fast
    for ts in traj.profile.switch_times:
        assert np.min(np.abs(sched.t - ts)) == 0.0
    assert sched.h.max() <= 1e-4 * (1 + 1e-12) and sched.t[-1] == traj.profile.duration
    # each node pair lies inside its step, with the step's stretch (its LSPB phase)
    nodes = sched.nodes.t.reshape(-1, 2)
    assert np.all((nodes > sched.t[:-1, None]) & (nodes < sched.t[1:, None]))
    np.testing.assert_array_equal(sched.nodes.stretch.reshape(-1, 2)[:, 0], sched.stretch)


@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_open_loop_replay_fast(fast, mass_model):
    traj, sched = fast
    rp = replay(THESIS, traj, mass_model, schedule=sched)
    assert rp.end_error <= 5e-6 and rp.max_error <= 5e-6
    assert rp.constraint_violation.max() <= 1e-9
    assert rp.steps == sched.steps and rp.max_pd_torque == 0.0
    np.testing.assert_allclose(rp.theta, rp.theta_ref, rtol=0, atol=1e-6)


@pytest.mark.slow
def test_open_loop_replay_slow(slow):
    traj, sched = slow
    rp = replay(THESIS, traj, "distributed", schedule=sched)
    assert rp.end_error <= 5e-6 and rp.constraint_violation.max() <= 1e-9


@pytest.mark.parametrize("case", ["fast", "slow"])
@pytest.mark.slow
def test_pd_loop_is_idle_with_correct_torques_and_carries_a_payload_mistake(request, case):
    """Correct torques: the PD adds ≤ 1e-2 N·m. Torques for a 10 g heavier payload: the PD torque
    is the torque error. Detection criterion: a PD contribution above 1e-2 N·m, and the PD torque
    equals the error (τ_true − τ_wrong) to 5 % RMS in the cruise, 0.05 s after the blend."""
    traj, sched = request.getfixturevalue(case)
    ok = replay(THESIS, traj, "distributed", schedule=sched, pd=PD_GAINS)
    assert ok.max_pd_torque <= 1e-2 and ok.end_error <= 5e-6
    wrong = replay(THESIS, traj, "distributed", schedule=sched, pd=PD_GAINS, torque_params=THESIS.replace(payload=0.01))
    assert wrong.max_pd_torque > 1e-2
    error = ok.feed_torque - wrong.feed_torque  # the torque the mistaken model omits
    switch = traj.profile.switch_times
    cruise = (sched.t[:-1] > switch[1] + 0.05) & (sched.t[:-1] < switch[2])
    mismatch = wrong.pd_torque[cruise] - error[cruise]
    assert np.sqrt(np.mean(mismatch**2)) <= 0.05 * np.sqrt(np.mean(error[cruise] ** 2))


def test_open_loop_replay_is_a_plain_step_loop_bit_for_bit(fast):
    """The rollout path is an optimisation only: a plain Python mj_step loop with the replay's own
    controls and steps gives the same states to the last bit."""
    traj, sched = fast
    rp = replay(THESIS, traj, "adams", schedule=sched)
    eng = MujocoDelta(THESIS, "adams")
    eng.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    q_ref, v_ref, _ = eng.to_generalized(sched.reference.joints)
    eng.set_state(q_ref[0], v_ref[0])
    platform = [eng.data.qpos[eng.platform_q].copy()]
    first = {ph: np.flatnonzero(sched.stretch == ph)[0] for ph in np.unique(sched.stretch)}
    for k, ph in enumerate(sched.stretch):
        eng.model.opt.timestep = sched.h[first[ph]]  # one MuJoCo step per phase: its steps are equal
        eng.data.ctrl[eng.actuators] = rp.feed_torque[k]
        mujoco.mj_step(eng.model, eng.data)
        platform.append(eng.data.qpos[eng.platform_q].copy())
    np.testing.assert_array_equal(rp.p, np.array(platform))


def test_closure_violation_is_measured_on_mujocos_own_sites():
    """The replay's closure violation comes from closed-form open-chain kinematics of MuJoCo's qpos; at
    arbitrary (unassembled) states it equals the distance of MuJoCo's own sites to 1e-12 m (rounding on
    ~1 m links)."""
    from delta_pin.kinematics import closure_gaps

    eng = MujocoDelta(THESIS, "distributed")
    rng = np.random.default_rng(3)
    qpos = rng.normal(size=(20, eng.model.nq)) * 0.5
    for q in qpos:
        eng.data.qpos[:] = q
        mujoco.mj_kinematics(eng.model, eng.data)
        sites = eng.data.site_xpos[eng.site_a] - eng.data.site_xpos[eng.site_b]
        gaps = closure_gaps(THESIS, q[eng.leg_q][None], q[eng.platform_q][None])[0]
        assert np.max(np.abs(gaps - sites)) <= 1e-12


@pytest.mark.parametrize("feed, fragment", [(1e6, "huge value in QVEL"), (1e12, "huge value in CTRL")])
def test_a_diverging_replay_is_an_error_and_writes_no_log(fast, tmp_path, monkeypatch, feed, fragment):
    """MuJoCo's warnings (which it would append to MUJOCO_LOG.TXT in the working directory) become the
    message of the error; no file appears where the user runs the command."""
    traj, sched = fast
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DeltaPinError, match=f"MuJoCo replay diverged.*{fragment}"):
        replay(THESIS, traj, "distributed", schedule=sched, feed=np.full((sched.steps, 3), feed))
    assert list(tmp_path.iterdir()) == []
    assert mujoco.get_mju_user_warning() is None  # the previous (default) handler is back


def test_open_loop_replay_exposes_a_payload_mistake(fast):
    traj, sched = fast
    wrong = replay(THESIS, traj, "distributed", schedule=sched, torque_params=THESIS.replace(payload=0.01))
    assert wrong.end_error > 1e-4  # versus ~6e-9 m with the right torques


@pytest.mark.parametrize("kwargs, fragment", [({"timestep": 0.0}, "timestep must be > 0"),
                                              ({"pd": (1.0, -1.0)}, "PD gains"),
                                              ({"timestep": 1e-5}, "exceed the timestep"),
                                              ({"feed": np.zeros((3, 3))}, "feed must have shape")])
def test_replay_rejects_bad_options(fast, kwargs, fragment):
    traj, sched = fast
    with pytest.raises(DeltaPinError, match=fragment):
        replay(THESIS, traj, "distributed", schedule=sched, **kwargs)


def test_replay_rejects_another_trajectorys_schedule(fast, slow):
    with pytest.raises(DeltaPinError, match="a schedule of another trajectory"):
        replay(THESIS, fast[0], "distributed", schedule=slow[1])


# ---------------------------------------------------------------------------- errors and CLI
def test_missing_mujoco_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` raise ImportError
    with pytest.raises(DeltaPinError, match=r"MuJoCo is not installed: pip install delta_pin\[mujoco\]"):
        require_mujoco()


def test_massless_body_is_an_error():
    with pytest.raises(DeltaPinError, match=r"platform would be massless \(mp \+ payload = 0.0 kg\)"):
        mjcf_text(THESIS.replace(mp=0.0), "lumped")


def test_cli_mjcf(tmp_path, capsys):
    assert main(["mjcf", "--mass-model", "adams", "--set", "L1=0.5"]) == 0
    out = capsys.readouterr().out
    m = mujoco.MjModel.from_xml_string(out)
    assert m.body_pos[m.body("leg1_forearm").id][0] == 0.5
    target = tmp_path / "delta.xml"
    assert main(["mjcf", "--timestep", "5e-5", "-o", str(target)]) == 0
    assert capsys.readouterr() == ("", "")
    m = mujoco.MjModel.from_xml_path(str(target))
    assert m.opt.timestep == 5e-5 and m.eq_solref[0, 0] == 1e-4


@pytest.mark.parametrize("argv, fragment", [
    (["mjcf", "--set", "L1=-1"], "L1 must lie in [0.0001, 100] m, got -1 m"),
    (["mjcf", "--set", "colour=3"], "unknown parameter 'colour'"),
    (["mjcf", "--mass-model", "foo"], "invalid choice: 'foo'"),
    (["mjcf", "--params", "missing.toml"], "no such file"),
    (["mjcf", "--timestep", "0"], "--timestep must lie in [1e-07, 0.1] s, got 0 s"),
    (["mjcf", "--timestep", "x"], "invalid float value"),
    (["mjcf", "--set", "mp=0"], "massless"),
])
def test_cli_mjcf_bad_input(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err and fragment in err


def test_mjcf_needs_no_mujoco(monkeypatch):
    """Writing the MJCF is plain text: it works without MuJoCo installed."""
    monkeypatch.setitem(sys.modules, "mujoco", None)
    assert "<mujoco" in mjcf_text(THESIS, "distributed")
    assert math.isfinite(float(mjcf_text().split('timestep="')[1].split('"')[0]))
