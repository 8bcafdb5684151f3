"""Pick-and-place cycles of a robot with motor friction (issue 17): planned with it, reported with it.

The planner computes τ = a·s̈ + b·ṡ² + c of the rigid mechanism and folds the friction f = b_f·θ̇ + c_f·sign θ̇
into each motor's torque window at its speed θ̇ = θ′·ṡ (:mod:`delta_pin.cycle.coefficients`).

| check | tolerance | reason |
|---|---|---|
| a·s̈ + b·ṡ² + c + f vs direct inverse dynamics with friction | 1e-10 of peak |τ| | an identity, as the frictionless one; observed ~1e-15 |
| the cycle's CSV / quadrature torques vs Method A of the cycle's joints, with friction | 1e-9 of peak |τ| | two independent inverse-dynamics methods (they agree to ~1e-15) |
| the friction part of the reported torques vs b_f·θ̇ + c_f·sign θ̇ | 1e-9 of peak |τ| | the same, minus the frictionless robot's torques |
| 10× finer resampling vs the full envelope (minimum time, κ, energy) | excess ≤ 1e-6 of T | the envelope tests' bound (planning margin 1e-4 + the mid-interval check) |
| cycle time over friction (0 … 2 N·m·s/rad, 0 … 8 N·m) | strictly increasing | friction takes torque from the envelope in every moving instant |
| mechanical energy ∫τ·θ̇ dt vs ΔPE + ∫f·θ̇ dt, per leg | 1e-6 of ∫|τ·θ̇| dt | Simpson per interval (5 points); the |θ̇| kink where a motor reverses is O(h³) locally; observed ≤ 3e-11 on the default cycle |
| resampled copper losses vs the optimizer's own estimate (κ = 0.3) | 1 % | as without friction: Simpson vs the trapezoid at the grid points |
"""  # noqa: E501 - Markdown table rows cannot wrap

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
from helpers import THESIS, assert_barrier_derivatives, resampled_law

from delta_pin import DeltaModel, DeltaParams, friction_torques, joint_motion, torques
from delta_pin.cli import main
from delta_pin.cycle.coefficients import path_dynamics, rigid_params
from delta_pin.cycle.path import pick_place_path
from delta_pin.cycle.planner import plan_cycle
from delta_pin.cycle.task import CycleTask, SolverOptions
from delta_pin.cycle.timing.energy import kappa_timing
from delta_pin.cycle.timing.phase_plane import time_optimal
from delta_pin.motor import MotorParams

MOTOR = MotorParams.example()
PICK, PLACE = (-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6)
TASK = CycleTask(PICK, PLACE, payload=1.0)
FRICTION = THESIS.replace(viscous_friction=(0.5, 0.5, 0.5), coulomb_friction=(2.0, 2.0, 2.0))
FAST = SolverOptions(n_points=400, n_energy=150)


@pytest.fixture(scope="module")
def cycle():
    return plan_cycle(FRICTION, MOTOR, TASK, options=FAST)


def _resampled(leg, per_interval=11):
    """Torques (with friction) and arm speeds of a leg's law at ``per_interval`` instants of every grid interval,
    both ends included: ten sub-intervals each, 10× finer than the grid."""
    q = leg.law.sample(per_interval)
    p, dp, ddp = leg.path.evaluate(q.s)
    motion = joint_motion(leg.params, p, dp * q.sd[:, None], dp * q.sdd[:, None] + ddp * (q.sd**2)[:, None])
    return torques(leg.params, motion, "pinocchio"), motion.theta_dot


def _assert_inside_envelope(cycle):
    for leg in cycle.legs:
        tau, speed = _resampled(leg)
        excess = (np.abs(tau) - cycle.limits.available(speed)) / np.asarray(cycle.limits.torque)
        assert excess.max() <= 1e-6, leg.name


