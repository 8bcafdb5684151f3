"""Gripper limits on the legs that carry the payload: the grip force payload·|a − g| and the payload's acceleration.

| check | tolerance | reason |
|---|---|---|
| grip force, acceleration every 10 µs | ≤ limit·(1 + 1e-6) | margin check at 7 instants per interval; O(h³) between |
| the limit is active | max ≥ limit·(1 − 1e-3) | a minimum-time law rides its binding constraint |
| empty legs untouched, loose limit | exact / 1e-12 relative | the same solve; a constraint that never binds |
| lift-off acceleration at rest | 1e-6 relative | closed form (u + g)² = (A(1 − δ))² at the vertical start |
"""

import json

import numpy as np
import pytest

from delta_pin import CycleTask, DeltaParams, InvalidParametersError, MotorParams, SolverOptions, plan_cycle
from delta_pin.cli import main
from delta_pin.commands.cycle.summary import cycle_summary

ROBOT, MOTOR = DeltaParams(), MotorParams.example()
PICK, PLACE = (-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6)
OPT = SolverOptions(n_points=400)
G = np.array([0.0, 0.0, ROBOT.g])


@pytest.fixture(scope="module")
def free():
    return plan_cycle(ROBOT, MOTOR, CycleTask(PICK, PLACE, payload=1.0), options=OPT)


def _loaded(cycle, dt=1e-5):
    """The cycle resampled every dt [s]: platform accelerations (M, 3) [m/s²] on the loaded leg."""
    data = cycle.sample(dt)
    on = data.t < cycle.starts[1]
    return data.a[on]


def test_grip_force_never_exceeds_the_limit_and_costs_time(free):
    assert free.grip_force.max() > 100.0  # unconstrained, the 1 kg product is held with up to 110 N
    limit = 60.0
    cycle = plan_cycle(ROBOT, MOTOR, CycleTask(PICK, PLACE, payload=1.0, max_grip_force=limit), options=OPT)
    force = 1.0 * np.linalg.norm(_loaded(cycle) + G, axis=1)
    assert force.max() <= limit * (1.0 + 1e-6)
    assert force.max() >= limit * (1.0 - 1e-3)
    # the time cost (measured at 1000 points: 0.3242 s against 0.3012 s, +7.6 %), on the loaded leg only
    assert cycle.cycle_time > free.cycle_time * 1.05
    assert cycle.legs[1].duration == free.legs[1].duration
    assert cycle.legs[0].duration > free.legs[0].duration
    summary = cycle_summary(cycle)
    assert summary["max_grip_force_N"] == limit and summary["peak_grip_force_N"] <= limit * (1.0 + 1e-6)
    # the torques still within the envelope
    assert cycle.metrics.envelope_margin.min() >= 0.0


def test_lift_off_acceleration_is_the_grip_limit_less_gravity():
    # at rest at the pick the path is vertical: |a − g| = u + g ≤ A(1 − δ) with A = F/m, long before the motors bind
    force, mass = 25.0, 1.0
    cycle = plan_cycle(ROBOT, MOTOR, CycleTask(PICK, PLACE, payload=mass, max_grip_force=force), options=OPT)
    law = cycle.legs[0].law
    margin = OPT.margin
    assert law.alpha[0] == pytest.approx(force / mass * (1.0 - margin) - ROBOT.g, rel=1e-6)


def test_payload_accel_cap_on_the_loaded_leg_only(free):
    cap = 30.0
    cycle = plan_cycle(ROBOT, MOTOR, CycleTask(PICK, PLACE, payload=1.0, max_payload_accel=cap), options=OPT)
    accel = np.linalg.norm(_loaded(cycle), axis=1)
    assert cap * (1.0 - 1e-3) <= accel.max() <= cap * (1.0 + 1e-6)
    assert cycle.legs[1].duration == free.legs[1].duration
    data = cycle.sample(1e-4)
    back = data.t > cycle.starts[1]
    assert np.linalg.norm(data.a[back], axis=1).max() > 3 * cap  # the empty return is not capped


def test_a_loose_limit_changes_nothing(free):
    loose = plan_cycle(ROBOT, MOTOR, CycleTask(PICK, PLACE, payload=1.0, max_grip_force=1e4), options=OPT)
    assert loose.cycle_time == pytest.approx(free.cycle_time, rel=1e-12)


def test_limits_are_minimum_time_only():
    task = CycleTask(PICK, PLACE, payload=1.0, max_grip_force=60.0)
    with pytest.raises(InvalidParametersError, match="minimum-time objective only"):
        plan_cycle(ROBOT, MOTOR, task, objective="kappa", kappa=0.5, options=OPT)


def test_cli_flags_and_json(capsys):
    argv = ["cycle", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--payload", "1", "--points", "200",
            "--max-grip-force", "60", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["max_grip_force_N"] == 60.0 and out["peak_grip_force_N"] <= 60.0 * (1 + 1e-6)
    assert main([*argv[:-1], "--objective", "energy"]) == 2
    assert "applies only to --objective time" in capsys.readouterr().err
    assert main([*argv[:-1], "--max-grip-force", "5"]) == 2  # below the 9.81 N weight
    assert "cannot hold the 1 kg product" in capsys.readouterr().err


def test_the_figure_draws_the_grip_force(tmp_path):
    pytest.importorskip("matplotlib")
    from delta_pin.viz.cycle_plots import cycle_figure

    cycle = plan_cycle(ROBOT, MOTOR, CycleTask(PICK, PLACE, payload=1.0, max_grip_force=60.0),
                       options=SolverOptions(n_points=200))
    out = cycle_figure(cycle, tmp_path / "grip.png")
    assert out.stat().st_size > 10_000
    assert cycle.grip_force.shape == cycle.quadrature.t.shape  # the force is drawn against these times
