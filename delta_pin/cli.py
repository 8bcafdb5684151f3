"""The ``delta-pin`` command line: a thin edge over the library.

Each subcommand (a module of :mod:`delta_pin.commands`, which also holds the parts they share)
parses its arguments, calls the library and prints or writes the result. This module builds the
parser from them and is the entry point: package errors (:class:`~delta_pin.errors.DeltaPinError`
and all its subclasses: invalid input, unreachable or singular configurations, infeasible requests,
unconverged solvers, missing optional dependencies) and bad arguments become one line on stderr and
exit code 2, never a traceback.

The library's numerics run with NumPy's floating-point warnings turned into errors (division by
zero, overflow, an invalid operation; underflow stays quiet), in this thread by ``np.errstate`` and
in the library's worker threads by a warnings filter on ``RuntimeWarning`` raised from delta_pin's
code: a value that would otherwise have become a NaN or an infinity in an output, with a warning on
stderr, stops the command instead. No such case is known (the fuzz test ``tests/commands/test_cli_fuzz.py``
looks for them); if one happens it is reported like a package error, in one line that says it is a
numerical failure.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from typing import NoReturn

import numpy as np

from . import __version__
from .commands import (
    UsageError,
    calibrate,
    control,
    cycle,
    design,
    fk,
    identify,
    ik,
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
from .commands._conveyor import join_sweep_values
from .commands._in_out import invocation
from .errors import DeltaPinError

PROG = "delta-pin"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, not argparse's usage block
        raise UsageError(f"{self.prog}: {message}")

    def parse_known_args(  # type: ignore[override]  # typeshed overloads it on the namespace's type
            self, args: Sequence[str] | None = None,
            namespace: argparse.Namespace | None = None) -> tuple[argparse.Namespace, list[str]]:
        # argparse drops an attached "--" ("--timestep=--") as if it ended the options and hands the action an
        # empty list instead of a value, past the option's type: refuse it here, before any option sees it
        for token in sys.argv[1:] if args is None else args:
            if token.startswith("--") and token.endswith("=--"):
                self.error(f"argument {token[:-3]}: '--' is not a value")
        return super().parse_known_args(args, namespace)


SUBCOMMANDS = (urdf, mjcf, torques, workspace, view, validate, cycle, steps, control, design, ros_package, record,
               ik, fk, calibrate, identify)
"""One module per subcommand, in ``--help`` order; each has ``register(subparsers)``."""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Model-driven kinematics and dynamics of rotary delta robots.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in SUBCOMMANDS:
        module.register(sub)
    return parser


def _one_line(message: str) -> str:
    message = " ".join(message.split())
    return message if message.startswith(PROG) else f"{PROG}: error: {message}"


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(join_sweep_values(sys.argv[1:] if argv is None else list(argv)))
        with np.errstate(divide="raise", over="raise", invalid="raise"), warnings.catch_warnings(), invocation():
            warnings.filterwarnings("error", category=RuntimeWarning, module=r"delta_pin(\.|$)")
            return int(args.func(args))
    except (UsageError, DeltaPinError) as exc:
        print(_one_line(str(exc)), file=sys.stderr)
        return 2
    except (FloatingPointError, RuntimeWarning) as exc:  # the safety net of the module doc
        print(_one_line(f"numerical failure ({exc}): the input is outside what the models can compute"),
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
