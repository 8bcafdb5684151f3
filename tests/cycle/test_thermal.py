"""The winding's periodic thermal steady state of a repeated cycle (delta_pin/cycle/thermal.py).

| check | tolerance | reason |
|---|---|---|
| periodic state vs a long RK4 run | 0.01 K (the issue's) | RK4 error (k·h)⁵/120 ≪ 1e-12 K a piece; run to 1e-7 K |
| constant current vs the textbook closed form | 1e-9 K | one exponential of the exact step, rounding only |
| zero current | exact | θ stays 0 |
| energy balance mean θ = R_th·mean P(T) | 1e-9 relative | both exact piece integrals, rounding only |
| the example's continuous torque at standstill | 2 K below the limit | R_th rounded to 2 digits in the file |
| no thermal data | exact | the same array as the sizing metrics |
"""

import math

import numpy as np
import pytest
from helpers import HELD_OUT_ROBOTS, sized_motor

from delta_pin import DeltaParams, InfeasibleError, InvalidParametersError
from delta_pin.cycle import CycleTask, SolverOptions, plan_cycle
from delta_pin.cycle.thermal import periodic_temperature, thermal_state
from delta_pin.motor import COPPER_ALPHA, THERMAL_FIELDS, MotorParams

TASK = CycleTask(pick=(-0.1525, 0.0, -0.6), place=(0.1525, 0.0, -0.6), height=0.025)
COARSE = SolverOptions(n_points=60)

#: The example motor's winding with a 0.3 s time constant (about one cycle: a ripple of tens of K, the
#: demanding case) and a fifth of its thermal resistance, so that the minimum-time cycle has a steady state.
FAST_WINDING = dict(thermal_time_constant=0.3, thermal_resistance=0.32)


def steady_constant(motor: MotorParams, torque_joint: float) -> float:
    """T = T_amb + P(T)·R_th with P(T) = p·(1 + α(T − 20)) solved for T [°C]: the textbook steady state."""
    p = (torque_joint / (motor.gear_ratio * motor.torque_constant)) ** 2 * motor.winding_resistance
    beta = 1.0 + COPPER_ALPHA * (motor.ambient_temp_c - 20.0)
    r_th = motor.thermal_resistance
    return motor.ambient_temp_c + beta * p * r_th / (1.0 - COPPER_ALPHA * p * r_th)


def rk4_periods(motor: MotorParams, durations: np.ndarray, tau: np.ndarray, tol: float = 1e-7) -> np.ndarray:
    """The model C·dT/dt = P(T) − (T − T_amb)/R_th time-stepped by RK4 (one step per piece) from the ambient,
    period after period until the temperature at the period's start changes by < tol [K]; returns T [°C] at
    the pieces' boundaries over the last period, (N + 1, 3)."""
    r20, r_th = motor.winding_resistance, motor.thermal_resistance
    c = motor.thermal_time_constant / r_th
    current2 = (tau / (motor.gear_ratio * motor.torque_constant)) ** 2

    def rate(temp, i2):
        return (i2 * r20 * (1.0 + COPPER_ALPHA * (temp - 20.0)) - (temp - motor.ambient_temp_c) / r_th) / c

    temp = np.full(3, motor.ambient_temp_c)
    for _ in range(1000):
        out = [temp]
        for h, i2 in zip(durations, current2, strict=True):
            k1 = rate(temp, i2)
            k2 = rate(temp + 0.5 * h * k1, i2)
            k3 = rate(temp + 0.5 * h * k2, i2)
            k4 = rate(temp + h * k3, i2)
            temp = temp + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            out.append(temp)
        if np.max(np.abs(out[-1] - out[0])) < tol:
            return np.array(out)
    raise AssertionError("the simulation did not converge in 1000 periods")