def test_coefficients_with_friction_reproduce_direct_inverse_dynamics():
    rng = np.random.default_rng(3)
    params = MOTOR.apply_to(FRICTION)
    path = pick_place_path(PICK, PLACE, 0.025)
    grid = np.sort(np.concatenate([[0.0, path.length], rng.uniform(0.0, path.length, 40)]))
    dyn = path_dynamics(params, path, grid)
    sd = rng.uniform(0.0, 5.0, len(grid))  # forward along the path
    sd[:3] = 0.0  # at rest the friction vanishes (sign 0 = 0)
    sdd = rng.uniform(-150.0, 150.0, len(grid))
    motion = joint_motion(params, dyn.p, dyn.dp * sd[:, None], dyn.dp * sdd[:, None] + dyn.ddp * (sd**2)[:, None])
    direct = torques(params, motion, "pinocchio")
    assert np.max(np.abs(dyn.torque(sdd, sd**2) - direct)) <= 1e-10 * np.max(np.abs(direct))
    # a, b, c are the rigid mechanism's: the same as the frictionless robot's, bit for bit
    rigid = path_dynamics(rigid_params(params), path, grid)
    assert np.array_equal(dyn.a, rigid.a) and np.array_equal(dyn.b, rigid.b) and np.array_equal(dyn.c, rigid.c)
    assert rigid_params(THESIS) is THESIS


def test_reported_torques_include_friction_and_equal_the_dynamics(cycle):
    """The CSV's samples and the metrics' quadrature are the cycle's joints' torques with friction, by Method A
    (independent of the planner's Pinocchio solver)."""
    sample = cycle.sample(1e-3)
    joints = cycle.evaluate(sample.t)
    expected = np.empty_like(sample.tau)
    starts = [seg.start for seg in cycle.segments]
    leg_of = np.clip(np.searchsorted(starts, sample.t, side="right") - 1, 0, len(cycle.legs) - 1)
    for k, seg in enumerate(cycle.segments):
        idx = leg_of == k
        expected[idx] = torques(seg.params, joint_motion(seg.params, joints.p[idx], joints.v[idx], joints.a[idx]),
                                "lagrange")
    peak = np.max(np.abs(expected))
    assert np.max(np.abs(sample.tau - expected)) <= 1e-9 * peak
    # the friction part is b_f·θ̇ + c_f·sign θ̇, and it is there
    rigid = np.empty_like(expected)
    for k, seg in enumerate(cycle.segments):
        idx = leg_of == k
        prm = rigid_params(seg.params)
        rigid[idx] = torques(prm, joint_motion(prm, joints.p[idx], joints.v[idx], joints.a[idx]), "lagrange")
    added = sample.tau - rigid
    assert np.max(np.abs(added - friction_torques(FRICTION, sample.theta_dot))) <= 1e-9 * peak
    assert np.max(np.abs(added)) > 2.0  # Coulomb 2 N·m plus the viscous part
    q = cycle.quadrature
    assert np.max(np.abs(cycle.metrics.peak_torque_Nm - np.max(np.abs(q.tau), axis=0))) == 0.0
    frictionless = plan_cycle(THESIS, MOTOR, TASK, options=FAST)
    assert cycle.metrics.energy_J != frictionless.metrics.energy_J


def test_minimum_time_with_friction_stays_inside_the_envelope(cycle):
    _assert_inside_envelope(cycle)


@pytest.mark.parametrize("objective, kwargs", [("kappa", {"kappa": 0.5}), ("energy", {"cycle_time": 0.6})])
@pytest.mark.slow
def test_energy_objectives_with_friction_stay_inside_the_envelope(objective, kwargs):
    _assert_inside_envelope(plan_cycle(FRICTION, MOTOR, TASK, objective=objective, options=FAST, **kwargs))


def test_friction_on_a_catalogue_curve_stays_inside_the_envelope():
    motor = MotorParams.packaged("servo")
    _assert_inside_envelope(plan_cycle(FRICTION, motor, TASK, options=FAST))


def test_the_cycle_time_grows_with_friction():
    path = pick_place_path(PICK, PLACE, 0.025)
    from delta_pin.cycle.timing.constraints import Limits

    limits = Limits.from_motor(MOTOR)
    times = [time_optimal(MOTOR.apply_to(THESIS.replace(viscous_friction=(b,) * 3, coulomb_friction=(c,) * 3)),
                          path, limits, 400).duration
             for b, c in ((0.0, 0.0), (0.25, 1.0), (0.5, 2.0), (1.0, 4.0), (2.0, 8.0))]
    assert np.all(np.diff(times) > 0.0), times


