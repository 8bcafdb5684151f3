"""Closed-loop motion control: the issue's numbers on the MuJoCo plant, and ``delta-pin control``.

Tolerances and why (the bounds are the issue's, the observed values those of this package):

* plant = model (lumped, no friction, 1 kHz, 20-bit encoders): computed-torque and pd-feedforward
  within 5e-5 m on trajectory 1 (observed 4.7e-6 and 4.4e-6 m: the zero-order hold over 1 ms, the
  half-tick lag of the differenced error, the encoder counts); pd at least 10× worse (observed ~1100×:
  gravity and inertia are carried by its tracking error).
* plant ``adams`` + 0.5 kg + friction (0.5 N·m·s/rad, 2 N·m): computed-torque within 5e-4 m on
  trajectory 1 (observed 1.6e-4 m: what the 20 Hz loop leaves of the unmodelled ~15 N·m).
* stability: the error over the last 0.1 s of each run below its maximum while the reference moves
  (no growth; a loop past its limit grows there, see test_control_loop), every state finite.
* holding: a motor 0.1 % below / above the largest static torque of the reference's ticks is refused /
  accepted (the torque computed here by Method B, the check's by Pinocchio: they agree to ~1e-12, far inside
  0.1 %); the message's torque to its 4 printed digits (5e-4 relative).
"""

import json

import numpy as np
import pytest
from helpers import THESIS

from delta_pin import MotorParams, builtin_trajectory, joint_motion, torques
from delta_pin.cli import main
from delta_pin.errors import InfeasibleError
from delta_pin.sim.control_run import ControlOptions, check_plant_holding, run_control
from delta_pin.sim.sampled_loop import PlantSpec
from delta_pin.sim.servo import CONTROLLERS

MOTOR = MotorParams.example()
ROBOT = MOTOR.apply_to(THESIS)
MISMATCH = PlantSpec(mass_model="adams", payload_error=0.5, viscous=0.5, coulomb=2.0)


def _bounded(run) -> bool:
    """No growth: the error of the last 0.1 s stays below its maximum during the motion; all finite."""
    moving = run.error[run.t <= run.duration].max()
    return bool(np.all(np.isfinite(run.error)) and run.error[run.t >= run.t[-1] - 0.1].max() <= moving)


@pytest.mark.slow
def test_tracking_with_the_controllers_model():
    runs = run_control(builtin_trajectory(1, ROBOT), "all", MOTOR)
    err = {name: r.summary()["max_error_m"] for name, r in runs.items()}
    assert err["computed-torque"] <= 5e-5 and err["pd-feedforward"] <= 5e-5
    assert err["pd"] >= 10 * max(err["computed-torque"], err["pd-feedforward"])
    assert err["pd-gravity"] < err["pd"]  # gravity compensation removes the droop, not the inertial lag
    assert runs["computed-torque"].summary()["settling_time_s"] == 0.0  # never leaves 10 µm after the end
    assert all(_bounded(r) for r in runs.values())


def test_computed_torque_with_a_mismatched_plant():
    runs = run_control(builtin_trajectory(1, ROBOT), ["computed-torque", "pd"], MOTOR, ControlOptions(plant=MISMATCH))
    assert runs["computed-torque"].summary()["max_error_m"] <= 5e-4
    assert runs["pd"].summary()["max_error_m"] > 5 * runs["computed-torque"].summary()["max_error_m"]
    assert all(_bounded(r) for r in runs.values())


