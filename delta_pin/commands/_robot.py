"""The robot options every subcommand shares: ``--params FILE``, ``--set NAME=VALUE``, ``--mass-model``, and the
parameters they ask for."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from ..mass_models import MASS_MODELS
from ._inputs import input_file

if TYPE_CHECKING:  # the library is imported when a command runs, so that --help stays fast
    from ..params import DeltaParams


def add_robot_options(parser: argparse.ArgumentParser, mass_model: bool = True) -> None:
    """``--params FILE``, ``--set NAME=VALUE`` and (optionally) ``--mass-model``."""
    group = parser.add_argument_group("robot")
    group.add_argument("--params", metavar="FILE.toml", type=Path,
                       help="robot parameters in TOML (SI; angles in rad, or NAME_deg in degrees)")
    group.add_argument("--set", metavar="NAME=VALUE", action="append", default=[], dest="assignments",
                       help="override one parameter, e.g. --set L1=0.5 or --set theta1_step_deg=2 (repeatable)")
    if mass_model:
        group.add_argument("--mass-model", choices=MASS_MODELS, default="lumped",
                           help="mass model of the description (default: lumped, the thesis's model)")


def robot_params(args: argparse.Namespace) -> DeltaParams:
    """The parameters an invocation asks for: defaults, then ``--params`` (checked by :func:`input_file`),
    then ``--set``."""
    from ..params import DeltaParams

    path = input_file(args.params, "--params")
    params = DeltaParams.from_toml(path) if path is not None else DeltaParams()
    return params.with_assignments(args.assignments)
