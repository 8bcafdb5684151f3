"""Workspace analysis: the thesis's discretization method, its constraints and usable volumes.

The discretization method (the seed's objective 3)
---------------------------------------------------
1. **Grid.** Every combination of the three motor angles θ1i ∈ {θmin, θmin + Δθ, …, θmax}
   (``params.theta1_min``, ``theta1_max``, ``theta1_step``; both ends included, and Δθ must
   divide the range): n³ combinations, n = (θmax − θmin)/Δθ + 1. The defaults, −90°…90° by 5°,
   give 37³ = 50 653.
2. **Forward kinematics** of each combination. A combination is *reachable* when the three
   forearm spheres meet (the loops close); FK takes the lower of the two intersections, as
   :func:`~delta_pin.kinematics.forward_kinematics` does.
3. **Constraints**, each evaluated on every reachable point (limits from ``params``): the six of
   :mod:`delta_pin.workspace_limits` (``theta2``, ``theta3``, ``det_jx``, ``det_jtheta``, ``box``, ``dexterity``;
   its table gives each one's test and unit, and what the singularity margins mean). Which values
   apply is the parameters' rule: the thesis's on the thesis robot, derived from the geometry on
   any other (:func:`~delta_pin.workspace_limits.limits_rule`).

**Counting semantics.** ``grid_points`` = n³; ``reachable`` = grid combinations whose FK
exists; ``removed[c]`` = how many *reachable* points violate constraint ``c``. The constraints
are counted **separately**, so a point violating several is counted under each and the removed
counts overlap (they need not add up to ``reachable − effective``); ``effective`` = reachable
points that satisfy all constraints.

Usable volumes (Cartesian, IK-based)
------------------------------------
A joint-space grid is non-uniform in Cartesian space (points crowd where the Jacobian is small),
so counting occupied voxels of the effective point cloud is a poor volume estimate. Instead
:func:`in_effective_workspace` decides, for any Cartesian point, whether it belongs to the
effective workspace: elbow-out IK, θ1i within [theta1_min, theta1_max], the point is the
lower sphere intersection (the one FK returns), and exactly the same constraints. The θ2 limits keep
0 < θ2 < π, which is the elbow-out branch, so this IK test describes the same set the grid
samples. It is used for

* the **volume**: midpoint rule on a regular Cartesian grid of cells of about ``cell_m`` filling
  the constraint box (deterministic; for the thesis robot with a box opened to ±1 m it changes
  by < 0.5 % between 3 cm, 2 cm, 1.5 cm and 1 cm cells);
* the **largest cylinder** — vertical, centred on the z axis, largest by volume;
* the **largest box** — axis-aligned, centred on the z axis, with a **square** cross-section
  (the delta is three-fold symmetric), largest by volume.

Both solids are found the same way (:func:`largest_cylinder`, :func:`largest_box`): on z levels
``cell_m`` apart, march 72 rays out from the axis to find the largest inscribed radius
(half-width) of each level's section, take the z interval that maximises the volume, refine its
ends by bisection, then check the solid by sampling its caps, side and inside (shrinking it if a
sample is outside). The default ``cell_m`` of 2 cm keeps the whole analysis of the 5° grid under
a second.

Parallelism and progress
------------------------
Every stage evaluates its points in chunks of :data:`~delta_pin.workspace_limits.CHUNK`. NumPy releases the
GIL in its array loops, so by default the chunks run on a thread pool with one thread per core,
made for the call. Inside a worker process that already has its share of the cores (a Dask
worker, a process pool) that oversubscribes: pass ``workers=1`` (inline, no pool), another
``workers`` count, or an ``executor`` of your own (any :class:`concurrent.futures.Executor`; it is
used, not shut down; the chunk functions pickle, so a process pool works too). Results come back in
chunk order whatever runs them, so the numbers do not depend on the choice. ``progress(done,
total)`` is called from the calling thread with the grid points evaluated so far (first 0, last
the total, never decreasing); the library draws nothing itself (``delta-pin workspace`` turns it
into a bar on a terminal).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from ..errors import InvalidParametersError, as_real
from ..kinematics import forward_kinematics_masked
from ..params import DeltaParams
from ..workspace_limits import (
    CHUNK,
    CONSTRAINT_BITS,
    CONSTRAINTS,
    constraint_violations,
    effective_mask,
)

#: Default Cartesian resolution of the volume, cylinder and box estimates [m].
DEFAULT_CELL_M = 0.02

Progress = Callable[[int, int], None]
"""A progress callback: ``progress(done, total)`` with the points evaluated so far and their total."""

StageProgress = Callable[[str, int, int], None]
"""A progress callback over every stage: ``on_stage(stage, done, total)``, ``stage`` one of :data:`STAGES`."""

STAGES = ("grid", "volume", "cylinder", "box")
"""The stages of :func:`analyze_workspace`, in order."""

#: Memory per grid combination kept by the result [bytes]: position and angles (6 float64), the flags
#: (1 byte), twice over while the chunks are joined; measured 664 MB peak for the 1° grid's 5.9 M.
GRID_BYTES_PER_POINT = 100
#: Memory of one chunk's evaluation per worker [bytes]: :data:`~delta_pin.workspace_limits.CHUNK` points through FK,
#: passive angles and Jacobians (measured: about 40 MB; doubled for margin).
CHUNK_BYTES = 80e6
#: Memory of one ray sample of the solids' search [bytes]: its membership flag (1 byte) and its march
#: position when bisected (float64).
RAY_BYTES_PER_SAMPLE = 9

_DEG = 180.0 / math.pi
_T = TypeVar("_T")


# ---------------------------------------------------------------------------- results
@dataclass(frozen=True)
class UsableCylinder:
    """A vertical cylinder centred on the z axis [m]; all zeros (and NaN z) when there is none."""

    diameter_m: float
    height_m: float
    z_min_m: float
    z_max_m: float

    @property
    def radius_m(self) -> float:
        return 0.5 * self.diameter_m

    @property
    def volume_m3(self) -> float:
        return math.pi * self.radius_m**2 * self.height_m

    def as_dict(self) -> dict:
        return _finite_or_none({"diameter_m": self.diameter_m, "height_m": self.height_m,
                                "z_min_m": self.z_min_m, "z_max_m": self.z_max_m})


@dataclass(frozen=True)
class UsableBox:
    """An axis-aligned box with a square cross-section centred on the z axis [m].

    It spans x, y ∈ [−width_m/2, width_m/2] and z ∈ [z_min_m, z_max_m].
    """

    width_m: float
    height_m: float
    z_min_m: float
    z_max_m: float

    @property
    def volume_m3(self) -> float:
        return self.width_m**2 * self.height_m

    def as_dict(self) -> dict:
        return _finite_or_none({"width_m": self.width_m, "depth_m": self.width_m, "height_m": self.height_m,
                                "z_min_m": self.z_min_m, "z_max_m": self.z_max_m})


@dataclass(frozen=True)
class WorkspaceResult:
    """The discretized workspace and its usable volumes.

    Attributes:
        params: the parameters analysed (robot and limits).
        grid_rad: (n,) the motor-angle values of the grid [rad]; the grid is their n³ triples.
        points_m: (N, 3) platform positions of the N reachable combinations [m].
        theta_rad: (N, 3) their motor angles θ11, θ12, θ13 [rad].
        violations: (N,) uint8 bitmask; bit k set ⇔ the point violates ``CONSTRAINTS[k]``.
        volume_m3: estimated volume of the effective workspace [m³] (Cartesian, see module doc).
        cylinder, box: the largest usable cylinder and square box.
        cell_m: the Cartesian resolution of the volume, cylinder and box estimates [m].
    """

    params: DeltaParams
    grid_rad: np.ndarray
    points_m: np.ndarray
    theta_rad: np.ndarray
    violations: np.ndarray
    volume_m3: float
    cylinder: UsableCylinder
    box: UsableBox
    cell_m: float

    # -- counts ------------------------------------------------------------------------
    @property
    def grid_points(self) -> int:
        """Number of motor-angle combinations, n³."""
        return len(self.grid_rad) ** 3

    @property
    def reachable(self) -> int:
        """Combinations whose forward kinematics exists."""
        return len(self.points_m)

    @property
    def removed(self) -> dict[str, int]:
        """Reachable points violating each constraint, counted separately (they overlap)."""
        return {name: int(np.count_nonzero(self.violations & CONSTRAINT_BITS[name])) for name in CONSTRAINTS}

    @property
    def effective(self) -> int:
        """Reachable points that satisfy every constraint."""
        return int(np.count_nonzero(self.effective_mask))

    # -- point sets --------------------------------------------------------------------
    @property
    def effective_mask(self) -> np.ndarray:
        """(N,) bool over the reachable points: True for the effective workspace."""
        return self.violations == 0

    @property
    def effective_points_m(self) -> np.ndarray:
        """(M, 3) the effective workspace as a point cloud [m]."""
        return self.points_m[self.effective_mask]

    @property
    def effective_theta_rad(self) -> np.ndarray:
        """(M, 3) the motor angles of each effective point [rad]."""
        return self.theta_rad[self.effective_mask]

    def violates(self, *names: str) -> np.ndarray:
        """(N,) bool: True where a reachable point violates any of the named constraints."""
        bits = np.uint8(0)
        for name in names:
            if not isinstance(name, str) or name not in CONSTRAINT_BITS:
                raise InvalidParametersError(f"unknown constraint {name!r}; expected one of {', '.join(CONSTRAINTS)}",
                                             "constraint", name)
            bits |= CONSTRAINT_BITS[name]
        return (self.violations & bits) != 0

    # -- export ------------------------------------------------------------------------
    def summary(self) -> dict:
        """The JSON-ready summary: counts, volume, cylinder and box (SI, units in the keys)."""
        return {
            "grid_points": self.grid_points,
            "reachable": self.reachable,
            "removed": self.removed,
            "effective": self.effective,
            "volume_m3": float(self.volume_m3),
            "cylinder": self.cylinder.as_dict(),
            "box": self.box.as_dict(),
            "theta1_step_rad": float(self.params.theta1_step),
            "cell_m": float(self.cell_m),
        }

    def save_npz(self, path: str | Path) -> None:
        """Write the point cloud and the summary to an ``.npz`` archive.

        Arrays: ``points_m``, ``theta_rad`` and ``violations`` of every reachable point
        (effective points: ``violations == 0``), ``constraints`` (bit k ↔ constraints[k]),
        ``grid_rad``, and scalars ``volume_m3``, ``cylinder_*``, ``box_*``, counts.
        """
        scalars = {f"cylinder_{k}": v for k, v in vars(self.cylinder).items()}
        scalars |= {f"box_{k}": v for k, v in vars(self.box).items()}
        with open(path, "wb") as file:  # exactly this path (np.savez would append ".npz" to a name)
            np.savez(
                file, points_m=self.points_m, theta_rad=self.theta_rad, violations=self.violations,
                constraints=np.array(CONSTRAINTS), grid_rad=self.grid_rad,
                removed=np.array([self.removed[c] for c in CONSTRAINTS]),
                grid_points=self.grid_points, reachable=self.reachable, effective=self.effective,
                volume_m3=self.volume_m3, cell_m=self.cell_m, **scalars,
            )


def _finite_or_none(values: dict) -> dict:
    """JSON has no NaN: an undefined length (no solid found) becomes ``None``."""
    return {k: (float(v) if math.isfinite(v) else None) for k, v in values.items()}


# ---------------------------------------------------------------------------- cost
@dataclass(frozen=True)
class WorkspaceCost:
    """What :func:`analyze_workspace` will evaluate and hold, estimated without allocating anything.

    Attributes:
        grid_points: n³ motor-angle combinations (a float: an absurd step gives an astronomical count).
        cells: Cartesian cells of the volume estimate.
        ray_samples: membership tests of the cylinder and box searches (72 rays per z level, marched
            every cell_m, then bisected).
        memory_bytes: the peak memory of the arrays [bytes] with ``workers`` threads.
    """

    grid_points: float
    cells: float
    ray_samples: float
    memory_bytes: float

    @property
    def samples(self) -> float:
        """Every point evaluated: grid points, cells and ray samples."""
        return self.grid_points + self.cells + self.ray_samples

    def stage_totals(self) -> dict[str, float]:
        """Stage (:data:`STAGES`) → the points it evaluates (the solids' share split evenly)."""
        return {"grid": self.grid_points, "volume": self.cells, "cylinder": self.ray_samples / 2.0,
                "box": self.ray_samples / 2.0}


def workspace_cost(params: DeltaParams, cell_m: float = DEFAULT_CELL_M, workers: int | None = None) -> WorkspaceCost:
    """The points :func:`analyze_workspace` evaluates and the memory it needs, from the limits alone.

    Raises:
        InvalidParametersError: ``cell_m`` not a finite length in (0, 1000] m.
    """
    _check_cell(cell_m)
    span = params.theta1_max - params.theta1_min
    # in floats throughout: an absurd step or cell gives an astronomical (or infinite) estimate, never an
    # OverflowError, and the budget refuses it
    n = float(np.rint(span / params.theta1_step)) + 1.0
    grid = n * n * n
    counts = [max(1.0, float(np.ceil((hi - lo) / cell_m - 1e-9))) for lo, hi in _domain(params)]
    cells = counts[0] * counts[1] * counts[2]
    levels = counts[2]
    march = float(np.floor((_section_reach(params) + 2.0 * cell_m) / cell_m)) + 1.0  # as _inscribed_sizes marches
    ray_samples = 2.0 * levels * _RAYS * (march + 7.0)
    _check_workers(workers)
    threads = _cores() if workers is None else int(workers)
    memory = (grid * GRID_BYTES_PER_POINT + threads * CHUNK_BYTES
              + levels * _RAYS * march * RAY_BYTES_PER_SAMPLE)
    return WorkspaceCost(float(grid), float(cells), float(ray_samples), float(memory))


# ---------------------------------------------------------------------------- the analysis
def analyze_workspace(params: DeltaParams, *, cell_m: float = DEFAULT_CELL_M, workers: int | None = None,
                      executor: Executor | None = None, progress: Progress | None = None,
                      on_stage: StageProgress | None = None) -> WorkspaceResult:
    """Run the discretization method and the usable-volume estimates.

    Args:
        params: robot and workspace limits (``theta1_*`` define the grid).
        cell_m: Cartesian resolution of the volume, cylinder and box estimates [m].
        workers: threads evaluating the chunks (default: one per core; 1 runs them inline, with no
            pool). One pool serves every stage of the analysis.
        executor: run the chunks on this executor instead (not shut down here); excludes ``workers``.
        progress: ``progress(done, total)`` as the grid's points are evaluated (see the module doc);
            the volume and solids that follow are not counted.
        on_stage: ``on_stage(stage, done, total)`` as every stage's points are evaluated (:data:`STAGES`;
            the cylinder's and box's totals grow as their searches refine), for a bar over the whole run.

    Raises:
        InvalidParametersError: the step does not divide the θ1 range, ``cell_m`` ≤ 0, or a bad
            ``workers``, ``executor`` or ``progress``.
    """
    grid = motor_angle_grid(params)
    _check_cell(cell_m)
    progress = _check_progress(progress)
    if on_stage is not None and not callable(on_stage):
        raise InvalidParametersError(f"on_stage must be a callable on_stage(stage, done, total) or None, got "
                                     f"{on_stage!r}", "on_stage", on_stage)

    def stage(name: str) -> Progress | None:
        if on_stage is None:
            return progress if name == "grid" else None
        if name == "grid" and progress is not None:
            return lambda done, total: (progress(done, total), on_stage(name, done, total))[-1]
        return lambda done, total: on_stage(name, done, total)

    with _chunk_runner(workers, executor) as pool:
        points, theta, violations = _evaluate_grid(params, grid, pool, stage("grid"))
        volume = _estimate_volume(params, cell_m, pool, stage("volume"))
        cylinder = _largest_cylinder(params, cell_m, pool, stage("cylinder"))
        box = _largest_box(params, cell_m, pool, stage("box"))
    for array in (grid, points, theta, violations):
        array.flags.writeable = False  # the result is frozen, its arrays too
    return WorkspaceResult(
        params=params, grid_rad=grid, points_m=points, theta_rad=theta, violations=violations,
        volume_m3=volume, cylinder=cylinder, box=box, cell_m=cell_m,
    )


def motor_angle_grid(params: DeltaParams) -> np.ndarray:
    """The motor-angle values θmin, θmin + Δθ, …, θmax of the grid [rad], shape (n,).

    Raises:
        InvalidParametersError: the range is not a whole number of steps (relative tolerance
            1e-9 on the quotient, so 180°/5° passes despite rounding in radians).
    """
    span = params.theta1_max - params.theta1_min
    steps = span / params.theta1_step
    n = round(steps)
    if n < 1 or abs(steps - n) > 1e-9 * max(1.0, steps):
        raise InvalidParametersError(
            f"theta1 range {span * _DEG:.6g}° (theta1_min {params.theta1_min * _DEG:.6g}° to theta1_max "
            f"{params.theta1_max * _DEG:.6g}°) is not a whole number of {params.theta1_step * _DEG:.6g}° "
            f"steps ({steps:.6g} steps)",
            "theta1_step", params.theta1_step,
        )
    return np.linspace(params.theta1_min, params.theta1_max, n + 1)


def evaluate_grid(params: DeltaParams, *, workers: int | None = None, executor: Executor | None = None,
                  progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """FK and constraints of every grid combination, in chunks (memory stays bounded).

    Args:
        workers, executor: what evaluates the chunks (see :func:`analyze_workspace`).
        progress: ``progress(done, total)`` with the grid points evaluated so far, of n³.

    Returns:
        points (N, 3) [m], theta (N, 3) [rad] and violations (N,) uint8 of the reachable
        combinations, in grid order (θ11 slowest, θ13 fastest).
    """
    grid = motor_angle_grid(params)
    progress = _check_progress(progress)
    with _chunk_runner(workers, executor) as pool:
        return _evaluate_grid(params, grid, pool, progress)


def _evaluate_grid(params: DeltaParams, grid: np.ndarray, pool: Executor | None,
                   progress: Progress | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    parts = _map_chunks(partial(_grid_chunk, params, grid), _bounds(len(grid) ** 3), pool, progress)
    points, theta, violations = (np.concatenate([part[k] for part in parts]) for k in range(3))
    return points, theta, violations


def _grid_chunk(params: DeltaParams, grid: np.ndarray, start: int,
                stop: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """FK and constraints of the grid combinations start … stop − 1 (flat index, θ13 fastest)."""
    n = len(grid)
    i, j, k = np.unravel_index(np.arange(start, stop), (n, n, n))
    theta = np.column_stack([grid[i], grid[j], grid[k]])
    p, closes = forward_kinematics_masked(params, theta)
    p, theta = p[closes], theta[closes]
    return p, theta, constraint_violations(params, p, theta)


def estimate_volume(params: DeltaParams, cell_m: float = DEFAULT_CELL_M, *, workers: int | None = None,
                    executor: Executor | None = None) -> float:
    """Volume of the effective workspace [m³]: midpoint rule on a Cartesian grid.

    The domain is the constraint box, clipped to the robot's reach (|x|, |y| ≤ |RA − RB| + L1 + L2,
    |z| ≤ L1 + L2); it is tiled by cells of about ``cell_m`` (each side adjusted so that a whole
    number of cells fits) and the volume is (cells whose centre is in the effective workspace)
    × (cell volume). Only boundary cells err, by at most a cell each and with random signs.
    ``workers``, ``executor``: what evaluates the chunks (see :func:`analyze_workspace`).
    """
    _check_cell(cell_m)
    with _chunk_runner(workers, executor) as pool:
        return _estimate_volume(params, cell_m, pool)


def _estimate_volume(params: DeltaParams, cell_m: float, pool: Executor | None,
                     progress: Progress | None = None) -> float:
    axes, sides = zip(*(_cells(lo, hi, cell_m) for lo, hi in _domain(params)), strict=True)
    shape = tuple(len(a) for a in axes)
    counts = _map_chunks(partial(_count_effective_cells, params, axes), _bounds(math.prod(shape)), pool, progress)
    return sum(counts) * math.prod(sides)


def _count_effective_cells(params: DeltaParams, axes: tuple[np.ndarray, ...], start: int, stop: int) -> int:
    """How many of the cells start … stop − 1 (flat index over the axes' grid) have their centre inside."""
    i, j, k = np.unravel_index(np.arange(start, stop), tuple(len(a) for a in axes))
    return int(np.count_nonzero(effective_mask(params, np.column_stack([axes[0][i], axes[1][j], axes[2][k]]))))


def _domain(params: DeltaParams) -> list[tuple[float, float]]:
    """Cartesian bounds [m] that contain the effective workspace: the box within the reach."""
    legs = params.legs  # the farthest any leg reaches
    r_xy = max(abs(leg.RA - leg.RB) + leg.L1 + leg.L2 for leg in legs)
    r_z = max(leg.L1 + leg.L2 for leg in legs)
    bounds = [(max(params.x_min, -r_xy), min(params.x_max, r_xy)),
              (max(params.y_min, -r_xy), min(params.y_max, r_xy)),
              (max(params.z_min, -r_z), min(params.z_max, r_z))]
    return [(lo, max(lo, hi)) for lo, hi in bounds]


def _cells(lo: float, hi: float, cell_m: float) -> tuple[np.ndarray, float]:
    """Centres of a whole number of equal cells of about ``cell_m`` tiling [lo, hi], and their side [m]."""
    n = max(1, math.ceil((hi - lo) / cell_m - 1e-9))
    side = (hi - lo) / n
    return lo + side * (np.arange(n) + 0.5), side


MAX_CELL_M = 1000.0
"""The largest ``cell_m`` [m]: a cell larger than any workspace the parameters allow."""


def _check_cell(cell_m: float) -> None:
    if not (math.isfinite(as_real(cell_m, "cell_m", "m")) and 0.0 < cell_m <= MAX_CELL_M):  # as_real: else an error
        raise InvalidParametersError(f"cell_m must be a length in (0, {MAX_CELL_M:g}] m, got {cell_m:.6g}", "cell_m",
                                     cell_m)


# ---------------------------------------------------------------------------- cylinder and box
_RAYS = 72  # search azimuths, 5° apart: a multiple of 12 holds the motor and mid-plane directions


def largest_cylinder(params: DeltaParams, cell_m: float = DEFAULT_CELL_M, *, workers: int | None = None,
                     executor: Executor | None = None) -> UsableCylinder:
    """The largest-volume vertical cylinder centred on the z axis inside the effective workspace.

    Searched on z levels ``cell_m`` apart along 72 rays (see the module doc) and checked by
    sampling its caps and side every ``cell_m`` and its inside every 2·cell_m; radius and z
    ends are resolved to cell_m/100 and then pulled in by cell_m/20 as a safety margin, so the
    result is a slightly conservative estimate of the optimum (within about one ``cell_m``).
    ``workers``, ``executor``: what evaluates the chunks (see :func:`analyze_workspace`).
    """
    _check_cell(cell_m)
    with _chunk_runner(workers, executor) as pool:
        return _largest_cylinder(params, cell_m, pool)


def _largest_cylinder(params: DeltaParams, cell_m: float, pool: Executor | None,
                      progress: Progress | None = None) -> UsableCylinder:
    angle = np.arange(_RAYS) * (2.0 * np.pi / _RAYS)
    rays = np.column_stack([np.cos(angle), np.sin(angle)])  # to the unit circle
    radius, z0, z1 = _largest_prism(params, cell_m, rays, lambda r: np.pi * r**2, _disc, pool, progress)
    if radius == 0.0:
        return UsableCylinder(0.0, 0.0, math.nan, math.nan)
    return UsableCylinder(2.0 * radius, z1 - z0, z0, z1)


def largest_box(params: DeltaParams, cell_m: float = DEFAULT_CELL_M, *, workers: int | None = None,
                executor: Executor | None = None) -> UsableBox:
    """The largest-volume axis-aligned box with a square section centred on the z axis.

    Same search as :func:`largest_cylinder`, with the rays scaled to the unit square (Chebyshev
    norm 1), so that the inscribed "radius" of a section is the square's half-width.
    ``workers``, ``executor``: what evaluates the chunks (see :func:`analyze_workspace`).
    """
    _check_cell(cell_m)
    with _chunk_runner(workers, executor) as pool:
        return _largest_box(params, cell_m, pool)


def _largest_box(params: DeltaParams, cell_m: float, pool: Executor | None,
                 progress: Progress | None = None) -> UsableBox:
    angle = np.arange(_RAYS) * (2.0 * np.pi / _RAYS)
    rays = np.column_stack([np.cos(angle), np.sin(angle)])
    rays /= np.max(np.abs(rays), axis=1, keepdims=True)
    half, z0, z1 = _largest_prism(params, cell_m, rays, lambda a: 4.0 * a**2, _square, pool, progress)
    if half == 0.0:
        return UsableBox(0.0, 0.0, math.nan, math.nan)
    return UsableBox(2.0 * half, z1 - z0, z0, z1)


def _largest_prism(params: DeltaParams, cell_m: float, rays: np.ndarray, area: Callable[[Any], Any],
                   section: Callable[[float, float], tuple[np.ndarray, np.ndarray]],
                   pool: Executor | None, progress: Progress | None = None) -> tuple[float, float, float]:
    """Largest-volume vertical prism of the section shape that ``rays`` and ``section`` describe.

    1. the inscribed size (radius or half-width) of every level's section;
    2. the z interval [z_i, z_j] maximising area(min size over it) × (z_j − z_i);
    3. each end moved by bisection towards the next level while the section keeps that size;
    4. size and ends pulled in by small margins (cell_m/20, and the rays' spacing);
    5. the solid sampled; if a sample is outside (a feature thinner than the search resolution),
       back to the searched levels, shrunk by 1 % steps until every sample is inside.

    Returns ``(size, z0, z1)`` [m]; size 0 when no prism of positive volume exists.
    """
    _check_cell(cell_m)
    z_lo, z_hi = _domain(params)[2]
    z, _ = _cells(z_lo, z_hi, cell_m)
    size = _inscribed_sizes(params, z, rays, cell_m, pool, progress)
    best_volume, i, j = 0.0, 0, 0
    for start in range(len(z)):
        running = np.minimum.accumulate(size[start:])  # the section every level in z[start..] allows
        volume = area(running) * (z[start:] - z[start])
        k = int(np.argmax(volume))
        if volume[k] > best_volume:
            best_volume, i, j = float(volume[k]), start, start + k
    if best_volume == 0.0:
        return 0.0, 0.0, 0.0
    # Samples do not see between themselves: a wall tangent between two rays is nearer than the
    # rays say by the factor cos(π/K), and a nearly flat end surface, crossed by the bisection
    # within its tolerance, can dip over a wide area just past it. Margins keep clear of both.
    margin = cell_m / 20.0
    s = float(np.min(size[i:j + 1])) * math.cos(math.pi / len(rays)) - margin
    if s <= 0.0:
        return 0.0, 0.0, 0.0

    def keeps_size(level: float) -> bool:
        return bool(_inscribed_sizes(params, np.array([level]), rays, cell_m, pool)[0] >= s)

    def fits(size_m: float, z0: float, z1: float) -> bool:
        return bool(np.all(effective_mask(params, _prism_samples(section, size_m, z0, z1, cell_m))))

    z0 = _bisect_end(keeps_size, float(z[i]), float(z[i - 1]) if i > 0 else z_lo, cell_m / 100.0) + margin
    z1 = _bisect_end(keeps_size, float(z[j]), float(z[j + 1]) if j + 1 < len(z) else z_hi, cell_m / 100.0) - margin
    if fits(s, z0, z1):
        return s, z0, z1
    # A feature thinner than the search resolution: fall back to the searched levels, then shrink.
    z0, z1 = float(z[i]) + margin, float(z[j]) - margin
    for _ in range(100):  # down to 0.99**100 ≈ 37 % of the searched size at most
        if fits(s, z0, z1):
            return s, z0, z1
        s *= 0.99
    return 0.0, 0.0, 0.0


def _bisect_end(good: Callable[[float], bool], inside: float, outside: float, tol: float) -> float:
    """Move ``inside`` (where ``good`` holds) towards ``outside`` (where it fails) to within ``tol``."""
    while abs(outside - inside) > tol:
        mid = 0.5 * (inside + outside)
        inside, outside = (mid, outside) if good(mid) else (inside, mid)
    return inside


def _inscribed_sizes(params: DeltaParams, z: np.ndarray, rays: np.ndarray, cell_m: float,
                     pool: Executor | None, progress: Progress | None = None) -> np.ndarray:
    """For each z level (L,), the largest s with every point t·d, 0 ≤ t ≤ s, inside along every ray d [m].

    Each ray is marched outwards in steps of ``cell_m`` to its first outside sample, then that
    crossing is bisected to cell_m/100. All levels and rays are evaluated together; a level
    whose axis point is outside has size 0.
    """
    reach = _section_reach(params) / np.min(np.linalg.norm(rays, axis=1))  # beyond it: outside the domain
    t = np.arange(0.0, reach + 2.0 * cell_m, cell_m)  # t[0] = 0: the axis itself
    march = len(z) * len(rays) * len(t)
    total = march + 7 * len(z) * len(rays)
    inside = _rayeffective_mask(params, z, rays, t, pool,
                                None if progress is None else lambda done, _: progress(done, total))  # (L, K, M)
    first_out = np.where(np.all(inside, axis=2), len(t) - 1, np.argmin(inside, axis=2))
    axis_out = first_out == 0
    lo, hi = t[np.maximum(first_out - 1, 0)], t[first_out]
    for rounds in range(7):  # cell_m / 2⁷ < cell_m / 100
        mid = 0.5 * (lo + hi)
        ok = _rayeffective_mask(params, z, rays, mid[..., None], pool)[..., 0]
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        if progress is not None:
            progress(march + (rounds + 1) * len(z) * len(rays), total)
    return np.where(np.any(axis_out, axis=1), 0.0, np.min(lo, axis=1))


def _section_reach(params: DeltaParams) -> float:
    """A distance from the axis beyond which no point of the domain lies [m]."""
    (x0, x1), (y0, y1), _ = _domain(params)
    return math.hypot(max(abs(x0), abs(x1)), max(abs(y0), abs(y1)))


def _rayeffective_mask(params: DeltaParams, z: np.ndarray, rays: np.ndarray, t: np.ndarray,
                       pool: Executor | None, progress: Progress | None = None) -> np.ndarray:
    """Membership of the points (t·d, z) for levels z (L,), rays d (K, 2) and t (M,) or (L, K, M).

    The points are made chunk by chunk from their flat index (:func:`_ray_chunk`): the (L, K, M)
    flags are the only array of the full size.
    """
    shape = (len(z), len(rays), t.shape[-1])
    parts = _map_chunks(partial(_ray_chunk, params, z, rays, t, shape), _bounds(math.prod(shape)), pool, progress)
    return np.concatenate(parts).reshape(shape) if parts else np.zeros(shape, dtype=bool)


def _ray_chunk(params: DeltaParams, z: np.ndarray, rays: np.ndarray, t: np.ndarray, shape: tuple[int, int, int],
               start: int, stop: int) -> np.ndarray:
    """Membership of the ray points start … stop − 1 (flat index over ``shape``, t fastest)."""
    i, j, k = np.unravel_index(np.arange(start, stop), shape)
    tt = t[k] if t.ndim == 1 else t[i, j, k]
    return effective_mask(params, np.column_stack([tt * rays[j, 0], tt * rays[j, 1], z[i]]))


def _disc(radius: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """A disc section: (lattice points inside it plus its rim, the rim alone), every ``spacing`` [m]."""
    phi = np.linspace(0.0, 2.0 * np.pi, max(12, math.ceil(2.0 * np.pi * radius / spacing)), endpoint=False)
    rim = radius * np.column_stack([np.cos(phi), np.sin(phi)])
    g = np.arange(-radius, radius + 1e-12, spacing)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    return np.vstack([np.column_stack([x, y])[x**2 + y**2 <= radius**2], rim]), rim


def _square(half: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """A square section of half-width ``half``: (lattice including its edges, the edges alone)."""
    g = np.linspace(-half, half, max(2, math.ceil(2.0 * half / spacing) + 1))
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    lattice = np.column_stack([x, y])
    return lattice, lattice[(np.abs(x) == half) | (np.abs(y) == half)]


def _prism_samples(section: Callable[[float, float], tuple[np.ndarray, np.ndarray]], size: float, z0: float,
                   z1: float, cell_m: float) -> np.ndarray:
    """Points checking a prism [m], (N, 3): both caps and the side every cell_m, inside every 2·cell_m."""
    cap, rim = section(size, cell_m)
    coarse, _ = section(size, 2.0 * cell_m)
    return np.vstack([_at_levels(cap, np.array([z0, z1])), _at_levels(rim, _levels(z0, z1, cell_m)),
                      _at_levels(coarse, _levels(z0, z1, 2.0 * cell_m))])


def _levels(z0: float, z1: float, spacing: float) -> np.ndarray:
    """Levels from z0 to z1, both included, at most ``spacing`` apart [m]."""
    return np.linspace(z0, z1, max(2, math.ceil((z1 - z0) / spacing) + 1))


def _at_levels(section: np.ndarray, z: np.ndarray) -> np.ndarray:
    return np.column_stack([np.tile(section, (len(z), 1)), np.repeat(z, len(section))])


# ---------------------------------------------------------------------------- chunked map, executors, progress
def _bounds(n_items: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of each chunk of ``range(n_items)``, :data:`~delta_pin.workspace_limits.CHUNK` items each."""
    return [(a, min(a + CHUNK, n_items)) for a in range(0, n_items, CHUNK)]


def _map_chunks(fn: Callable[..., _T], bounds: Sequence[tuple[int, int]], pool: Executor | None,
                progress: Progress | None = None, *, rows: np.ndarray | None = None) -> list[_T]:
    """``[fn(start, stop) for each chunk]`` (or ``fn(rows[start:stop])``), on ``pool``, in chunk order.

    ``pool`` ``None`` runs inline, and so does a single chunk (a pool would only add its overhead).
    Given ``rows``, each chunk's slice is the argument: a view for threads, and only that slice is
    pickled for a process pool. ``progress(done, total)`` counts items, once before the first chunk
    and once after each.
    """
    total, done = (bounds[-1][1] if bounds else 0), 0
    if progress is not None:
        progress(0, total)
    if not bounds:
        return []
    columns = ([rows[a:b] for a, b in bounds],) if rows is not None else tuple(zip(*bounds, strict=True))
    outputs = map(fn, *columns) if pool is None or len(bounds) <= 1 else pool.map(fn, *columns)
    results = []
    for (a, b), out in zip(bounds, outputs, strict=True):  # in chunk order, as each completes
        results.append(out)
        done += b - a
        if progress is not None:
            progress(done, total)
    return results


@contextmanager
def _chunk_runner(workers: int | None, executor: Executor | None) -> Iterator[Executor | None]:
    """The executor the chunks run on (``None``: inline), from a public function's arguments.

    The caller's ``executor`` is used as it is; otherwise a thread pool of ``workers`` threads (by
    default one per core) is made for the call and shut down after it; ``workers=1`` means inline.

    Raises:
        InvalidParametersError: both given, ``workers`` not an integer ≥ 1, or ``executor`` not a
            :class:`concurrent.futures.Executor`.
    """
    if executor is not None:
        if workers is not None:
            raise InvalidParametersError(f"pass workers or executor, not both (got workers={workers!r} and an "
                                         "executor)", "workers", workers)
        if not isinstance(executor, Executor):
            raise InvalidParametersError(f"executor must be a concurrent.futures.Executor, got {executor!r}",
                                         "executor", executor)
        yield executor
        return
    _check_workers(workers)
    threads = _cores() if workers is None else int(workers)
    if threads == 1:
        yield None
        return
    with ThreadPoolExecutor(threads) as pool:
        yield pool


def _check_progress(progress: object) -> Progress | None:
    if progress is not None and not callable(progress):
        raise InvalidParametersError(f"progress must be a callable progress(done, total) or None, got {progress!r}",
                                     "progress", progress)
    return progress


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _check_workers(workers: object) -> None:
    """Raise :class:`InvalidParametersError` unless ``workers`` is None or an integer ≥ 1."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                or workers < 1):
        raise InvalidParametersError(f"workers must be an integer ≥ 1, got {workers!r}", "workers", workers)
