"""
Closed-loop control on the MuJoCo plant
=======================================

The torques of the inverse dynamics are what a perfect robot needs; a real one is driven by a servo loop that
reads encoders, computes a torque at a fixed rate and holds it until the next tick. :func:`delta_pin.run_control`
(``delta-pin control`` on the command line) closes that loop with MuJoCo as the plant: the controller samples the
encoder angles at 1 kHz, its torque is held over the tick and clipped by the motor's torque–speed envelope, and
the plant need not be the controller's model.

This tutorial runs the four controllers — independent-joint PD, PD with gravity compensation, PD with the
planned feed-forward torque and computed torque — on a short thesis trajectory, first on a plant equal to the
model, then on one that is heavier, laid out differently and has friction the model does not know; finally on a
robot of your own, with asymmetric legs and friction, along a planned pick-and-place cycle. It needs the
``mujoco`` extra. Every number printed and drawn is computed when the page is built.
"""

# %%
# The robot, the motor and the reference
# --------------------------------------
# The thesis robot with the example motor (a servo behind a 30:1 gearbox): :meth:`delta_pin.MotorParams.apply_to`
# adds the motor's rotor inertia, reflected through the gearbox, to every arm, so the plant and the controller's
# model both carry it. The reference is the thesis's trajectory 1, a straight line with a trapezoidal speed profile
# (:func:`delta_pin.builtin_trajectory`).

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import delta_pin as dp

motor = dp.MotorParams.example()
robot = motor.apply_to(dp.DeltaParams())
line = dp.builtin_trajectory(1, robot)
print(f"motor: {motor.name}; reflected rotor inertia {motor.reflected_inertia:.4f} kg·m² per arm")
print(f"trajectory 1: {line.duration:.4f} s from {line.joints.p[0]} m to {line.joints.p[-1]} m")

# %%
# Plant = model
# -------------
# :class:`delta_pin.ControlOptions` holds how the loop runs; its defaults are a drive's: 1 kHz, a closed-loop
# bandwidth of 20 Hz with damping 1 (the PD gains follow from the joint-space inertia reflected to the motors at
# the lightest pose, so the requested bandwidth is an upper bound everywhere), 20-bit encoders on the motor
# shafts, MuJoCo stepping at 0.1 ms and the loop running on for 0.25 s after the motion ends. ``"all"`` runs each
# controller from the reference's initial state on the same plant. The shell equivalent::
#
#     delta-pin control --trajectory 1 --controller all -o t1.csv --plot t1.png

options = dp.ControlOptions()
print(f"rate {options.rate_hz:g} Hz, bandwidth {options.bandwidth_hz:g} Hz, damping {options.damping:g}, "
      f"{options.encoder_bits} encoder bits, plant step {options.plant_step:g} s, hold {options.hold:g} s")
ideal = dp.run_control(line, "all", motor, options)


def table(runs: dict[str, dp.ControlRun]) -> None:
    """Print each run's tracking error [m], its peak torque [N·m] and the share of ticks the envelope clipped."""
    print(f"{'controller':>16s} {'max error [m]':>14s} {'RMS error [m]':>14s} {'final [m]':>10s} "
          f"{'peak |τ| [N·m]':>15s} {'clipped':>8s}")
    for name, run in runs.items():
        s = run.summary()
        print(f"{name:>16s} {s['max_error_m']:14.3e} {s['rms_error_m']:14.3e} {s['final_error_m']:10.2e} "
              f"{max(s['peak_torque_Nm']):15.1f} {100 * s['saturated_fraction']:7.1f}%")


table(ideal)

# %%
# PD alone has no model: gravity and the arms' inertia are carried by its error. Gravity compensation removes
# the droop at rest but not the lag while the arms accelerate; the feed-forward of the planned torque and the
# computed torque (the inverse dynamics of the measured state, every tick) leave only what the sampling, the
# encoder counts and MuJoCo's soft loop closures make. The error is the distance between MuJoCo's platform and
# the reference, in metres, on a logarithmic axis.

COLORS = {"pd": "tab:red", "pd-gravity": "tab:orange", "pd-feedforward": "tab:green", "computed-torque": "tab:blue"}


def error_axes(ax: plt.Axes, runs: dict[str, dp.ControlRun], title: str) -> None:
    """Each run's platform error over time, the motion's end marked."""
    for name, run in runs.items():
        ax.semilogy(run.t, np.maximum(run.error, 1e-9), color=COLORS[name], label=name)
    ax.axvline(next(iter(runs.values())).duration, color="grey", ls=":", label="motion ends")
    ax.set(xlabel="t [s]", ylabel="|p − p_ref| [m]", title=title)
    ax.legend(fontsize=8)


fig, ax = plt.subplots(figsize=(7, 4))
error_axes(ax, ideal, "trajectory 1, plant = model")
fig.tight_layout()

# %%
# A plant that is not the model
# -----------------------------
# :class:`delta_pin.PlantSpec` changes the plant only: here its masses are laid out as in the thesis's ADAMS
# model (spheres at the arms' middles and the elbows) while the controller keeps the lumped model, it carries
# 0.5 kg more than the controller believes, and each motor has viscous (0.5 N·m·s/rad) and Coulomb (2 N·m)
# friction at the arm that the controller does not know. MuJoCo applies the friction itself, as joint damping and
# its dry-friction constraint. The shell equivalent::
#
#     delta-pin control --trajectory 1 --controller all --plant-mass-model adams --payload-error 0.5 \
#         --friction 0.5 2 -o t1_mismatch.csv

