"""Workspace analysis: the thesis's discretization method, its counts, and the whole analysis with its cost.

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
A joint-space grid is non-uniform in Cartesian space, so the usable volumes are measured on Cartesian
points by an IK-based membership test that applies the same constraints
(:func:`~delta_pin.workspace_limits.in_effective_workspace`): the **volume** by the midpoint rule on a grid of
cells of about ``cell_m`` (:mod:`delta_pin.analysis.volume`), the **largest cylinder** and the **largest box**
(square section) centred on the z axis by a ray search on z levels (:mod:`delta_pin.analysis.inscribed`).
:func:`analyze_workspace` runs the grid and all three; the default ``cell_m`` of 2 cm keeps the whole analysis
of the 5° grid under a second.

Parallelism and progress
------------------------
Every stage evaluates its points in chunks of :data:`~delta_pin.workspace_limits.CHUNK`
(:mod:`delta_pin.analysis.chunked`). NumPy releases the GIL in its array loops, so by default the
chunks run on a thread pool with one thread per core, made for the call. Inside a worker process
that already has its share of the cores (a Dask worker, a process pool) that oversubscribes: pass
``workers=1`` (inline, no pool), another ``workers`` count, or an ``executor`` of your own (any
:class:`concurrent.futures.Executor`; it is used, not shut down; the chunk functions pickle, so a
process pool works too). Results come back in chunk order whatever runs them, so the numbers do not
depend on the choice. ``progress(done, total)`` is called from the calling thread with the grid
points evaluated so far (first 0, last the total, never decreasing); the library draws nothing
itself (``delta-pin workspace`` turns it into a bar on a terminal).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from ..errors import InvalidParametersError
from ..kinematics import forward_kinematics_masked
from ..params import DeltaParams
from ..workspace_limits import CONSTRAINT_BITS, CONSTRAINTS, constraint_violations
from .chunked import Progress, check_progress, check_workers, chunk_bounds, chunk_runner, cores, map_chunks
from .inscribed import RAYS, UsableBox, UsableCylinder, pooled_box, pooled_cylinder, section_reach
from .volume import DEFAULT_CELL_M, cartesian_domain, check_cell, pooled_volume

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


# ---------------------------------------------------------------------------- results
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
    check_cell(cell_m)
    span = params.theta1_max - params.theta1_min
    # in floats throughout: an absurd step or cell gives an astronomical (or infinite) estimate, never an
    # OverflowError, and the budget refuses it
    n = float(np.rint(span / params.theta1_step)) + 1.0
    grid = n * n * n
    counts = [max(1.0, float(np.ceil((hi - lo) / cell_m - 1e-9))) for lo, hi in cartesian_domain(params)]
    cells = counts[0] * counts[1] * counts[2]
    levels = counts[2]
    march = float(np.floor((section_reach(params) + 2.0 * cell_m) / cell_m)) + 1.0  # as the solids' search marches
    ray_samples = 2.0 * levels * RAYS * (march + 7.0)
    check_workers(workers)
    threads = cores() if workers is None else int(workers)
    memory = (grid * GRID_BYTES_PER_POINT + threads * CHUNK_BYTES
              + levels * RAYS * march * RAY_BYTES_PER_SAMPLE)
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
    check_cell(cell_m)
    progress = check_progress(progress)
    if on_stage is not None and not callable(on_stage):
        raise InvalidParametersError(f"on_stage must be a callable on_stage(stage, done, total) or None, got "
                                     f"{on_stage!r}", "on_stage", on_stage)

    def stage(name: str) -> Progress | None:
        if on_stage is None:
            return progress if name == "grid" else None
        if name == "grid" and progress is not None:
            return lambda done, total: (progress(done, total), on_stage(name, done, total))[-1]
        return lambda done, total: on_stage(name, done, total)

    with chunk_runner(workers, executor) as pool:
        points, theta, violations = _evaluate_grid(params, grid, pool, stage("grid"))
        volume = pooled_volume(params, cell_m, pool, stage("volume"))
        cylinder = pooled_cylinder(params, cell_m, pool, stage("cylinder"))
        box = pooled_box(params, cell_m, pool, stage("box"))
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
    progress = check_progress(progress)
    with chunk_runner(workers, executor) as pool:
        return _evaluate_grid(params, grid, pool, progress)


def _evaluate_grid(params: DeltaParams, grid: np.ndarray, pool: Executor | None,
                   progress: Progress | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    parts = map_chunks(partial(_grid_chunk, params, grid), chunk_bounds(len(grid) ** 3), pool, progress)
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
