"""
Model your own delta
====================

Every model in ``delta_pin`` is built from one frozen :class:`~delta_pin.DeltaParams`, and its defaults are
the thesis robot. This tutorial models a different robot, a smaller one whose three arms were measured a
little unequal and whose motors have rotor inertia and friction: a parameter file, the parameters it
gives, the robot description for Pinocchio (URDF) and for MuJoCo (MJCF), the viewer's animation, and a
figure of the mechanism in its workspace. All quantities are SI (m, s, rad, kg, N·m).
"""

# %%
# A parameter file
# ----------------
# A robot is a TOML file of ``name = value`` lines in a ``[robot]`` table; a name left out keeps the
# thesis robot's value (the packaged ``delta_pin/data/robots/thesis.toml`` lists every name with its unit
# and range: copy it as a starting point). This robot has 0.30 m arms and 0.70 m forearms, a 0.12 m base
# and a 0.04 m platform, lighter links, a rotor inertia of 4e-3 kg·m² at each arm and friction at each
# motor. The ``[legs]`` table gives each leg's own arm length as measured: leg 1 is 1.5 mm long, leg 2
# 1 mm short. The file is written to a scratch directory, as you would write your own.

import os
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import delta_pin as dp
from delta_pin.cli import main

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


robot_file = work / "my_delta.toml"
robot_file.write_text(
    """\
[robot]
L1 = 0.30                               # [m] arm, shaft axis to elbow (the nominal)
L2 = 0.70                               # [m] forearm, elbow to platform joint
RA = 0.12                               # [m] base radius
RB = 0.04                               # [m] platform radius
m1 = 0.9                                # [kg] one arm
m2 = 0.22                               # [kg] one forearm rod (a forearm is a pair)
mp = 0.35                               # [kg] the platform
I_motor = 0.004                         # [kg·m²] rotor inertia at the arm
viscous_friction = [0.15, 0.15, 0.15]   # [N·m·s/rad] motors 1, 2, 3
coulomb_friction = [0.4, 0.4, 0.4]      # [N·m]

[legs]
L1 = [0.3015, 0.2990, 0.3004]           # [m] each leg's measured arm
""",
    encoding="utf-8",
)

# %%
# The parameters
# --------------
# :meth:`~delta_pin.DeltaParams.from_toml` reads the file and checks every value against its range before
# anything is computed (a wrong value is refused with its name, the value and the limit). The per-leg arm
# lengths are stored as deviations from the nominal ``L1``; ``leg_array`` gives the three values the
# kinematics uses. The workspace limits that belong to a robot (the singularity margins and the box) were
# not given, so they are derived from this geometry rather than copied from the thesis robot.

robot = dp.DeltaParams.from_toml(robot_file)
print("symmetric:", robot.is_symmetric)
print("arm lengths L1 [m]:", robot.leg_array("L1"))
print("deviations dL1 [m]:", np.round(robot.dL1, 6))
print("total mass [kg]:", round(robot.total_mass, 4))
limits = robot.workspace_limits()
print("where the limits come from:", sorted(set(robot.limit_sources().values())))
print(f"derived box: x in ({limits['x_min']:.4f}, {limits['x_max']:.4f}) m, "
      f"z in ({limits['z_min']:.4f}, {limits['z_max']:.4f}) m, dexterity > {limits['dexterity_min']}")
assert dp.DeltaParams.from_toml_text(robot.to_toml()) == robot  # the file form is exact, bit for bit

# %%
# Kinematics
# ----------
# Inverse kinematics gives the motor angles θ [rad] (elbow-out; θ > 0 moves the arm tip down) for a
# platform position [m]; forward kinematics takes them back to the position. With unequal arms the three
# angles differ even on the axis.

target = np.array([0.05, 0.02, -0.60])
theta = dp.inverse_kinematics(robot, target)
back = dp.forward_kinematics(robot, theta)
print("θ [deg]:", np.round(np.degrees(theta), 4))
print(f"FK(IK(p)) − p: {np.max(np.abs(back - target)):.1e} m")
print("θ on the axis at z = −0.6 m [deg]:", np.round(np.degrees(dp.inverse_kinematics(robot, [0, 0, -0.6])), 4))

# %%
# The URDF
# --------
# The command line writes the robot description; this is ``delta-pin urdf --params my_delta.toml -o
# my_delta.urdf`` in a shell, run here in-process. The URDF holds three open chains: each leg a motor
# joint, an arm, two elbow joints and a forearm whose tip frame ``leg<i>_loop_a`` is to be pinned to the
# platform's socket ``leg<i>_loop_b``, and the platform on three prismatic joints. The motors carry a
# ``<transmission>``; :func:`~delta_pin.actuated_joints` and :func:`~delta_pin.closure_pairs` read both
# back from the text.

