"""Measurements files: measured poses as CSV tables (:mod:`delta_pin.tables`), read and written.

A measurements file for :func:`~delta_pin.calibrate.fit.calibrate_kinematics` has a header row and the columns
``theta1,theta2,theta3`` (the **encoder** angles [rad] the drives report) and ``x,y,z`` (the platform
centre measured in the base frame [m], e.g. by a laser tracker or a camera), in any order, optionally
``sigma_m`` (the measurement's standard deviation per coordinate [m], > 0); other columns are ignored. A column
that is read may appear only once in the header (which of two ``x`` columns is meant cannot be guessed).
The same reader serves ``delta-pin ik --input`` (``x,y,z``) and ``fk --input`` (``theta1..3``).

**What a file may hold.** A table as :mod:`delta_pin.tables` reads it (a byte-order mark, CRLF and blank lines
accepted; messages naming the data row and line, the column, the value and its range), every value within its
column's physical range (:func:`column_ranges`): an encoder angle within one turn either way, a position within
twice the robot's reach, a σ above 0 and within the reach.

**Rows and poses.** A pose is a distinct triple of encoder angles. :func:`distinct_rows` drops the rows that are
exact copies of an earlier row (the same angles, position and σ to the last bit: a copied line, not another
measurement); :func:`pose_index` groups the rows that remain by their encoder angles, so that repeated
measurements of one pose (the same angles, other positions) count as one pose, measured several times.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidParametersError, as_float_array, check_batch
from ..params import DeltaParams
from ..tables import ANGLE_COLUMNS, POSITION_COLUMNS, SIGMA_COLUMN, column_ranges, read_table, write_table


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


def write_measurements(path: str | Path, data: Measurements) -> None:
    """``data`` as a measurements file (``theta1..3, x, y, z`` and, when known, ``sigma_m``)."""
    columns = [*ANGLE_COLUMNS, *POSITION_COLUMNS]
    table = np.hstack([data.theta, data.position])
    if data.sigma is not None:
        columns.append(SIGMA_COLUMN)
        table = np.hstack([table, data.sigma[:, None]])
    write_table(path, columns, table)
