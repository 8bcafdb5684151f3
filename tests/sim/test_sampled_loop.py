"""The sampled loop's parts: the reference at the ticks, the gains' stability limit, sensors, delay, envelope,
friction and the plant switch, each checked against the physics it models.

Tolerances and why:

* tick-mean feed-forward against a 200-point midpoint rule on each piece of a tick (cut at the
  acceleration switches) 1e-6 of the peak torque: the midpoint rule's error, (h²/24)·τ″ with
  h ≤ 5 µs, against the two-point Gauss rule's, both far below it.
* applied torques against the inverse dynamics of the logged plant motion 1e-3 of the peak (the
  issue's bound): MuJoCo's soft closures deflect by ~1e-9 m, which at their stiffness (time constant
  2 steps) is a ~0.02 m/s² acceleration residual, ~0.035 N·m here (observed 3.4e-4 of the peak).
* friction: the same residual, the friction torque b·θ̇ + c·sign θ̇ added where the motor turns faster
  than 0.05 rad/s (MuJoCo's dry friction is a soft constraint: below that it is still building up).
* the stability limit: 0.9× and 1.1× the predicted limit bandwidth, a factor the nominal linear
  analysis resolves (spectral radius 0.94 and 1.06 at 250 Hz) and the nonlinear plant does not blur.
"""

import math
from itertools import pairwise

import numpy as np
import pytest
from helpers import THESIS

from delta_pin import InvalidParametersError, MotorParams, builtin_trajectory, joint_motion, torques
from delta_pin.motion import sample
from delta_pin.sim.control_run import ControlOptions, motion_gains, run_control
from delta_pin.sim.controllers import Controller, MotorState
from delta_pin.sim.sampled_loop import Encoder, PlantSpec, plant_models, run_loop
from delta_pin.sim.servo import (
    CONTROLLERS,
    ErrorRate,
    ServoGains,
    check_sampled_stability,
    make_controller,
    sampled_spectral_radius,
    stable_bandwidth,
)
from delta_pin.sim.tick_reference import tick_reference

MOTOR = MotorParams.example()
ROBOT = MOTOR.apply_to(THESIS)
T1 = builtin_trajectory(1, ROBOT)


def _plant_inverse_dynamics(run, robot, mass_model="lumped"):
    """Pinocchio's closed-loop torques of the plant's logged motion (platform p, v, a at each tick)."""
    ticks = len(run.tau)
    return torques(robot, joint_motion(robot, run.p[:ticks], run.v, run.a), "pinocchio", mass_model)


# ---------------------------------------------------------------------------- the reference at the ticks
def test_tick_reference_means_and_hold():
    """The tick mean of the planned torque against a fine quadrature, and the reference at rest after the end."""
    ref = tick_reference(T1, 1e-3, hold=0.05)
    assert ref.t[-1] >= T1.duration + 0.05 and np.allclose(np.diff(ref.t), 1e-3, rtol=1e-12, atol=0)
    ff = ref.feedforward("lumped")
    moving = np.flatnonzero(ref.t[1:] <= T1.duration)
    sub = (np.arange(200) + 0.5) / 200
    times, weights, owner = [], [], []
    for k in moving:
        lo, hi = ref.t[k], ref.t[k + 1]
        cuts = np.concatenate([[lo], T1.switch_times[(T1.switch_times > lo) & (T1.switch_times < hi)], [hi]])
        for a, b in pairwise(cuts):
            times.append(a + (b - a) * sub)
            weights.append(np.full(sub.size, (b - a) / sub.size / 1e-3))
            owner.append(np.full(sub.size, k))
    tau = torques(ROBOT, T1.evaluate(np.concatenate(times)), "pinocchio") * np.concatenate(weights)[:, None]
    fine = np.zeros((ref.ticks, 3))
    np.add.at(fine, np.concatenate(owner), tau)
    assert np.max(np.abs(ff[moving] - fine[moving])) <= 1e-6 * np.max(np.abs(fine))
    straddling = [k for k in moving if np.any((T1.switch_times > ref.t[k]) & (T1.switch_times < ref.t[k + 1]))]
    assert len(straddling) == 1  # of trajectory 1's inner switches, 0.05 s is a tick, 0.3437 s falls inside one
    after = ref.t[:-1] >= T1.duration
    end = T1.evaluate([T1.duration], "left")
    assert np.all(ref.theta_dot[ref.t > T1.duration] == 0.0) and np.allclose(ref.theta[-1], end.theta[0])
    hold = torques(ROBOT, joint_motion(ROBOT, end.p), "pinocchio")[0]
    # (k + 1)·T − k·T is T only to rounding: the held torque's tick means agree to ~1e-14 relative
    assert np.allclose(ff[after][1:], hold, atol=0, rtol=1e-12)
    # the held tick-mean accelerations integrate to the reference's rate at every tick, through the switches
    assert np.allclose(np.cumsum(ref.theta_ddot * 1e-3, axis=0), ref.theta_dot[1:] - ref.theta_dot[0], atol=1e-12)
    for bad in ({"period": 0.0}, {"period": -1e-3}, {"period": 1e-3, "hold": -1.0}):
        with pytest.raises(InvalidParametersError):
            tick_reference(T1, **bad)


