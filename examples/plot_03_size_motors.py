"""
Size motors for a pick-and-place cycle
======================================

A delta's motors are sized by the cycle it must run: pick → place → pick along a smooth path, timed as fast
as the motors' torque–speed envelope allows, or for the least copper losses at a given rate. This tutorial
plans the benchmark cycle (25 mm up, 305 mm across, 25 mm down and back, a 1 kg product from pick to place)
on the thesis robot with the package's example servo, reads the peak and RMS torques against the motor's
ratings, then sizes a motor from a catalogue curve for a different robot, adds jerk and gripper limits,
and plans a stepper with its step schedule. Torques and speeds are at the arms (after the gearbox): N·m,
rad/s.

The jerk-limited timing needs the optional extra ``timing`` (CasADi with IPOPT). Every plan here but the
first (the user guide's benchmark row) uses a coarser grid than the command line's default
(``SolverOptions(n_points=200)`` instead of 1000) to keep the run short; the cycle times move a little.
"""

# %%
# The motor's envelope
# --------------------
# :meth:`MotorParams.example() <delta_pin.MotorParams.example>` is an illustrative 750 W servo on a 30:1
# gearbox (not any product's data). At the arm its envelope is the straight line
# ``|τ| ≤ G·τ_peak·(1 − G·|θ̇|/ω_nl)`` in all four quadrants; its continuous rating is ``G·τ_cont``.

import dataclasses
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import delta_pin as dp
from delta_pin.cycle.timing.rates import rate_report

thesis = dp.DeltaParams()
servo = dp.MotorParams.example()
print(servo.name)
print(f"at the arm: peak {servo.joint_peak_torque:.1f} N·m, continuous {servo.joint_continuous_torque:.1f} N·m, "
      f"no-load speed {servo.joint_no_load_speed:.2f} rad/s")

# %%
# The cycle at minimum time
# -------------------------
# A :class:`~delta_pin.CycleTask` says what to do; :func:`~delta_pin.plan_cycle` times it. In a shell this is
# ``delta-pin cycle --pick -0.1525 0 -0.6 --place 0.1525 0 -0.6 --payload 1 --json``. Minimum time keeps the
# outer motors 1 and 3 at their envelope nearly all the time (margin ≈ 0), so their RMS torque is far above
# the continuous rating: this rate can run in bursts, not all day.

task = dp.CycleTask(pick=(-0.1525, 0.0, -0.6), place=(0.1525, 0.0, -0.6), height=0.025, payload=1.0)
fastest = dp.plan_cycle(thesis, servo, task)
m = fastest.metrics
print(f"cycle time {fastest.cycle_time:.4f} s, {fastest.picks_per_min:.1f} picks/min")
print("peak |τ| [N·m]      ", np.round(m.peak_torque_Nm, 1))
print("RMS τ [N·m]         ", np.round(m.rms_torque_Nm, 1))
print("RMS / continuous    ", np.round(m.rms_ratio, 2))
print("envelope margin     ", np.round(m.envelope_margin, 5))
print(f"copper losses {m.energy_J:.1f} J per cycle")
assert np.all(m.rms_ratio[[0, 2]] > 1.5) and np.all(m.envelope_margin[[0, 2]] < 1e-3)  # what the text says

# %%
# A rate the motors can sustain
# -----------------------------
# Planned for the least copper losses in a fixed, slower cycle time (``--objective energy --cycle-time
# 0.5``), the same motors stay below their continuous rating.

coarse = dp.SolverOptions(n_points=200, n_energy=100)
sustained = dp.plan_cycle(thesis, servo, task, objective="energy", cycle_time=0.5, options=coarse)
print(f"{sustained.cycle_time:.4f} s ({sustained.picks_per_min:.1f} picks/min): "
      f"RMS / continuous {np.round(sustained.metrics.rms_ratio, 2)}, copper losses {sustained.metrics.energy_J:.1f} J")
assert np.all(sustained.metrics.rms_ratio < 1.0)  # what the text says

# %%
# Your robot, your motor's catalogue curve
# ----------------------------------------
# A motor file may give the envelope as a catalogue draws it, peak torque against speed
# (``torque_speed_rpm``, motor side) and the continuous rating likewise. Here an illustrative 400 W servo on
# a 20:1 gearbox, flat to 3000 rpm and falling to its 6000 rpm maximum, drives a smaller robot than the
# thesis's (0.30 m arms, 0.70 m forearms, rotor inertia and motor friction), both written as files. The
# planner solves the piecewise envelope exactly and plans with the friction; the motor's rotor inertia,
# reflected through the gearbox (G²·J), is added to the arms.

