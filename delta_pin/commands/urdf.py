"""``delta-pin urdf``: write the open-chain URDF of the robot."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._outputs import Outputs
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "urdf", help="write the open-chain URDF of the robot",
        description="Render the parameterized xacro into the delta's open-chain URDF "
                    "(loop closures are named <leg>_loop_a / <leg>_loop_b).")
    add_robot_options(p)
    p.add_argument("-o", "--output", type=Path, metavar="FILE.urdf",
                   help="output file, .urdf or .xml (default: stdout)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..description import urdf_text

    outputs = Outputs()
    output = outputs.add(args.output, "-o/--output", "urdf")
    text = urdf_text(robot_params(args), args.mass_model)
    if output is None:
        sys.stdout.write(text)
        return 0
    with outputs:
        outputs.write(output, lambda path: path.write_text(text, encoding="utf-8"))
    return 0
