"""Whole cycles: objectives, the corner-path baselines, the Pareto front, fixed cycle times, errors.

| check | tolerance | reason |
|---|---|---|
| minimum-time PH cycle ≤ corner path, LSPB at its fastest feasible v_max/a_max | strict | issue requirement; observed 0.291 s vs 0.416 s |
| corner path: optimal timing ≤ its LSPB timing | strict | LSPB is one admissible timing of the same path |
| return leg = outward leg with equal loads | 1e-4 relative | time reversal; grids graded separately (observed ~1e-7) |
| fixed cycle time reached | 1e-6 relative | the search's stopping rule |
| κ = 0 cold vs warm start | 1e-6 in time, 1e-9 in energy | the optimum is flat in time; barrier gap 1e-9 |
| energy at a fixed cycle time vs the κ sweep | between the bracketing points | both are points of one (decreasing) front |
| resampled copper losses vs the optimizer's own estimate | 1 % | Simpson on the resampled law vs trapezoid at the grid points |
| envelope margin with ``SolverOptions(margin=δ)`` | ≥ δ/2 | the margin check keeps checked instants within 1 − δ/2 of the envelope; observed 0.046 for δ = 0.05 |
| a mass model's plan under its own torques | margin in [−1e-6, 1e-3] | on the limit, as the default cycle (timing and metrics use one model) |
"""  # noqa: E501 - Markdown table rows cannot wrap


import numpy as np
import pytest
from helpers import THESIS, corner_lspb_once, plan_cycle_once

from delta_pin import InfeasibleError, InvalidParametersError, UnreachableError
from delta_pin.commands.cycle.summary import cycle_summary
from delta_pin.cycle.planner import pareto_front, plan_cycle
from delta_pin.cycle.task import CycleTask, SolverOptions
from delta_pin.cycle.timing.constraints import Limits
from delta_pin.motor import MotorParams

MOTOR = MotorParams.example()
PICK, PLACE = [-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6]
TASK = CycleTask(PICK, PLACE)
FAST = SolverOptions(n_points=400, n_energy=150)  # coarser grids keep the sweeps quick


@pytest.fixture(scope="module")
def default_cycle():
    return plan_cycle_once(THESIS, MOTOR, TASK)  # the cycles page's ph / 0 kg row plans it too


@pytest.mark.slow
@pytest.mark.xdist_group("planner-default-cycle")  # one worker plans the default cycle they share
def test_default_cycle(default_cycle):
    c = default_cycle
    out, back = c.legs
    assert (out.name, back.name) == ("pick→place", "place→pick")
    assert back.duration == pytest.approx(out.duration, rel=1e-4)  # time reversal, equal (zero) loads
    assert c.picks_per_min == pytest.approx(60.0 / c.cycle_time, rel=1e-15)
    m = c.metrics
    assert np.all(m.envelope_margin >= -1e-6) and np.min(m.envelope_margin) <= 1e-3  # on the limit
    assert np.all(m.peak_torque_Nm <= MOTOR.joint_peak_torque)
    s = cycle_summary(c)
    assert s["cycle_time_s"] == c.cycle_time and len(s["rms_torque_Nm"]) == 3
    loaded = plan_cycle_once(THESIS, MOTOR, CycleTask(PICK, PLACE, payload=1.0))  # the page's ph / 1 kg row's
    assert loaded.legs[0].duration > out.duration
    assert loaded.legs[1].duration == pytest.approx(back.duration, rel=1e-9)  # the return leg is empty


@pytest.mark.slow
@pytest.mark.xdist_group("planner-default-cycle")  # one worker plans the default cycle they share
def test_minimum_time_beats_the_corner_path(default_cycle):
    limits = Limits.from_motor(MOTOR, margin=0.0)  # the full envelope: the baseline's best chance
    lspb = corner_lspb_once(MOTOR.apply_to(THESIS), limits, PICK, PLACE)  # the cycles page's sentence times it too
    assert all(seg.usage <= 1.0 for seg in lspb)
    lspb_time = sum(seg.duration for seg in lspb)
    corner = plan_cycle_once(THESIS, MOTOR, CycleTask(PICK, PLACE, path_kind="corner"))  # the page's corner / 0 kg
    assert len(corner.legs) == 6 and np.all(corner.metrics.envelope_margin >= -1e-6)
    assert default_cycle.cycle_time < corner.cycle_time < lspb_time


