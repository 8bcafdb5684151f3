"""The ``delta-pin`` command line: a thin edge over the library.

Each subcommand (a module of :mod:`delta_pin.commands`, which also holds the parts they share and the
parser, :mod:`delta_pin.commands.parser`) parses its arguments, calls the library and prints or writes
the result. This module is the entry point: package errors (:class:`~delta_pin.errors.DeltaPinError`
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

Ctrl-C (SIGINT) and SIGTERM, at any moment, end the run with one line (``delta-pin: interrupted``,
``delta-pin: terminated``) and exit code 130 or 143, after every temporary file is removed: the process
entry :func:`run` installs :mod:`delta_pin.interrupts` before anything heavy is imported, which is why
this module imports only the standard library at its top.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, NoReturn

from . import interrupts

if TYPE_CHECKING:
    import argparse

PROG = "delta-pin"


def _one_line(message: str) -> str:
    message = " ".join(message.split())
    return message if message.startswith(PROG) else f"{PROG}: error: {message}"


def _dispatch(argv: list[str] | None) -> int:
    from .commands._conveyor import join_sweep_values
    from .commands._usage import UsageError
    from .commands.parser import build_parser

    try:  # the parser and its options import no NumPy nor the library: --help and a bad option answer at once
        args = build_parser().parse_args(join_sweep_values(sys.argv[1:] if argv is None else list(argv)))
    except UsageError as exc:
        print(_one_line(str(exc)), file=sys.stderr)
        return 2
    return _run(args)


def _run(args: argparse.Namespace) -> int:
    """Run the parsed command ``args`` under the numerics' rules of the module doc; its exit code."""
    import warnings

    import numpy as np

    from .commands._in_out import invocation
    from .commands._usage import UsageError
    from .errors import DeltaPinError

    try:
        with np.errstate(divide="raise", over="raise", invalid="raise"), warnings.catch_warnings(), invocation():
            warnings.filterwarnings("error", category=RuntimeWarning, module=r"delta_pin(\.|$)")
            return int(args.func(args))
    except (UsageError, DeltaPinError) as exc:
        print(_one_line(str(exc)), file=sys.stderr)
        return 2
    except (FloatingPointError, RuntimeWarning) as exc:  # the safety net of the module doc
        if interrupts.received() is not None:
            raise  # a signal that a library turned into this exception: reported as the signal
        print(_one_line(f"numerical failure ({exc}): the input is outside what the models can compute"),
              file=sys.stderr)
        return 2


def _interrupted(exc: BaseException) -> int:
    """The exit code of a run ended by ``exc`` if it stands for a signal (saying so in one line); else
    ``exc`` is raised again."""
    signum = interrupts.signal_of(exc)
    if signum is None:
        raise exc
    print(f"{PROG}: {interrupts.WORDS[signum]}", file=sys.stderr)
    return 128 + signum


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    try:
        return _dispatch(argv)
    except BaseException as exc:  # anything else is raised again by _interrupted
        return _interrupted(exc)


def run() -> NoReturn:
    """The process entry (the ``delta-pin`` script, ``python -m delta_pin``): :func:`main` with SIGINT and
    SIGTERM handled from the first instant this package runs until the process ends."""
    interrupts.install()
    try:
        code = main()
        sys.stdout.flush()  # before the shutdown, where a signal exits at once
        interrupts.exit_at_once_on_signal(PROG)
    except BaseException as exc:  # a signal between the statements above
        code = _interrupted(exc)
        interrupts.exit_at_once_on_signal(PROG)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