@pytest.mark.slow
def test_computed_torque_with_a_robot_with_friction_and_asymmetric_legs():
    """A robot whose model has motor friction (0.5 N·m·s/rad, 2 N·m) and per-leg geometry (the shipped example's
    legs, azimuths and offsets): the plant carries it (MuJoCo's damping and dry friction), computed-torque
    compensates it at the measured rate and tracks trajectory 1 as well as on the frictionless symmetric robot
    (within 10 %; observed 4.71e-6 m with friction against 4.72e-6 m without), far better than the same loop
    whose model leaves the plant's friction out (observed 1.46e-4 m)."""
    from helpers import asymmetric_robot

    friction = dict(viscous_friction=(0.5,) * 3, coulomb_friction=(2.0,) * 3)
    robot = MOTOR.apply_to(THESIS.replace(**friction))
    with_friction = run_control(builtin_trajectory(1, robot), "computed-torque", MOTOR)["computed-torque"]
    without = run_control(builtin_trajectory(1, ROBOT), "computed-torque", MOTOR)["computed-torque"]
    unmodelled = run_control(builtin_trajectory(1, ROBOT), "computed-torque", MOTOR,
                             ControlOptions(plant=PlantSpec(viscous=0.5, coulomb=2.0)))["computed-torque"]
    err = with_friction.summary()["max_error_m"]
    assert err <= 1.1 * without.summary()["max_error_m"] and err <= 5e-5
    assert unmodelled.summary()["max_error_m"] >= 10 * err
    legs = asymmetric_robot()  # its own friction, legs ±5 mm, azimuths ±1°, encoder offsets
    runs = run_control(builtin_trajectory(1, MOTOR.apply_to(legs)), ["computed-torque", "pd-gravity"], MOTOR)
    assert runs["computed-torque"].summary()["max_error_m"] <= 5e-5
    assert all(_bounded(r) for r in (with_friction, *runs.values()))


@pytest.mark.parametrize("number", range(1, 9))
@pytest.mark.slow
def test_every_controller_stays_stable_on_every_trajectory(number):
    """With the mismatched plant, at the default gains; the plant at 1e-3 s steps, which changes the errors by
    under 0.1 % (the validation measures it against 1e-4 s) and leaves the question, growth, unchanged."""
    runs = run_control(builtin_trajectory(number, ROBOT), "all", MOTOR,
                       ControlOptions(plant=MISMATCH, timestep=1e-3, log_acceleration=False))
    for name, r in runs.items():
        assert _bounded(r), name
        assert not r.saturated.any(), name  # the thesis trajectories leave the example motor ample margin


@pytest.mark.parametrize("rate", [250.0, 500.0, 2000.0, 4000.0])
@pytest.mark.slow
def test_every_controller_stays_stable_from_250_hz_to_4_khz(rate):
    runs = run_control(builtin_trajectory(1, ROBOT), "all", MOTOR,
                       ControlOptions(rate_hz=rate, plant=MISMATCH, log_acceleration=False))
    for name, r in runs.items():
        assert _bounded(r), (rate, name)
    assert runs["computed-torque"].summary()["max_error_m"] <= 5e-4


def test_pd_saturates_on_the_cycle_where_computed_torque_does_not():
    """The default cycle at 0.9 of its minimum-time speed: the envelope leaves computed-torque and pd-feedforward
    their margin, while pd's and pd-gravity's millimetre errors times their gains ask for more than the motor gives."""
    from delta_pin.cycle.planner import plan_cycle
    from delta_pin.cycle.task import CycleTask
    from delta_pin.sim.time_scaled import TimeScaled

    cycle = TimeScaled(plan_cycle(THESIS, MOTOR, CycleTask((-0.1525, 0, -0.6), (0.1525, 0, -0.6))), 0.9)
    runs = run_control(cycle, "all", MOTOR, ControlOptions(plant=MISMATCH, timestep=1e-3, log_acceleration=False))
    sat = {name: r.summary()["saturated_fraction"] for name, r in runs.items()}
    assert sat["computed-torque"] == 0.0 and sat["pd-feedforward"] == 0.0
    assert sat["pd"] > 0.05 and sat["pd-gravity"] > 0.05
    assert all(_bounded(r) for r in runs.values())
    assert runs["computed-torque"].summary()["max_error_m"] <= 5e-4