@pytest.mark.slow
def test_pareto_front_and_fixed_cycle_time():
    front = pareto_front(THESIS, MOTOR, TASK, kappas=(1.0, 0.5, 0.2, 0.05, 0.0), options=FAST)
    times = [p.cycle_time_s for p in front]
    energies = [p.energy_J for p in front]
    assert np.all(np.diff(times) > 0.0) and np.all(np.diff(energies) < 0.0)  # κ falls: slower, cheaper
    s = 0.5 * (times[1] + times[2])
    fixed = plan_cycle(THESIS, MOTOR, TASK, objective="energy", cycle_time=s, options=FAST)
    assert fixed.cycle_time == pytest.approx(s, rel=1e-6)
    assert energies[2] < fixed.metrics.energy_J < energies[1]
    assert fixed.weight > 0.0
    slow = plan_cycle(THESIS, MOTOR, TASK, objective="energy", cycle_time=1.5 * times[-1], options=FAST)
    assert slow.cycle_time == pytest.approx(1.5 * times[-1], rel=1e-6)
    assert slow.weight < 0.0 and slow.metrics.energy_J > energies[-1]  # holding the arms up costs more
    least = plan_cycle(THESIS, MOTOR, TASK, objective="energy", options=FAST)
    # κ = 0 from a cold start and warm-started along the sweep: one optimum (a flat one in time)
    assert least.cycle_time == pytest.approx(times[-1], rel=1e-6)
    assert least.metrics.energy_J == pytest.approx(energies[-1], rel=1e-9)


def test_copper_losses_match_the_optimizer():
    from delta_pin.cycle.coefficients import path_dynamics
    from delta_pin.cycle.timing.energy import kappa_timing

    c = plan_cycle(THESIS, MOTOR, TASK, objective="kappa", kappa=0.3, options=FAST)
    leg = c.legs[0]
    # the optimizer's own estimate, re-solved on the grid the plan used (the leg's law's grid)
    res = kappa_timing(path_dynamics(leg.params, leg.path, leg.law.s), c.limits, 0.3)
    estimate = 2 * 3 * MOTOR.copper_loss_at_peak * res.effort  # two equal legs
    assert c.metrics.energy_J == pytest.approx(estimate, rel=0.01)


@pytest.mark.parametrize("task, kwargs, error, message", [
    ({}, dict(objective="kappa", kappa=1.2), InvalidParametersError, r"kappa must lie in \[0, 1\], got 1.2"),
    ({}, dict(objective="kappa", kappa=-0.1), InvalidParametersError, r"kappa must lie in \[0, 1\]"),
    ({}, dict(objective="energy", cycle_time=0.1), InfeasibleError, "shorter than the minimum"),
    ({}, dict(cycle_time=1.0), InvalidParametersError, "only to the energy objective"),
    (dict(payload=-1.0), {}, InvalidParametersError, "payload must be ≥ 0 kg"),
    (dict(path_kind="zigzag"), {}, InvalidParametersError, "unknown path 'zigzag'"),
    ({}, dict(objective="speed"), InvalidParametersError, "unknown objective 'speed'"),
])
def test_bad_input(task, kwargs, error, message):
    with pytest.raises(error, match=message):
        plan_cycle(THESIS, MOTOR, CycleTask(PICK, PLACE, **task), options=SolverOptions(n_points=200), **kwargs)


def test_weak_motor_names_the_first_point():
    weak = MOTOR.replace(peak_torque=0.75, continuous_torque=0.5)  # 22.5 N·m at the arm
    with pytest.raises(InfeasibleError, match=r"too weak to hold the platform with a 2 kg payload .* "
                                                     r"at \(-0.1525, 0, -0.6\) m \(arc length 0 m"):
        plan_cycle(THESIS, weak, CycleTask(PICK, PLACE, payload=2.0))
    with pytest.raises(UnreachableError, match="leaves the effective workspace"):
        plan_cycle(THESIS, MOTOR, CycleTask([0.0, 0.0, -0.6], [0.5, 0.0, -0.6]))


def test_plan_cycle_takes_only_the_objects():
    with pytest.raises(InvalidParametersError, match="task must be a CycleTask, got list"):
        plan_cycle(THESIS, MOTOR, PICK)
    with pytest.raises(InvalidParametersError, match="options must be a SolverOptions, got dict"):
        plan_cycle(THESIS, MOTOR, TASK, options=dict(n_points=400))
    with pytest.raises(TypeError):  # the old keywords are gone, not silently ignored
        plan_cycle(THESIS, MOTOR, TASK, n_points=400)


@pytest.mark.xdist_group("planner-default-cycle")  # one worker plans the default cycle they share
def test_options_reach_the_timing_and_the_metrics(default_cycle):
    delta = 0.05
    wide = plan_cycle(THESIS, MOTOR, TASK, options=SolverOptions(n_points=400, margin=delta))
    assert wide.limits.margin == delta and wide.cycle_time > default_cycle.cycle_time  # less envelope, slower
    assert np.min(wide.metrics.envelope_margin) >= 0.5 * delta
    other = plan_cycle(THESIS, MOTOR, TASK, options=SolverOptions(n_points=400, mass_model="distributed"))
    assert other.mass_model == "distributed"
    # timed and checked with one model: on its envelope limit, as the lumped plan is on its own
    assert np.all(other.metrics.envelope_margin >= -1e-6) and np.min(other.metrics.envelope_margin) <= 1e-3
    assert abs(other.cycle_time / default_cycle.cycle_time - 1.0) > 0.01  # the models' masses differ