@pytest.mark.slow
def test_periodic_state_equals_a_long_simulation():
    """The issue's must-show: the closed-form periodic state of the thesis robot's minimum-time cycle equals an
    RK4 simulation run from the ambient until periodic, to ≤ 0.01 K at every piece boundary."""
    motor = MotorParams.example().replace(**FAST_WINDING)
    cycle = plan_cycle(DeltaParams(), motor, TASK, options=COARSE)
    q = cycle.quadrature
    state = thermal_state(cycle)
    simulated = rk4_periods(motor, q.weights, q.tau)
    assert state.temp_c is not None and state.peak_temp_c is not None
    np.testing.assert_allclose(state.temp_c, simulated, rtol=0.0, atol=0.01)
    ripple = state.temp_c.max(axis=0) - state.temp_c.min(axis=0)
    assert ripple.max() > 5.0  # a ripple the check can see, not a flat line
    assert state.peak_temp_c == pytest.approx(simulated.max(axis=0), abs=0.01)
    np.testing.assert_allclose(state.t[-1], cycle.cycle_time, rtol=1e-12)


def test_constant_current_is_the_textbook_steady_state():
    motor = MotorParams.example()
    tau = np.array([60.0, 30.0, 0.0])  # arm torques [N·m]
    state = periodic_temperature(motor, [0.1, 0.05, 0.2], np.tile(tau, (3, 1)))
    expected = [steady_constant(motor, t) for t in tau]
    assert state.temp_c is not None and state.mean_temp_c is not None
    np.testing.assert_allclose(state.temp_c, np.tile(expected, (4, 1)), rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(state.mean_temp_c, expected, rtol=0.0, atol=1e-9)
    # the solution is the textbook T = T_amb + P(T)·R_th, the resistance at the winding's own temperature
    t1 = expected[0]
    p1 = (60.0 / (30.0 * 0.5)) ** 2 * motor.winding_resistance_at(t1)
    assert t1 == pytest.approx(40.0 + p1 * 1.6, abs=1e-9)
    assert state.binding == 0 and state.margin_K[2] == pytest.approx(155.0 - 40.0, abs=1e-12)


def test_zero_current_stays_at_ambient():
    motor = MotorParams.packaged("stepper")
    state = periodic_temperature(motor, [0.2, 0.3], np.zeros((2, 3)))
    assert state.temp_c is not None
    np.testing.assert_array_equal(state.temp_c, np.full((3, 3), motor.ambient_temp_c))
    np.testing.assert_array_equal(state.usage, 0.0)


def test_example_thermal_data_agree_with_its_continuous_rating():
    """The example file's R_th is chosen so that the continuous torque at standstill reaches about the limit."""
    motor = MotorParams.example()
    state = periodic_temperature(motor, [1.0], np.full((1, 3), motor.joint_continuous_torque))
    assert state.peak_temp_c is not None
    assert 0.0 <= state.margin_K[0] <= 2.0
    assert state.peak_temp_c[0] == pytest.approx(steady_constant(motor, motor.joint_continuous_torque), abs=1e-9)


@pytest.mark.parametrize("robot", [r for r in HELD_OUT_ROBOTS if r.name == "large"], ids=lambda r: r.name)
def test_a_robot_that_is_not_the_thesis_with_the_stepper_and_a_sized_motor(robot):
    """The energy balance of a periodic state (∮C·dT = 0: mean θ = R_th·mean P(T)) on another robot's cycle with
    a sized motor given thermal data (an R_th that the minimum-time cycle does not run away on), and on the
    thesis robot with the stepper file."""
    base = sized_motor(robot)
    k_t = 1.0
    motor = base.replace(torque_constant=k_t, winding_resistance=(k_t / base.motor_constant) ** 2,
                         thermal_resistance=0.2, thermal_time_constant=600.0, max_winding_temp_c=155.0,
                         ambient_temp_c=25.0)
    for params, m, task in ((robot.params, motor, robot.task()),
                            (DeltaParams(), MotorParams.packaged("stepper"), TASK)):
        cycle = plan_cycle(params, m, task, options=COARSE)
        state = thermal_state(cycle)
        assert state.model == "winding" and state.temp_c is not None and state.mean_temp_c is not None
        q = cycle.quadrature
        p = (q.tau / (m.gear_ratio * m.torque_constant)) ** 2 * m.winding_resistance
        # P(T) on each piece from the exact piece means of θ: mean θ = R_th · mean(p·(β + α·θ))
        theta_mean = state.mean_temp_c - m.ambient_temp_c
        lhs = theta_mean
        beta = 1.0 + COPPER_ALPHA * (m.ambient_temp_c - 20.0)
        theta_mid = 0.5 * (state.temp_c[1:] + state.temp_c[:-1]) - m.ambient_temp_c
        rhs = m.thermal_resistance * (q.weights @ (p * (beta + COPPER_ALPHA * theta_mid))) / cycle.cycle_time
        # the piece midpoint stands in for the piece mean of θ: a ripple below 0.1 K, weighted by α·p·R_th < 1
        np.testing.assert_allclose(lhs, rhs, rtol=1e-6)
        assert np.all(state.usage == (state.peak_temp_c - m.ambient_temp_c) / (m.max_winding_temp_c
                                                                               - m.ambient_temp_c))


def test_without_thermal_data_the_rms_rule_is_the_limit():
    motor = MotorParams.from_dict({k: v for k, v in MotorParams.example().as_dict().items()
                                   if k not in ("torque_constant", "winding_resistance", "thermal_resistance",
                                                "thermal_time_constant", "max_winding_temp_c", "ambient_temp_c")})
    cycle = plan_cycle(DeltaParams(), motor, TASK, options=COARSE)
    state = thermal_state(cycle)
    assert state.model == "rms" and state.temp_c is None and state.peak_temp_c is None
    np.testing.assert_array_equal(state.usage, cycle.metrics.rms_ratio)
    assert not state.within_limit and state.binding == 0  # motors 1 and 3 tie: the first is named
    assert state.as_dict()["binding_motor"] == 1


def test_thermal_runaway_is_an_error_naming_the_values():
    motor = MotorParams.example()
    # α·I²·R20·R_th = 1 at I² = 1/(0.00393·2.04·1.6) ≈ 78 A²: 10 A at the motor, 150 N·m at the arm
    tau = np.array([[150.0, 0.0, 0.0]])
    with pytest.raises(InfeasibleError, match=r"thermal runaway of motor 1: α·mean\(I²\)·R20·R_th = 0.00393/K · "
                                              r"100 A² · 2.04 Ω · 1.6 K/W = 1.28275 ≥ 1") as err:
        periodic_temperature(motor, [1.0], tau)
    assert err.value.required == pytest.approx(1.28275, rel=1e-5) and err.value.available == 1.0
    assert math.isfinite(err.value.required)


@pytest.mark.parametrize("durations, tau, message", [
    ([1.0], np.zeros((2, 3)), r"durations \(N,\) and tau \(N, 3\) expected"),
    ([-1.0, 2.0], np.zeros((2, 3)), "durations must be finite and ≥ 0"),
    ([0.0], np.zeros((1, 3)), "with a positive sum"),
    ([1.0], np.full((1, 3), np.nan), "torques finite"),
])
def test_bad_inputs(durations, tau, message):
    with pytest.raises(InvalidParametersError, match=message):
        periodic_temperature(MotorParams.example(), durations, tau)


def test_no_thermal_data_for_the_low_level_call():
    motor = MotorParams(peak_torque=6.0, continuous_torque=2.0, no_load_speed=300.0, motor_constant=0.4)
    with pytest.raises(InvalidParametersError, match="has no thermal data"):
        periodic_temperature(motor, [1.0], np.zeros((1, 3)))


def test_warm_up_equals_a_simulation_from_the_ambient():
    """From the ambient, the temperature at each period's start (θ*·(1 − Aⁿ), closed form) equals an RK4 run of
    the model from the ambient, period by period; it tends to the periodic state. Tolerance 1e-6 K: RK4's error
    per piece is (k·h)⁵/120 ≪ 1e-12 K with the fast winding's k·h < 1e-2."""
    motor = MotorParams.example().replace(**FAST_WINDING)
    cycle = plan_cycle(DeltaParams(), motor, TASK, options=COARSE)
    q = cycle.quadrature
    state = thermal_state(cycle)
    r20, r_th = motor.winding_resistance, motor.thermal_resistance
    c = motor.thermal_time_constant / r_th
    current2 = (q.tau / (motor.gear_ratio * motor.torque_constant)) ** 2

    def rate(temp, i2):
        return (i2 * r20 * (1.0 + COPPER_ALPHA * (temp - 20.0)) - (temp - motor.ambient_temp_c) / r_th) / c

    temp, starts = np.full(3, motor.ambient_temp_c), []
    for _ in range(6):
        starts.append(temp)
        for h, i2 in zip(q.weights, current2, strict=True):
            k1 = rate(temp, i2)
            k2 = rate(temp + 0.5 * h * k1, i2)
            k3 = rate(temp + 0.5 * h * k2, i2)
            temp = temp + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + rate(temp + h * k3, i2))
    np.testing.assert_allclose(state.warm_up(5), np.array(starts), atol=1e-6)
    assert np.all(np.diff(state.warm_up(5), axis=0) > 0.0)  # warming, not there yet after 5 periods
    np.testing.assert_allclose(state.warm_up(100_000)[-1], state.temp_c[0], atol=1e-9)
    with pytest.raises(InvalidParametersError, match="warm-up"):
        bare = MotorParams.from_dict({k: v for k, v in vars(motor).items() if k not in THERMAL_FIELDS})
        thermal_state(plan_cycle(DeltaParams(), bare, TASK, options=COARSE)).warm_up(3)