def test_energy_balance_with_friction():
    """Per leg (rest to rest): the motors' mechanical work ∫τ·θ̇ dt = ΔPE + ∫f·θ̇ dt, the friction dissipation
    ∫(b_f·θ̇² + c_f·|θ̇|) dt > 0; the potential energy from Pinocchio's own function (the lumped model). Pick and
    place at different heights and off the symmetry plane, so that ΔPE ≠ 0 (the payload rides one way)."""
    task = CycleTask((-0.1, 0.05, -0.55), (0.15, -0.05, -0.65), payload=1.0)
    cycle = plan_cycle(FRICTION, MOTOR, task, options=FAST)
    q = cycle.quadrature
    for k, leg in enumerate(cycle.legs):
        idx = q.leg == k
        w, rate, tau = q.weights[idx], q.theta_dot[idx], q.tau[idx]
        work = float(np.sum(w * np.sum(tau * rate, axis=1)))
        dissipation = float(np.sum(w * np.sum(friction_torques(leg.params, rate) * rate, axis=1)))
        model = DeltaModel(leg.params, "lumped")
        ends = leg.motion(np.array([0.0, leg.duration]))
        qs = model.to_generalized(ends)[0]
        potential = [pin.computePotentialEnergy(model.model, model.data, qk) for qk in qs]
        scale = float(np.sum(w * np.abs(np.sum(tau * rate, axis=1))))
        assert dissipation > 0.01 * scale and abs(potential[1] - potential[0]) > 0.01 * scale
        assert abs(work - (potential[1] - potential[0]) - dissipation) <= 1e-6 * scale, leg.name


def test_copper_losses_with_friction_match_the_optimizer():
    """The energy objective's own losses are those of the torques with friction: they match the resampled ones
    (1 %), which the frictionless a, b, c alone would miss by more than 1 % (observed 0.05 % and 2.5 %)."""
    strong = THESIS.replace(viscous_friction=(2.0,) * 3, coulomb_friction=(8.0,) * 3)
    c = plan_cycle(strong, MOTOR, CycleTask(PICK, PLACE), objective="kappa", kappa=0.3, options=FAST)
    leg = c.legs[0]
    res = kappa_timing(path_dynamics(leg.params, leg.path, leg.law.s), c.limits, 0.3)
    estimate = 2 * 3 * MOTOR.copper_loss_at_peak * res.effort  # two equal legs
    assert c.metrics.energy_J == pytest.approx(estimate, rel=0.01)
    rigid = kappa_timing(path_dynamics(rigid_params(leg.params), leg.path, leg.law.s), c.limits, 0.3)
    assert abs(2 * 3 * MOTOR.copper_loss_at_peak * rigid.effort / c.metrics.energy_J - 1.0) > 0.01


def test_cycle_takes_an_identified_robot_with_friction(tmp_path, capsys):
    """``delta-pin cycle --params IDENTIFIED.toml`` end to end: an excitation of a robot with friction, identified,
    planned; the CSV's torques are the identified robot's with its friction."""
    excite, identified = tmp_path / "excite.csv", tmp_path / "identified.toml"
    friction = ["--set", "viscous_friction=0.5,0.5,0.5", "--set", "coulomb_friction=2,2,2"]
    assert main(["identify", "--excite", "--iterations", "0", "--dt", "0.004", *friction, "-o", str(excite)]) == 0
    assert main(["identify", str(excite), "-o", str(identified)]) == 0
    robot = DeltaParams.from_toml(identified)
    assert np.allclose(robot.viscous_friction, 0.5, rtol=1e-6) and np.allclose(robot.coulomb_friction, 2.0, rtol=1e-6)
    capsys.readouterr()
    out = tmp_path / "c.csv"
    code = main(["cycle", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--points", "200",
                 "--params", str(identified), "-o", str(out), "--json"])
    text, err = capsys.readouterr()
    assert code == 0, err
    summary = json.loads(text)
    table = np.genfromtxt(out, delimiter=",", names=True)
    arm = MOTOR.apply_to(robot)
    p = np.column_stack([table["x_m"], table["y_m"], table["z_m"]])
    v = np.column_stack([table["vx_m_s"], table["vy_m_s"], table["vz_m_s"]])
    a = np.column_stack([table["ax_m_s2"], table["ay_m_s2"], table["az_m_s2"]])
    tau = np.column_stack([table[f"tau{k}_Nm"] for k in (1, 2, 3)])
    expected = torques(arm, joint_motion(arm, p, v, a), "lagrange")  # no payload: the command's default
    assert np.max(np.abs(tau - expected)) <= 1e-9 * np.max(np.abs(expected))
    assert summary["peak_torque_Nm"] == pytest.approx(np.max(np.abs(tau), axis=0).tolist(), rel=0.05)


