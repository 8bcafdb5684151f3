"""Design variables and one design's evaluation: masses, bounds, the thesis baseline, the metrics' physics.

Tolerances: the evaluation and ``plan_cycle`` run the same code on the same inputs, so their numbers
agree to rounding (1e-12 relative); the moving mass is a sum of five terms (1e-12).
"""

from __future__ import annotations

import functools
import pickle

import numpy as np
import pytest

from delta_pin import CycleTask, DeltaParams, InvalidParametersError, MotorParams, plan_cycle
from delta_pin.design import DESIGN_OPTIONS, DesignProblem, DesignSpace, design_params, evaluate_design, parse_bounds
from delta_pin.design.evaluate import ACROSS_M, LIFT_M
from delta_pin.design.space import ARM_MASS_PER_LENGTH, ROD_MASS_PER_LENGTH, Bound, physical_range

THESIS = DeltaParams()


@functools.cache
def thesis_baseline():
    """The default problem's baseline evaluation (the thesis robot at 150 picks/min), shared by the tests of this
    module that evaluate it (a pure function of a frozen problem)."""
    return evaluate_design(DesignProblem())


def test_masses_follow_the_lengths_at_the_thesis_mass_per_length():
    assert pytest.approx(3.569, abs=5e-4) == ARM_MASS_PER_LENGTH
    assert pytest.approx(0.747, abs=5e-4) == ROD_MASS_PER_LENGTH
    space = DesignSpace.create()
    robot, motor = space.apply(THESIS, MotorParams.example(), {"L1": 0.5, "L2": 1.0, "RA": 0.15, "gear_ratio": 20})
    assert (robot.L1, robot.L2, robot.RA, motor.gear_ratio) == (0.5, 1.0, 0.15, 20.0)
    assert robot.m1 == pytest.approx(0.5 * 2.213 / 0.62) and robot.m2 == pytest.approx(1.0 * 0.6575 / 0.88)
    assert robot.mp == THESIS.mp
    fixed, _ = DesignSpace.create(mass_scaling="fixed").apply(THESIS, MotorParams.example(), {"L1": 0.5})
    assert (fixed.m1, fixed.m2) == (THESIS.m1, THESIS.m2)
    # at the thesis lengths the scaled masses are the thesis's: the baseline is a design of the space
    same, _ = space.apply(THESIS, MotorParams.example(), space.baseline_values(THESIS, MotorParams.example()))
    assert same.m1 == pytest.approx(THESIS.m1, rel=1e-15) and same.m2 == pytest.approx(THESIS.m2, rel=1e-15)


@pytest.mark.parametrize(("make", "match"), [
    (lambda: Bound("L1", 0.5, 0.5), "LO .* must be smaller than HI"),
    (lambda: Bound("L2", 0.9, 0.6), "must be smaller than HI"),
    (lambda: Bound("RA", -0.1, 0.2), "LO must be > 0"),
    (lambda: Bound("gear_ratio", 0.0, 10.0), "LO must be > 0"),
    (lambda: Bound("L3", 0.1, 0.2), "unknown design variable 'L3'"),
    (lambda: DesignSpace.create(["L1", "RB"]), "unknown design variable 'RB'"),
    (lambda: DesignSpace.create(["L1"], {"L2": (0.5, 1.0)}), "not varied"),
    (lambda: DesignSpace.create([]), "at least one"),
    (lambda: parse_bounds(["L1=0.3-0.9"]), "NAME=LO:HI"),
    (lambda: parse_bounds(["L1=a:0.9"]), "must be numbers"),
    (lambda: DesignSpace.create().check({"L1": 2.0, "L2": 1.0, "RA": 0.2, "gear_ratio": 30}), "outside its bounds"),
    (lambda: DesignProblem(diameter=0.0), "diameter must be > 0"),
    (lambda: DesignProblem(diameter=0.3), r"the Ø 0\.3 × 0\.3 m cylinder cannot hold the standard cycle .* the "
     r"diameter must be ≥ 0\.305 m"),
    (lambda: DesignProblem(height=0.049), r"cannot hold the standard cycle .* height ≥ 0\.05 m"),
    (lambda: DesignProblem(min_dexterity=1.5), "min_dexterity"),
    # issue 26, item 3: the physical range of what a variable sets, and designs in the box the robot refuses
    (lambda: Bound("gear_ratio", 10.0, 20000.0),
     r"HI = 20000 lies outside the physical range of the motor's gear_ratio, \[0\.001, 10000\]"),
    (lambda: Bound("L2", 0.5, 1e300), r"HI = 1e\+300 m lies outside the physical range of the robot's L2"),
    (lambda: DesignProblem(space=DesignSpace.create(["RA"], {"RA": (0.1, 50.0)})),
     "the bounds hold designs the robot model refuses: at RA = 50, the loops cannot close"),
    (lambda: DesignProblem(params=THESIS.replace(dL1=(0.35, 0.0, 0.0)), space=DesignSpace.create(["L1"])),
     "at L1 = 0.3, leg 1's L1 = 0.65 m is more than a factor 2 from the nominal L1 = 0.3 m"),
])
def test_bad_design_inputs_are_invalid_parameters(make, match):
    with pytest.raises(InvalidParametersError, match=match):
        make()


