"""A ROS 2 description package of the robot (ament_cmake): its URDF, a launch file and an RViz configuration.

``colcon build`` installs ``urdf/``, ``launch/`` and ``rviz/`` to the package's share directory;
``ros2 launch <name> display.launch.py`` then starts ``robot_state_publisher`` with the URDF and
``rviz2`` with the configuration, and ``bag:=OUT.mcap`` plays a recording of
:mod:`delta_pin.export.recording` instead, node-free: the recording carries ``/tf``, ``/tf_static`` and
``/robot_description`` itself, so no ``robot_state_publisher`` runs (it could not close the loops
anyway: every joint angle, passive ones included, comes from delta_pin).

The files are plain text made here (no ROS needed): ``package.xml`` (format 3, REP 149),
``CMakeLists.txt``, ``urdf/<name>.urdf`` (byte for byte what ``delta-pin urdf`` writes for the same
parameters and mass model), ``launch/display.launch.py`` and ``rviz/display.rviz`` (fixed frame
``base_link``; RobotModel from the ``/robot_description`` topic, TF, the path marker and a grid).
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

from .. import interrupts
from ..description import check_mass_model, urdf_text
from ..errors import InvalidParametersError
from ..params import DeltaParams

DEFAULT_NAME = "delta_description"
"""Default package name."""
LAUNCH_FILE = "launch/display.launch.py"
RVIZ_FILE = "rviz/display.rviz"
INSTALLED_DIRECTORIES = ("urdf", "launch", "rviz")
"""What ``CMakeLists.txt`` installs to ``share/<name>``."""
_NAME = re.compile(r"[a-z][a-z0-9_]*")  # REP 144: lower case, digits and underscores, a letter first
_VERSION = "0.1.0"


def check_package_name(name: str) -> str:
    """``name`` if it is a valid ROS package name (REP 144), else :class:`InvalidParametersError`."""
    if not isinstance(name, str) or not _NAME.fullmatch(name) or "__" in name or name.endswith("_"):
        raise InvalidParametersError(
            f"package name {name!r} is not a valid ROS package name: lower-case letters, digits and single "
            "underscores, starting with a letter (REP 144)", "name", name)
    return name


def urdf_file(name: str) -> str:
    """The package's URDF path, relative to the package."""
    return f"urdf/{name}.urdf"


def package_files(params: DeltaParams | None = None, mass_model: str = "lumped",
                  name: str = DEFAULT_NAME) -> dict[str, str]:
    """The package's files: relative path → text (UTF-8).

    Raises:
        InvalidParametersError: an invalid package name or unknown mass model.
    """
    check_package_name(name)
    params = DeltaParams() if params is None else params
    urdf = urdf_text(params, check_mass_model(mass_model))
    return {
        "package.xml": _package_xml(name, mass_model),
        "CMakeLists.txt": _cmakelists(name),
        urdf_file(name): urdf,
        LAUNCH_FILE: _launch(name),
        RVIZ_FILE: _rviz(),
    }


def write_package(outdir: str | os.PathLike[str], params: DeltaParams | None = None, mass_model: str = "lumped",
                  name: str = DEFAULT_NAME, *, force: bool = False) -> list[Path]:
    """Write the package into ``outdir``; return the files written.

    ``outdir`` must not exist, or be an empty directory; with ``force`` an existing directory's package
    files are replaced and anything else in it is left alone. The files are written into a temporary
    directory beside ``outdir`` first and moved into place, so a failed write leaves no partial package.

    Raises:
        InvalidParametersError: ``outdir`` is a file, or a non-empty directory without ``force``; an
            invalid name or mass model.
        OSError: the file system refused (no permission, no space, …).
    """
    files = package_files(params, mass_model, name)
    target = Path(outdir)
    if target.exists() and not target.is_dir():
        raise InvalidParametersError(f"{target} exists and is not a directory", "outdir", str(target))
    existing = sorted(p.name for p in target.iterdir()) if target.is_dir() else []
    if existing and not force:
        shown = ", ".join(existing[:3]) + (", …" if len(existing) > 3 else "")
        raise InvalidParametersError(f"{target} exists and is not empty ({len(existing)} entries: {shown}); "
                                     "pass --force to write the package into it", "outdir", str(target))
    parent = target.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    with interrupts.deferred():  # made and recorded, or not made: a signal cannot leave it behind
        scratch = Path(tempfile.mkdtemp(prefix=".delta-pin-package-", dir=parent))
    try:
        package = scratch / "package"  # made by mkdir, so it gets the umask's mode (mkdtemp's is 0700)
        for relative, text in files.items():
            path = package / relative
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
        with interrupts.deferred():  # the whole package moves in, or none of it
            if not target.exists():
                os.replace(package, target)
            else:
                for relative in files:
                    (target / relative).parent.mkdir(parents=True, exist_ok=True)
                    os.replace(package / relative, target / relative)
    finally:
        with interrupts.deferred():
            shutil.rmtree(scratch, ignore_errors=True)
    return [target / relative for relative in files]