plant = dp.PlantSpec(mass_model="adams", payload_error=0.5, viscous=0.5, coulomb=2.0)
mismatch = dp.run_control(line, "all", motor, dp.ControlOptions(plant=plant))
table(mismatch)
ratio = {n: mismatch[n].summary()["max_error_m"] / ideal[n].summary()["max_error_m"] for n in ideal}
print("max error with the mismatch / without: " + ", ".join(f"{n} {r:.1f}×" for n, r in ratio.items()))

# %%
# The model-based controllers now carry the unknown payload and friction in their error, which the loop, having
# no integral action, does not remove: the error stays after the motion ends. The right panel shows motor 1's
# torque at the arm, the computed-torque controller's applied torque against PD's and against the planned
# inverse-dynamics torque of the reference for the controller's model.

fig, (ax_err, ax_tau) = plt.subplots(1, 2, figsize=(12, 4))
error_axes(ax_err, mismatch, "trajectory 1, plant: adams, +0.5 kg, friction")
planned = dp.torques(robot, line.joints)
ax_tau.plot(line.t, planned[:, 0], color="black", ls="--", label="planned (model)")
for name in ("pd", "computed-torque"):
    run = mismatch[name]
    ax_tau.step(run.t[:-1], run.tau[:, 0], where="post", color=COLORS[name], label=f"{name}, applied")
ax_tau.set(xlabel="t [s]", ylabel="motor 1 torque at the arm [N·m]", title="torque, motor 1")
ax_tau.legend(fontsize=8)
fig.tight_layout()

# %%
# Your robot on a pick-and-place cycle
# ------------------------------------
# The same loop for a robot that is not the thesis's, from a parameter file: shorter arms, longer forearms, each
# leg a little different (its own arm length, azimuth and encoder offset, as a calibration would find them) and
# friction in every motor, which the controller's model now knows. The computed-torque tick dynamics is written
# leg by leg, so it takes the per-leg geometry and adds the friction at the measured rate.
#
# The reference is a cycle, pick → place → pick (25 mm up, 305 mm across, 25 mm down), planned by
# :func:`delta_pin.plan_cycle` for minimum time within the motor's envelope and played at 0.9 of that speed with
# :class:`delta_pin.TimeScaled`, which leaves the feedback a torque margin; 0.4 kg is carried from pick to place.
# The plant carries 0.2 kg more than the model and more friction. The shell equivalent::
#
#     delta-pin control --cycle --params my_robot.toml --payload 0.4 --controller all --payload-error 0.2 \
#         --friction 0.2 0.5

ROBOT = """\
[robot]
L1 = 0.45                            # arm [m]
L2 = 0.95                            # forearm [m]
RA = 0.17                            # base radius [m]
RB = 0.045                           # platform radius [m]
m1 = 1.6
m2 = 0.55
mp = 0.7
viscous_friction = [0.4, 0.5, 0.3]   # [N·m·s/rad]
coulomb_friction = [1.5, 1.2, 1.8]   # [N·m]

[legs]
L1 = [0.452, 0.448, 0.4505]          # [m]
azimuth_deg = [150.5, 269.6, 30.2]
encoder_offset_deg = [0.3, -0.2, 0.1]
"""

with tempfile.TemporaryDirectory() as scratch:
    robot_file = Path(scratch) / "my_robot.toml"
    robot_file.write_text(ROBOT, encoding="utf-8")
    mine = dp.DeltaParams.from_toml(str(robot_file))
print(f"my robot: symmetric {mine.is_symmetric}, arms {mine.leg_array('L1')} m, "
      f"viscous friction {mine.viscous_friction} N·m·s/rad")

task = dp.CycleTask(pick=(-0.1525, 0.0, -0.75), place=(0.1525, 0.0, -0.75), height=0.025, payload=0.4)
cycle = dp.plan_cycle(mine, motor, task)
reference = dp.TimeScaled(cycle, 0.9)
print(f"minimum cycle time {cycle.cycle_time:.4f} s; played in {reference.duration:.4f} s")
mine_plant = dp.PlantSpec(payload_error=0.2, viscous=0.2, coulomb=0.5)
cycle_runs = dp.run_control(reference, ["pd", "pd-feedforward", "computed-torque"], motor,
                            dp.ControlOptions(plant=mine_plant))
table(cycle_runs)

# %%
# The cycle drives the motors much harder than the thesis line: PD's large error times its gains asks for more
# torque than the envelope gives at that speed, so its commands are clipped (the marks below the error curves),
# while the model-based controllers, whose feedback only corrects what the model misses, stay inside it.

fig, ax = plt.subplots(figsize=(7, 4))
error_axes(ax, cycle_runs, "my robot, cycle at 0.9 of its minimum time")
for name, run in cycle_runs.items():
    clipped = run.saturated.any(axis=1)
    if clipped.any():
        ax.plot(run.t[:-1][clipped], np.full(np.count_nonzero(clipped), 2e-9), "|", color=COLORS[name],
                label=f"{name}: a tick clipped")
ax.legend(fontsize=8)
fig.tight_layout()

# %%
# Where next
# ----------
# - :doc:`../guide/control`: the controllers, the gains and the stability limit of the sampled loop, the
#   encoder and envelope models, the CSV and JSON outputs, the compute per tick.
# - :doc:`../guide/mujoco`: the MJCF model and MuJoCo as a second engine for the inverse dynamics and replays.
# - :doc:`../guide/identification`: identify the masses, rotors and friction from a control log.
# - :doc:`../guide/cycles`: planning the pick-and-place cycle used as the reference.
# - :doc:`../cli` and :doc:`../api/index`: ``delta-pin control``, :func:`delta_pin.run_control`.