def test_error_rate_is_the_backward_difference_of_the_error():
    rate = ErrorRate(1e-3)
    rate.reset(MotorState(theta=np.zeros(3), theta_dot=np.array([0.5, 0.0, -0.5])))
    e, ed, est = rate.update([0.0] * 3, [1.0, 1.0, 1.0], [0.0] * 3)
    assert ed == [0.5, 1.0, 1.5] and est == [0.5, 0.0, -0.5]  # first tick: the reset state's rate
    e, ed, est = rate.update([2e-3, 1e-3, 0.0], [1.0, 1.0, 1.0], [1e-3, 1e-3, 1e-3])
    assert np.allclose(e, [1e-3, 0.0, -1e-3], atol=1e-18) and np.allclose(ed, [1.0, 0.0, -1.0], atol=1e-12)
    assert np.allclose(est, [0.0, 1.0, 2.0], atol=1e-12)


# ---------------------------------------------------------------------------- the gains' stability limit
def test_the_default_gains_are_stable_from_250_hz_to_4_khz():
    for rate in (250.0, 500.0, 1000.0, 2000.0, 4000.0):
        assert check_sampled_stability(20.0, 1.0, rate) < 1.0
        assert stable_bandwidth(1.0, rate) >= 1.39 * 20.0  # the margin is smallest at the slowest rate
    assert sampled_spectral_radius(20.0, 1.0, 1000.0, 1) < 1.0  # and with a one-tick delay at 1 kHz
    with pytest.raises(InvalidParametersError, match=r"largest stable bandwidth is 12\.8 Hz"):
        check_sampled_stability(20.0, 1.0, 250.0, 1)
    with pytest.raises(InvalidParametersError, match="below half the controller rate"):
        check_sampled_stability(600.0, 1.0, 1000.0)
    with pytest.raises(InvalidParametersError, match="unstable"):
        ControlOptions(rate_hz=250.0, bandwidth_hz=40.0)


def test_the_predicted_stability_limit_holds_on_the_plant():
    """Computed torque at 250 Hz: 0.9× the predicted limit bandwidth settles; 1.1× ends in a growing, then clipped,
    oscillation. (Past the check of ControlOptions, with the gains made by hand.)"""
    rate = 250.0
    limit = stable_bandwidth(1.0, rate)
    assert limit == pytest.approx(27.9, abs=0.1)
    ref = tick_reference(T1, 1.0 / rate, 0.5)
    base = motion_gains(ref, ControlOptions(rate_hz=rate))
    plants = plant_models(ref.robots, PlantSpec(), "lumped", 1e-4)
    tail = {}
    for factor in (0.9, 1.1):
        bw = factor * limit
        gains = ServoGains(bw, 1.0, rate, 0, base.inertia, sampled_spectral_radius(bw, 1.0, rate))
        run = run_loop("computed-torque", ref, make_controller("computed-torque", ref, gains), plants,
                       Encoder(20, MOTOR.gear_ratio), MOTOR, steps_per_tick=40)
        tail[factor] = run.error[run.t > run.t[-1] - 0.1].max()
    assert tail[0.9] < 1e-6 and tail[1.1] > 1e-4


