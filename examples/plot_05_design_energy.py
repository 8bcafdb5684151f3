"""
Design a delta for the lowest energy per pick
=============================================

A delta that is already built can only be analysed; one that is still on paper can be *designed*.
``delta-pin design`` varies the arm length ``L1``, the forearm length ``L2``, the base radius ``RA`` and the
motor's gear ratio within bounds and looks for the design whose pick-and-place cycle costs the least
copper-loss energy, under two requirements: a vertical cylinder of usable workspace (reachable, passive
angles inside their limits, dexterity above a floor) and a cycle rate the motors must make within their
torque–speed envelope.

This tutorial runs a small study on a robot of your own, described in a TOML file, compares the best design
with your robot, and shows beside it the stored result of the project's default study on the thesis robot.
Every number printed and drawn below is computed when the page is built.
"""

# %%
# Your robot, as a parameter file
# -------------------------------
# A parameter file holds ``name = value`` lines in SI units (see the parameter table of the robot-model guide).
# This robot is not the thesis's: shorter arms, longer forearms, a smaller base, a heavier platform (a vacuum
# gripper) and point masses at the elbows. Its arm and rod masses are the thesis robot's masses per length,
# 3.569 kg/m and 0.747 kg/m: the study's default mass scaling (``--mass-scaling thesis``) gives every varied
# length those masses per length, so the baseline and the designs are made of the same tubes.

import contextlib
import csv
import io
import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import delta_pin as dp
from delta_pin.cli import main

ROBOT = """\
[robot]
L1 = 0.50                        # arm [m]
L2 = 1.00                        # forearm [m]
RA = 0.18                        # base radius [m]
RB = 0.045                       # platform radius [m]
m1 = 1.7845                      # arm [kg]: 3.569 kg/m × L1
m2 = 0.747                       # one forearm rod [kg]: 0.747 kg/m × L2
mp = 0.80                        # platform with its gripper [kg]
m_elbow = 0.03                   # each elbow's joint hardware [kg]
"""

scratch = tempfile.TemporaryDirectory()
work = Path(scratch.name)
robot_file = work / "my_robot.toml"
robot_file.write_text(ROBOT, encoding="utf-8")
robot = dp.DeltaParams.from_toml(str(robot_file))
print(f"my robot: L1 {robot.L1} m, L2 {robot.L2} m, RA {robot.RA} m, RB {robot.RB} m, "
      f"moving masses m1 {robot.m1} kg, m2 {robot.m2} kg, mp {robot.mp} kg")


