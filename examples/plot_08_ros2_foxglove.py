"""
ROS 2, RViz and Foxglove
========================

ROS's ``robot_state_publisher`` cannot close kinematic loops: to draw a delta it needs every joint's angle, the
passive elbows included, which is what this package computes. Two commands give ROS users files their tools open,
without ROS installed where they are written:

- ``delta-pin ros-package`` writes an ament_cmake **description package** (URDF, launch file, RViz
  configuration) for ``colcon build``;
- ``delta-pin record`` writes a **rosbag2 recording** (MCAP, which Foxglove opens directly, or SQLite 3) of a
  motion: every joint's state with the motor torques, the TF tree, the URDF and the platform's path.

This tutorial writes both for a robot of your own, reads the recordings back with the independent ``mcap``
readers, and plots a joint's state from them. It needs the ``ros`` extra (``pip install ".[ros]"``) and, for the
closed-loop recording, ``mujoco``. Every number printed and drawn is computed when the page is built.
"""

# %%
# Your robot and the description package
# ---------------------------------------
# A parameter file with other lengths than the thesis robot's and legs that differ a little from each other (as a
# calibration finds them). ``ros-package`` makes the package's directory, not its parents; it refuses a directory
# that exists and is not empty unless ``--force``. The shell equivalent::
#
#     mkdir -p ~/ws/src
#     delta-pin ros-package ~/ws/src/delta_description --params my_robot.toml

import contextlib
import io
import tempfile
from collections import Counter
from pathlib import Path
from xml.etree import ElementTree

import matplotlib.pyplot as plt
import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

import delta_pin as dp
from delta_pin.cli import main

ROBOT = """\
[robot]
L1 = 0.45                     # arm [m]
L2 = 0.95                     # forearm [m]
RA = 0.17                     # base radius [m]
RB = 0.045                    # platform radius [m]
m1 = 1.6
m2 = 0.55
mp = 0.7

[legs]
L1 = [0.452, 0.448, 0.4505]   # [m]
azimuth_deg = [150.5, 269.6, 30.2]
"""