# ---------------------------------------------------------------------------- sensors, delay, envelope, plant
@pytest.fixture(scope="module")
def nominal():
    """pd and computed-torque on trajectory 1, the plant = the model."""
    return run_control(T1, ["pd", "computed-torque"], MOTOR)


def test_encoders_report_the_count_below_the_angle(nominal):
    run = nominal["computed-torque"]
    q = Encoder(20, MOTOR.gear_ratio).resolution
    assert q == pytest.approx(2 * math.pi / (2**20 * 30))
    true = run.theta[:-1]
    assert np.all(run.theta_measured <= true) and np.all(true - run.theta_measured < q * (1 + 1e-9))
    counts = run.theta_measured / q
    assert np.allclose(counts, np.round(counts), atol=1e-6)


def test_the_plant_simulates_the_logged_torques(nominal):
    """No mismatch: the applied torques equal the inverse dynamics of the plant's own motion at each tick."""
    for run in nominal.values():
        tau_id = _plant_inverse_dynamics(run, ROBOT)
        assert np.max(np.abs(tau_id - run.tau)) <= 1e-3 * np.max(np.abs(run.tau))


def test_friction_acts_in_the_plant_only():
    """With friction alone in the plant, the applied torque exceeds the frictionless inverse dynamics of the motion
    by exactly b·θ̇ + c·sign θ̇ wherever the motor turns."""
    viscous, coulomb = 0.5, 2.0
    run = run_control(T1, "computed-torque", MOTOR, ControlOptions(plant=PlantSpec(viscous=viscous, coulomb=coulomb)))
    run = run["computed-torque"]
    extra = run.tau - _plant_inverse_dynamics(run, ROBOT)
    turning = np.abs(run.theta_dot) > 0.05
    friction = viscous * run.theta_dot + coulomb * np.sign(run.theta_dot)
    assert np.max(np.abs(extra - friction)[turning]) <= 1e-3 * np.max(np.abs(run.tau))
    assert turning.mean() > 0.5


@pytest.mark.slow
def test_a_cycle_drops_its_payload_at_the_first_tick_after_the_place_instant():
    """Both the plant and the controller's model switch robots at the tick at or after the place instant: the
    applied torques are the inverse dynamics of the logged motion for the robot of each tick's segment."""
    from delta_pin.cycle.planner import plan_cycle
    from delta_pin.cycle.task import CycleTask
    from delta_pin.sim.time_scaled import TimeScaled

    cycle = TimeScaled(plan_cycle(THESIS, MOTOR, CycleTask((-0.1525, 0, -0.6), (0.1525, 0, -0.6), payload=1.0)), 0.9)
    run = run_control(cycle, "computed-torque", MOTOR, ControlOptions(hold=0.05))["computed-torque"]
    ticks = len(run.tau)
    segment = run.reference.segment[:ticks]
    moving = run.t[:ticks] <= cycle.duration
    assert np.array_equal(segment[moving], sample(cycle, run.t[:ticks][moving]).segment)
    place = cycle.segments[1].start
    assert run.t[np.argmax(segment == 1)] == pytest.approx(math.ceil(place / 1e-3) * 1e-3)
    tau_id = np.empty((ticks, 3))
    for k, seg in enumerate(cycle.segments):
        idx = np.flatnonzero(segment == k)
        robot = seg.params
        tau_id[idx] = torques(robot, joint_motion(robot, run.p[idx], run.v[idx], run.a[idx]), "pinocchio")
    assert np.max(np.abs(tau_id - run.tau)) <= 1e-3 * np.max(np.abs(run.tau))
    assert run.summary()["max_error_m"] < 5e-5  # the controller's model switched with it