urdf_file = work / "my_delta.urdf"
assert delta_pin_command("urdf", "--params", "my_delta.toml", "-o", "my_delta.urdf") == 0
urdf = urdf_file.read_text(encoding="utf-8")
assert urdf == dp.urdf_text(robot)  # the command writes the library's text
joints = ET.fromstring(urdf).findall("joint")
print("URDF joints by type:", dict(sorted(Counter(j.get("type") for j in joints).items())))
print("actuated:", dp.actuated_joints(urdf))
print("closures:", dp.closure_pairs(urdf))
lines = urdf.splitlines()
first = next(i for i, line in enumerate(lines) if 'name="leg1_motor" type=' in line)
print("\n".join(lines[first:first + 8]))

# %%
# The MJCF
# --------
# The same robot for MuJoCo (``delta-pin mjcf --params my_delta.toml -o my_delta.xml``; writing it needs no
# MuJoCo): the URDF's joint names, a ``motor`` actuator per motor joint (so a control is the torque τᵢ in
# N·m, with the project's sign), the rotor inertia as each motor joint's ``armature``, the friction as its
# ``damping`` and ``frictionloss``, and the three loop closures as ``connect`` equalities.

mjcf = dp.mjcf_text(robot)
tree = ET.fromstring(mjcf)
mj_joints = [j for j in tree.iter("joint") if j.get("name")]
print("MJCF joints by type:", dict(sorted(Counter(j.get("type") for j in mj_joints).items())))
print("motors:", [m.get("joint") for m in tree.iter("motor")])
print("closures:", [(c.get("site1"), c.get("site2")) for c in tree.iter("connect")])
motor1 = next(j for j in mj_joints if j.get("name") == "leg1_motor")
print({key: motor1.get(key) for key in ("armature", "damping", "frictionloss")})
assert len(mj_joints) == sum(j.get("type") != "fixed" for j in joints)  # one MuJoCo joint per moving URDF joint

# %%
# The Pinocchio model
# -------------------
# :class:`~delta_pin.DeltaModel` loads the URDF into Pinocchio with the three closures as constraint models
# (here the ``distributed`` mass model: each forearm's two rods with their own mass and inertia). A platform
# motion becomes every joint's q, q̇, q̈, consistent with the closures: at the pose above the forearm tips
# meet their sockets to rounding error.

model = dp.DeltaModel(robot, "distributed")
motion = dp.joint_motion(robot, [target])
q, v, a = model.to_generalized(motion)
print(f"nq = {model.nq}, closure rows = {model.constraint_dim}")
gap = np.max(np.abs(model.constraint_residual(q[0])))
print(f"closure gap at the pose: {gap:.1e} m")
assert gap < 1e-12  # rounding error of metre-sized lengths, as the text says

# %%
# The viewer
# ----------
# A straight line across the workspace, 0.3 m long, at most 1 m/s and 10 m/s² with a trapezoidal speed
# profile, drawn by the viewer as one self-contained HTML page (meshcat's viewer inline, no network): the
# forearms as their two rods with ball joints, each arm coloured by its motor's torque (blue τ < 0, red
# τ > 0), the largest usable box and cylinder translucent, the platform's path in red. In a shell:
# ``delta-pin view --params my_delta.toml --start -0.15 0 -0.6 --end 0.15 0.05 -0.65 --vmax 1 --amax 10
# --workspace --torque-colors --html my_delta.html``.

line = dp.line_trajectory(robot, [-0.15, 0.0, -0.60], [0.15, 0.05, -0.65], vmax=1.0, amax=10.0)
print(f"line: {line.duration:.4f} s, {line.t.size} samples")
page = Path(os.environ.get("DELTA_PIN_DOCS_EXTRA", tempfile.gettempdir())) / "tutorial_own_delta.html"
dp.write_html(page, dp.DeltaModel(robot), motion=line, workspace=True, torque_colors=True, title="my delta")
print(f"viewer page: {page.stat().st_size / 1e6:.2f} MB")