def delta_pin(*args: object) -> str:
    """Run ``delta-pin ARGS`` in this process and return what it printed; a failure raises."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main([str(a) for a in args])
    if code != 0:
        raise RuntimeError(f"delta-pin {' '.join(map(str, args))} exited with {code}")
    return out.getvalue()


# %%
# A small study
# -------------
# The requirement is set for this robot's job: a cylinder Ø 0.6 × 0.25 m of usable workspace, a 0.5 kg part
# carried from pick to place and 120 picks per minute (a 0.5 s cycle); the task is the standard cycle (25 mm up,
# 305 mm across, 25 mm down) at the cylinder's mid-height, with the example motor (``--motor`` takes your own).
# All four variables vary within their default bounds.
#
# Six trials, seeded, in two batches of three, evaluated in this process (``--workers 2`` would spread a batch over a
# local Dask cluster). The study lives in an Optuna storage, here an SQLite file in a scratch directory: a second
# run with the same ``--storage`` adds trials to it. Optuna's TPE sampler draws its first ten trials at random
# (its start-up), so a study this small is a seeded random search; the larger stored default study below is
# where TPE models the history. The shell equivalent::
#
#     delta-pin design --params my_robot.toml --cylinder 0.6 0.25 --payload 0.5 --picks-per-min 120 \
#         --trials 6 --batch 3 --seed 0 -o designs.csv --best best.toml --json
#
# ``--json`` prints one JSON object (the baseline, the best design, the counts); ``-o`` writes every trial as a
# CSV row; ``--best`` writes the best design as a parameter file and its motor beside it.

designs_csv, best_toml = work / "designs.csv", work / "best.toml"
report = json.loads(delta_pin(
    "design", "--params", robot_file, "--cylinder", 0.6, 0.25, "--payload", 0.5, "--picks-per-min", 120,
    "--trials", 6, "--batch", 3, "--seed", 0, "-o", designs_csv, "--best", best_toml,
    "--storage", f"sqlite:///{work / 'design.db'}", "--json"))
print(f"{report['trials']} trials, {report['feasible_trials']} feasible, "
      f"{report['designs_per_s']:.2f} designs/s; the best is trial {report['best']['trial']}")

# %%
# Baseline against best
# ---------------------
# The baseline is your robot with the example motor, evaluated exactly as every trial is. The energy is the
# copper loss of the minimum-energy cycle timed to the rate; the torque ratios are the energy-timed cycle's
# peak and RMS torque over the motor's peak and continuous ratings (worst motor; above 1 the motor overheats
# or saturates); the dexterity is the worst inverse condition number of the Jacobian in the cylinder.

ROWS = [("L1 [m]", "L1", ".4f"), ("L2 [m]", "L2", ".4f"), ("RA [m]", "RA", ".4f"), ("gear ratio", "gear_ratio", ".2f"),
        ("energy per cycle [J]", "energy_J", ".3f"), ("minimum cycle time [s]", "cycle_time_s", ".4f"),
        ("peak torque / peak rating", "peak_torque_ratio", ".3f"),
        ("RMS torque / continuous rating", "rms_torque_ratio", ".3f"),
        ("worst dexterity in the cylinder", "min_dexterity", ".3f"), ("moving mass [kg]", "moving_mass_kg", ".3f")]


def comparison(before: dict, after: dict, labels: tuple[str, str]) -> None:
    """Print a two-column table of design summaries with the relative change."""
    print(f"{'':34s}{labels[0]:>14s}{labels[1]:>14s}{'change':>10s}")
    for label, key, fmt in ROWS:
        a, b = before[key], after[key]
        print(f"{label:34s}{format(a, fmt):>14s}{format(b, fmt):>14s}{100 * (b / a - 1):>+9.1f}%")


baseline, best = report["baseline"], report["best"]
comparison(baseline, best, ("my robot", "best design"))

# %%
# The best design as a parameter file
# -----------------------------------
# ``best.toml`` is a ``[robot]`` table with every parameter, the masses scaled to the design's lengths and the
# workspace box lifted to the cylinder it was certified on; ``best_motor.toml`` is its motor with the chosen
# gear ratio. Every command takes them, for instance to size the motors along the cycle::
#
#     delta-pin cycle --params best.toml --motor best_motor.toml --payload 0.5 --objective energy --cycle-time 0.5
#
# Here the file is read back as the library's one parameter class, which checks every value.

print("\n".join(best_toml.read_text(encoding="utf-8").splitlines()[:4]))
designed = dp.DeltaParams.from_toml(str(best_toml))
motor = dp.MotorParams.from_toml(str(work / "best_motor.toml"))
print(f"read back: L1 {designed.L1:.4f} m, m1 {designed.m1:.4f} kg (scaled), mp {designed.mp} kg (kept), "
      f"gear ratio {motor.gear_ratio:.2f}")

# %%
# The stored default study, beside it
# -----------------------------------
# The project's default study is the same search on the thesis robot with ``delta-pin design``'s default
# requirement (:class:`delta_pin.DesignProblem`'s defaults, printed below) and many more trials, on two Dask
# workers: too long for this page. Its outcome is stored in ``docs/design/default_study.json`` (made by
# ``python scripts/readme_design.py --run --trials N``); the stored best design and the thesis robot are
# evaluated again here with :func:`delta_pin.evaluate_design`, the function every trial runs.


def stored_study() -> dict:
    """The stored default study's outcome (the repository's docs/design/default_study.json).

    The gallery runs its examples from ``examples/``, a plain run from the repository root: both are tried."""
    for base in (Path.cwd(), Path.cwd().parent):
        path = base / "docs" / "design" / "default_study.json"
        if path.is_file():
            return json.loads(path.read_text(encoding="utf-8"))
    raise FileNotFoundError("docs/design/default_study.json: run this example from a checkout of the repository")


stored = stored_study()
print(f"stored: {stored['trials']} trials ({stored['feasible_trials']} feasible), seed {stored['seed']}, "
      f"{stored['wall_time_s']:.0f} s on {stored['workers']} workers; best trial {stored['best_trial']}")
problem = dp.DesignProblem()  # the default study's problem: the thesis robot, the example motor
print(f"requirement: cylinder Ø {problem.diameter:g} × {problem.height:g} m, {problem.payload:g} kg, "
      f"{problem.picks_per_min:g} picks/min")
thesis = dp.evaluate_design(problem)
stored_best = dp.evaluate_design(problem, stored["best"])
comparison(thesis.summary(problem.diameter, problem.height), stored_best.summary(problem.diameter, problem.height),
           ("thesis robot", "stored best"))

# %%
# The figure
# ----------
# Left: every trial of the small study in the order it ran, feasible ones as dots with the running best,
# infeasible ones (the cylinder does not fit, or the rate is not made) as crosses at the bottom; the baseline as
# a line. Middle: the energy per cycle of each baseline and best. Right: where the best designs lie in the
# bounds (0 the lower bound, 1 the upper), against their baselines.

with open(designs_csv, encoding="utf-8") as file:
    rows = list(csv.DictReader(file))
number = np.array([int(r["trial"]) for r in rows])
feasible = np.array([r["feasible"] == "True" for r in rows])
energy = np.array([float(r["energy_J"]) if r["feasible"] == "True" else np.inf for r in rows])
fig, (ax_trials, ax_energy, ax_bounds) = plt.subplots(1, 3, figsize=(14, 4.2))
ax_trials.plot(number[feasible], energy[feasible], "o", color="tab:blue", label="feasible trial")
ax_trials.plot(number, np.minimum.accumulate(energy), drawstyle="steps-post", color="tab:blue", alpha=0.5,
               label="running best")
ax_trials.plot(number[~feasible], np.zeros(np.count_nonzero(~feasible)), "x", color="grey",
               label="infeasible trial")
ax_trials.axhline(baseline["energy_J"], color="tab:red", ls="--", label="my robot")
ax_trials.set(xlabel="trial", ylabel="energy per cycle [J]", title="small study on my robot")
ax_trials.legend(fontsize=8)

cases = [("my robot", baseline["energy_J"]), (f"its best\n({report['trials']} trials)", best["energy_J"]),
         ("thesis robot", thesis.energy_J), (f"stored best\n({stored['trials']} trials)", stored_best.energy_J)]
bars = ax_energy.bar([c[0] for c in cases], [c[1] for c in cases],
                     color=["tab:red", "tab:blue", "tab:orange", "tab:green"])
ax_energy.bar_label(bars, fmt="%.1f J")
ax_energy.margins(y=0.12)
ax_energy.set(ylabel="energy per cycle [J]", title="baseline and best")

space = dp.DesignSpace.create()
names = list(space.names)
for label, values, style, color in (("my robot", baseline, "s--", "tab:red"), ("its best", best, "o-", "tab:blue"),
                                    ("thesis robot", thesis.values, "s--", "tab:orange"),
                                    ("stored best", stored_best.values, "o-", "tab:green")):
    where = [(values[n] - space.bound(n).low) / (space.bound(n).high - space.bound(n).low) for n in names]
    ax_bounds.plot(names, where, style, color=color, label=label)
ax_bounds.set(ylabel="position in the bounds [1]", ylim=(-0.05, 1.05), title="design variables")
ax_bounds.legend(fontsize=8)
fig.tight_layout()

# %%
# Which way each variable moved, in the small study and in the stored one. Copper losses grow with the square
# of the motor torque: a higher gear ratio makes the arms' torque with less of it, shorter or lighter arms need
# less arm torque, and a study weighs these against the cylinder's reach and the rate.

for n in names:
    moves = ["up" if b[n] > a[n] else "down" for a, b in ((baseline, best), (thesis.values, stored_best.values))]
    print(f"{n:>10s}: my robot's best {moves[0]:<4s}  stored best {moves[1]}")

# %%
# With six random trials the best of your robot's study is a sample, not an optimum: run more trials (the
# storage resumes) or spread them over Dask workers before building it, and check the answer with a finer
# cycle plan (``delta-pin cycle --params best.toml``).

# %%
# Where next
# ----------
# - :doc:`../guide/design`: every option of the study, its constraints, storage, parallel runs and the brute-force
#   check of the optimizer.
# - :doc:`../guide/cycles`: the pick-and-place cycle each trial plans, and motor sizing.
# - :doc:`../guide/workspace`: the usable workspace the cylinder must fit in.
# - :doc:`../cli` and :doc:`../api/index`: ``delta-pin design`` and :mod:`delta_pin.design`.

scratch.cleanup()
