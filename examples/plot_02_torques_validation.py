"""
Torques along a motion, and how they are validated
==================================================

The motor torques a delta needs along a motion come from three independent routes in ``delta_pin``:
Pinocchio's recursive Newton–Euler algorithm on the open chains with the loop closures as constraints, and
the thesis's two hand-derived methods, Lagrange's equations with multipliers (Method A) and virtual work
(Method B). This tutorial computes them along one of the thesis's trajectories, compares them with each
other, with the thesis's ADAMS curves and with MuJoCo as a second engine, replays them in forward
dynamics, and then does the same for a robot that is not the thesis's. Torques are in N·m at the arms;
τ > 0 drives the arm down.

This is a small part of the validation run, ``delta-pin validate --out validation`` in a shell (all eight
trajectories, every mass model, the stability and control sections), whose report the :doc:`../validation`
page shows. MuJoCo is the optional extra ``mujoco``.
"""

# %%
# A thesis trajectory
# -------------------
# Trajectory 1 of the thesis is a straight line with a trapezoidal speed profile (LSPB: constant
# acceleration, cruise, constant deceleration) at up to 2 m/s and 40 m/s² on the thesis robot (the
# defaults of :class:`~delta_pin.DeltaParams`). :func:`~delta_pin.builtin_trajectory` samples it every
# millisecond, switch times included, with every joint's motion consistent with the closures.

import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import delta_pin as dp
from delta_pin.analysis.adams import compare_to_adams
from delta_pin.cli import main

thesis = dp.DeltaParams()
row = dp.thesis_trajectory(1)
t1 = dp.builtin_trajectory(1)
print(f"from {row.start} m to {row.end} m, {row.length:.4f} m, vmax {row.vmax} m/s, amax {row.amax} m/s²")
print(f"{t1.duration:.4f} s, {t1.t.size} samples, switch times {np.round(t1.switch_times, 4)} s")

# %%
# Three routes to the torques
# ---------------------------
# :func:`~delta_pin.torques` takes the joint motion and a method (:data:`~delta_pin.METHODS`). Methods A
# and B are the thesis's ``lumped`` mass model by construction (each forearm's mass split between its
# ends), so Pinocchio runs on that model here too. On the same motion they agree to rounding error.

tau = {method: dp.torques(thesis, t1.joints, method, "lumped") for method in dp.METHODS}
peak = np.max(np.abs(tau["pinocchio"]))
print(f"peak |τ| {peak:.2f} N·m")
for method in ("lagrange", "virtual_work"):
    gap = np.max(np.abs(tau[method] - tau["pinocchio"])) / peak
    print(f"max |τ_{method} − τ_pinocchio| / peak = {gap:.1e}")
    assert gap < 1e-12  # rounding error, as the text says (κ·ε with a modest condition number κ)

# %%
# Mass models
# -----------
# The URDF can carry three mass models (:data:`~delta_pin.MASS_MODELS`): ``lumped`` (the thesis's Methods
# A and B), ``distributed`` (each forearm's two rods with their inertia) and ``adams`` (the point masses of
# the thesis's ADAMS model). Only Pinocchio's route takes all three; here is how much they differ.

by_model = {mass_model: dp.torques(thesis, t1.joints, "pinocchio", mass_model) for mass_model in dp.MASS_MODELS}
for mass_model, values in by_model.items():
    rms = np.sqrt(np.mean(values**2, axis=0))
    print(f"{mass_model:12s} peak {np.round(np.max(np.abs(values), axis=0), 2)} N·m, RMS {np.round(rms, 2)} N·m")

# %%
# Against ADAMS
# -------------
# The thesis simulated the same trajectories in the commercial multibody program ADAMS; its torques ship
# with the package (:func:`~delta_pin.thesis_adams`). ADAMS shows spikes a few samples long at every
# acceleration switch, so the comparison (:func:`delta_pin.analysis.adams.compare_to_adams`) evaluates the
# model at ADAMS's own sample times and leaves out 10 ADAMS samples on each side of each switch. With the
# ADAMS model's own mass layout (``adams``) the difference is smaller than with the thesis's ``lumped`` one.

