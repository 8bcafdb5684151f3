"""``delta-pin ros-package``: write a ROS 2 description package (ament_cmake) of the robot."""

from __future__ import annotations

import argparse
from pathlib import Path

from ._outputs import output_dir
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._usage import UsageError


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "ros-package", help="write a ROS 2 description package: URDF, launch file, RViz configuration",
        description="Write an ament_cmake package into OUTDIR: package.xml (format 3), CMakeLists.txt (installs "
                    "urdf/, launch/, rviz/), urdf/NAME.urdf (the same bytes as delta-pin urdf with the same "
                    "options), launch/display.launch.py (robot_state_publisher + rviz2, or bag:=OUT.mcap to play "
                    "a delta-pin record recording node-free) and rviz/display.rviz. Build it with colcon build.")
    p.add_argument("outdir", type=Path, metavar="OUTDIR",
                   help="the package directory: new (in an existing directory), empty, or with --force")
    p.add_argument("--name", default="delta_description", metavar="NAME",
                   help="package name (REP 144: lower case, digits, underscores; default delta_description)")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty OUTDIR (the package's files are replaced, others left alone)")
    add_robot_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..export.ros2 import LAUNCH_FILE, RVIZ_FILE, check_package_name, package_files, urdf_file, write_package

    # the files it writes, which may not be inputs (--force replaces them)
    writes = ("package.xml", "CMakeLists.txt", urdf_file(check_package_name(args.name)), LAUNCH_FILE, RVIZ_FILE)
    outdir = output_dir(args.outdir, "OUTDIR", force=args.force, writes=writes)
    params = robot_params(args)
    files = package_files(params, args.mass_model, args.name)  # a bad name fails before anything is touched
    try:  # write_package fills a scratch directory beside OUTDIR and moves it into place: all or nothing
        write_package(outdir, params, args.mass_model, args.name, force=args.force)
    except OSError as exc:
        raise UsageError(f"cannot write {outdir}: {exc.strerror or exc}") from None
    print(f"wrote {outdir}: the ROS 2 package {args.name}, {len(files)} files ({', '.join(sorted(files))}); "
          "build it with colcon build")
    return 0