# ---------------------------------------------------------------------------- a motor that cannot hold the robot
def _holding_need(robot, reference) -> np.ndarray:
    """The static torques (ticks, 3) [N·m] at the reference's positions, by Method B (virtual work)."""
    zero = np.zeros_like(reference.p)
    return np.abs(torques(robot, joint_motion(robot, reference.p, zero, zero), "virtual_work"))


def _motor_giving(arm_torque: float) -> MotorParams:
    """The example motor with its peak torque set so that G·τ_peak = ``arm_torque`` [N·m]."""
    return MOTOR.replace(peak_torque=arm_torque / MOTOR.gear_ratio, continuous_torque=arm_torque / MOTOR.gear_ratio / 3)


def test_a_motor_too_weak_to_hold_the_platform_is_refused_before_the_loop():
    """Before the fix this ran: 0.67 m error, 100 % of the ticks clipped, no error. The cycle's holding check is
    applied to every tick of the reference, with the plant's payload; the threshold is the largest static
    torque, not a rule of thumb."""
    from delta_pin.sim.tick_reference import tick_reference

    options = ControlOptions()
    motion = builtin_trajectory(1, ROBOT)
    reference = tick_reference(motion, options.period, options.hold)
    need = _holding_need(ROBOT, reference)
    worst = float(need.max())
    assert 10.0 < worst < MOTOR.joint_peak_torque  # the example motor holds it with a margin
    check_plant_holding(reference, _motor_giving(1.001 * worst), options)  # just strong enough: accepted
    with pytest.raises(InfeasibleError, match="too weak to hold the platform against gravity") as info:
        check_plant_holding(reference, _motor_giving(0.999 * worst), options)
    assert info.value.available == pytest.approx(0.999 * worst, rel=1e-12)
    weak = _motor_giving(15.0)
    with pytest.raises(InfeasibleError, match=r"motor 1 .* \(t = 0 s of the reference\): it needs 16\.7\d N·m at "
                                              r"the arm, the envelope gives 15 N·m at standstill") as info:
        run_control(motion, "all", weak)
    first = np.argmax((need >= 15.0).any(axis=1))
    assert first == 0 and info.value.required == pytest.approx(need[first, 0], rel=1e-9)
    # the plant, not only the model: a payload error the motor cannot carry is refused, naming the payload
    heavy = ControlOptions(plant=PlantSpec(payload_error=2.0))
    with pytest.raises(InfeasibleError, match="with a 2 kg payload"):
        check_plant_holding(reference, _motor_giving(1.001 * worst), heavy)


