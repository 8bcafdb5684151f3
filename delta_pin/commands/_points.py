"""What ``delta-pin ik`` and ``delta-pin fk`` share: one point on the command line or a CSV of many.

Angles in and out are **encoder** angles θ_encoder = θ − encoder_offset [rad] (what a drive commands
and reports; for a robot without offsets the arm angles of the README's conventions); positions are the
platform centre in the base frame [m].
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

from ._budget import Budget, add_budget_options
from ._inputs import input_file
from ._usage import UsageError

if TYPE_CHECKING:  # NumPy and the library are imported when a command runs, so that --help stays fast
    import numpy as np

CSV_BYTES_PER_ROW = 12
"""The fewest bytes a CSV row of three numbers can take ("0,0,0\\n" is 6; typical rows take 30–60): the
row estimate from a file's size, before it is read, errs on the safe side."""
CHUNK = 20_000
"""Rows ik and fk compute at a time: the progress bar's step, and a bound on the temporaries."""
BYTES_PER_ROW = 400
"""Memory per row while reading and computing [bytes]: Python's cells (3 strings, ~50 B each), the lists,
the float arrays of the inputs, outputs and masks, and the CSV's text."""


def add_point_options(parser: argparse.ArgumentParser, names: tuple[str, str, str], unit: str,
                      columns: tuple[str, str, str]) -> None:
    """The positional point, ``--input FILE.csv`` and ``-o OUT.csv``, ``--json`` and the budget."""
    parser.add_argument("point", nargs="*", type=float, metavar=names[0],
                        help=f"one point: {' '.join(names)} [{unit}]")
    parser.add_argument("--input", type=Path, metavar="FILE.csv",
                        help=f"many points: a CSV with a header row and the columns {','.join(columns)} [{unit}]")
    parser.add_argument("-o", "--output", type=Path, metavar="OUT.csv",
                        help="with --input: write the input columns, the results and a reachable column (1/0; the "
                             "results of an unreachable row are left empty)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_budget_options(parser)


def point_or_file(args: argparse.Namespace, names: tuple[str, str, str]) -> np.ndarray | None:
    """The command line's point (3,), or None when the points come from ``--input`` (which needs ``-o``).

    Raises:
        UsageError: neither or both, a point of other than three numbers, a non-finite coordinate,
            ``-o`` without ``--input``.
    """
    import numpy as np

    if args.input is not None:
        if args.point:
            raise UsageError(f"give either {' '.join(names)} or --input FILE.csv, not both")
        if args.output is None:
            raise UsageError("--input needs -o OUT.csv")
        input_file(args.input, "--input")
        return None
    if len(args.point) != 3:
        raise UsageError(f"give one point as {' '.join(names)} (three numbers), or --input FILE.csv; got "
                         f"{len(args.point)} number{'s' if len(args.point) != 1 else ''}")
    if args.output is not None:
        raise UsageError("-o writes the results of --input FILE.csv; for one point use --json")
    for name, value in zip(names, args.point, strict=True):
        if not math.isfinite(value):
            raise UsageError(f"{name} must be a finite number, got {value}")
    return np.array(args.point, dtype=float)


def check_rows(args: argparse.Namespace, path: Path, label: str = "--input") -> None:
    """Refuse a file whose rows (estimated from its size) exceed the budget, before reading it; ``label`` is how
    the command line names the file (its option, or its positional argument's name)."""
    rows = path.stat().st_size / CSV_BYTES_PER_ROW
    Budget.from_args(args).check(f"{label} {path} (up to {rows:.3g} rows by its size)", samples=rows,
                                 memory_bytes=rows * BYTES_PER_ROW)
