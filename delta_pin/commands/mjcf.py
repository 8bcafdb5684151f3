"""``delta-pin mjcf``: write the delta as a MuJoCo model (MJCF)."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import Subparsers, add_robot_options, robot_params, write_text


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "mjcf", help="write the robot as a MuJoCo model (MJCF)",
        description="Write the delta as an MJCF: each leg a motor hinge (actuator motor<i>, gear 1), an arm, two "
                    "elbow hinges and a forearm ending in site leg<i>_loop_a, connected to site leg<i>_loop_b on "
                    "the platform (three slides) by equality constraints; contacts off, RK4. Needs no MuJoCo "
                    "installation; load it with mujoco.MjModel.from_xml_path.")
    add_robot_options(p)
    p.add_argument("--timestep", type=float, default=None, metavar="S",
                   help="MuJoCo time step [s] (default 1e-4); the equalities' solref time constant is twice it")
    p.add_argument("-o", "--output", type=Path, metavar="FILE", help="output file (default: stdout)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..export.mjcf import DEFAULT_TIMESTEP, mjcf_text

    timestep = DEFAULT_TIMESTEP if args.timestep is None else args.timestep
    write_text(mjcf_text(robot_params(args), args.mass_model, timestep=timestep), args.output)
    return 0
