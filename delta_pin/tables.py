"""Tables of named columns in CSV files: read into checked float arrays, written back at full precision.

**What a file may hold.** UTF-8 text, with or without a byte-order mark (as spreadsheet programs write it), lines
ending in LF or CRLF, blank lines ignored; a header row naming the columns, in any order, other columns ignored.
A column that is read may appear only once in the header (which of two ``x`` columns is meant cannot be
guessed). Every value read must be a finite number, and within its column's physical range when it has one
(:class:`ColumnRange`). Messages name a value by its **data row** (1-based, the header not counted: the
numbering of ``ik``'s and ``fk``'s ``unreachable_rows``) and its line in the file (the header's is 1), the column,
the value and the range.

**A robot's columns.** The position and encoder-angle columns (``x,y,z``, ``theta1..3``, ``sigma_m``) have
physical ranges for a given robot (:func:`column_ranges`): an angle within :data:`ONE_TURN` either way (the
commands' limit on a motor angle too), a position within twice the robot's :func:`reach`, a σ above 0 and
within it.

The readers of the package's files use it: measurements (:mod:`delta_pin.calibrate.measurements`), the point
inputs of ``ik`` and ``fk``, and the identification data (:mod:`delta_pin.identify.data`).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InvalidParametersError
from .params import DeltaParams


@dataclass(frozen=True)
class ColumnRange:
    """The physical range of a table's column: ``low ≤ value ≤ high`` (``low < value`` with ``low_open``).

    Attributes:
        unit: the column's unit, for messages; why: where the range comes from, in words ("one turn either way").
    """

    low: float
    high: float
    unit: str
    why: str
    low_open: bool = False

    def outside(self, values: np.ndarray) -> np.ndarray:
        """(N,) bool: the values outside the range (NaN and infinities included)."""
        values = np.asarray(values, dtype=float)
        above = values > self.low if self.low_open else values >= self.low
        return ~(above & (values <= self.high))

    def text(self) -> str:
        """``[-6.28319, 6.28319] rad (one turn either way)``."""
        return f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}] {self.unit} ({self.why})"


class Table(dict[str, np.ndarray]):
    """The columns of a CSV file (name → (N,) float array), and where each data row is in the file.

    Attributes:
        lines: (N,) the line of the file each data row ends on (the header's is 1); label: how messages name the
            file (``"measurements m.csv"``).
    """

    lines: np.ndarray
    label: str

    def row(self, k: int) -> str:
        """How messages name data row ``k`` (0-based): ``data row 3 (line 4)``."""
        return f"data row {k + 1} (line {int(self.lines[k])})"


def read_table(path: str | Path, required: Sequence[str], optional: Sequence[str] = (), *,
               what: str = "table", ranges: dict[str, ColumnRange] | None = None) -> Table:
    """Columns of a CSV file with a header row (see the module's doc), as float arrays (N,), every value finite.

    Args:
        required: columns that must be present; optional: columns read when present.
        what: how messages name the file (``"measurements"``).
        ranges: the physical range of each column that has one (e.g.
            :func:`~delta_pin.tables.column_ranges`).

    Raises:
        InvalidParametersError: an unreadable or empty file, a missing column (naming it and the header), a column
            named twice, a row of another length, a value that is not a number, not finite or outside its column's
            range (naming its data row, line, column, value and the range).
    """
    path = Path(path)
    rows: list[list[str]] = []
    lines: list[int] = []
    try:
        # utf-8-sig: a byte-order mark is no part of the first column's name; newline="": csv reads CRLF itself
        with path.open(encoding="utf-8-sig", newline="") as file:
            reader = csv.reader(file)
            for row in reader:
                if any(cell.strip() for cell in row):  # blank lines are ignored
                    rows.append(row)
                    lines.append(reader.line_num)
    except UnicodeDecodeError as exc:
        raise InvalidParametersError(f"{what} {path}: not a UTF-8 text file ({exc.reason})", "path", str(path)) \
            from None
    except (OSError, csv.Error) as exc:
        raise InvalidParametersError(f"{what} {path}: cannot read it ({exc})", "path", str(path)) from None
    if not rows:
        needs = f"a header row with {', '.join(required)}" if required else "a header row naming its columns"
        raise InvalidParametersError(f"{what} {path}: empty; it needs {needs} and rows of numbers", "path", str(path))
    header = [cell.strip() for cell in rows[0]]
    twice = [name for name in (*required, *optional) if header.count(name) > 1]
    if twice:
        columns = [k + 1 for k, name in enumerate(header) if name == twice[0]]
        raise InvalidParametersError(f"{what} {path}: column {twice[0]} appears {len(columns)} times in the header "
                                     f"(columns {', '.join(map(str, columns))}); each column must be named once",
                                     twice[0], header)
    missing = [name for name in required if name not in header]
    if missing:
        raise InvalidParametersError(f"{what} {path}: missing column{'s' if len(missing) > 1 else ''} "
                                     f"{', '.join(missing)} (header: {', '.join(header) or 'empty'})",
                                     missing[0], header)
    wanted = [name for name in (*required, *optional) if name in header]
    index = {name: header.index(name) for name in wanted}
    body = rows[1:]
    if not body:
        raise InvalidParametersError(f"{what} {path}: no data rows below the header", "path", str(path))
    out = Table({name: np.empty(len(body)) for name in wanted})
    out.lines, out.label = np.array(lines[1:], dtype=int), f"{what} {path}"
    for r, row in enumerate(body):
        if len(row) != len(header):
            raise InvalidParametersError(f"{out.label}: {out.row(r)} has {len(row)} cells, the header "
                                         f"{len(header)}", "row", r + 1)
        for name in wanted:
            cell = row[index[name]].strip()
            try:
                out[name][r] = float(cell)
            except ValueError:
                raise InvalidParametersError(f"{out.label}: {out.row(r)}, column {name}: not a number "
                                             f"({cell!r})", name, cell) from None
    for name in wanted:  # after parsing, vectorized: a million rows are checked in milliseconds
        limits = (ranges or {}).get(name)
        bad = ~np.isfinite(out[name]) if limits is None else limits.outside(out[name])
        if bad.any():
            r = int(np.argmax(bad))
            value = float(out[name][r])
            must = " and ".join((["be finite"] if not math.isfinite(value) else [])
                                + ([f"lie in {limits.text()}"] if limits is not None else []))
            unit = "" if limits is None else f" {limits.unit}"
            raise InvalidParametersError(f"{out.label}: {out.row(r)}, column {name} must {must}, got {value:.6g}{unit}",
                                         name, value)
    return out


def read_header(path: str | Path, what: str = "table") -> list[str]:
    """The header of a CSV file as :func:`read_table` reads it: the first non-empty row, its cells stripped ([] for
    an empty or unreadable file, whose problem :func:`read_table` names).

    Raises:
        InvalidParametersError: not a UTF-8 text file.
    """
    path = Path(path)
    try:
        with path.open(encoding="utf-8-sig", newline="") as file:  # as read_table reads it
            for row in csv.reader(file):
                if any(cell.strip() for cell in row):
                    return [cell.strip() for cell in row]
    except UnicodeDecodeError as exc:
        raise InvalidParametersError(f"{what} {path}: not a UTF-8 text file ({exc.reason})", "path", str(path)) \
            from None
    except (OSError, csv.Error):
        pass  # read_table names the problem
    return []


def write_table(path: str | Path, columns: Sequence[str], values: np.ndarray,
                valid: np.ndarray | None = None, blank: Sequence[str] = (),
                progress: Callable[[int], object] | None = None) -> None:
    """A CSV with a header row and ``values`` (N, len(columns)) at full precision (``%.17g``), no −0.

    Args:
        valid: (N,) bool; in the rows where it is False the ``blank`` columns are left empty (an
            unreachable point's angles are not numbers, and are not written as any).
        progress: ``progress(rows written)`` every 20 000 rows and at the end.

    Raises:
        InvalidParametersError: a non-finite value in a cell that is written (never written silently).
    """
    values = np.asarray(values, dtype=float) + 0.0
    shown = np.ones(values.shape, dtype=bool)
    if valid is not None:
        for k, name in enumerate(columns):
            if name in blank:
                shown[:, k] = valid
    if not np.all(np.isfinite(values[shown])):
        raise InvalidParametersError("internal error: a non-finite value in a table to be written", None, None)
    with open(path, "w", encoding="utf-8", newline="\n") as file:
        file.write(",".join(columns) + "\n")
        for done, (row, keep) in enumerate(zip(values, shown, strict=True), 1):
            file.write(",".join(f"{v:.17g}" if k else "" for v, k in zip(row, keep, strict=True)) + "\n")
            if progress is not None and (done % 20_000 == 0 or done == len(values)):
                progress(done)


# ---------------------------------------------------------------------------- a robot's columns
ANGLE_COLUMNS = ("theta1", "theta2", "theta3")
"""Encoder angles [rad] of motors 1–3."""
POSITION_COLUMNS = ("x", "y", "z")
"""Platform centre in the base frame [m]."""
SIGMA_COLUMN = "sigma_m"
"""Optional: standard deviation of each measured coordinate [m]."""

REACH_FACTOR = 2.0
"""Positions read from a file lie within this many times the robot's reach (:func:`reach`) of the base centre in
each coordinate: a measured robot may be somewhat larger than its nominal parameters, a value beyond twice its
reach is no position of it (a length in mm instead of m, a wrong column)."""

ONE_TURN = 2.0 * math.pi
"""The largest |motor angle| a file or a command may give [rad]: no arm of a rotary delta turns a whole turn (it
would pass through the base and its rods), and an encoder's offset lies within half a turn (the parameters'
range), so a larger angle is no pose; most often it is degrees typed as radians."""

ANGLE_RANGE = ColumnRange(-ONE_TURN, ONE_TURN, "rad", "one turn either way; are they in rad?")
"""An encoder angle's column [rad]: within :data:`ONE_TURN` either way."""


def reach(params: DeltaParams) -> float:
    """The farthest the platform centre can be from the base centre [m]: ``max(|RA − RB| + L1 + L2)`` over the
    legs (a leg's chain stretched straight)."""
    legs = params.leg_arrays
    return float(np.max(np.abs(legs.RA - legs.RB) + legs.L1 + legs.L2))


def column_ranges(params: DeltaParams) -> dict[str, ColumnRange]:
    """The physical ranges of the measurement columns for the robot ``params``: angles within one turn, positions
    within :data:`REACH_FACTOR` times its :func:`reach` in each coordinate, σ in (0, reach]."""
    r = reach(params)
    position = ColumnRange(-REACH_FACTOR * r, REACH_FACTOR * r, "m",
                           f"twice the robot's reach of {r:.4g} m; are they in m?")
    sigma = ColumnRange(0.0, r, "m", f"above 0 and within the robot's reach of {r:.4g} m", low_open=True)
    return {**dict.fromkeys(ANGLE_COLUMNS, ANGLE_RANGE), **dict.fromkeys(POSITION_COLUMNS, position),
            SIGMA_COLUMN: sigma}
