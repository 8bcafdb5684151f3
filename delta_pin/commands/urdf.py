"""``delta-pin urdf``: write the open-chain URDF of the robot."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import Subparsers, add_robot_options, robot_params, write_text


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "urdf", help="write the open-chain URDF of the robot",
        description="Render the parameterized xacro into the delta's open-chain URDF "
                    "(loop closures are named <leg>_loop_a / <leg>_loop_b).")
    add_robot_options(p)
    p.add_argument("-o", "--output", type=Path, metavar="FILE", help="output file (default: stdout)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..description import urdf_text

    write_text(urdf_text(robot_params(args), args.mass_model), args.output)
    return 0