def test_barrier_derivatives_with_friction_against_finite_differences():
    """The energy objective's barrier problem with friction (φ·√x in the torques, the rest instants' rows):
    gradient and tridiagonal Hessian against central differences (step 1e-6·x: truncation ~1e-12, rounding
    ~1e-10 relative; bound 1e-6 as without friction)."""
    from delta_pin.cycle.timing.constraints import Limits
    from delta_pin.cycle.timing.energy import BarrierProblem, feasible_start

    limits = Limits.from_motor(MOTOR, max_speed=3.0, max_accel=80.0)
    strong = MOTOR.apply_to(THESIS.replace(viscous_friction=(3.0, 2.0, 4.0), coulomb_friction=(6.0, 4.0, 8.0)))
    dyn = path_dynamics(strong, pick_place_path(PICK, PLACE, 0.025), 14)
    margins = np.full(14, limits.margin)
    x = feasible_start(dyn, limits, margins)
    problem = BarrierProblem(dyn, limits, margins, 0.7, 0.3)
    assert problem.m == BarrierProblem(path_dynamics(rigid_params(strong), dyn.path, 14), limits, margins,
                                       0.7, 0.3).m + 12  # the two rest instants' rows
    assert_barrier_derivatives(problem, x, 50.0)
    # and its torques are those with friction (each interval's left end, at the interval's s̈; the moving points)
    u, tl, _ = problem._torques(x)
    direct = dyn.torque(np.append(u, 0.0), x)[:-1]
    assert np.max(np.abs(tl - direct)[1:]) <= 1e-12 * np.max(np.abs(tl))
    assert np.max(np.abs(tl[1:] - (direct - dyn.friction(x)[:-1])[1:])) > 1.0


@pytest.mark.slow
def test_rate_limited_timing_with_friction_holds_every_limit_resampled_10x():
    """The jerk- and torque-rate-limited collocation with friction (its envelope rows and the viscous part of the
    torque rate, φ′·ṡ² + φ·s̈): resampled 10×, jerk, torque rate and the envelope with friction within 1e-3 of
    their limits (``test_cycle_jerk``'s bound), and the rate limit binds."""
    pytest.importorskip("casadi")
    from delta_pin.cycle.timing.constraints import Limits
    from delta_pin.cycle.timing.jerk import jerk_limited_time

    robot = MOTOR.apply_to(THESIS.replace(viscous_friction=(4.0,) * 3, coulomb_friction=(2.0,) * 3))
    _name, path, _ = CycleTask(PICK, PLACE).legs[0]
    # 90 points (the two solves 3.8 s of CPU, 5.7 on 120): the limits bind as on 120 (measured: usage 0.99985,
    # jerk 7999.2 m/s³, torque rate 9998.0 N·m/s)
    bang = time_optimal(robot, path, Limits.from_motor(MOTOR), 90)
    for kwargs in ({"max_torque_rate": 10000.0}, {"max_jerk": 8000.0}):
        law = jerk_limited_time(bang.dyn, bang.limits, bang_bang=bang, **kwargs).law
        jerk, rate, tau, avail = resampled_law(robot, MOTOR, path, law)
        assert np.all(np.abs(tau) <= avail * (1 + 1e-3))
        if "max_jerk" in kwargs:
            assert 0.95 * 8000.0 <= jerk.max() <= 8000.0 * (1 + 1e-3)
        else:
            assert 0.95 * 10000.0 <= np.abs(rate).max() <= 10000.0 * (1 + 1e-3)
