"""The ``delta-pin`` command line: a thin edge over the library.

Each subcommand (a module of :mod:`delta_pin.commands`, which also holds the parts they share)
parses its arguments, calls the library and prints or writes the result. This module builds the
parser from them and is the entry point: package errors (:class:`~delta_pin.errors.DeltaPinError`
and all its subclasses: invalid input, unreachable or singular configurations, infeasible requests,
unconverged solvers, missing optional dependencies) and bad arguments become one line on stderr and
exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from .commands import UsageError, control, cycle, mjcf, torques, urdf, validate, view, workspace
from .errors import DeltaPinError

PROG = "delta-pin"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, not argparse's usage block
        raise UsageError(f"{self.prog}: {message}")


SUBCOMMANDS = (urdf, mjcf, torques, workspace, view, validate, cycle, control)
"""One module per subcommand, in ``--help`` order; each has ``register(subparsers)``."""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Model-driven kinematics and dynamics of rotary delta robots.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in SUBCOMMANDS:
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