# %%
# The page, embedded (drag to turn the view; Open Controls → Animations to pause or slow it):
#
# .. raw:: html
#
#     <iframe src="../tutorial_own_delta.html" width="100%" height="480" style="border: 0"
#             title="the viewer: my delta along a line"></iframe>
#
# The workspace and a figure
# --------------------------
# :func:`~delta_pin.analyze_workspace` runs the thesis's discretization method on this robot (every
# combination of motor angles from −90° to 90° by 5°, forward kinematics, the passive-angle, dexterity and
# box limits), then the volume and the largest usable centred cylinder on 2 cm cells. The figure shows the
# mechanism at the line's start and the vertical slice y = 0 of the effective workspace, tested point by
# point with :func:`~delta_pin.in_effective_workspace`, with the usable cylinder's section.

result = dp.analyze_workspace(robot, workers=1)
summary = result.summary()
cyl = summary["cylinder"]
print(f"grid points {summary['grid_points']}, reachable {summary['reachable']}, effective {summary['effective']}")
print("removed by (counted separately):", summary["removed"])
print(f"volume {summary['volume_m3']:.4f} m³; usable cylinder Ø {cyl['diameter_m']:.3f} m × {cyl['height_m']:.3f} m, "
      f"z from {cyl['z_min_m']:.3f} to {cyl['z_max_m']:.3f} m")

xs = np.linspace(-0.7, 0.7, 141)
zs = np.linspace(-1.05, 0.0, 106)
X, Z = np.meshgrid(xs, zs)
inside = np.asarray(dp.in_effective_workspace(robot, np.column_stack([X.ravel(), 0 * X.ravel(), Z.ravel()])))

u, _ = dp.leg_axes(robot)
shafts = robot.leg_array("RA")[:, None] * u                       # (3 legs, xyz) [m]
p0 = line.p[0]
elbows = dp.elbow_positions(robot, line.theta[:1])[0]              # (3 legs, xyz) [m]
sockets = p0 + robot.leg_array("RB")[:, None] * u

fig = plt.figure(figsize=(10, 4.6))
ax3 = fig.add_subplot(1, 2, 1, projection="3d")
ring = [0, 1, 2, 0]
ax3.plot(*shafts[ring].T, color="0.3", lw=2, label="base (motor shafts)")
ax3.plot(*sockets[ring].T, color="tab:green", lw=2, label="platform")
for i in range(3):
    ax3.plot(*np.stack([shafts[i], elbows[i]]).T, color="tab:orange", lw=4, label="arms" if i == 0 else None)
    ax3.plot(*np.stack([elbows[i], sockets[i]]).T, color="tab:blue", lw=1.5, label="forearms" if i == 0 else None)
    ax3.text(*shafts[i], f" {i + 1}", fontsize=9)
ax3.plot(*line.p.T, color="tab:red", lw=1, label="the line")
ax3.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title="my delta at the line's start",
        xlim=(-0.4, 0.4), ylim=(-0.4, 0.4), zlim=(-0.7, 0.05))
ax3.set_box_aspect((0.8, 0.8, 0.75))  # the limits' spans: one metre is as long on every axis
ax3.view_init(elev=15, azim=-60)
ax3.legend(fontsize=7, loc="upper right", bbox_to_anchor=(1.25, 1.0))

ax = fig.add_subplot(1, 2, 2)
ax.contourf(X, Z, inside.reshape(X.shape), levels=[0.5, 1.5], colors=["tab:blue"], alpha=0.35)
r = cyl["diameter_m"] / 2
ax.add_patch(plt.Rectangle((-r, cyl["z_min_m"]), 2 * r, cyl["height_m"], fill=False, ec="k", lw=1.5,
                           label="usable cylinder"))
ax.plot(line.p[:, 0], line.p[:, 2], color="tab:red", lw=2, label="the line (projected)")
ax.plot(shafts[:, 0], shafts[:, 2], "ks", ms=4, label="motor shafts")
ax.set(xlabel="x [m]", ylabel="z [m]", aspect="equal", ylim=(-1.05, 0.05), title="effective workspace, slice y = 0")
ax.legend(fontsize=7, loc="lower right")
fig.tight_layout()

scratch.cleanup()

# %%
# Where next
# ----------
# - :doc:`../guide/robot-model`: every parameter, per-leg geometry, encoder offsets, the mass models.
# - :doc:`../guide/mujoco`: the MJCF in detail; :doc:`../guide/workspace`: the limits and what they mean.
# - :doc:`../guide/viewer`: the live viewer and its overlays; :doc:`../guide/ros2`: the same robot in RViz.
# - :doc:`../cli` for ``delta-pin urdf``, ``mjcf`` and ``view``; :doc:`../api/index` for the library.
