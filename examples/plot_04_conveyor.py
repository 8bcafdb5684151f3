"""
Pick from a moving conveyor
===========================

Products often arrive on a belt. The robot then meets each one on the move: it descends onto the product
with the belt's velocity, moves with it while the gripper closes, rises and places it. This tutorial plans
that cycle on the thesis robot, finds where the robot meets the product (the intercept), the stretch of
belt where it may (the pick window) and the highest belt speed it can serve, sweeps a few belt speeds, and
then serves a belt with a different robot and motor that also places onto a second belt. Positions in m,
speeds in m/s, times in s; the belt runs along +y.

Every plan here runs on 100-point grids (the command line's ``--points 100``; its default is 1000) to keep
the run short, so the numbers differ a little from the user guide's (the highest belt speed is compared with
the stored 1000-point result below).
"""

# %%
# The conveyor task
# -----------------
# A :class:`~delta_pin.ConveyorTask` wraps the static cycle's :class:`~delta_pin.CycleTask`: the belt runs
# along +y through the pick's x and z at ``belt_speed``; the product is at ``belt_y0`` (default: the pick's
# y) when the robot leaves the place for it; the platform moves with it for ``grip_time``.
# :func:`~delta_pin.plan_conveyor` finds the intercept (a secant iteration on the return leg's time) and
# times every leg with its moving ends. In a shell: ``delta-pin cycle --pick -0.1525 0 -0.6 --place 0.1525
# 0 -0.6 --payload 1 --belt-speed 0.5 --points 100 --json``.

import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import delta_pin as dp

thesis = dp.DeltaParams()
servo = dp.MotorParams.example()
options = dp.SolverOptions(n_points=100, n_energy=50)
static = dp.CycleTask(pick=(-0.1525, 0.0, -0.6), place=(0.1525, 0.0, -0.6), payload=1.0)
task = dp.ConveyorTask(static, belt_speed=0.5, grip_time=0.05)
plan = dp.plan_conveyor(thesis, servo, task, options=options)
s = plan.summary()
print(f"reachable belt line y in [{s['belt_reach_m'][0]:.4f}, {s['belt_reach_m'][1]:.4f}] m; "
      f"pick window at {s['belt_speed_m_s']} m/s [{s['pick_window_m'][0]:.4f}, {s['pick_window_m'][1]:.4f}] m")
print(f"intercept at y = {s['pick_y_m']:.4f} m after a {s['return_time_s']:.4f} s return leg "
      f"({s['intercept_solves']} solves, residual {s['intercept_residual_m']:.1e} m)")
print(f"cycle {s['cycle_time_s']:.4f} s, {s['picks_per_min']:.1f} picks/min; legs:",
      [f"{leg.duration:.4f} s" for leg in plan.cycle.legs])

# %%
# Does the platform really move with the product?
# -----------------------------------------------
# The plan is a :class:`~delta_pin.Cycle` (a motion starting at the pick instant), so it can be sampled like
# any other. :meth:`~delta_pin.ConveyorPlan.product_position` says where the belt has carried the product,
# independently of the planner: on the grip stretch the platform must be on it, at the belt's velocity.

samples = plan.cycle.sample(1e-4)
product = plan.product_position(samples.t)
t0, t1 = plan.grip_interval
grip = (samples.t >= t0) & (samples.t <= t1)
distance = np.max(np.linalg.norm(samples.p[grip] - product[grip], axis=1))
velocity_error = np.max(np.linalg.norm(samples.v[grip] - [0.0, task.belt_speed, 0.0], axis=1))
print(f"grip {t0:.3f} … {t1:.3f} s: platform–product distance ≤ {distance:.1e} m, "
      f"velocity error ≤ {velocity_error:.1e} m/s")
assert distance < 1e-9 and velocity_error < 1e-6  # the bounds the conveyor tests hold the planner to

fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), gridspec_kw={"width_ratios": [1.0, 1.6, 1.6]})
ax = axes[0]
ax.axvline(static.pick[0], color="0.6", lw=6, alpha=0.5, label="belt line")
lo, hi = s["pick_window_m"]
ax.plot([static.pick[0]] * 2, [lo, hi], color="tab:green", lw=2, label="pick window")
ax.plot(samples.p[:, 0], samples.p[:, 1], color="tab:red", label="platform path")
ax.plot(*s["pick_point_m"][:2], "ko", ms=4, label="pick (intercept)")
ax.set(xlabel="x [m]", ylabel="y [m]", title="from above", aspect="equal", xlim=(-0.3, 0.3), ylim=(-0.45, 0.45))
ax.legend(fontsize=6, loc="lower right")
ax = axes[1]
ax.plot(samples.p[:, 0], samples.p[:, 2], color="tab:red", label="platform path")
ax.plot(product[grip, 0], product[grip, 2], "k^", ms=6, label="the product during the grip")
ax.set(xlabel="x [m]", ylabel="z [m]", title="from the side (y not shown)")
ax.legend(fontsize=7)
ax = axes[2]
ax.plot(samples.t, samples.v[:, 1], color="tab:red", label="platform v_y")
ax.axhline(task.belt_speed, color="0.4", ls="--", label="belt speed")
ax.axvspan(t0, t1, color="tab:green", alpha=0.2, label="grip")
ax.set(xlabel="t [s] (0: the pick)", ylabel="v_y [m/s]", title="velocity along the belt")
ax.legend(fontsize=7)
fig.tight_layout()

# %%
# A sweep of belt speeds
# ----------------------
# :func:`~delta_pin.belt_speed_sweep` plans the task at several belt speeds and finds the highest one; in a
# shell: ``delta-pin cycle --pick -0.1525 0 -0.6 --place 0.1525 0 -0.6 --payload 1 --belt-speed-sweep
# 0:1.2:4 --points 100 -o sweep.csv`` (the CSV holds the table below). A faster belt shrinks the pick window
# (the tracking needs more belt) and moves the intercept downstream; above the highest speed there is no
# intercept. The sweep says what bounds that speed: here the torque envelope (the motors cannot match a
# faster belt), not the window.

sweep = dp.belt_speed_sweep(thesis, servo, task, np.linspace(0.0, 1.2, 4), options=options).as_dict()
print("belt speed   pick y     pick window           cycle time  picks/min")
for row in sweep["rows"]:
    lo, hi = row["pick_window_m"]
    if row["feasible"]:
        print(f"{row['belt_speed_m_s']:.2f} m/s   {row['pick_y_m']:7.4f} m  [{lo:.4f}, {hi:.4f}] m  "
              f"{row['cycle_time_s']:.4f} s    {row['picks_per_min']:.1f}")
    else:
        print(f"{row['belt_speed_m_s']:.2f} m/s   —          [{lo:.4f}, {hi:.4f}] m  {row['reason']}")
highest = sweep["max_belt_speed_m_s"]
assert sweep["max_belt_speed_bound"] == "envelope"  # what the text above says
print(f"highest belt speed on 100 points: {highest:.4f} m/s, bound by the {sweep['max_belt_speed_bound']}")

# %%
# The large study behind the user guide's number re-finds the highest speed on the default 1000-point grid
# (``scripts/conveyor_highest.py``); its result is stored in the repository as
# ``docs/conveyor/highest.json`` and read here, not recomputed.



def repository_file(relative: str) -> Path:
    """A file stored in the repository, looked for above this script (sphinx-gallery runs each tutorial in its
    own directory, where ``__file__`` is not set)."""
    start = Path(globals()["__file__"]).resolve().parent if "__file__" in globals() else Path.cwd()
    for folder in (start, *start.parents):
        if (folder / relative).is_file():
            return folder / relative
    raise FileNotFoundError(f"{relative} is stored in the delta_pin repository: run this tutorial in a checkout")