@pytest.mark.parametrize("name", ["L1", "L2", "RA", "gear_ratio"])
def test_the_bounds_range_is_the_one_the_parameter_classes_enforce(name):
    """Not a second copy of the numbers: the ends of :func:`physical_range` are accepted by the robot or motor,
    and just beyond the upper end refused."""
    _, spec = physical_range(name)

    def make(value):
        if name == "gear_ratio":
            return MotorParams.example().replace(gear_ratio=value)
        return THESIS.replace(**{name: value}, RB=0.0, L1=50.0, L2=50.0) if name == "RA" else THESIS.replace(
            **{name: value})

    make(spec.high)
    with pytest.raises(InvalidParametersError):
        make(spec.high * (1 + 1e-9))
    Bound(name, max(spec.low, 1e-3), spec.high)  # the whole range is a valid bound


@pytest.mark.slow
def test_the_thesis_robot_is_feasible_and_its_numbers_are_the_planner_s():
    """Baseline: feasible for Ø 0.80 × 0.30 m; the energy and minimum time are plan_cycle's on the design's
    parameters at the cylinder's mid-height (an independent call)."""
    problem = DesignProblem()
    result = thesis_baseline()
    assert result.feasible and result.constraint is None and result.reason == ""
    assert result.values == {"L1": 0.62, "L2": 0.88, "RA": 0.21, "gear_ratio": 30.0}
    assert result.moving_mass_kg == pytest.approx(3 * THESIS.m1 + 6 * THESIS.m2 + THESIS.mp, rel=1e-12)
    assert result.min_dexterity >= 0.2 and result.z_top_m - result.z_bottom_m == pytest.approx(0.3)
    z = 0.5 * (result.z_bottom_m + result.z_top_m)
    prm = design_params(THESIS, 0.8, result.z_bottom_m, result.z_top_m)
    task = CycleTask((-0.1525, 0.0, z), (0.1525, 0.0, z), 0.025, payload=1.0)
    fast = plan_cycle(prm, MotorParams.example(), task, options=DESIGN_OPTIONS)
    slow = plan_cycle(prm, MotorParams.example(), task, objective="energy", cycle_time=0.4, options=DESIGN_OPTIONS)
    assert result.cycle_time_s == pytest.approx(fast.cycle_time, rel=1e-12)
    assert result.energy_J == pytest.approx(slow.metrics.energy_J, rel=1e-12)
    assert slow.cycle_time == pytest.approx(0.4, rel=1e-6)
    # the energy-timed cycle is slower than the fastest and costs less than it
    assert result.energy_J < fast.metrics.energy_J and result.cycle_time_s < 0.4
    assert 0 < result.peak_torque_ratio <= 1.0 + 1e-3  # inside the envelope
    assert result.rms_torque_ratio == pytest.approx(float(np.max(slow.metrics.rms_ratio)), rel=1e-12)
    assert result.rate_shortfall_s == pytest.approx(result.cycle_time_s - 0.4)
    # pure and picklable: a result and a problem survive a round trip; a second evaluation is identical
    again = pickle.loads(pickle.dumps(evaluate_design(pickle.loads(pickle.dumps(problem)))))
    assert again.row() == result.row()


def test_the_smallest_cylinder_still_holds_the_standard_cycle():
    """The cylinder's floor (Ø 0.305 × 0.05 m) is enough for the cycle: at the floor the thesis baseline's cycle
    stays inside the design's workspace box (cylinder + 1 cm) and plans. A Ø 0.125 m cylinder, which the floor now
    refuses, left every design's cycle outside the box ("the ph path leaves the effective workspace")."""
    result = evaluate_design(DesignProblem(diameter=ACROSS_M, height=2.0 * LIFT_M))
    assert result.feasible, result.reason


def test_infeasible_designs_say_why():
    problem = DesignProblem(picks_per_min=400.0)  # 0.15 s: faster than the motor envelope allows
    rate = evaluate_design(problem)
    assert not rate.feasible and rate.constraint == "rate" and rate.rate_shortfall_s > 0
    assert rate.cycle_time_s == pytest.approx(rate.rate_shortfall_s + 0.15)
    assert rate.reason == (f"cycle rate: the minimum cycle time {rate.cycle_time_s:.4g} s exceeds the rate's 0.15 s "
                           "(400 picks/min)")
    tiny = DesignProblem(space=DesignSpace.create(["L1", "L2"], {"L1": (0.1, 0.9), "L2": (0.2, 1.4)}))
    small = evaluate_design(tiny, {"L1": 0.2, "L2": 0.4})
    assert not small.feasible and small.constraint.startswith("workspace:") and small.workspace_shortfall_m > 0
    assert small.energy_J is None and small.reason.startswith("workspace: ")
    assert f"limited by the {small.constraint.split(':')[1]} constraint at" in small.reason
    weak = evaluate_design(DesignProblem(motor=MotorParams.example().replace(peak_torque=0.3, continuous_torque=0.1)))
    assert not weak.feasible and weak.constraint == "holding" and weak.reason.startswith("holding torque: motor ")
    # the limit in the reason is the weak motor's envelope at the arm: 30 × 0.3 N·m
    assert "too weak" in weak.reason and "the envelope gives 9 N·m at standstill" in weak.reason


@pytest.mark.slow
def test_a_higher_rate_costs_more_energy():
    """Copper losses of the minimum-energy cycle fall as the cycle time grows (towards the unconstrained
    minimum): 120 picks/min cheaper than 150."""
    assert DesignProblem(picks_per_min=150.0) == DesignProblem()  # the default rate: the baseline's evaluation
    fast = thesis_baseline()
    slow = evaluate_design(DesignProblem(picks_per_min=120.0))
    assert slow.feasible and slow.energy_J < fast.energy_J
    assert slow.cycle_time_s == pytest.approx(fast.cycle_time_s, rel=1e-12)  # the minimum time does not care
