"""The ``delta-pin`` argument parser, assembled from the subcommand modules.

:mod:`delta_pin.cli` (the entry point) imports this module only after it has installed the signal
handling of :mod:`delta_pin.interrupts`, so that a Ctrl-C while the subcommands import ends the run
like any other.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import NoReturn

from .. import __version__
from . import (
    calibrate,
    completion,
    control,
    cycle,
    design,
    fk,
    identify,
    ik,
    line,
    mjcf,
    record,
    ros_package,
    steps,
    torques,
    urdf,
    validate,
    view,
    workspace,
)
from ._usage import UsageError

PROG = "delta-pin"

SUBCOMMANDS = (urdf, mjcf, torques, workspace, view, validate, cycle, steps, control, design, line, ros_package,
               record, ik, fk, calibrate, identify, completion)
"""One module per subcommand, in ``--help`` order; each has ``register(subparsers)``."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, not argparse's usage block
        raise UsageError(f"{self.prog}: {message}")

    def parse_args(  # type: ignore[override]  # typeshed overloads it on the namespace's type
            self, args: Sequence[str] | None = None,
            namespace: argparse.Namespace | None = None) -> argparse.Namespace:
        """The parsed arguments; or, for a subcommand whose result is the parser's own output as ``--help``'s is
        (a ``parser_output(args) -> str`` default: ``completion``), that text on stdout and exit 0, once every
        argument has been read and checked."""
        parsed = super().parse_args(args, namespace)
        output = getattr(parsed, "parser_output", None)
        if output is not None:
            sys.stdout.write(output(parsed))
            self.exit(0)
        return parsed

    def parse_known_args(  # type: ignore[override]  # typeshed overloads it on the namespace's type
            self, args: Sequence[str] | None = None,
            namespace: argparse.Namespace | None = None) -> tuple[argparse.Namespace, list[str]]:
        # argparse drops an attached "--" ("--timestep=--") as if it ended the options and hands the action an
        # empty list instead of a value, past the option's type: refuse it here, before any option sees it
        for token in sys.argv[1:] if args is None else args:
            if token.startswith("--") and token.endswith("=--"):
                self.error(f"argument {token[:-3]}: '--' is not a value")
        return super().parse_known_args(args, namespace)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Model-driven kinematics and dynamics of rotary delta robots.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in SUBCOMMANDS:
        module.register(sub)
    sub.choices[completion.NAME].set_defaults(command_line=parser)  # its script is the whole command line's
    return parser
