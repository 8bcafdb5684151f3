"""The command line's promise, and the one error a bad input raises.

**The promise.** A bad input gives exit code 2 and one line on stderr naming the value and the
limit, never a traceback, and leaves no output file behind (not even a partial one); a good one
writes every file it was asked for, or none. Every subcommand keeps it with these parts, in this
order:

1. **Options** are checked first, their limits stated (:mod:`~delta_pin.commands._values`:
   ``check_range``, ``check_count``).
2. **Input files** (:mod:`~delta_pin.commands._inputs`: ``input_file``): missing, a directory, not a
   regular file (a FIFO would block), unreadable → one line naming the option and the path.
3. **Output files** are declared on an ``Outputs`` (:mod:`~delta_pin.commands._outputs`) before anything is
   computed (``Outputs.add``): the extension must name the format the command writes (``FORMATS``),
   the target may not be a directory or a special file, two options may not name one file, and no
   output may be one of the inputs, by any name or link (:mod:`~delta_pin.commands._in_out`). Entering
   the ``with outputs:`` block reserves a temporary file next to each target (proving that the
   directory exists and is writable); ``Outputs.write`` fills it, and leaving the block renames
   them all into place, or, on any exception (a package error, Ctrl-C), removes them. An output
   directory (``validate --out``) is checked by ``output_dir``: new in an existing directory, empty, or
   with ``--force`` one holding other files.
4. **Resources** are estimated before anything large is allocated and checked against the
   ``Budget`` (:mod:`~delta_pin.commands._budget`) of ``--max-samples N`` and ``--max-memory-gb G``;
   above it the command refuses, naming the estimate and the option that raises the budget.
5. **Progress** of anything that may run longer than a second, in :mod:`delta_pin.commands._progress`:
   ``progress_bar``, a tqdm bar on stderr that appears only on a terminal and only after ``PROGRESS_DELAY_S``.

Numbers written for people or programs never show ``-0`` (:mod:`~delta_pin.commands._writers`:
``no_negative_zero``, ``json_text``, ``fixed``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ._in_out import SameFileError


class UsageError(Exception):
    """A command-line usage problem (reported in one line, exit 2)."""


def refuse_same_file(claim: Callable[..., None], *args: Any) -> None:
    """``claim(*args)`` (one of the claims of :mod:`~delta_pin.commands._in_out`), its refusal as a
    :class:`UsageError`."""
    try:
        claim(*args)
    except SameFileError as exc:
        raise UsageError(str(exc)) from None