stored = json.loads(repository_file("docs/conveyor/highest.json").read_text(encoding="utf-8"))["readme_y0_0"]
print(f"stored: {stored['speed_m_s']:.4f} m/s on {stored['n_points']} points, bound by the {stored['bound']}; "
      f"100 points are {100 * (highest / stored['speed_m_s'] - 1):+.2f} % off")

fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
rows = [row for row in sweep["rows"] if row["feasible"]]
speeds = [row["belt_speed_m_s"] for row in sweep["rows"]]
axes[0].plot([row["belt_speed_m_s"] for row in rows], [row["picks_per_min"] for row in rows], "o-",
             label="planned (sweep)")
axes[0].axvline(highest, color="tab:red", ls="--", label=f"highest, 100 points: {highest:.3f} m/s")
axes[0].axvline(stored["speed_m_s"], color="k", ls=":",
                label=f"highest, stored 1000 points: {stored['speed_m_s']:.3f} m/s")
axes[0].set(xlabel="belt speed [m/s]", ylabel="picks/min", title="cycle rate against the belt speed")
axes[0].legend(fontsize=7)
windows = np.array([row["pick_window_m"] for row in sweep["rows"]])
axes[1].fill_between(speeds, windows[:, 0], windows[:, 1], color="tab:green", alpha=0.25, label="pick window")
axes[1].plot([row["belt_speed_m_s"] for row in rows], [row["pick_y_m"] for row in rows], "ko-",
             label="intercept (pick y)")
axes[1].set(xlabel="belt speed [m/s]", ylabel="y [m]", title="where on the belt the robot picks")
axes[1].legend(fontsize=7)
fig.tight_layout()

# %%
# Another robot, onto a second belt
# ---------------------------------
# A smaller robot than the thesis's (0.30 m arms, 0.70 m forearms, rotor inertia and motor friction) with an
# illustrative 400 W servo whose envelope is a catalogue curve picks from the same belt line, its products
# 0.1 m upstream when it leaves the place, and places each onto a second belt running at 0.3 m/s
# (``place_belt_speed``: the same tracking at the place).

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
I_motor = 0.004
viscous_friction = [0.15, 0.15, 0.15]
coulomb_friction = [0.4, 0.4, 0.4]
""",
    encoding="utf-8",
)
(work / "my_servo.toml").write_text(
    """\
[motor]
name = "my servo: 400 W + 20:1 gearbox (illustrative)"
torque_speed_rpm = [[0, 3.8], [3000, 3.8], [4500, 2.9], [6000, 1.6]]
continuous_torque_speed_rpm = [[0, 1.27], [3000, 1.27], [6000, 0.95]]
motor_constant = 0.2
gear_ratio = 20.0
rotor_inertia = 0.4e-4
""",
    encoding="utf-8",
)
mine = dp.DeltaParams.from_toml(work / "my_delta.toml")
my_servo = dp.MotorParams.from_toml(work / "my_servo.toml")
two_belts = dp.ConveyorTask(static, belt_speed=0.5, belt_y0=-0.1, place_belt_speed=0.3)
my_plan = dp.plan_conveyor(mine, my_servo, two_belts, options=options)
ms = my_plan.summary()
print(f"my robot: belt line reachable over [{ms['belt_reach_m'][0]:.4f}, {ms['belt_reach_m'][1]:.4f}] m, "
      f"intercept y = {ms['pick_y_m']:.4f} m, cycle {ms['cycle_time_s']:.4f} s ({ms['picks_per_min']:.1f} picks/min)")
print("legs:", [f"{leg.duration:.4f} s" for leg in my_plan.cycle.legs])

scratch.cleanup()

# %%
# Where next
# ----------
# - :doc:`../guide/conveyor`: the intercept, the pick window and the highest belt speed in full, and the
#   sweep's outputs.
# - :doc:`../guide/cycles`: the static cycle, motors and limits; :doc:`../guide/workspace`: what limits the
#   reachable belt line.
# - :doc:`../cli` for ``delta-pin cycle``'s belt options; :doc:`../api/index` for the library.