scratch = tempfile.TemporaryDirectory()
work = Path(scratch.name)
(work / "my_delta.toml").write_text(
    """\
[robot]
L1 = 0.30
L2 = 0.70
RA = 0.12
RB = 0.04
m1 = 0.9
m2 = 0.22
mp = 0.35
I_motor = 0.004                        # [kg·m²] arm-side hardware; the motor's rotor is added by the planner
viscous_friction = [0.15, 0.15, 0.15]  # [N·m·s/rad]
coulomb_friction = [0.4, 0.4, 0.4]     # [N·m]
""",
    encoding="utf-8",
)
(work / "my_servo.toml").write_text(
    """\
[motor]
name = "my servo: 400 W + 20:1 gearbox (illustrative)"
kind = "servo"
torque_speed_rpm = [[0, 3.8], [3000, 3.8], [4500, 2.9], [6000, 1.6]]   # [rpm, N·m] peak
continuous_torque_speed_rpm = [[0, 1.27], [3000, 1.27], [6000, 0.95]]  # [rpm, N·m]
motor_constant = 0.2       # [N·m/√W]
gear_ratio = 20.0
rotor_inertia = 0.4e-4     # [kg·m²] motor side
""",
    encoding="utf-8",
)
mine = dp.DeltaParams.from_toml(work / "my_delta.toml")
my_servo = dp.MotorParams.from_toml(work / "my_servo.toml")
print("envelope at the arm (rad/s, N·m):", np.round(my_servo.joint_torque_speed, 2).tolist())
print(f"reflected rotor inertia {my_servo.reflected_inertia:.4f} kg·m² per arm")
my_cycle = dp.plan_cycle(mine, my_servo, task, options=coarse)
mm = my_cycle.metrics
print(f"my robot: {my_cycle.cycle_time:.4f} s ({my_cycle.picks_per_min:.1f} picks/min), "
      f"peak {np.round(mm.peak_torque_Nm, 1)} N·m, RMS / continuous {np.round(mm.rms_ratio, 2)}")

# %%
# The torques in the envelope
# ---------------------------
# Each motor's path in the torque–speed plane over the cycle (:meth:`Cycle.sample <delta_pin.Cycle.sample>`,
# every millisecond), inside the peak envelope, against the continuous rating.


def torque_speed_plane(ax: plt.Axes, cycle: dp.Cycle, motor: dp.MotorParams, title: str) -> None:
    """Draw ``cycle``'s (θ̇, τ) paths in ``motor``'s envelope (both signs: four quadrants)."""
    s = cycle.sample()
    speed = np.linspace(0.0, motor.joint_torque_speed[-1, 0], 200)
    for sign in (1, -1):
        ax.plot(sign * speed, motor.available_torque(speed), color="k", lw=1.5,
                label="peak envelope" if sign == 1 else None)
        ax.plot(sign * speed, -motor.available_torque(speed), color="k", lw=1.5)
        ax.plot(sign * speed, motor.continuous_torque_at(speed), color="0.5", ls="--",
                label="continuous rating" if sign == 1 else None)
        ax.plot(sign * speed, -motor.continuous_torque_at(speed), color="0.5", ls="--")
    for leg in range(3):
        ax.plot(s.theta_dot[:, leg], s.tau[:, leg], lw=1.2, label=f"motor {leg + 1}")
    ax.set(xlabel="θ̇ [rad/s]", ylabel="τ [N·m]", title=title)
    ax.legend(fontsize=7, loc="lower left")


fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
torque_speed_plane(axes[0], fastest, servo, f"thesis robot, example servo: {fastest.cycle_time:.4f} s")
torque_speed_plane(axes[1], my_cycle, my_servo, f"my robot, my catalogue servo: {my_cycle.cycle_time:.4f} s")
fig.tight_layout()

# %%
# Jerk and gripper limits
# -----------------------
# A minimum-time plan is bang-bang: the platform acceleration, and with it the torques, jump at its
# switches, which no drive follows and which shakes a product loose. ``CycleTask.max_jerk`` (``--max-jerk``,
# m/s³) limits the platform jerk; the leg is then timed by direct collocation with IPOPT (fewer grid points
# still here: 80, since its cost grows quickly with them). ``max_grip_force`` (``--max-grip-force``, N)
# limits the force that holds the product, ``payload·|a − g|``, on the loaded leg.

jerk_limited = dp.plan_cycle(thesis, servo, dataclasses.replace(task, max_jerk=5000.0),
                             options=dp.SolverOptions(n_points=80, n_energy=50))
bang = jerk_limited.bang_bang
for name, cycle in (("bang-bang", bang), ("--max-jerk 5000", jerk_limited)):
    rates = rate_report(cycle.legs, cycle.mass_model)
    print(f"{name:16s} {cycle.cycle_time:.4f} s, largest acceleration jump {rates['accel_jump_m_s2']:.3g} m/s², "
          f"max jerk between grid points {rates['max_jerk_m_s3']:.0f} m/s³, bounded: {rates['rates_bounded']}")

gentle = dp.plan_cycle(thesis, servo, dataclasses.replace(task, max_grip_force=60.0), options=coarse)
free = dp.plan_cycle(thesis, servo, task, options=coarse)


