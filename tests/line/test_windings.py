"""Each robot's windings pick by pick: the losses the tables hold are the planned cycle's, the replay of identical
cycles is the winding model's periodic state, a hot robot is reported, and the refusals."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from delta_pin.cycle.conveyor.plan import plan_conveyor
from delta_pin.cycle.thermal import equilibrium_temperature, periodic_temperature, winding_loss_20
from delta_pin.errors import InvalidParametersError
from delta_pin.line.description import Line, Station
from delta_pin.line.durations import DurationTable, build_tables, direct_plan, hold_loss, station_robot
from delta_pin.line.simulate import simulate_line
from delta_pin.line.windings import winding_temperatures
from delta_pin.motor import COPPER_ALPHA, MotorParams


@pytest.fixture(scope="module")
def hot(small_line: Line) -> tuple[Line, tuple[DurationTable, ...]]:
    line = small_line.replace(simulation=dataclasses.replace(small_line.simulation, lateral_points=2, belt_points=3))
    return line, build_tables(line, thermal=True)


@pytest.mark.slow
@pytest.mark.xdist_group("line_windings")  # one worker plans the tables with losses once
def test_the_tables_losses_are_the_planned_cycles(hot: tuple[Line, tuple[DurationTable, ...]]) -> None:
    """At a table point the losses are the direct plan's; the direct plan's legs hold the same losses as the
    conveyor planner's own cycle for that pick (its legs joined there, its quadrature), and holding still costs
    the static torque's I²·R20."""
    line, tables = hot
    table = tables[0]
    robot = station_robot(line, line.robots[0])
    plan = direct_plan(robot, float(table.u[1]), float(table.y[1]), losses=True)
    back, ahead = table.losses(table.u[1], table.y[1])
    assert plan.ret_loss is not None and plan.after_loss is not None
    assert np.allclose(back, plan.ret_loss, rtol=1e-12) and np.allclose(ahead, plan.after_loss, rtol=1e-12)
    # the planner's cycle with the product tracked from where the table's leg would leave: the same pick point
    task = dataclasses.replace(robot.at(float(table.u[1])), belt_y0=float(table.y[1] - 0.5 * plan.ret_s))
    whole = plan_conveyor(robot.params, robot.motor, task, options=robot.options)
    assert whole.intercept.pick_y == pytest.approx(float(table.y[1]), abs=1e-6)  # its intercept's tolerance
    q = whole.cycle.quadrature
    energy = q.weights @ winding_loss_20(robot.motor, q.tau)
    # the intercept lands within ~1e-7 m of the table's point: the losses agree to that order, relative
    assert np.allclose(plan.ret_loss + plan.after_loss, energy, rtol=1e-5)
    assert np.all(table.hold_loss[0] > 0.0) and np.allclose(table.hold_loss[0], hold_loss(robot), rtol=1e-12)


def _fast_motor(tmp_path: Path) -> Path:
    """The example motor with a 3 s winding time constant: a run of a minute reaches its periodic state."""
    from importlib import resources

    text = resources.files("delta_pin").joinpath("data/motors/example.toml").read_text(encoding="utf-8")
    path = tmp_path / "fast.toml"
    path.write_text(text.replace("thermal_time_constant = 1200.0", "thermal_time_constant = 3.0"), encoding="utf-8")
    assert MotorParams.from_toml(path).thermal_time_constant == 3.0
    return path


def test_identical_cycles_replay_the_periodic_state(tmp_path: Path) -> None:
    """One robot, regular products 1 s apart, every cycle the same (a constant table): idle, return leg, loaded
    leg. After 60 τ_th of replay the temperature at each cycle's launch is the winding model's periodic state
    for those three pieces, computed on its own; from the steady start the run begins at the equilibrium of its
    mean loss."""
    motor_file = _fast_motor(tmp_path)
    motor = MotorParams.from_toml(motor_file)
    loss_ret, loss_after, hold = np.array([8.0, 3.0, 12.0]), np.array([10.0, 6.0, 15.0]), np.array([2.0, 3.0, 1.0])
    grid = np.ones((2, 2, 3))
    table = DurationTable(np.array([-0.1, 0.1]), np.array([0.0, 0.3]), np.full((2, 2), 0.2), np.full((2, 2), 0.3),
                          0.5, (0.0, 0.3), (grid * loss_ret)[None], (grid * loss_after)[None], hold[None])
    line = Line(robots=(Station(position=1.0, motor=str(motor_file)),))
    line = line.replace(stream=dataclasses.replace(line.stream, rate_per_min=60.0, arrivals="regular", count=200))
    res = simulate_line(line, [table], strategy="first-come")
    assert res.missed == 0
    (w,) = winding_temperatures(line, res, [table])
    a, b = res.attempts[-3], res.attempts[-2]
    idle = b.launch - a.place
    # the same pieces as currents held constant: I = √(p/R20)·G·k_t per motor, the model's own input
    tau = np.sqrt(np.array([hold * idle, loss_ret, loss_after]) / np.array([idle, 0.2, 0.3])[:, None]
                  / motor.winding_resistance) * motor.gear_ratio * motor.torque_constant
    periodic = periodic_temperature(motor, [idle, 0.2, 0.3], tau)
    at_launch = w.temp_c[np.searchsorted(w.t, b.launch - 1e-9)]
    assert np.allclose(w.t[np.searchsorted(w.t, b.launch - 1e-9)], b.launch, atol=1e-9)
    # e^{-60} of the cold start is left; the rest is rounding
    assert np.allclose(at_launch, periodic.temp_c[1], atol=1e-6)
    (s,) = winding_temperatures(line, res, [table], start="steady")
    assert np.allclose(s.temp_c[0], s.steady_c) and s.start == "steady"
    # the periodic state's mean is the equilibrium of the mean loss but for α's coupling of loss and ripple:
    # averaging the model, θ̄ − θ* = α·R_th·cov(p, θ)/(1 − α·R_th·p̄), and |cov| ≤ std(p)·(θ_max − θ_min)/2
    # (p̄ of one period: the run's mean, which s.steady_c is of, adds its first wait and its end)
    h = np.array([idle, 0.2, 0.3])
    p = np.array([hold, loss_ret / 0.2, loss_after / 0.3])
    mean = h @ p / h.sum()
    assert np.allclose(w.mean_loss_w, mean, rtol=0.02)
    std = np.sqrt(h @ (p - mean) ** 2 / h.sum())
    a_r = COPPER_ALPHA * motor.thermal_resistance
    bound = a_r * std * np.ptp(periodic.temp_c, axis=0) / 2 / (1 - a_r * mean)
    gap = np.abs(periodic.mean_temp_c - equilibrium_temperature(motor, mean))
    assert np.all(gap <= bound) and np.all(gap > 0.01 * bound) and np.all(bound < 1.0)
    assert not w.overheats and w.first_over_s is None