def _package_xml(name: str, mass_model: str) -> str:
    return f"""<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>{name}</name>
  <version>{_VERSION}</version>
  <description>
    URDF, RViz configuration and launch file of a rotary delta robot (mass model {mass_model}), generated by
    delta_pin (delta-pin ros-package). The URDF describes the robot as open chains; the three loop closures
    pin each leg's forearm tip frame leg_i_loop_a to its platform socket frame leg_i_loop_b.
  </description>
  <maintainer email="delta_pin@example.com">delta_pin</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>ros2bag</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>
  <exec_depend>rviz2</exec_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
"""


def _cmakelists(name: str) -> str:
    return f"""cmake_minimum_required(VERSION 3.8)
# A description package: data only, so no compiler is needed (NONE).
project({name} NONE)

find_package(ament_cmake REQUIRED)

install(DIRECTORY {' '.join(INSTALLED_DIRECTORIES)}
  DESTINATION share/${{PROJECT_NAME}})

ament_package()
"""


def _launch(name: str) -> str:
    return f'''"""Display the delta robot in RViz (generated by delta_pin).

    ros2 launch {name} display.launch.py
        robot_state_publisher with urdf/{name}.urdf and rviz2 with rviz/display.rviz; feed it joint states,
        e.g. ros2 bag play OUT.mcap --clock --topics /joint_states /platform_path (and use_sim_time:=true)
    ros2 launch {name} display.launch.py bag:=OUT.mcap
        node-free: no robot_state_publisher; plays a delta-pin recording (its /tf, /tf_static and
        /robot_description draw the robot) in a loop with its clock, and rviz2 on that clock
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

PACKAGE = "{name}"
URDF_FILE = os.path.join("urdf", "{name}.urdf")
RVIZ_FILE = os.path.join("rviz", "display.rviz")


def generate_launch_description():
    share = get_package_share_directory(PACKAGE)
    with open(os.path.join(share, URDF_FILE), encoding="utf-8") as urdf:
        robot_description = urdf.read()
    bag = LaunchConfiguration("bag")
    playing = PythonExpression(["'", bag, "' != ''"])
    sim_time = PythonExpression(["'", bag, "' != '' or '", LaunchConfiguration("use_sim_time"), "'.lower() == 'true'"])
    return LaunchDescription([
        DeclareLaunchArgument("bag", default_value="",
                              description="a delta-pin recording (.mcap, .db3 or a bag directory) to play node-free"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="follow /clock (true when playing a recording with --clock)"),
        Node(package="robot_state_publisher", executable="robot_state_publisher", output="screen",
             parameters=[{{"robot_description": robot_description, "use_sim_time": sim_time}}],
             condition=UnlessCondition(playing)),
        ExecuteProcess(cmd=["ros2", "bag", "play", bag, "--clock", "--loop"], output="screen",
                       condition=IfCondition(playing)),
        Node(package="rviz2", executable="rviz2", output="screen",
             arguments=["-d", os.path.join(share, RVIZ_FILE)], parameters=[{{"use_sim_time": sim_time}}]),
    ])
'''


def _rviz() -> str:
    latched = """        Durability Policy: Transient Local
        History Policy: Keep Last
        Reliability Policy: Reliable"""
    return f"""# RViz 2 configuration of the delta robot (generated by delta_pin)
Panels:
  - Class: rviz_common/Displays
    Name: Displays
  - Class: rviz_common/Views
    Name: Views
Visualization Manager:
  Class: ""
  Displays:
    - Class: rviz_default_plugins/Grid
      Name: Grid
      Enabled: true
      Reference Frame: <Fixed Frame>
      Plane: XY
      Cell Size: 0.1
      Plane Cell Count: 20
      Offset:
        X: 0
        Y: 0
        Z: -0.8
    - Class: rviz_default_plugins/RobotModel
      Name: RobotModel
      Enabled: true
      Description Source: Topic
      Description Topic:
        Depth: 1
{latched}
        Value: /robot_description
      TF Prefix: ""
      Visual Enabled: true
      Collision Enabled: false
    - Class: rviz_default_plugins/TF
      Name: TF
      Enabled: true
      Show Arrows: false
      Show Axes: true
      Show Names: false
      Marker Scale: 0.3
    - Class: rviz_default_plugins/Marker
      Name: Platform path
      Enabled: true
      Topic:
        Depth: 1
{latched}
        Value: /platform_path
  Enabled: true
  Global Options:
    Background Color: 48; 48; 48
    Fixed Frame: base_link
    Frame Rate: 30
  Tools:
    - Class: rviz_default_plugins/MoveCamera
    - Class: rviz_default_plugins/Select
    - Class: rviz_default_plugins/Measure
  Views:
    Current:
      Class: rviz_default_plugins/Orbit
      Distance: 2.4
      Focal Point:
        X: 0
        Y: 0
        Z: -0.4
      Pitch: 0.35
      Yaw: 5.5
      Target Frame: <Fixed Frame>
"""