class _Recording:
    """A controller that records what it returns (the protocol's members passed through)."""

    def __init__(self, inner):
        self.inner, self.period, self.delay_ticks, self.out = inner, inner.period, inner.delay_ticks, []

    def reset(self, state):
        self.inner.reset(state)

    def planned(self, ticks):
        return None

    def step(self, t, measured):
        tau = self.inner.step(t, measured)
        self.out.append((t, tau))
        return tau


def test_the_delay_holds_each_command_one_tick_later():
    ref = tick_reference(T1, 1e-3, 0.05)
    gains = motion_gains(ref, ControlOptions(delay_ticks=1))
    controller = _Recording(make_controller("pd-feedforward", ref, gains))
    assert isinstance(controller.inner, Controller) and controller.inner.planned(ref.t) is None
    run = run_loop("pd-feedforward", ref, controller, plant_models(ref.robots, PlantSpec(), "lumped", 1e-4),
                   Encoder(20, 30.0), MOTOR, steps_per_tick=10)
    times = [t for t, _ in controller.out]
    assert times[0] == -1e-3 and times[1:] == [k * 1e-3 for k in range(len(run.tau))]  # a pre-start tick, then each
    outputs = np.array([tau for _, tau in controller.out])
    assert np.array_equal(run.tau_cmd, outputs[:-1])  # tick k applies what was computed at tick k − 1
    # the pre-start command is the feed-forward of the first hold interval (the reference rests there), up to
    # K_p times the encoder's count below the initial angle
    count = Encoder(20, 30.0).resolution
    assert np.all(np.abs(outputs[0] - ref.feedforward()[0]) <= gains.kp * count * 1.001)
    assert run.summary()["max_error_m"] < 5e-5
    with pytest.raises(InvalidParametersError, match="no tick"):
        controller.inner.step(0.5e-3, MotorState(theta=np.zeros(3)))


def test_the_envelope_clips_at_the_plant_speed():
    """On the cycle, pd asks for more than the motor gives: the applied torque is the command clipped to
    MotorParams.available_torque at the plant's motor speed at the tick, and only there."""
    from delta_pin.cycle.planner import plan_cycle
    from delta_pin.cycle.task import CycleTask
    from delta_pin.sim.time_scaled import TimeScaled

    cycle = TimeScaled(plan_cycle(THESIS, MOTOR, CycleTask((-0.1525, 0, -0.6), (0.1525, 0, -0.6))), 0.9)
    run = run_control(cycle, "pd", MOTOR, ControlOptions(timestep=1e-3, hold=0.05))["pd"]
    avail = MOTOR.available_torque(run.theta_dot)
    assert np.allclose(run.available, avail, rtol=1e-15, atol=0)
    assert np.array_equal(run.tau, np.clip(run.tau_cmd, -avail, avail))
    assert np.array_equal(run.saturated, np.abs(run.tau_cmd) > avail) and run.saturated.any()


def test_bad_plant_and_sensor_inputs():
    for kwargs, fragment in (({"viscous": -0.1}, "viscous friction"), ({"coulomb": -1.0}, "coulomb friction"),
                             ({"mass_model": "rigid"}, "mass model"), ({"payload_error": float("nan")}, "payload")):
        with pytest.raises(InvalidParametersError, match=fragment):
            PlantSpec(**kwargs)
    with pytest.raises(InvalidParametersError, match="negative"):
        PlantSpec(payload_error=-0.5).robot(THESIS)
    for bits in (0, 60, 2.5, True):
        with pytest.raises(InvalidParametersError, match="encoder bits"):
            Encoder(bits)
    with pytest.raises(InvalidParametersError, match="unknown controller"):
        run_control(T1, "pid", MOTOR)
    with pytest.raises(InvalidParametersError, match="delay"):
        ControlOptions(delay_ticks=2)
    assert set(CONTROLLERS) == {"pd", "pd-gravity", "pd-feedforward", "computed-torque"}