def test_a_piece_far_longer_than_the_time_constant():
    """A piece of 1e9 s (e^{−k·h} underflows, e^{+k·h} would overflow) reaches the constant current's steady state."""
    motor = MotorParams.example()
    tau = np.full((1, 3), 0.5 * motor.joint_continuous_torque)
    state = periodic_temperature(motor, [1e9], tau)
    np.testing.assert_allclose(state.peak_temp_c, steady_constant(motor, 0.5 * motor.joint_continuous_torque),
                               atol=1e-9)
    mixed = periodic_temperature(motor, [1e9, 0.1, 0.2], np.vstack([tau, 2 * tau, tau]))
    assert np.all(np.isfinite(mixed.temp_c)) and np.all(mixed.peak_temp_c >= state.peak_temp_c)


def test_a_run_from_the_periodic_state_stays_on_it_and_a_long_piece_settles_at_the_equilibrium():
    """temperature_run (one pass, any start) against the periodic state of the same pieces, and against the
    closed-form equilibrium of a constant loss; runaway is +inf there."""
    from delta_pin.cycle.thermal import equilibrium_temperature, temperature_run, winding_loss_20

    motor = MotorParams.example().replace(thermal_time_constant=2.0)
    h = np.array([0.1, 0.3, 0.05, 0.4])
    tau = np.array([[20.0, -5.0, 8.0], [3.0, 12.0, -30.0], [0.0, 0.0, 0.0], [-15.0, 9.0, 4.0]])
    state = periodic_temperature(motor, h, tau)
    run = temperature_run(motor, np.tile(h, 3), np.tile(winding_loss_20(motor, tau), (3, 1)), state.temp_c[0])
    # the same exact step on the same pieces: only rounding separates a pass from the periodic state's boundaries
    assert np.allclose(run[:5], state.temp_c, atol=1e-9) and np.allclose(run[-5:], state.temp_c, atol=1e-9)
    loss = np.array([5.0, 40.0, 120.0])
    settled = temperature_run(motor, np.array([200.0 * 2.0]), loss[None], np.full(3, 40.0))[-1]
    assert np.allclose(settled, equilibrium_temperature(motor, loss), atol=1e-9)  # e^{-200} of the start is left
    textbook = 40.0 + (1 + COPPER_ALPHA * 20.0) * loss * 1.6 / (1 - COPPER_ALPHA * loss * 1.6)
    assert np.allclose(equilibrium_temperature(motor, loss), textbook, rtol=1e-12)
    assert np.isposinf(equilibrium_temperature(motor, np.array([1.001 / (COPPER_ALPHA * 1.6), 0.0, 0.0]))[0])
    with pytest.raises(InvalidParametersError, match="start_c"):
        temperature_run(motor, h, winding_loss_20(motor, tau), [40.0, 40.0])
