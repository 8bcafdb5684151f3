"""Measurement tables: CSV files of named columns, read into checked float arrays, written back.

A measurements file for :func:`~delta_pin.calibrate.fit.calibrate_kinematics` has a header row and the columns
``theta1,theta2,theta3`` (the **encoder** angles [rad] the drives report) and ``x,y,z`` (the platform
centre measured in the base frame [m], e.g. by a laser tracker or a camera), in any order, optionally
``sigma_m`` (the measurement's standard deviation per coordinate [m], > 0); other columns are ignored. A column
that is read may appear only once in the header (which of two ``x`` columns is meant cannot be guessed).
The same reader serves ``delta-pin ik --input`` (``x,y,z``) and ``fk --input`` (``theta1..3``).

**What a file may hold.** UTF-8 text, with or without a byte-order mark (as spreadsheet programs write it), lines
ending in LF or CRLF, blank lines ignored. Every value read must be a finite number within its column's physical
range (:class:`ColumnRange`, :func:`column_ranges`): an encoder angle within one turn either way, a position
within twice the robot's reach, a σ above 0 and within the reach. Messages name a value by its **data row**
(1-based, the header not counted: the numbering of ``ik``'s and ``fk``'s ``unreachable_rows``) and its line in
the file (the header's is 1), the column, the value and the range.

**Rows and poses.** A pose is a distinct triple of encoder angles. :func:`distinct_rows` drops the rows that are
exact copies of an earlier row (the same angles, position and σ to the last bit: a copied line, not another
measurement); :func:`pose_index` groups the rows that remain by their encoder angles, so that repeated
measurements of one pose (the same angles, other positions) count as one pose, measured several times.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidParametersError, as_float_array, check_batch
from ..params import DeltaParams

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


ANGLE_RANGE = ColumnRange(-2.0 * math.pi, 2.0 * math.pi, "rad", "one turn either way; are they in rad?")
"""An encoder angle [rad]: an arm's angle lies within half a turn of horizontal and its encoder offset within
another half (the parameters' range), so an encoder angle beyond one turn is no angle of the robot's."""


def reach(params: DeltaParams) -> float:
    """The farthest the platform centre can be from the base centre [m]: ``max(|RA − RB| + L1 + L2)`` over the
    legs (a leg's chain stretched straight)."""
    return float(np.max(np.abs(params.leg_array("RA") - params.leg_array("RB")) + params.leg_array("L1")
                        + params.leg_array("L2")))


def column_ranges(params: DeltaParams) -> dict[str, ColumnRange]:
    """The physical ranges of the measurement columns for the robot ``params``: angles within one turn, positions
    within :data:`REACH_FACTOR` times its :func:`reach` in each coordinate, σ in (0, reach]."""
    r = reach(params)
    position = ColumnRange(-REACH_FACTOR * r, REACH_FACTOR * r, "m",
                           f"twice the robot's reach of {r:.4g} m; are they in m?")
    sigma = ColumnRange(0.0, r, "m", f"above 0 and within the robot's reach of {r:.4g} m", low_open=True)
    return {**dict.fromkeys(ANGLE_COLUMNS, ANGLE_RANGE), **dict.fromkeys(POSITION_COLUMNS, position),
            SIGMA_COLUMN: sigma}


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


@dataclass(frozen=True)
class Measurements:
    """N measured poses.

    Attributes:
        theta: (N, 3) encoder angles [rad]; position: (N, 3) measured platform centres [m] (base frame);
        sigma: (N,) standard deviation of each coordinate [m], or ``None`` (unknown, equal for all).
    """

    theta: np.ndarray
    position: np.ndarray
    sigma: np.ndarray | None = None

    def __post_init__(self) -> None:
        theta, _ = check_batch(self.theta, "encoder angles theta1..3")
        position, _ = check_batch(self.position, "measured positions x, y, z", samples=len(theta))
        object.__setattr__(self, "theta", theta)
        object.__setattr__(self, "position", position)
        if self.sigma is not None:
            raw = as_float_array(self.sigma, SIGMA_COLUMN)
            if raw.shape != (len(theta),):
                raise InvalidParametersError(f"{SIGMA_COLUMN} must have shape ({len(theta)},), one σ per pose, got "
                                             f"{raw.shape}", SIGMA_COLUMN, raw)
            sigma = np.asarray(check_batch(raw[:, None], SIGMA_COLUMN, width=1)[0][:, 0])
            if not np.all(sigma > 0.0):
                k = int(np.argmax(~(sigma > 0.0)))
                raise InvalidParametersError(f"{SIGMA_COLUMN} must be > 0 m, got {sigma[k]:g} at pose {k}",
                                             SIGMA_COLUMN, sigma[k])
            object.__setattr__(self, "sigma", sigma)

    def __len__(self) -> int:
        return len(self.theta)

    def subset(self, index: np.ndarray) -> Measurements:
        """The poses ``index`` (an index array or a boolean mask)."""
        return Measurements(self.theta[index], self.position[index],
                            None if self.sigma is None else self.sigma[index])


def read_table(path: str | Path, required: Sequence[str], optional: Sequence[str] = (), *,
               what: str = "table", ranges: dict[str, ColumnRange] | None = None) -> Table:
    """Columns of a CSV file with a header row (see the module's doc), as float arrays (N,), every value finite.

    Args:
        required: columns that must be present; optional: columns read when present.
        what: how messages name the file (``"measurements"``).
        ranges: the physical range of each column that has one (e.g. :func:`column_ranges`).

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


def distinct_rows(data: Measurements) -> tuple[Measurements, np.ndarray, np.ndarray]:
    """``data`` without the rows that are exact copies of an earlier row.

    A copy has the same encoder angles, position and σ (when given) to the bit; the first occurrence is kept.

    Returns:
        the kept rows, their indices (R,) in ``data``, and for every row of ``data`` (N,) the index of the first
        row it equals (itself when it is no copy).
    """
    columns = [data.theta, data.position] + ([data.sigma[:, None]] if data.sigma is not None else [])
    _, first, inverse = np.unique(np.hstack(columns), axis=0, return_index=True, return_inverse=True)
    kept = np.sort(first)
    return (data if len(kept) == len(data) else data.subset(kept)), kept, first[np.asarray(inverse).reshape(-1)]


def pose_index(theta: np.ndarray) -> np.ndarray:
    """The pose of every row (N,) of encoder angles (N, 3): rows with equal angles (to the bit) share one; poses are
    numbered 0, 1, … in the order they first appear."""
    _, first, inverse = np.unique(np.asarray(theta, dtype=float), axis=0, return_index=True, return_inverse=True)
    order = np.empty(len(first), dtype=int)
    order[np.argsort(first)] = np.arange(len(first))
    return order[np.asarray(inverse).reshape(-1)]


def read_measurements(path: str | Path, params: DeltaParams | None = None) -> Measurements:
    """A measurements file (see the module's doc) as :class:`Measurements`, its values within the
    :func:`column_ranges` of the robot ``params`` (default: the thesis robot, :class:`DeltaParams`)."""
    table = read_table(path, (*ANGLE_COLUMNS, *POSITION_COLUMNS), (SIGMA_COLUMN,), what="measurements",
                       ranges=column_ranges(DeltaParams() if params is None else params))
    theta = np.stack([table[c] for c in ANGLE_COLUMNS], axis=1)
    position = np.stack([table[c] for c in POSITION_COLUMNS], axis=1)
    return Measurements(theta, position, table.get(SIGMA_COLUMN))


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


def write_measurements(path: str | Path, data: Measurements) -> None:
    """``data`` as a measurements file (``theta1..3, x, y, z`` and, when known, ``sigma_m``)."""
    columns = [*ANGLE_COLUMNS, *POSITION_COLUMNS]
    table = np.hstack([data.theta, data.position])
    if data.sigma is not None:
        columns.append(SIGMA_COLUMN)
        table = np.hstack([table, data.sigma[:, None]])
    write_table(path, columns, table)
