"""Catalogue torque–speed curves: files, validation, the piecewise envelope in every timing, step loss.

| check | tolerance | reason |
|---|---|---|
| rpm → rad/s of a curve | 1e-15 relative | one multiplication |
| the line written as a curve, minimum time | exact | the same constraint values, another code path |
| the line in five pieces, minimum time | 1e-12 relative | the same constraint, rounding in the piece walk |
| the same, κ objective | 1e-8 relative | the barrier method stops at a duality gap of 1e-9 |
| resampled torques within the curve | usage ≤ 1 + 1e-6 | margin check at 7 instants per interval; O(h³) between |
| RMS ratio against the continuous curve | 1e-12 relative | Simpson on a smooth integrand with 2001 samples |
| step-loss time share, uniform samples | 2 % absolute | both grids' resolution of the crossings |
"""

import math

import numpy as np
import pytest

from delta_pin import CycleTask, DeltaParams, InvalidParametersError, SolverOptions, plan_cycle
from delta_pin.commands.cycle.summary import cycle_summary
from delta_pin.cycle.sizing import motor_metrics, step_loss
from delta_pin.cycle.timing.constraints import Limits
from delta_pin.motor import MotorParams

RPM = 2.0 * math.pi / 60.0
ROBOT = DeltaParams()
TASK = CycleTask(pick=(-0.1525, 0.0, -0.6), place=(0.1525, 0.0, -0.6))
OPT = SolverOptions(n_points=300, n_energy=100)
BASE = dict(continuous_torque=2.0, motor_constant=0.4, gear_ratio=30.0)


@pytest.fixture(scope="module")
def servo_cycles():
    servo = MotorParams.packaged("servo")
    line = MotorParams.example()  # the same peak torque and highest speed, the straight line
    return plan_cycle(ROBOT, servo, TASK, options=OPT), plan_cycle(ROBOT, line, TASK, options=OPT)


@pytest.fixture(scope="module")
def stepper_cycle():
    return plan_cycle(ROBOT, MotorParams.packaged("stepper"), TASK, options=OPT)


