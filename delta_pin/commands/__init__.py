"""Subcommands of the ``delta-pin`` command line, one module each, and the parts they share.

:mod:`delta_pin.cli` builds the parser from the subcommand modules and turns errors into exit
codes; the subcommands import their shared parts from here, never from :mod:`delta_pin.cli`, so
the dependency runs one way (``cli`` → ``commands``).

Each subcommand module has ``register(subparsers)`` and imports the heavy library parts inside
its handler, so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from ..description import MASS_MODELS
from ..params import DeltaParams


class UsageError(Exception):
    """A command-line usage problem (reported in one line, exit 2)."""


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
    """The parameters an invocation asks for: defaults, then ``--params``, then ``--set``."""
    params = DeltaParams.from_toml(args.params) if args.params else DeltaParams()
    return params.with_assignments(args.assignments)


def write_text(text: str, output: Path | None) -> None:
    """Write ``text`` to ``output``, or to stdout without one."""
    if output is None:
        sys.stdout.write(text)
        return
    write_output(output, lambda path: path.write_text(text, encoding="utf-8"))


def write_output(path: Path, writer: Callable[[Path], object], *, prog: str | None = None) -> None:
    """Run ``writer(path)``; an ``OSError`` (no such directory, no permission, …) becomes one line.

    Args:
        writer: writes the file, e.g. ``lambda p: np.savetxt(p, table)`` or a figure's save.
        prog: the message's prefix (``"delta-pin workspace"`` gives "delta-pin workspace: error: …");
            without it the command line adds its own ("delta-pin: error: …").

    Raises:
        UsageError: ``cannot write PATH: REASON``.
    """
    try:
        writer(path)
    except OSError as exc:
        prefix = f"{prog}: error: " if prog else ""
        raise UsageError(f"{prefix}cannot write {path}: {exc.strerror}") from None
