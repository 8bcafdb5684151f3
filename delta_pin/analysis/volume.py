"""The volume of the effective workspace: the midpoint rule on a Cartesian grid, and that grid's domain.

A joint-space grid is non-uniform in Cartesian space (points crowd where the Jacobian is small),
so counting occupied voxels of the effective point cloud is a poor volume estimate. Instead
:func:`~delta_pin.workspace_limits.in_effective_workspace` decides, for any Cartesian point, whether it
belongs to the effective workspace (elbow-out IK, θ1i within [theta1_min, theta1_max], the lower sphere
intersection, the grid's constraints), and the **volume** is the midpoint rule on a regular Cartesian grid of
cells of about ``cell_m`` filling the constraint box within the robot's reach (:func:`cartesian_domain`;
deterministic; for the thesis robot with a box opened to ±1 m it changes by < 0.5 % between 3 cm, 2 cm,
1.5 cm and 1 cm cells). The same domain and cells serve the solids' search (:mod:`delta_pin.analysis.inscribed`).
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from functools import partial

import numpy as np

from ..errors import InvalidParametersError, as_real
from ..params import DeltaParams
from ..workspace_limits import effective_mask
from .chunked import Progress, chunk_bounds, chunk_runner, map_chunks

#: Default Cartesian resolution of the volume, cylinder and box estimates [m].
DEFAULT_CELL_M = 0.02

MAX_CELL_M = 1000.0
"""The largest ``cell_m`` [m]: a cell larger than any workspace the parameters allow."""


def estimate_volume(params: DeltaParams, cell_m: float = DEFAULT_CELL_M, *, workers: int | None = None,
                    executor: Executor | None = None) -> float:
    """Volume of the effective workspace [m³]: midpoint rule on a Cartesian grid.

    The domain is the constraint box, clipped to the robot's reach (|x|, |y| ≤ |RA − RB| + L1 + L2,
    |z| ≤ L1 + L2); it is tiled by cells of about ``cell_m`` (each side adjusted so that a whole
    number of cells fits) and the volume is (cells whose centre is in the effective workspace)
    × (cell volume). Only boundary cells err, by at most a cell each and with random signs.
    ``workers``, ``executor``: what evaluates the chunks (see :func:`~delta_pin.analysis.workspace.analyze_workspace`).
    """
    check_cell(cell_m)
    with chunk_runner(workers, executor) as pool:
        return pooled_volume(params, cell_m, pool)


def pooled_volume(params: DeltaParams, cell_m: float, pool: Executor | None,
                  progress: Progress | None = None) -> float:
    """:func:`estimate_volume` [m³] on an executor the caller holds (``None``: inline), with ``progress(done,
    total)`` over the cells; ``cell_m`` already checked (:func:`check_cell`)."""
    axes, sides = zip(*(cell_centres(lo, hi, cell_m) for lo, hi in cartesian_domain(params)), strict=True)
    shape = tuple(len(a) for a in axes)
    counts = map_chunks(partial(_count_effective_cells, params, axes), chunk_bounds(math.prod(shape)), pool,
                        progress)
    return sum(counts) * math.prod(sides)


def _count_effective_cells(params: DeltaParams, axes: tuple[np.ndarray, ...], start: int, stop: int) -> int:
    """How many of the cells start … stop − 1 (flat index over the axes' grid) have their centre inside."""
    i, j, k = np.unravel_index(np.arange(start, stop), tuple(len(a) for a in axes))
    return int(np.count_nonzero(effective_mask(params, np.column_stack([axes[0][i], axes[1][j], axes[2][k]]))))


def cartesian_domain(params: DeltaParams) -> list[tuple[float, float]]:
    """Cartesian bounds ``[(x_lo, x_hi), (y_lo, y_hi), (z_lo, z_hi)]`` [m] that contain the effective workspace:
    the constraint box within the farthest any leg reaches (an empty side is ``(lo, lo)``)."""
    legs = params.legs  # the farthest any leg reaches
    r_xy = max(abs(leg.RA - leg.RB) + leg.L1 + leg.L2 for leg in legs)
    r_z = max(leg.L1 + leg.L2 for leg in legs)
    bounds = [(max(params.x_min, -r_xy), min(params.x_max, r_xy)),
              (max(params.y_min, -r_xy), min(params.y_max, r_xy)),
              (max(params.z_min, -r_z), min(params.z_max, r_z))]
    return [(lo, max(lo, hi)) for lo, hi in bounds]


def cell_centres(lo: float, hi: float, cell_m: float) -> tuple[np.ndarray, float]:
    """Centres (n,) [m] of a whole number n ≥ 1 of equal cells of about ``cell_m`` tiling [lo, hi], and their
    side [m]."""
    n = max(1, math.ceil((hi - lo) / cell_m - 1e-9))
    side = (hi - lo) / n
    return lo + side * (np.arange(n) + 0.5), side


def check_cell(cell_m: float) -> None:
    """Raise :class:`~delta_pin.errors.InvalidParametersError` unless ``cell_m`` is a length in (0,
    :data:`MAX_CELL_M`] m."""
    if not (math.isfinite(as_real(cell_m, "cell_m", "m")) and 0.0 < cell_m <= MAX_CELL_M):  # as_real: else an error
        raise InvalidParametersError(f"cell_m must be a length in (0, {MAX_CELL_M:g}] m, got {cell_m:.6g}", "cell_m",
                                     cell_m)
