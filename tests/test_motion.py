"""The Motion protocol: lines and pick-and-place cycles evaluated, timed, replayed and simulated alike.

The cycle is the default one of the brief: the thesis robot with the example motor, pick
(−0.1525, 0, −0.6) m, place (0.1525, 0, −0.6) m, a 1 kg object carried from pick to place.

Tolerances and why:

* bitwise (``assert_array_equal``): the same formula on the same input (a trajectory evaluated at
  its own samples, a motion's torques against ``torques()`` of its segment's robot, MuJoCo's run
  split into two segments whose models are the same).
* continuity of p 1e-12 m and v 1e-11 m/s at the switch times: the two sides use the formulas of two
  intervals of the time law, equal in exact arithmetic (observed ≤ 2e-16 m, 1.2e-14 m/s).
* the payload's torque at the place instant 1e-9 of its size: two linear routes to the same point
  load (a heavier platform, and a 1 kg load in a stronger gravity g + a_z), rounding only (observed
  ~1e-14 relative).
* torque just off the place instant 1e-4 N·m at ε = 1e-9 s: the torque rate there is below
  1e4 N·m/s, so ε moves it by ≤ 1e-5 N·m, while the jump is several N·m.
* Pinocchio replay of the cycle 1e-8 m: RK4 at 1 ms with steps aligned to the 2000 switch times;
  observed 2.2e-10 m (lumped). With one switch unaligned (the path's mid-leg joint, before it was a
  switch time) it was 1.1e-7 m, so the bound catches a single stage straddling a kink.
* MuJoCo replay of the cycle 5e-7 m: the held command's O(dt²) departure at 1e-4 s (the docs'
  bound for the thesis trajectories, 6e-7 m); observed 3.6e-8 m. Closure violation 5e-9 m: the soft
  closures deflect with the load, under ~100 m/s² here (observed 1.7e-9 m).
* replays with the torques of the wrong robot: > 1e-3 m (observed 5–7 cm): the payload's 1 kg is
  ~40 % of the moving platform, and an unmodelled force drifts quadratically over 0.15 s.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import THESIS

from delta_pin import (
    Cycle,
    InvalidParametersError,
    Motion,
    MotorParams,
    builtin_trajectory,
    joint_motion,
    line_trajectory,
    torques,
)
from delta_pin.cycle.planner import plan_cycle
from delta_pin.cycle.task import CycleTask
from delta_pin.dynamics.dispatch import motion_torques
from delta_pin.kinematics import JointMotion
from delta_pin.motion import Segment, check_motion, sample, sample_within
from delta_pin.sim import mujoco_engine
from delta_pin.sim.controllers import DEFAULT_PD_GAINS, FeedForward, MotorState, PDController
from delta_pin.sim.mujoco_loop import step_schedule, tick_steps
from delta_pin.sim.replay import replay, step_grid

PICK, PLACE = [-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6]
PAYLOAD = 1.0


@pytest.fixture(scope="module")
def cycle() -> Cycle:
    return plan_cycle(THESIS, MotorParams.example(), CycleTask(PICK, PLACE, payload=PAYLOAD))


@pytest.fixture(scope="module")
def place_time(cycle) -> float:
    return float(cycle.starts[1])


class SplitLine:
    """A line whose one robot is split into two segments at a switch time: a Motion that is neither a
    Trajectory nor a Cycle. The second robot differs only in a workspace threshold, which neither the
    MJCF nor the dynamics use, so its plant is a second, identical MuJoCo model."""

    def __init__(self, line, at: float):
        self.line, self.at = line, at
        self.other = line.params.replace(det_jx_min=line.params.det_jx_min + 0.01)

    @property
    def duration(self) -> float:
        return self.line.duration

    @property
    def switch_times(self) -> np.ndarray:
        return self.line.switch_times

    @property
    def segments(self) -> tuple[Segment, ...]:
        return (Segment(0.0, self.at, self.line.params), Segment(self.at, self.duration, self.other))

    def evaluate(self, t, side: str = "right") -> JointMotion:
        return self.line.evaluate(t, side)


# ---------------------------------------------------------------------------- the line
def test_a_line_evaluates_to_its_own_samples_on_either_grid():
    """Trajectory.evaluate is the line's time law: on the uniform grid (a switch sample takes the phase it
    starts) and on the thesis grid (the phase it ends, side="left") it gives the stored samples exactly."""
    uniform = check_motion(builtin_trajectory(1))
    np.testing.assert_array_equal(uniform.evaluate(uniform.t).qdd, uniform.joints.qdd)
    thesis = builtin_trajectory(5, grid="thesis", dt=None)
    tau = thesis.profile.blend_time
    assert np.any(thesis.t == tau)  # a sample exactly on the first switch, where the two sides differ
    np.testing.assert_array_equal(thesis.evaluate(thesis.t, "left").qdd, thesis.joints.qdd)
    assert not np.array_equal(thesis.evaluate(thesis.t, "right").qdd, thesis.joints.qdd)


def test_a_line_switches_its_acceleration_by_side():
    traj = builtin_trajectory(3)
    prof = traj.profile
    u = (traj.end - traj.start) / prof.length
    _, tau, t2, _ = prof.switch_times
    left, right = traj.evaluate([tau, t2], "left"), traj.evaluate([tau, t2], "right")
    np.testing.assert_allclose(left.a, [prof.amax * u, np.zeros(3)], rtol=0, atol=1e-12)
    np.testing.assert_allclose(right.a, [np.zeros(3), -prof.amax * u], rtol=0, atol=1e-12)
    np.testing.assert_allclose(left.p, right.p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(left.v, right.v, rtol=0, atol=1e-11)
    # a triangular profile has no cruise: three switch times, not a zero-length stretch
    short = line_trajectory(THESIS, [0.0, 0.0, -0.6], [0.1, 0.0, -0.6], 2.0, 10.0)
    assert short.profile.triangular and len(short.switch_times) == 3
    peak = short.switch_times[1]
    np.testing.assert_allclose(short.evaluate([peak], "left").a[0], [10.0, 0.0, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(short.evaluate([peak], "right").a[0], [-10.0, 0.0, 0.0], rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------- the cycle
@pytest.mark.xdist_group("motion-payload-cycle")  # one worker plans the payload cycle they share
def test_a_cycle_is_a_motion_switching_at_every_grid_point_and_path_joint(cycle, place_time):
    assert isinstance(cycle, Motion) and check_motion(cycle) is cycle
    switches = cycle.switch_times
    for leg, t0 in zip(cycle.legs, cycle.starts, strict=True):
        assert np.all(np.isin(t0 + leg.law.t[:-1], switches))  # every grid point of every time law
        inner, tau = leg.joint_times()
        assert inner.size == len(leg.path.pieces) - 1  # the fillets' joint, mid-leg, off the grid
        s = leg.law.local(inner, tau)[0]
        np.testing.assert_allclose(s, leg.path.breaks[1:-1], rtol=0, atol=1e-12)
    left, right = cycle.evaluate(switches, "left"), cycle.evaluate(switches, "right")
    np.testing.assert_allclose(left.p, right.p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(left.v, right.v, rtol=0, atol=1e-11)
    k = int(np.flatnonzero(switches == place_time)[0])
    assert np.linalg.norm(left.a[k] - right.a[k]) > 10.0  # braking into place, then accelerating back up
    # between switches, the leg's own motion in leg time
    t = np.random.default_rng(0).uniform(0.0, cycle.duration, 400)
    got = cycle.evaluate(t)
    for leg, t0 in zip(cycle.legs, cycle.starts, strict=True):
        inside = (t > t0) & (t < t0 + leg.duration)
        np.testing.assert_allclose(got.qdd[inside], leg.motion(t[inside] - t0).qdd, rtol=1e-9, atol=1e-9)


@pytest.mark.xdist_group("motion-payload-cycle")  # one worker plans the payload cycle they share
def test_a_cycle_carries_its_payload_from_pick_to_place_only(cycle, place_time):
    loaded, empty = cycle.segments
    assert (loaded.start, loaded.end, empty.end) == (0.0, place_time, cycle.duration)
    assert loaded.params.payload == pytest.approx(empty.params.payload + PAYLOAD, abs=1e-15)
    at_place = cycle.evaluate([place_time, place_time], "left")
    np.testing.assert_allclose(at_place.p, [PLACE, PLACE], rtol=0, atol=1e-12)
    assert np.all(at_place.v == 0.0)  # at rest where the robot changes
    assert list(sample(cycle, [place_time], "left").segment) == [0]
    assert list(sample(cycle, [place_time], "right").segment) == [1]
    with pytest.raises(InvalidParametersError, match="outside the cycle"):
        cycle.evaluate([cycle.duration * 1.001])


@pytest.mark.xdist_group("motion-payload-cycle")  # one worker plans the payload cycle they share
def test_torques_change_at_the_place_instant_by_the_payloads_weight(cycle, place_time):
    """Just before the place instant the motors carry the 1 kg object, just after they do not. At rest
    (v = 0) with the vertical acceleration a_z of the braking, the object's force on the platform is
    1 kg·(g + a_z) downward: its torque is the static torque of 1 kg at the place point, in a gravity
    g + a_z."""
    loaded, empty = (s.params for s in cycle.segments)
    t = np.array([place_time])
    before, after = (motion_torques(cycle, t, side=side)[0] for side in ("left", "right"))
    at_left, at_right = cycle.evaluate(t, "left"), cycle.evaluate(t, "right")
    np.testing.assert_array_equal(before, torques(loaded, at_left)[0])
    np.testing.assert_array_equal(after, torques(empty, at_right)[0])
    payload_torque = before - torques(empty, at_left)[0]
    a_z = float(at_left.a[0, 2])
    assert abs(at_left.a[0, 0]) < 1e-9 and a_z > 10.0  # vertical, braking the descent into place
    rest = joint_motion(loaded, [PLACE])
    stronger = {p: p.replace(g=p.g + a_z) for p in (loaded, empty)}
    static = torques(stronger[loaded], rest)[0] - torques(stronger[empty], rest)[0]
    np.testing.assert_allclose(payload_torque, static, rtol=1e-9, atol=0)
    weight = torques(loaded, rest)[0] - torques(empty, rest)[0]  # 1 kg's own static torque at g
    np.testing.assert_allclose(static, weight * (THESIS.g + a_z) / THESIS.g, rtol=1e-9)
    # the change happens at the place instant itself, not around it
    eps = 1e-9
    near = motion_torques(cycle, [place_time - eps, place_time + eps])
    assert np.max(np.abs(near[0] - before)) < 1e-4 and np.max(np.abs(near[1] - after)) < 1e-4
    assert np.max(np.abs(before - after)) > 1.0


@pytest.mark.xdist_group("motion-payload-cycle")  # one worker plans the payload cycle they share
def test_sample_within_takes_a_stretch_end_from_the_left(cycle, place_time):
    switches = cycle.switch_times
    k = int(np.flatnonzero(switches == place_time)[0])
    both = sample_within(cycle, [place_time, place_time, 0.5 * (switches[k] + switches[k + 1])], [k - 1, k, k])
    np.testing.assert_array_equal(both.joints.qdd[0], cycle.evaluate([place_time], "left").qdd[0])
    np.testing.assert_array_equal(both.joints.qdd[1], cycle.evaluate([place_time], "right").qdd[0])
    assert list(both.segment) == [0, 1, 1]
    with pytest.raises(InvalidParametersError, match="outside its stretch"):
        sample_within(cycle, [place_time], [k + 1])


# ---------------------------------------------------------------------------- replays of the cycle
@pytest.mark.xdist_group("motion-payload-cycle")  # one worker plans the payload cycle they share
def test_pinocchio_replays_the_cycle_with_the_payload_dropped_at_place(cycle):
    """Open loop, the lumped model the cycle was planned with: ends 2.2e-10 m off (observed). Torques of
    either robot on both legs drive it centimetres off: the plant carries the payload on the loaded leg
    (the empty robot's torques fail there) and drops it at place (the loaded robot's fail after)."""
    rp = replay(None, cycle, cycle.mass_model)
    assert rp.end_error <= 1e-8 and rp.max_error <= 1e-8
    assert np.all(np.isin(cycle.switch_times, rp.t))  # every stage aligned to every switch
    assert np.max(np.diff(rp.t)) <= 1e-3 * (1 + 1e-12)
    empty, loaded = cycle.segments[1].params, cycle.segments[0].params
    assert replay(None, cycle, cycle.mass_model, torque_params=empty).end_error > 1e-3
    assert replay(None, cycle, cycle.mass_model, torque_params=loaded).end_error > 1e-3
    with pytest.raises(InvalidParametersError, match="differs from the one moving the motion"):
        replay(loaded, cycle, cycle.mass_model)


@pytest.mark.xdist_group("motion-payload-cycle")  # one worker plans the payload cycle they share
def test_mujoco_replays_the_cycle_and_its_platform_mass_drops_at_place(cycle, place_time):
    """Open loop at 1e-4 s: ends 3.6e-8 m off (observed). The platform body of the plant weighs the
    payload more up to the place instant and not after; the feed torques of the empty robot on the
    loaded leg drive it off."""
    sched = step_schedule(cycle)
    assert np.all(np.isin(cycle.switch_times, sched.t))
    rp = mujoco_engine.replay(None, cycle, cycle.mass_model, schedule=sched)
    assert rp.end_error <= 5e-7 and rp.max_error <= 5e-7
    assert rp.constraint_violation.max() <= 5e-9
    before = sched.t[:-1] < place_time
    assert np.all(rp.platform_mass[before] == rp.platform_mass[0])
    assert np.all(rp.platform_mass[~before] == rp.platform_mass[-1])
    assert rp.platform_mass[0] - rp.platform_mass[-1] == pytest.approx(PAYLOAD, abs=1e-12)
    empty = cycle.segments[1].params
    assert mujoco_engine.replay(None, cycle, cycle.mass_model, schedule=sched, torque_params=empty).end_error > 1e-3
    pd = mujoco_engine.replay(None, cycle, cycle.mass_model, schedule=sched, feed=rp.feed_torque,
                              pd=DEFAULT_PD_GAINS)
    assert pd.max_pd_torque <= 1e-2 and pd.end_error <= 5e-7  # the loop stays idle: the torques are right


@pytest.mark.parametrize("pd", [None, DEFAULT_PD_GAINS])
def test_mujoco_carries_the_full_state_into_the_next_segments_plant(pd):
    """A line split into two segments whose robots differ only where MuJoCo does not look is stepped on
    two MuJoCo models; carrying the physics state and the warm start across gives the unsplit run to
    the last bit (rollout and Python loop alike)."""
    line = builtin_trajectory(1)
    split = SplitLine(line, float(line.switch_times[1]))
    whole = mujoco_engine.replay(None, line, "distributed", pd=pd)
    sched = step_schedule(split)
    assert set(sched.segment) == {0, 1}
    parts = mujoco_engine.replay(None, split, "distributed", pd=pd, schedule=sched, feed=whole.feed_torque)
    np.testing.assert_array_equal(parts.p, whole.p)
    np.testing.assert_array_equal(parts.theta, whole.theta)


# ---------------------------------------------------------------------------- controllers
def test_pd_controller_is_the_feed_forward_plus_the_loop():
    times = np.array([0.0, 0.1, 0.2])
    ff = FeedForward(times, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]])
    pd = PDController(ff, times, np.full((3, 3), 0.5), np.full((3, 3), -1.0), gains=(100.0, 10.0))
    pd.reset(MotorState(np.zeros(3), np.zeros(3)))
    measured = MotorState(np.array([0.4, 0.5, 0.6]), np.array([0.0, -1.0, -2.0]))
    tau = pd.step(0.15, measured)  # held from 0.1 s: the second entries
    np.testing.assert_allclose(tau, [4.0 + 10.0 - 10.0, 5.0 + 0.0 + 0.0, 6.0 - 10.0 + 10.0], rtol=1e-15)
    np.testing.assert_allclose(pd.feedback, [tau - ff.torque[1]], rtol=1e-15)
    assert pd.planned(times) is None
    np.testing.assert_array_equal(ff.planned(np.array([0.05, 0.2])), ff.torque[[0, 2]])
    with pytest.raises(InvalidParametersError, match="precedes the first entry"):
        ff.step(-0.1, measured)
    with pytest.raises(InvalidParametersError, match="PD gains"):
        PDController(ff, times, np.zeros((3, 3)), np.zeros((3, 3)), gains=(1.0, float("nan")))


class SlowDrive:
    """A drive at its own control rate: the feed-forward of the tick, measured and recorded each tick."""

    def __init__(self, feed_forward: FeedForward, period: float):
        self.feed_forward, self.period = feed_forward, period
        self.calls: list[tuple[float, np.ndarray]] = []

    def reset(self, state: MotorState) -> None:
        self.calls = []

    def step(self, t: float, measured: MotorState) -> np.ndarray:
        self.calls.append((t, measured.theta.copy()))
        return self.feed_forward.step(t, measured)

    def planned(self, ticks: np.ndarray) -> None:
        return None


def test_the_loop_calls_a_controller_at_its_period_and_holds_its_torque():
    line = builtin_trajectory(1)
    sched = step_schedule(line)
    first = mujoco_engine.replay(None, line, "distributed", schedule=sched)
    period = 4.5e-4  # 4.5 steps of 1e-4 s: ticks fall between step starts
    drive = SlowDrive(FeedForward(sched.t[:-1], first.feed_torque), period)
    rp = mujoco_engine.replay(None, line, "distributed", schedule=sched, controller=drive)
    ticks = np.flatnonzero(tick_steps(sched.t[:-1], period))
    np.testing.assert_array_equal([t for t, _ in drive.calls], sched.t[ticks])
    for k in range(1, 20):  # each tick is the first step start at or after k·period
        j = int(np.searchsorted(sched.t[:-1], k * period - 1e-12))
        assert j in ticks
    for (_, theta), k in zip(drive.calls, ticks, strict=True):
        np.testing.assert_array_equal(theta, rp.theta[k])  # it measured the simulated state at its tick
    held = np.searchsorted(ticks, np.arange(sched.steps), side="right") - 1
    np.testing.assert_array_equal(rp.torque, first.feed_torque[ticks][held])
    assert rp.end_error > first.end_error  # holding the torque over 4.5 steps is a real change


def test_replay_takes_either_pd_gains_or_a_controller():
    line = builtin_trajectory(1)
    ff = FeedForward([0.0], [[0.0, 0.0, 0.0]])
    with pytest.raises(InvalidParametersError, match="not both"):
        mujoco_engine.replay(None, line, "distributed", pd=DEFAULT_PD_GAINS, controller=ff)


def test_a_malformed_motion_is_refused():
    line = builtin_trajectory(1)
    with pytest.raises(InvalidParametersError, match="is not a Motion"):
        replay(None, line.p, "distributed")
    gap = SplitLine(line, float(line.switch_times[1]))
    gap.at = 0.5 * float(line.switch_times[1])  # a segment boundary off the switch times
    with pytest.raises(InvalidParametersError, match="is not a switch time"):
        step_grid(check_motion(gap), 1e-3)
