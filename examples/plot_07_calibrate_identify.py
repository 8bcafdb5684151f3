"""
Calibrate and identify a robot from measurements
================================================

A built delta is never its drawing: each leg's lengths, its motor's azimuth and its encoder's zero are off by
millimetres and fractions of a degree, and its masses, rotor inertias and friction are not the catalogue's. Two
steps recover them from measurements, each writing a parameter file every other command takes (``--params``):

1. **kinematic calibration** (``delta-pin calibrate``, :func:`delta_pin.calibrate_kinematics`): each leg's
   geometry and encoder offset from platform positions measured at planned poses (a laser tracker, a camera);
2. **dynamic identification** (``delta-pin identify``, :func:`delta_pin.identify`): the masses, each motor's
   rotor inertia and the motor friction from torques logged along an exciting motion.

Here the measurements are synthesized from a "true" robot that differs from the nominal one, with seeded noise,
so that what the two steps recover can be compared with the truth. Every number printed and drawn is computed
when the page is built.
"""

# %%
# The nominal robot and the truth
# -------------------------------
# The nominal robot is yours, from its drawing: a parameter file with other lengths and masses than the thesis
# robot's, no rotor inertia and no friction. The true robot has every leg off: arm, forearm, base and platform
# radius by up to 1.5 mm, the motor's azimuth and the encoder's zero by up to 0.4°; its arm and platform are
# heavier, each motor has a rotor and friction. :class:`delta_pin.LegGeometry` holds one leg's geometry and
# :meth:`delta_pin.DeltaParams.with_legs` returns a validated robot with them.

import contextlib
import io
import math
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import delta_pin as dp
from delta_pin.calibrate import write_measurements
from delta_pin.cli import main
from delta_pin.identify import motion_from_motors

NOMINAL = """\
[robot]
L1 = 0.45      # arm [m]
L2 = 0.95      # forearm [m]
RA = 0.17      # base radius [m]
RB = 0.045     # platform radius [m]
m1 = 1.6       # arm [kg]
m2 = 0.55      # one forearm rod [kg]
mp = 0.7       # platform [kg]
"""

scratch = tempfile.TemporaryDirectory()
work = Path(scratch.name)
nominal_file = work / "my_robot.toml"
nominal_file.write_text(NOMINAL, encoding="utf-8")
nominal = dp.DeltaParams.from_toml(str(nominal_file))

MM, DEG = 1e-3, math.pi / 180.0
# per leg: ΔL1, ΔL2, ΔRA, ΔRB [m], Δazimuth, Δencoder offset [rad]
LEG_ERRORS = [(1.5 * MM, -1.0 * MM, 0.8 * MM, 0.5 * MM, 0.3 * DEG, 0.4 * DEG),
              (-1.2 * MM, 0.9 * MM, -1.1 * MM, -0.7 * MM, -0.4 * DEG, -0.25 * DEG),
              (0.6 * MM, 1.4 * MM, 0.5 * MM, 0.3 * MM, 0.2 * DEG, 0.35 * DEG)]
true_legs = [dp.LegGeometry(leg.L1 + e[0], leg.L2 + e[1], leg.RA + e[2], leg.RB + e[3], leg.azimuth + e[4],
                            leg.encoder_offset + e[5]) for leg, e in zip(nominal.legs, LEG_ERRORS, strict=True)]
truth = nominal.with_legs(true_legs).replace(
    m1=1.75, mp=0.85,                                        # [kg]
    I_motor=0.11, dI_motor=(0.0, 0.015, -0.01),              # rotors 0.110 / 0.125 / 0.100 kg·m² at the arms
    viscous_friction=(0.5, 0.6, 0.4), coulomb_friction=(1.5, 2.0, 1.2))  # [N·m·s/rad], [N·m]
for i, leg in enumerate(truth.legs, 1):
    print(f"true leg {i}: L1 {leg.L1:.4f} m, L2 {leg.L2:.4f} m, RA {leg.RA:.4f} m, RB {leg.RB:.4f} m, "
          f"azimuth {math.degrees(leg.azimuth):.2f}°, encoder offset {math.degrees(leg.encoder_offset):+.2f}°")

# %%
# Plan the poses to measure
# -------------------------
# :func:`delta_pin.plan_poses` chooses poses inside the effective workspace that make the parameters as visible
# as possible (the largest product of the scaled identification Jacobian's singular values, the O1 index),
# among random candidates. The shell equivalent::
#
#     delta-pin calibrate --plan 30 --params my_robot.toml -o poses.csv

plan = dp.plan_poses(nominal, 30)
print(f"{len(plan.theta)} poses; O1 {plan.o1:.3g}, {plan.gain:.0f}× the median of random sets of as many")