def grip_force(cycle: dp.Cycle) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and the force [N] holding the product, payload·|a − g|, on the loaded leg (pick → place)."""
    s = cycle.sample(1e-4)
    loaded = s.segment == 0  # the samples of the first leg; the place instant itself starts the return leg
    return s.t[loaded], task.payload * np.linalg.norm(s.a[loaded] + [0.0, 0.0, thesis.g], axis=1)


for name, cycle in (("no grip limit", free), ("--max-grip-force 60", gentle)):
    print(f"{name:20s} {cycle.cycle_time:.4f} s, largest grip force {grip_force(cycle)[1].max():.1f} N")

fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
for cycle, name, style in ((bang, "bang-bang", "-"), (jerk_limited, "--max-jerk 5000", "--")):
    s = cycle.sample(1e-4)
    axes[0].plot(s.t, s.tau[:, 0], ls=style, label=f"motor 1, {name}")
    axes[0].plot(s.t, s.tau[:, 1], ls=style, label=f"motor 2, {name}")
axes[0].set(xlabel="t [s]", ylabel="τ [N·m]", title="torques: bang-bang against jerk-limited")
axes[0].legend(fontsize=7)
for cycle, name in ((free, "no limit"), (gentle, "--max-grip-force 60")):
    axes[1].plot(*grip_force(cycle), label=name)
axes[1].axhline(60.0, color="k", lw=0.8, ls=":", label="the limit")
axes[1].set(xlabel="t [s]", ylabel="grip force [N]", title="the 1 kg product on the pick → place leg")
axes[1].legend(fontsize=7)
fig.tight_layout()

# %%
# A stepper and its step schedule
# -------------------------------
# A stepper loses steps silently when its load exceeds its pull-out torque, so for a motor file with
# ``kind = "stepper"`` the cycle reports where the required torque exceeds ``pull_out_safety`` (0.5 here)
# times the pull-out curve (:attr:`Cycle.step_loss <delta_pin.Cycle.step_loss>`). The packaged illustrative
# stepper (12 N·m, 10:1) at minimum time needs far more than that; planned for least losses in 0.8 s it fits.
# :func:`~delta_pin.pulse_schedule` then gives every STEP/DIR pulse of the three drives (200 steps per
# revolution, 16 microsteps), with the peak pulse rate each drive's STEP input must take. In a shell:
# ``delta-pin steps --objective energy --cycle-time 0.8 --strict -o pulses.csv --json``.

stepper = dp.MotorParams.packaged("stepper")
empty = dataclasses.replace(task, payload=0.0)
rushed = dp.plan_cycle(thesis, stepper, empty, options=coarse)
calm = dp.plan_cycle(thesis, stepper, empty, objective="energy", cycle_time=0.8, options=coarse)
for name, cycle in (("minimum time", rushed), ("energy, 0.8 s", calm)):
    loss = cycle.step_loss
    print(f"{name:14s} {cycle.cycle_time:.4f} s: worst |τ| / (0.5·pull-out) {np.round(loss.worst_ratio, 2)}, "
          f"above 1 for {np.round(100 * loss.time_fraction, 1)} % of the cycle")
assert rushed.step_loss.worst_ratio.max() > 1.5 and calm.step_loss.worst_ratio.max() < 1.0  # the text's claims
pulses = dp.pulse_schedule(calm, steps_per_rev=200, microsteps=16)
print(f"pulses per motor {pulses.pulse_counts.tolist()}, net {pulses.net_counts.tolist()}, "
      f"peak rate {np.round(pulses.peak_pulse_rate_hz / 1e3, 2)} kHz")

fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
for cycle, name, style in ((rushed, "minimum time", "-"), (calm, "energy, 0.8 s", "--")):
    s = cycle.sample()
    ratio = np.abs(s.tau) / (stepper.pull_out_safety * stepper.available_torque(s.theta_dot))
    for leg in (0, 1):
        axes[0].plot(s.t / cycle.cycle_time, ratio[:, leg], ls=style, label=f"motor {leg + 1}, {name}")
axes[0].axhline(1.0, color="k", lw=0.8, ls=":")
axes[0].set(xlabel="fraction of the cycle", ylabel="|τ| / (0.5 · pull-out)", title="step-loss risk above 1")
axes[0].legend(fontsize=7)
for leg in range(3):
    mine_k = pulses.motor == leg
    axes[1].step(pulses.t[mine_k], np.cumsum(pulses.direction[mine_k]), where="post", label=f"motor {leg + 1}")
axes[1].set(xlabel="t [s]", ylabel="drive position [microsteps]", title="STEP/DIR schedule, 0.8 s cycle")
axes[1].legend(fontsize=7)
fig.tight_layout()

scratch.cleanup()

# %%
# Where next
# ----------
# - :doc:`../guide/cycles`: paths, the minimum-time and energy timings, catalogue curves, steppers, jerk and
#   grip limits in full, with the benchmark tables.
# - :doc:`../guide/conveyor`: picking off a moving belt; :doc:`../guide/design`: choosing the robot's
#   lengths and gear ratio for the lowest energy.
# - :doc:`../cli` for ``delta-pin cycle`` and ``steps``; :doc:`../api/index` for the library.
