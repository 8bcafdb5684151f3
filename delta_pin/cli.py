"""The ``delta-pin`` command line: a thin edge over the library.

Each subcommand parses its arguments, calls the library and prints or writes the result. Package
errors (:class:`~delta_pin.errors.DeltaPinError`) and bad arguments become one line on stderr and
exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .description import MASS_MODELS
from .errors import DeltaPinError
from .params import DeltaParams

PROG = "delta-pin"


class UsageError(Exception):
    """A command-line usage problem (reported in one line, exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not argparse's usage block
        raise UsageError(f"{self.prog}: {message}")


# ---------------------------------------------------------------------------- shared options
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
    try:
        output.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write {output}: {exc.strerror}") from None


# ---------------------------------------------------------------------------- subcommands
def _subcommand_modules():
    """One module per subcommand under ``delta_pin.commands``; each has ``register(subparsers)``.

    A subcommand module imports the heavy library parts inside its handler, so ``--help`` stays fast.
    """
    from .commands import cycle, mjcf, torques, urdf, validate, view, workspace

    return [urdf, mjcf, torques, workspace, view, validate, cycle]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Model-driven kinematics and dynamics of rotary delta robots.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in _subcommand_modules():
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except (UsageError, DeltaPinError) as exc:
        message = " ".join(str(exc).split())
        if not message.startswith(PROG):
            message = f"{PROG}: error: {message}"
        print(message, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