def test_curve_from_toml_in_rpm_gives_the_ratings(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text('[motor]\ntorque_speed_rpm = [[0, 6], [2000, 6], [3000, 3.5]]\n'
                 'continuous_torque_speed_rpm = [[0, 2], [3000, 1.5]]\nmotor_constant = 0.4\ngear_ratio = 10\n')
    m = MotorParams.from_toml(f)
    assert m.torque_speed == ((0.0, 6.0), (pytest.approx(2000 * RPM, rel=1e-15), 6.0),
                              (pytest.approx(3000 * RPM, rel=1e-15), 3.5))
    assert (m.peak_torque, m.continuous_torque) == (6.0, 2.0)
    assert m.no_load_speed == pytest.approx(3000 * RPM, rel=1e-15)
    # at the arm: speeds / 10, torques × 10; linear between the points, 0 beyond the highest speed
    w = np.array([0.0, 1000 * RPM, 2500 * RPM, -2500 * RPM, 3000 * RPM, 3001 * RPM]) / 10.0
    np.testing.assert_allclose(m.available_torque(w), [60.0, 60.0, 47.5, 47.5, 35.0, 0.0], rtol=1e-14)
    np.testing.assert_allclose(m.continuous_torque_at(w[:3]), [20.0, 20 - 5 / 3, 20 - 25 / 6], rtol=1e-14)


@pytest.mark.parametrize("values, message", [
    ({"torque_speed_rpm": [[0, 6]]}, "needs at least two"),
    ({"torque_speed_rpm": [[10, 6], [3000, 3]]}, "must start at speed 0, got 10 rpm"),
    ({"torque_speed_rpm": [[0, 6], [2000, 7], [3000, 3]]}, "must not increase with speed, got 7 N·m at 2000 rpm"),
    ({"torque_speed_rpm": [[0, 6], [3000, 3], [3000, 2]]}, "speeds must increase, got 3000 rpm after 3000 rpm"),
    ({"torque_speed_rpm": [[0, 0], [3000, 0]]}, "torque > 0 N·m at standstill"),
    ({"torque_speed_rpm": [[0, 6], [3000, -1]]}, r"torques must lie in \[0, 1e\+06\] N·m, got -1 N·m"),
    ({"torque_speed_rpm": [[0, 6], [2e7, 1]]}, "speeds must lie in"),
    ({"torque_speed_rpm": [[0, 6, 1], [3000, 3, 1]]}, "every row needs two numbers"),
    ({"torque_speed_rpm": "steep"}, "must be a list of rows of two numbers"),
    ({"torque_speed_rpm": [[0, 6], [3000, 3]], "peak_torque": 7.0}, "peak_torque .* must equal the first torque"),
    ({"torque_speed_rpm": [[0, 6], [3000, 3]], "no_load_speed_rpm": 4000.0},
     "no_load_speed_rpm .* must equal the last speed of torque_speed"),
    ({"torque_speed_rpm": [[0, 6], [3000, 1]], "continuous_torque_speed_rpm": [[0, 2], [3000, 2]]},
     "must not exceed the peak envelope there"),
    ({"torque_speed_rpm": [[0, 6], [3000, 3]], "continuous_torque_speed_rpm": [[0, 2], [4000, 1]]},
     "beyond the peak envelope's highest speed"),
    ({"torque_speed_rpm": [[0, 6], [3000, 3]], "kind": "hydraulic"}, "kind must be one of servo, stepper"),
    ({"torque_speed_rpm": [[0, 6], [3000, 3]], "pull_out_safety": 1.5}, r"pull_out_safety must lie in \(0, 1\]"),
])
def test_bad_curves_are_refused_with_the_value(values, message):
    with pytest.raises(InvalidParametersError, match=message):
        MotorParams.from_dict({**BASE, **values})


def test_packaged_catalogue_motors_are_marked_illustrative():
    servo, stepper, example = (MotorParams.packaged(n) for n in ("servo", "stepper", "example"))
    for m in (servo, stepper):
        assert "illustrative" in m.name
    assert (servo.kind, stepper.kind, example.kind) == ("servo", "stepper", "servo")
    assert example.torque_speed is None and example.envelope_shape is None
    # the servo is the example motor with a catalogue curve: same peak, highest speed, gear, rotor
    assert (servo.peak_torque, servo.gear_ratio, servo.rotor_inertia) == (7.16, 30.0, 1.3e-4)
    assert servo.no_load_speed == example.no_load_speed
    # the stepper's pull-out torque falls as 1/speed above its 300 rpm corner (within the rounding of the file)
    w, t = np.array(stepper.torque_speed).T
    above = w >= 300 * RPM
    np.testing.assert_allclose(t[above] * w[above], t[above][0] * w[above][0], rtol=0.05)
    with pytest.raises(InvalidParametersError, match="unknown packaged motor 'x'"):
        MotorParams.packaged("x")


@pytest.mark.slow
@pytest.mark.xdist_group("motor-curves-plans")  # one worker plans the module's shared cycles
def test_the_line_written_as_a_curve_times_the_cycle_the_same(servo_cycles):
    line = MotorParams.example()
    t, w = line.peak_torque, line.no_load_speed
    as_curve = line.replace(torque_speed=((0.0, t), (w, 0.0)))
    five = line.replace(torque_speed=((0.0, t), (0.2 * w, 0.8 * t), (0.35 * w, 0.65 * t), (0.5 * w, 0.5 * t),
                                      (w, 0.0)))
    base = servo_cycles[1].cycle_time  # the straight line's plan, the fixture's
    assert servo_cycles[1].motor == line
    assert plan_cycle(ROBOT, as_curve, TASK, options=OPT).cycle_time == base
    assert plan_cycle(ROBOT, five, TASK, options=OPT).cycle_time == pytest.approx(base, rel=1e-12)
    kappa = plan_cycle(ROBOT, line, TASK, objective="kappa", kappa=0.5, options=OPT).cycle_time
    assert plan_cycle(ROBOT, five, TASK, objective="kappa", kappa=0.5, options=OPT).cycle_time == pytest.approx(
        kappa, rel=1e-8)


def _usage(cycle, dt=2e-5):
    """|τ|/τ_avail(θ̇) of the cycle resampled every dt [s] with fresh inverse dynamics, (M, 3)."""
    data = cycle.sample(dt)
    avail = cycle.motor.available_torque(data.theta_dot)
    return np.abs(data.tau) / avail, data


@pytest.mark.xdist_group("motor-curves-plans")  # one worker plans the module's shared cycles
def test_the_catalogue_servo_beats_the_straight_line_of_the_same_peak(servo_cycles):
    curve, line = servo_cycles
    # a flat curve gives more torque at mid speed: the same cycle is faster (measured 0.2656 vs 0.2905 s at
    # 1000 points, 8.6 % faster)
    assert curve.cycle_time < 0.95 * line.cycle_time
    usage, data = _usage(curve)
    assert usage.max() <= 1.0 + 1e-6
    # and it uses what the line does not have: torque above the line's envelope at that speed
    line_avail = line.motor.available_torque(data.theta_dot)
    assert np.max(np.abs(data.tau) - line_avail) > 0.2 * line.motor.joint_peak_torque
    assert curve.metrics.envelope_margin.min() >= 0.0


@pytest.mark.slow
@pytest.mark.xdist_group("motor-curves-plans")  # one worker plans the module's shared cycles
def test_energy_objectives_respect_the_curve(stepper_cycle):
    motor = stepper_cycle.motor
    balanced = plan_cycle(ROBOT, motor, TASK, objective="kappa", kappa=0.5, options=OPT)
    assert balanced.cycle_time > stepper_cycle.cycle_time
    usage, _ = _usage(balanced)
    assert usage.max() <= 1.0 + 1e-6
    fixed = plan_cycle(ROBOT, motor, TASK, objective="energy", cycle_time=0.45, options=OPT)
    assert fixed.cycle_time == pytest.approx(0.45, rel=1e-5)
    assert _usage(fixed)[0].max() <= 1.0 + 1e-6


@pytest.mark.xdist_group("motor-curves-plans")  # one worker plans the module's shared cycles
def test_the_stepper_reports_where_it_would_lose_steps(stepper_cycle, servo_cycles):
    loss = stepper_cycle.step_loss
    assert loss is not None and loss.safety == 0.5 and loss.at_risk
    assert servo_cycles[0].step_loss is None and "step_loss" not in cycle_summary(servo_cycles[0])
    # independently: the cycle resampled, against half the pull-out curve
    data = stepper_cycle.sample(2e-5)
    over = np.abs(data.tau) > 0.5 * stepper_cycle.motor.available_torque(data.theta_dot)
    np.testing.assert_allclose(loss.time_fraction, over.mean(axis=0), atol=0.02)
    # a minimum-time stepper plan runs on its full curve: twice the derated one (less the planning margin)
    np.testing.assert_allclose(loss.worst_ratio[[0, 2]], 2.0, rtol=1e-3)
    for k, intervals in enumerate(loss.intervals_s):
        total = sum(b - a for a, b in intervals)
        assert total == pytest.approx(loss.time_fraction[k] * stepper_cycle.cycle_time, abs=0.02 *
                                      stepper_cycle.cycle_time)
        assert all(0.0 <= a <= b <= stepper_cycle.cycle_time for a, b in intervals)
    summary = cycle_summary(stepper_cycle)["step_loss"]
    assert summary["safety_factor"] == 0.5 and len(summary["intervals_s"]) == 3


def test_step_loss_of_known_samples():
    m = MotorParams.from_dict({**BASE, "torque_speed": [[0.0, 6.0], [300.0, 3.0]], "kind": "stepper",
                               "pull_out_safety": 0.5, "continuous_torque": 2.0})
    t = np.linspace(0.0, 1.0, 5)
    w = np.array([0.125, 0.25, 0.25, 0.25, 0.125])  # trapezoid weights [s]
    speeds = np.zeros((5, 3))  # standstill: 0.5 × 180 N·m at the arm = 90 N·m usable
    tau = np.array([[0, 0, 0], [100, 0, 0], [100, 0, 0], [0, -95, 0], [0, 0, 0]], dtype=float)
    loss = step_loss(m, t, w, speeds, tau)
    np.testing.assert_allclose(loss.worst_ratio, [100 / 90, 95 / 90, 0.0])
    np.testing.assert_allclose(loss.time_fraction, [0.5, 0.25, 0.0])
    assert loss.intervals_s == (((0.25, 0.5),), ((0.75, 0.75),), ())


def test_rms_ratio_uses_the_continuous_curve_at_the_rms_speed():
    m = MotorParams.from_dict({**BASE, "torque_speed": [[0.0, 6.0], [300.0, 3.0]],
                               "continuous_torque_speed": [[0.0, 2.0], [300.0, 1.0]], "continuous_torque": 2.0})
    t = np.linspace(0.0, 1.0, 2001)
    w = np.full(t.size, 1.0 / 3.0 / 1000)
    w[1:-1:2] *= 4.0
    w[2:-1:2] *= 2.0  # Simpson
    speed = np.stack([5.0 * np.sin(2 * np.pi * t)] * 3, axis=1)  # RMS 5/√2 rad/s at the arm
    tau = np.stack([30.0 * np.cos(2 * np.pi * t)] * 3, axis=1)  # RMS 30/√2 N·m
    metrics = motor_metrics(m, w, speed, tau)
    rating = 30.0 * (2.0 - (5.0 / math.sqrt(2.0)) * 30.0 / 300.0 * 1.0)  # G·(2 − ω_motor/300): the curve
    np.testing.assert_allclose(metrics.rms_ratio, (30.0 / math.sqrt(2.0)) / rating, rtol=1e-12)


def test_limits_refuse_bad_shapes():
    for shape in ([[0.0, 1.0]], [[0.0, 0.9], [1.0, 0.0]], [[0.0, 1.0], [0.5, 1.2], [1.0, 0.0]], "flat",
                  [[0.0, 1.0], [0.9, 0.5]]):
        with pytest.raises(InvalidParametersError, match="envelope shape"):
            Limits((1.0, 1.0, 1.0), (1.0, 1.0, 1.0), shape=shape)
    with pytest.raises(InvalidParametersError, match="finite highest speeds"):
        Limits((1.0, 1.0, 1.0), shape=((0.0, 1.0), (1.0, 0.5)))


def test_as_dict_round_trips_with_and_without_curves():
    for m in (MotorParams.example(), MotorParams.packaged("servo"), MotorParams.packaged("stepper")):
        assert MotorParams.from_dict(m.as_dict()) == m


def test_the_closed_loop_clips_at_the_catalogue_curve():
    """delta-pin control with a catalogue motor: the applied torque is the command clipped to its curve at the
    plant's speed (the curve interpolated in floats by the loop, by numpy here: the same to rounding)."""
    pytest.importorskip("mujoco")
    from delta_pin.sim.control_run import ControlOptions, run_control
    from delta_pin.sim.time_scaled import TimeScaled

    servo = MotorParams.packaged("servo")
    cycle = TimeScaled(plan_cycle(ROBOT, servo, TASK, options=OPT), 0.9)
    run = run_control(cycle, "pd", servo, ControlOptions(timestep=1e-3, hold=0.05))["pd"]
    avail = servo.available_torque(run.theta_dot)
    np.testing.assert_allclose(run.available, avail, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(run.tau, np.clip(run.tau_cmd, -run.available, run.available), rtol=0, atol=0)
    assert run.saturated.any()
    # somewhere on the flat part above the straight line's envelope: the curve, not the line, was used
    assert np.any(run.available > MotorParams.example().available_torque(run.theta_dot) * 1.05)


@pytest.mark.xdist_group("motor-curves-plans")  # one worker plans the module's shared cycles
def test_the_figure_draws_the_curves_and_the_step_loss(tmp_path, stepper_cycle):
    from delta_pin.viz.cycle_plots import cycle_figure, envelope_polygon

    w, t = envelope_polygon(stepper_cycle.motor)
    curve = stepper_cycle.motor.joint_torque_speed
    assert w.max() == curve[-1, 0] and t.max() == curve[0, 1] and (w[0], t[0]) == (w[-1], t[-1])  # closed
    assert cycle_figure(stepper_cycle, tmp_path / "stepper.png").stat().st_size > 10_000