# %%
# Measure them
# ------------
# The robot is commanded to each pose's encoder angles; where its platform really goes is the true robot's
# forward kinematics at its own arm angles (θ = θ_encoder + its encoder offset). A tracker reports that position
# with 20 µm of Gaussian noise per coordinate (seeded). :func:`~delta_pin.calibrate.write_measurements` writes
# the file ``delta-pin calibrate`` reads: the encoder angles [rad] and the measured position [m].

rng = np.random.default_rng(0)
reached = dp.forward_kinematics(truth, truth.arm_angles(plan.theta))
data = dp.Measurements(plan.theta, reached + rng.normal(0.0, 20e-6, reached.shape))
measurements_csv = work / "measurements.csv"
write_measurements(measurements_csv, data)
print("\n".join(measurements_csv.read_text(encoding="utf-8").splitlines()[:3]))

# %%
# Calibrate
# ---------
# The fit has 18 parameters (six per leg) but positions measured in the base frame see 15 of them: a platform
# that only translates feels RA and RB only through RA − RB, so each leg's RB stays at its nominal value and
# its RA carries the difference. Besides the error at the fitted poses (which a fit always makes small), the
# calibration reports two figures it did not choose: each pose predicted by the fit of the others
# (leave-one-out) and the model error the parameters' uncertainty leaves over the workspace (expected).

calibration = dp.calibrate_kinematics(nominal, data)
calibrated = calibration.calibrated
errors = calibration.errors()
print(f"fixed: {', '.join(calibration.identifiability.fixed)}; warnings: {list(calibration.warnings) or 'none'}")
print("RMS error at the measured poses: " + ", ".join(
    f"{label} {errors[f'rms_error_{key}_m'] * 1e6:.1f} µm" for label, key in (
        ("nominal", "before"), ("in-sample", "in_sample"), ("leave-one-out", "leave_one_out"),
        ("expected over the workspace", "expected"))))

# %%
# The command line does the same from the file and writes the calibrated robot as a parameter file with a
# ``[legs]`` table; it is the robot the library found:
#
# .. code-block:: bash
#
#     delta-pin calibrate measurements.csv --params my_robot.toml -o calibrated.toml

calibrated_toml = work / "calibrated.toml"
with contextlib.redirect_stdout(io.StringIO()) as said:
    code = main(["calibrate", str(measurements_csv), "--params", str(nominal_file), "-o", str(calibrated_toml)])
print(said.getvalue().strip().splitlines()[0])
print(f"exit {code}; the file's robot equals the library's: "
      f"{dp.DeltaParams.from_toml(str(calibrated_toml)) == calibrated}")

# %%
# Held out: where the platform goes at poses nobody measured
# ----------------------------------------------------------
# 300 random points of the effective workspace, commanded with the encoder angles the nominal model gives them;
# the error of each model is the distance between where it predicts the platform and where the true robot puts
# it, with no noise: the model's own error.

box = np.array([[nominal.x_min, nominal.y_min, nominal.z_min], [nominal.x_max, nominal.y_max, nominal.z_max]])
points = rng.uniform(box[0], box[1], (4000, 3))
points = points[dp.in_effective_workspace(nominal, points)][:300]
encoder = nominal.encoder_angles(dp.inverse_kinematics(nominal, points))
where = dp.forward_kinematics(truth, truth.arm_angles(encoder))
held_out = {name: np.linalg.norm(dp.forward_kinematics(model, model.arm_angles(encoder)) - where, axis=1)
            for name, model in (("nominal", nominal), ("calibrated", calibrated))}
for name, err in held_out.items():
    print(f"{name:>10s}: RMS {np.sqrt(np.mean(err**2)) * 1e6:8.1f} µm, max {err.max() * 1e6:8.1f} µm "
          f"over {len(err)} held-out poses")

# %%
# Recovered against true
# ----------------------
# Left: each identifiable parameter's change from nominal as estimated, with ±3 standard errors, and the truth
# (for RA the true RA − RB shift, which is what RA carries). Lengths in mm, angles in degrees. Right: the
# held-out errors of the two models.

free = calibration.free
names = [n for n, f in zip(calibration.names, free, strict=True) if f]
true_vector = np.array([[leg.L1, leg.L2, leg.RA - (leg.RB - nom.RB), leg.RB, leg.azimuth, leg.encoder_offset]
                        for leg, nom in zip(truth.legs, nominal.legs, strict=True)]).ravel()