def test_control_command_refuses_a_motor_too_weak_to_hold_the_platform(tmp_path, capsys):
    motor = tmp_path / "weak.toml"
    motor.write_text("peak_torque = 0.5\ncontinuous_torque = 0.3\nno_load_speed_rpm = 5000\nmotor_constant = 0.35\n"
                     "gear_ratio = 30\nrotor_inertia = 1.3e-4\n", encoding="utf-8")
    out = tmp_path / "t.csv"
    assert main(["control", "--trajectory", "1", "--controller", "all", "--motor", str(motor), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "motor 1 is too weak to hold the platform" in err[0], err
    assert "it needs 16.77 N·m at the arm, the envelope gives 15 N·m at standstill" in err[0]
    assert not out.exists()


# ---------------------------------------------------------------------------- the command
def test_control_command_csv_json_and_plot(tmp_path, capsys):
    out, png = tmp_path / "t1.csv", tmp_path / "t1.png"
    assert main(["control", "--trajectory", "1", "--controller", "all", "-o", str(out), "--plot", str(png),
                 "--json", "--hold", "0.1"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["controllers"]) == set(CONTROLLERS)
    for r in summary["controllers"].values():
        assert {"max_error_m", "rms_error_m", "final_error_m", "settling_time_s", "peak_torque_Nm", "rms_torque_Nm",
                "saturated_fraction", "step_time_us"} <= set(r)
        assert len(r["peak_torque_Nm"]) == 3 and r["step_time_us"] > 0
    header = out.read_text().splitlines()[0].split(",")
    assert header[:7] == ["t_s", "x_ref_m", "y_ref_m", "z_ref_m", "motor_ref1_rad", "motor_ref2_rad",
                          "motor_ref3_rad"]
    assert "computed-torque_ax_m_s2" in header and "pd_tau_cmd3_Nm" in header and len(header) == 7 + 4 * 18
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    col = {name: k for k, name in enumerate(header)}
    err = np.hypot(np.hypot(data[:, col["computed-torque_x_m"]] - data[:, col["x_ref_m"]],
                            data[:, col["computed-torque_y_m"]] - data[:, col["y_ref_m"]]),
                   data[:, col["computed-torque_z_m"]] - data[:, col["z_ref_m"]])
    # the JSON's maximum also sees the run's last state, which has no row (no torque follows it)
    assert err.max() <= summary["controllers"]["computed-torque"]["max_error_m"] * (1 + 1e-12)
    assert np.allclose(np.diff(data[:, 0]), 1e-3)
    assert png.stat().st_size > 20_000


def test_control_command_table_for_one_controller(tmp_path, capsys):
    out = tmp_path / "c.csv"
    assert main(["control", "--trajectory", "5", "--controller", "pd", "-o", str(out), "--timestep", "1e-3",
                 "--hold", "0.05"]) == 0
    text = capsys.readouterr().out
    assert "trajectory 5" in text and text.splitlines()[2].startswith("pd ")
    assert out.read_text().splitlines()[0].split(",")[7:10] == ["x_m", "y_m", "z_m"]


@pytest.mark.parametrize("args, fragment", [
    (["--trajectory", "1", "--rate", "0"], "--rate must lie in (0, 1e+06] Hz, got 0 Hz"),
    (["--trajectory", "1", "--rate", "-100"], "--rate must lie in (0, 1e+06] Hz, got -100 Hz"),
    (["--trajectory", "1", "--bandwidth", "600"], "below half the controller rate"),
    (["--trajectory", "1", "--bandwidth", "40", "--rate", "250"], "largest stable bandwidth"),
    (["--trajectory", "1", "--friction", "-0.5", "2"], "--friction VISCOUS must lie in [0, 1e+06] N·m·s/rad"),
    (["--trajectory", "1", "--friction", "0.5", "-2"], "--friction COULOMB must lie in [0, 1e+06] N·m"),
    (["--trajectory", "1", "--controller", "pid"], "invalid choice: 'pid'"),
    (["--cycle", "--payload", "100"], "too weak to hold"),
    (["--cycle", "--rate-fraction", "1.5"], "--rate-fraction must lie in (0, 1], got 1.5"),
    (["--trajectory", "9"], "trajectory"),
    (["--trajectory", "1", "--payload", "1"], "--payload applies only to --cycle"),
    ([], "give one of --trajectory N or --cycle"),
    (["--trajectory", "1", "--cycle"], "give one of --trajectory N or --cycle"),
    (["--trajectory", "1", "--encoder-bits", "0"], "--encoder-bits"),
    (["--trajectory", "1", "--payload-error", "-1"], "negative"),
    (["--trajectory", "1", "--timestep", "5e-324"], "plant steps per controller tick"),
])
def test_control_command_bad_input(tmp_path, capsys, args, fragment):
    """Exit 2, one line on stderr naming the problem, no file left behind."""
    out = tmp_path / "bad.csv"
    argv = ["control", *args, "-o", str(out)]
    if "--controller" not in args:
        argv += ["--controller", "computed-torque"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_control_command_leaves_no_csv_when_the_plot_cannot_be_written(tmp_path, capsys):
    out = tmp_path / "t.csv"
    assert main(["control", "--trajectory", "1", "--controller", "pd", "-o", str(out), "--plot",
                 str(tmp_path / "missing" / "t.png"), "--timestep", "1e-3", "--hold", "0.02"]) == 2
    assert "no such directory" in capsys.readouterr().err and not out.exists()  # refused before computing