comparison = {mass_model: compare_to_adams(thesis, 1, mass_model) for mass_model in ("lumped", "adams")}
for mass_model, c in comparison.items():
    print(f"{mass_model:7s} RMS |τ − τ_ADAMS| per motor {np.round(c.rms, 3)} N·m, max {np.round(c.max, 3)} N·m "
          f"over {int(c.smooth.sum())} of {c.t.size} ADAMS samples")
assert np.all(comparison["adams"].rms < comparison["lumped"].rms)  # what the text says

fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), sharex=True)
for leg, ax in enumerate(axes):
    c = comparison["adams"]
    ax.plot(c.t, c.adams[:, leg], color="k", lw=2.5, label="ADAMS (thesis)")
    ax.plot(c.t, comparison["lumped"].model[:, leg], color="tab:blue", lw=1, label="Pinocchio, lumped")
    ax.plot(c.t, c.model[:, leg], color="tab:orange", lw=1, ls="--", label="Pinocchio, adams layout")
    # the windows around the switches that the comparison leaves out
    ax.fill_between(c.t, 0, 1, where=~c.smooth, color="0.85", transform=ax.get_xaxis_transform(), lw=0)
    ax.set(title=f"motor {leg + 1}", xlabel="t [s]")
axes[0].set_ylabel("τ [N·m]")
axes[0].legend(fontsize=7)
fig.suptitle("thesis trajectory 1: torques against ADAMS (grey: excluded around the switches)")
fig.tight_layout()

# %%
# Against MuJoCo
# --------------
# MuJoCo is an independent engine (its own model compiler and algorithms). With its loop equalities
# disabled, its inverse dynamics at the closed-form q, q̇, q̈ gives the open-chain forces; the closure
# forces follow from its constraint Jacobians, and the motor torques from them
# (:func:`~delta_pin.inverse_agreement`). They equal Pinocchio's to rounding error for every mass model.

for mass_model in dp.MASS_MODELS:
    agreement = dp.inverse_agreement(thesis, t1, mass_model)
    print(f"{mass_model:12s} max |τ_MuJoCo − τ_Pinocchio| = {agreement['max_Nm']:.1e} N·m "
          f"({agreement['rel']:.1e} of the peak {agreement['peak_Nm']:.2f} N·m)")
    assert agreement["rel"] < 1e-12  # rounding error, as the text says (the validation's bound is 1e-9)

# %%
# Forward dynamics: the torques move the robot along the motion
# -------------------------------------------------------------
# An inverse model can be wrong in ways that still agree with another. The replay
# (:func:`~delta_pin.replay`) drives Pinocchio's closed-loop forward dynamics with the computed torques,
# open loop from the exact initial state (RK4, steps aligned to the acceleration switches); the platform
# must end where the motion was planned to end.

run = dp.replay(thesis, t1, "distributed")
print(f"{run.steps} steps; end error {run.end_error:.1e} m, largest error {run.max_error:.1e} m, "
      f"closure violation ≤ {np.max(run.constraint_violation):.1e} m")
assert run.end_error < 1e-6  # the validation run's bound for the open-loop replays

# %%
# A robot that is not the thesis's
# --------------------------------
# Nothing above is specific to the thesis robot. Here is an illustrative robot of the size of an ABB
# IRB 360-1/1600 (0.524 m arms, 1.244 m forearms; the masses are guesses, not ABB's), with a 1 kg gripper
# carried at the platform, rotor inertia, friction and one arm 3 mm long, written as a parameter file.
# The command line computes its torques by all three methods along a line (in a shell: ``delta-pin torques
# --params big_delta.toml --start -0.4 0 -0.9 --end 0.4 0.2 -1.1 --vmax 3 --amax 30 --methods
# pinocchio,lagrange,virtual_work -o big.csv``); its CSV has the platform, the motor angles and each
# method's torques.

scratch = tempfile.TemporaryDirectory()
work = Path(scratch.name)
def delta_pin_command(*args: str) -> int:
    """Run ``delta-pin ARGS`` in the scratch directory, as a shell there would; return its exit code."""
    here = Path.cwd()
    os.chdir(work)
    try:
        return main(list(args))
    finally:
        os.chdir(here)