scale = np.array([1e3 if n.split(".")[1] in ("L1", "L2", "RA", "RB") else 1.0 / DEG for n in calibration.names])
change = ((calibration.estimate - calibration.nominal_vector) * scale)[free]
band = (3 * calibration.standard_errors * scale)[free]
true_change = ((true_vector - calibration.nominal_vector) * scale)[free]

fig, (ax_par, ax_err) = plt.subplots(1, 2, figsize=(13, 4.5), gridspec_kw={"width_ratios": [2, 1]})
x = np.arange(len(names))
ax_par.errorbar(x, change, yerr=band, fmt="o", color="tab:blue", capsize=3, label="estimate ± 3 SE")
ax_par.plot(x, true_change, "_", color="tab:red", markersize=14, mew=2, label="truth")
ax_par.axhline(0.0, color="grey", lw=0.5)
ax_par.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
ax_par.set(ylabel="change from nominal [mm or °]", title="kinematic calibration: 15 identifiable parameters")
ax_par.legend(fontsize=8)
bins = np.geomspace(1e-7, 2e-2, 40)
for name, color in (("nominal", "tab:orange"), ("calibrated", "tab:blue")):
    ax_err.hist(held_out[name], bins=bins, color=color, alpha=0.7, label=name)
ax_err.set_xscale("log")
ax_err.set(xlabel="held-out position error [m]", ylabel="poses", title="300 held-out poses")
ax_err.legend(fontsize=8)
fig.tight_layout()

# %%
# Excite the dynamics
# -------------------
# Masses, rotors and friction show in the torques of a motion that moves every motor, fast and in many
# directions. :func:`delta_pin.optimize_excitation` searches a Fourier series in the motor angles (starting and
# ending at rest, inside the workspace, within half the motor's speed and 80 % of its torque envelope) for the
# smallest condition number of the identification's regressor; here with a short search. It is planned on the
# calibrated robot, the best geometry known now. The shell equivalent::
#
#     delta-pin identify --excite --params calibrated.toml --iterations 60 -o excite.csv

search = dp.optimize_excitation(calibrated, iterations=60, seed=0)
excitation = search.excitation
print(f"excitation: {excitation.duration:g} s, condition number {search.start_condition_number:.2f} at the "
      f"start → {search.condition_number:.2f} after {search.evaluations} evaluations")

# %%
# Log the torques
# ---------------
# The drives play the excitation's encoder angles; the true robot's motion follows from its own arm angles, and
# its motor torques are its inverse dynamics with its masses, rotors and friction (:func:`delta_pin.torques`),
# logged every 4 ms with 0.2 N·m of Gaussian noise. The true robot uses the same mass layout (``lumped``) as the
# model identified here, so that the values can be compared one to one (the identification guide shows a model
# identified from the thesis's ADAMS runs, whose layout differs).

t = np.arange(0.0, excitation.duration, 0.004)
model_motion = excitation.evaluate(t)                        # the calibrated model's view of the motion
encoder = calibrated.encoder_angles(model_motion.theta)
true_motion = motion_from_motors(truth, truth.arm_angles(encoder), model_motion.theta_dot, model_motion.theta_ddot)
tau_true = dp.torques(truth, true_motion)
tau_logged = tau_true + rng.normal(0.0, 0.2, tau_true.shape)
print(f"{len(t)} samples; peak |τ| {np.abs(tau_true).max(axis=0).round(1)} N·m")

# %%
# Identify
# --------
# The torques are linear in the inertial parameters; :func:`delta_pin.identify` fits, by weighted least squares
# with physical bounds, the arm and platform masses, each motor's rotor inertia and each motor's viscous and
# Coulomb friction. The rest is fixed by choice at the given robot's values: the geometry (the calibrated one)
# and the forearm rods' mass ``m2`` (a light part, weighed), because a heavier forearm, a lighter platform and a
# rotor move the torques the same way. Samples where a motor turns slower than 0.05 rad/s are left out (Coulomb
# friction is indeterminate at rest). The column z is (identified − true) / standard error: for a right model
# and white noise, a draw of the standard normal distribution.

result = dp.identify(calibrated, model_motion, tau_logged)
true_values = {"m1": truth.m1, "mp": truth.mp,
               **{f"rotor{i + 1}": truth.I_motor + truth.dI_motor[i] for i in range(3)},
               **{f"viscous{i + 1}": truth.viscous_friction[i] for i in range(3)},
               **{f"coulomb{i + 1}": truth.coulomb_friction[i] for i in range(3)}}
nominal_values = {"m1": nominal.m1, "mp": nominal.mp}
print(f"{result.samples} samples used, condition number {result.condition_number:.2f}, "
      f"residual RMS {result.rms.round(3)} N·m per motor")