def delta_pin(*args: object) -> str:
    """Run ``delta-pin ARGS`` in this process and return what it printed; a failure raises."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main([str(a) for a in args])
    if code != 0:
        raise RuntimeError(f"delta-pin {' '.join(map(str, args))} exited with {code}")
    return out.getvalue()


scratch = tempfile.TemporaryDirectory()
work = Path(scratch.name)
robot_file = work / "my_robot.toml"
robot_file.write_text(ROBOT, encoding="utf-8")
robot = dp.DeltaParams.from_toml(str(robot_file))
(work / "ws" / "src").mkdir(parents=True)
package = work / "ws" / "src" / "delta_description"
print(delta_pin("ros-package", package, "--params", robot_file).strip().replace(str(work), "…"))
for path in sorted(p for p in package.rglob("*") if p.is_file()):
    print(f"{path.relative_to(package)!s:32s} {path.stat().st_size:7d} bytes")

# %%
# The URDF in the package is the one ``delta-pin urdf --params my_robot.toml`` writes (and
# :func:`delta_pin.urdf_text` returns): open chains, each leg's loop closure marked by a pair of frames
# ``leg<i>_loop_a`` / ``leg<i>_loop_b``. Build and show it in RViz::
#
#     cd ~/ws && colcon build --packages-select delta_description && . install/setup.bash
#     ros2 launch delta_description display.launch.py

urdf = (package / "urdf" / "delta_description.urdf").read_text(encoding="utf-8")
tree = ElementTree.fromstring(urdf)
kinds = Counter(joint.get("type") for joint in tree.findall("joint"))
print(f"URDF: {len(urdf)} characters, equal to urdf_text(robot): {urdf == dp.urdf_text(robot)}; "
      f"joints {dict(kinds)}; {len(tree.findall('transmission'))} transmissions (the actuated joints)")

# %%
# Record a pick-and-place cycle
# -----------------------------
# ``delta-pin record --cycle -o cycle.mcap`` plans the same cycle as ``delta-pin cycle`` with the same options
# (here 0.5 kg carried from pick to place, the example motor, minimum time) and writes one sample per millisecond.
# A second recording is of a closed-loop run (``--control computed-torque``, as ``delta-pin control`` runs it on the
# MuJoCo plant, the cycle at 0.9 of its speed): the platform where MuJoCo put it at each controller tick, every
# joint closed about it, and the applied torques as the efforts. The shell equivalent::
#
#     delta-pin record --cycle --payload 0.5 --params my_robot.toml -o cycle.mcap
#     delta-pin record --cycle --payload 0.5 --params my_robot.toml --control computed-torque -o cycle_ct.mcap

recordings = {"planned": work / "cycle.mcap", "closed loop": work / "cycle_ct.mcap"}
print(delta_pin("record", "--cycle", "--payload", 0.5, "--params", robot_file, "-o", recordings["planned"]
                ).strip().replace(str(work), "…"))
print(delta_pin("record", "--cycle", "--payload", 0.5, "--params", robot_file, "--control", "computed-torque",
                "-o", recordings["closed loop"]).strip().replace(str(work), "…"))

# %%
# Read it back
# ------------
# Any MCAP reader opens the file; ``mcap`` with ``mcap-ros2-support`` decodes the ROS 2 messages from the
# definitions stored in it. The summary lists each topic's message type and count: ``/joint_states`` and ``/tf``
# at every sample; ``/tf_static``, ``/robot_description`` and ``/platform_path`` once, with the *transient
# local* durability that ``robot_state_publisher`` and tf2 use, so a viewer that starts later still gets them.


def read(path: Path) -> dict:
    """The recording's topics and counts, its joint states as arrays (stamps [s]; positions [m, rad], velocities,
    efforts [N·m], one column per joint), its URDF and its path marker's points [m]."""
    stamps, position, velocity, effort = [], [], [], []
    out: dict = {}
    with open(path, "rb") as file:
        reader = make_reader(file, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        out["topics"] = {c.topic: (summary.schemas[c.schema_id].name, summary.statistics.channel_message_counts[c.id])
                         for c in summary.channels.values()}
        for _, channel, _, message in reader.iter_decoded_messages(log_time_order=True):
            if channel.topic == "/joint_states":
                out["names"] = list(message.name)
                stamps.append(message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec)
                position.append(message.position)
                velocity.append(message.velocity)
                effort.append(message.effort)
            elif channel.topic == "/robot_description":
                out["urdf"] = message.data
            elif channel.topic == "/platform_path":
                out["path"] = np.array([[p.x, p.y, p.z] for p in message.points])
    out.update(t=np.array(stamps), position=np.array(position), velocity=np.array(velocity), effort=np.array(effort))
    return out


logs = {label: read(path) for label, path in recordings.items()}
for topic, (kind, count) in logs["planned"]["topics"].items():
    print(f"{topic:20s} {kind:32s} {count:5d} messages")
names = logs["planned"]["names"]
print("joints:", ", ".join(names))
print(f"leg1_motor is /joint_states.name[{names.index('leg1_motor')}]")
print(f"the recorded URDF is the package's: {logs['planned']['urdf'] == urdf}")

# %%
# Every joint is in each message, the passive elbows and the platform's three slides included, consistent with
# the closures: the platform slides' positions equal the forward kinematics of the recorded motor angles.

log = logs["planned"]
motors = [names.index(f"leg{i}_motor") for i in (1, 2, 3)]
platform = [names.index(f"platform_{axis}") for axis in "xyz"]
gap = np.linalg.norm(dp.forward_kinematics(robot, log["position"][:, motors]) - log["position"][:, platform], axis=1)
print(f"{len(log['t'])} samples over {log['t'][-1]:.4f} s; largest |FK(motor angles) − platform| {gap.max():.1e} m")

# %%
# A joint's state from the recording
# ----------------------------------
# Motor 1 (``leg1_motor``): its angle, rate and torque in the planned recording and in the closed-loop one, where
# the torque is what the controller applied, held over each 1 ms tick, and the run goes on after the cycle ends.
# Beside them the platform's path, as the ``/platform_path`` marker draws it, and the platform's recorded
# positions.

fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
for label, data in logs.items():
    k = data["names"].index("leg1_motor")
    style = {"planned": {"color": "black", "lw": 2.5, "alpha": 0.5}, "closed loop": {"color": "tab:blue"}}[label]
    for ax, series in zip(axes[:3], ("position", "velocity", "effort"), strict=True):
        ax.plot(data["t"], data[series][:, k], label=label, **style)
for ax, unit in zip(axes[:3], ("angle [rad]", "rate [rad/s]", "torque [N·m]"), strict=True):
    ax.set(xlabel="t [s]", ylabel=f"leg1_motor {unit}")
axes[0].legend(fontsize=8)
marker = log["path"]
axes[3].plot(marker[:, 0], marker[:, 2], color="tab:red", lw=3, alpha=0.5, label="/platform_path marker")
axes[3].plot(log["position"][:, platform[0]], log["position"][:, platform[2]], "k.", ms=2, label="/joint_states")
axes[3].set(xlabel="x [m]", ylabel="z [m]", title="platform path")
axes[3].set_aspect("equal", adjustable="datalim")
axes[3].legend(fontsize=8)
fig.tight_layout()
scratch.cleanup()

# %%
# Open it in Foxglove or play it in ROS 2
# ---------------------------------------
# **Foxglove**: open the ``.mcap`` file, add a 3D panel and choose the URDF from the ``/robot_description``
# topic; the TF topics place its links and the path marker is drawn. A Plot panel shows any field, e.g.
# ``/joint_states.effort[K]`` with K the index of ``leg1_motor`` printed above.
#
# **ROS 2** (the messages use Jazzy's definitions; JointState, TFMessage and String are the same since Humble):
# time stamps start at 0, so play with the recording's clock, in one terminal the display with simulated time
# and in a second the recording::
#
#     ros2 launch delta_description display.launch.py use_sim_time:=true
#     ros2 bag play cycle.mcap --clock --topics /joint_states /platform_path
#
# or without a ``robot_state_publisher`` node, the recording's own TF::
#
#     ros2 launch delta_description display.launch.py bag:=cycle.mcap
#
# From Python, :func:`delta_pin.write_recording` takes any time series of states (:class:`delta_pin.RobotStates`,
# e.g. :func:`delta_pin.states_from_motion` of a planned motion and its torques), so a planned motion and a
# simulation are recorded the same way.

# %%
# Where next
# ----------
# - :doc:`../guide/ros2`: the package's files, the topics and their QoS, bag directories and SQLite 3, the
#   independent checks of the recordings.
# - :doc:`../guide/viewer`: the meshcat viewer, live or as one HTML file, without ROS.
# - :doc:`../guide/cycles` and :doc:`../guide/control`: the motions recorded here.
# - :doc:`../cli` and :doc:`../api/index`: ``delta-pin ros-package``, ``delta-pin record``.