robot_file = work / "big_delta.toml"
robot_file.write_text(
    """\
[robot]
L1 = 0.524
L2 = 1.244
RA = 0.1637
RB = 0.0439
m1 = 1.6
m2 = 0.45
mp = 0.7
payload = 1.0                          # [kg] the gripper
I_motor = 0.02                         # [kg·m²] at the arm
viscous_friction = [0.8, 0.8, 0.8]     # [N·m·s/rad]
coulomb_friction = [2.0, 2.0, 2.0]     # [N·m]

[legs]
L1 = [0.527, 0.524, 0.524]
""",
    encoding="utf-8",
)
big = dp.DeltaParams.from_toml(robot_file)
start, end = [-0.4, 0.0, -0.9], [0.4, 0.2, -1.1]
assert delta_pin_command("torques", "--params", "big_delta.toml", "--start", *map(str, start),
                         "--end", *map(str, end), "--vmax", "3", "--amax", "30",
                         "--methods", "pinocchio,lagrange,virtual_work", "-o", "big.csv") == 0
table = np.genfromtxt(work / "big.csv", delimiter=",", names=True)
by_method = {m: np.column_stack([table[f"{m}_tau{i}_Nm"] for i in (1, 2, 3)]) for m in dp.METHODS}
big_peak = np.max(np.abs(by_method["pinocchio"]))
for method in ("lagrange", "virtual_work"):
    gap = np.max(np.abs(by_method[method] - by_method["pinocchio"])) / big_peak
    print(f"max |τ_{method} − τ_pinocchio| / peak = {gap:.1e}")
    assert gap < 1e-12  # rounding error on this robot too

# %%
# The same line in the library, the friction's share of the torques
# (:func:`~delta_pin.friction_torques`, b·θ̇ + c·sign θ̇), MuJoCo's agreement on this robot (its friction is
# the motor joints' ``damping`` and ``frictionloss``), and the replay:

line = dp.line_trajectory(big, start, end, vmax=3.0, amax=30.0)
assert np.allclose(dp.torques(big, line.joints, "lagrange"), by_method["lagrange"], rtol=0, atol=1e-9 * big_peak)
friction = dp.friction_torques(big, line.joints.theta_dot)
agreement = dp.inverse_agreement(big, line, "lumped")
run = dp.replay(big, line, "lumped")
print(f"{line.duration:.4f} s; peak |τ| per motor {np.round(np.max(np.abs(by_method['pinocchio']), axis=0), 2)} N·m, "
      f"of which friction up to {np.round(np.max(np.abs(friction), axis=0), 2)} N·m")
print(f"MuJoCo: {agreement['rel']:.1e} of the peak; Pinocchio replay end error {run.end_error:.1e} m")

fig, ax = plt.subplots(figsize=(8, 3.8))
for leg, color in enumerate(("tab:blue", "tab:orange", "tab:green")):
    ax.plot(table["t_s"], by_method["pinocchio"][:, leg], color=color, lw=2.5, alpha=0.5, label=f"motor {leg + 1}")
    ax.plot(table["t_s"], by_method["virtual_work"][:, leg], color=color, lw=1, ls="--")
    ax.plot(line.t, friction[:, leg], color=color, lw=1, ls=":")
ax.set(xlabel="t [s]", ylabel="τ [N·m]",
       title="an IRB 360-sized robot: Pinocchio (solid), Method B (dashed), friction's share (dotted)")
ax.legend(fontsize=8)
fig.tight_layout()

scratch.cleanup()

# %%
# Where next
# ----------
# - :doc:`../guide/inverse-dynamics`: the three routes, conditioning near singularities, the thesis's stored
#   torques and their correction.
# - :doc:`../guide/mujoco`: the MJCF, the rigid inverse cross-check, the forward replay with a PD loop.
# - :doc:`../validation`: the whole validation run's tables; :doc:`../guide/robot-model`: the mass models.
# - :doc:`../cli` for ``delta-pin torques`` and ``validate``; :doc:`../api/index` for the library.