print(f"{'parameter':>10s} {'nominal':>8s} {'true':>8s} {'identified':>11s} {'± SE':>8s} {'z':>6s}")
for name, value, se in zip(result.names, result.values, result.se, strict=True):
    z = (value - true_values[name]) / se
    print(f"{name:>10s} {nominal_values.get(name, 0.0):8.4f} {true_values[name]:8.4f} {value:11.4f} {se:8.4f} "
          f"{z:+6.2f}")

# %%
# Held out: torques along a motion not used
# ------------------------------------------
# A fast straight line (2 m/s, 20 m/s²) through the workspace: the true robot's torques against those of the
# identified robot (``result.params``, the calibrated geometry with the identified fields) and of the nominal
# dynamics on the same geometry, all without noise.

line = dp.line_trajectory(calibrated, [-0.2, -0.1, -0.95], [0.25, 0.15, -1.1], vmax=2.0, amax=20.0)
line_truth = motion_from_motors(truth, truth.arm_angles(calibrated.encoder_angles(line.joints.theta)),
                                line.joints.theta_dot, line.joints.theta_ddot)
tau_line = dp.torques(truth, line_truth)
predicted = {"identified": dp.torques(result.params, line.joints), "nominal": dp.torques(calibrated, line.joints)}
for name, tau in predicted.items():
    rms = np.sqrt(np.mean((tau - tau_line) ** 2, axis=0))
    print(f"{name:>10s}: RMS error {rms.round(4)} N·m per motor")

# %%
# Left: each identified parameter over its true value, with ±3 standard errors (1 is the truth; the nominal
# robot had no rotor and no friction, and its masses are marked). Right: motor 2's torque along the held-out
# line.

fig, (ax_id, ax_tau) = plt.subplots(1, 2, figsize=(13, 4.5))
ratio = result.values / np.array([true_values[n] for n in result.names])
x = np.arange(len(result.names))
ax_id.errorbar(x, ratio, yerr=3 * result.se / np.array([true_values[n] for n in result.names]), fmt="o",
               capsize=3, label="identified ± 3 SE")
marked = [k for k, n in enumerate(result.names) if n in nominal_values]
ax_id.plot(marked, [nominal_values[result.names[k]] / true_values[result.names[k]] for k in marked], "s",
           color="tab:orange", label="nominal")
ax_id.axhline(1.0, color="tab:red", lw=1, label="truth")
ax_id.set_xticks(x, result.names, rotation=45, ha="right")
ax_id.set(ylabel="value / true value [1]", title="dynamic identification")
ax_id.legend(fontsize=8)
ax_tau.plot(line.t, tau_line[:, 1], color="black", lw=3, alpha=0.4, label="true robot")
ax_tau.plot(line.t, predicted["identified"][:, 1], color="tab:blue", label="identified")
ax_tau.plot(line.t, predicted["nominal"][:, 1], color="tab:orange", ls="--", label="nominal")
ax_tau.set(xlabel="t [s]", ylabel="motor 2 torque [N·m]", title="held-out line")
ax_tau.legend(fontsize=8)
fig.tight_layout()

# %%
# The identified robot as a parameter file
# ----------------------------------------
# :meth:`delta_pin.DeltaParams.to_toml` writes every field, the ``[legs]`` table of the calibration included;
# ``delta-pin identify DATA.csv --params calibrated.toml -o identified.toml`` writes the same from a log file.
# Every command takes it, e.g. ``delta-pin torques --params identified.toml -o torques.csv`` or
# ``delta-pin control --params identified.toml --controller computed-torque``.

identified_toml = work / "identified.toml"
identified_toml.write_text(result.params.to_toml(), encoding="utf-8")
assert dp.DeltaParams.from_toml(str(identified_toml)) == result.params  # the file is the robot, bit for bit
text = identified_toml.read_text(encoding="utf-8").splitlines()
print("\n".join(row for row in text if row.split("=")[0].strip() in ("m1", "mp", "I_motor", "dI_motor",
                                                                           "viscous_friction", "coulomb_friction")))
scratch.cleanup()

# %%
# Where next
# ----------
# - :doc:`../guide/calibration`: the model, identifiability, the accuracy figures and their warnings, robust
#   losses, pose planning and the learned residual for deflection.
# - :doc:`../guide/identification`: the regressor, base parameters, what is fixed by choice, excitation, control
#   logs as data, and the results on the MuJoCo plant and the thesis's ADAMS runs.
# - :doc:`../guide/robot-model`: per-leg geometry, encoder offsets and friction in the parameter file.
# - :doc:`../cli` and :doc:`../api/index`: ``delta-pin calibrate``, ``delta-pin identify``.
