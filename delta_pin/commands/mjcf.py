"""``delta-pin mjcf``: write the delta as a MuJoCo model (MJCF)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._outputs import Outputs
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._values import check_range

TIMESTEP_RANGE = (1e-7, 0.1)
"""Accepted ``--timestep`` [s]: from far below any useful step to one that no closure survives."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "mjcf", help="write the robot as a MuJoCo model (MJCF)",
        description="Write the delta as an MJCF: each leg a motor hinge (actuator motor<i>, gear 1), an arm, two "
                    "elbow hinges and a forearm ending in site leg<i>_loop_a, connected to site leg<i>_loop_b on "
                    "the platform (three slides) by equality constraints; contacts off, RK4. Needs no MuJoCo "
                    "installation; load it with mujoco.MjModel.from_xml_path.")
    add_robot_options(p)
    p.add_argument("--timestep", type=float, default=None, metavar="S",
                   help=f"MuJoCo time step [s] in [{TIMESTEP_RANGE[0]:g}, {TIMESTEP_RANGE[1]:g}] (default 1e-4); "
                        "the equalities' solref time constant is twice it")
    p.add_argument("-o", "--output", type=Path, metavar="FILE.xml",
                   help="output file, .xml or .mjcf (default: stdout)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..export.mjcf import DEFAULT_TIMESTEP, mjcf_text

    timestep = DEFAULT_TIMESTEP if args.timestep is None else args.timestep
    check_range("--timestep", timestep, *TIMESTEP_RANGE, unit="s", low_open=False)
    outputs = Outputs()
    output = outputs.add(args.output, "-o/--output", "mjcf")
    text = mjcf_text(robot_params(args), args.mass_model, timestep=timestep)
    if output is None:
        sys.stdout.write(text)
        return 0
    with outputs:
        outputs.write(output, lambda path: path.write_text(text, encoding="utf-8"))
    return 0
