"""Measurement tables: CSV files of named columns, read into checked float arrays, written back.

A measurements file for :func:`~delta_pin.calibrate.fit.calibrate_kinematics` has a header row and the columns
``theta1,theta2,theta3`` (the **encoder** angles [rad] the drives report) and ``x,y,z`` (the platform
centre measured in the base frame [m], e.g. by a laser tracker or a camera), in any order, optionally
``sigma_m`` (the measurement's standard deviation per coordinate [m], > 0); other columns are ignored. A column
that is read may appear only once in the header (which of two ``x`` columns is meant cannot be guessed).
The same reader serves ``delta-pin ik --input`` (``x,y,z``) and ``fk --input`` (``theta1..3``).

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

ANGLE_COLUMNS = ("theta1", "theta2", "theta3")
"""Encoder angles [rad] of motors 1–3."""
POSITION_COLUMNS = ("x", "y", "z")
"""Platform centre in the base frame [m]."""
SIGMA_COLUMN = "sigma_m"
"""Optional: standard deviation of each measured coordinate [m]."""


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
               what: str = "table") -> dict[str, np.ndarray]:
    """Columns of a CSV file with a header row, as float arrays (N,), every value finite.

    Args:
        required: columns that must be present; optional: columns read when present.
        what: how messages name the file (``"measurements"``).

    Raises:
        InvalidParametersError: an unreadable or empty file, a missing column (naming it and the header),
            a row of another length, a value that is not a number or not finite (naming its row and column).
    """
    path = Path(path)
    try:
        with path.open(encoding="utf-8", newline="") as file:
            rows = list(csv.reader(file))
    except UnicodeDecodeError as exc:
        raise InvalidParametersError(f"{what} {path}: not a UTF-8 text file ({exc.reason})", "path", str(path)) \
            from None
    except (OSError, csv.Error) as exc:
        raise InvalidParametersError(f"{what} {path}: cannot read it ({exc})", "path", str(path)) from None
    rows = [row for row in rows if any(cell.strip() for cell in row)]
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
    out = {name: np.empty(len(body)) for name in wanted}
    for r, row in enumerate(body):
        if len(row) != len(header):
            raise InvalidParametersError(f"{what} {path}: row {r + 1} has {len(row)} cells, the header "
                                         f"{len(header)}", "row", r + 1)
        for name in wanted:
            cell = row[index[name]].strip()
            try:
                value = float(cell)
            except ValueError:
                raise InvalidParametersError(f"{what} {path}: row {r + 1}, column {name}: not a number "
                                             f"({cell!r})", name, cell) from None
            if not math.isfinite(value):
                raise InvalidParametersError(f"{what} {path}: row {r + 1}, column {name}: not finite ({cell}); every "
                                             "value must be finite", name, value)
            out[name][r] = value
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


def read_measurements(path: str | Path) -> Measurements:
    """A measurements file (see the module's doc) as :class:`Measurements`."""
    table = read_table(path, (*ANGLE_COLUMNS, *POSITION_COLUMNS), (SIGMA_COLUMN,), what="measurements")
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