@pytest.mark.slow
@pytest.mark.xdist_group("line_windings")
def test_an_overloaded_line_is_reported(hot: tuple[Line, tuple[DurationTable, ...]]) -> None:
    """At 420 products/min the example motors' equilibrium at the run's load lies far above 155 °C (every leg at
    minimum time), so each busy robot overheats though a one-minute run from cold stays near the ambient."""
    line, tables = hot
    line = line.replace(stream=dataclasses.replace(line.stream, rate_per_min=420.0, count=200))
    res = simulate_line(line, tables)
    cold = winding_temperatures(line, res, tables)
    assert all(w.overheats for w in cold) and all(np.all(w.peak_c < 100.0) for w in cold)
    assert cold[0].first_over_s is None and cold[0].binding_motor == int(np.argmax(cold[0].steady_c))
    warm = winding_temperatures(line, res, tables, start="steady")
    assert warm[0].first_over_s == 0.0  # it starts above its limit
    assert warm[0].as_dict()["overheats"] is True


def test_refusals(small_line: Line, real_tables: tuple[DurationTable, ...], tmp_path: Path) -> None:
    res = simulate_line(small_line.replace(stream=dataclasses.replace(small_line.stream, count=20)), real_tables)
    with pytest.raises(InvalidParametersError, match=r"planned with the motors' losses \(build_tables"):
        winding_temperatures(small_line, res, real_tables)
    with pytest.raises(InvalidParametersError, match="start must be one of ambient, steady, got 'warm'"):
        winding_temperatures(small_line, res, real_tables, start="warm")
    with pytest.raises(InvalidParametersError, match="this duration table was planned without the motors' losses"):
        real_tables[0].losses(0.0, 0.0)
    from importlib import resources

    text = resources.files("delta_pin").joinpath("data/motors/example.toml").read_text(encoding="utf-8")
    cold = tmp_path / "no_thermal.toml"
    cold.write_text("\n".join(x for x in text.splitlines() if not x.startswith(("torque_constant",
                    "winding_resistance", "thermal_", "max_winding", "ambient"))), encoding="utf-8")
    line = small_line.replace(robots=(Station(position=1.0, motor=str(cold)),))
    with pytest.raises(InvalidParametersError, match=r"need the motor's thermal data .* of the robot at 1 m has none"):
        build_tables(line, thermal=True)


@pytest.mark.slow
def test_the_losses_on_a_turned_asymmetric_robot_with_friction(small_line: Line) -> None:
    """The same agreement with the planner's own cycle on the shipped asymmetric robot (legs ±5 mm, friction),
    turned for a belt along +x of its frame, to a place on a second belt (the release leg counted too)."""
    from importlib import resources

    asymmetric = str(resources.files("delta_pin").joinpath("data/robots/asymmetric_example.toml"))
    line = small_line.replace(belt=dataclasses.replace(small_line.belt, direction=0.0),
                              robots=(Station(position=1.0, params=asymmetric, place_belt_speed=0.3),))
    robot = station_robot(line, line.robots[0])
    assert robot.params.coulomb_friction != (0.0, 0.0, 0.0)
    y = 0.05
    plan = direct_plan(robot, 0.03, y, losses=True)
    assert plan.ret_loss is not None and plan.after_loss is not None
    task = dataclasses.replace(robot.at(0.03), belt_y0=y - 0.5 * plan.ret_s)
    whole = plan_conveyor(robot.params, robot.motor, task, options=robot.options)
    assert whole.intercept.pick_y == pytest.approx(y, abs=1e-6)
    assert [leg.name for leg in whole.cycle.legs] == ["grip", "pick→place", "release", "place→pick"]
    q = whole.cycle.quadrature
    assert np.allclose(plan.ret_loss + plan.after_loss, q.weights @ winding_loss_20(robot.motor, q.tau), rtol=1e-5)
    assert plan.after_s == pytest.approx(sum(leg.duration for leg in whole.cycle.legs[:3]), rel=1e-9)
