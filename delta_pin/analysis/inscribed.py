"""The largest usable solids: a vertical cylinder and a square box on the z axis inside the effective workspace.

Both solids are found the same way (:func:`largest_cylinder`, :func:`largest_box`): on z levels
``cell_m`` apart, march :data:`RAYS` rays out from the axis to find the largest inscribed radius
(half-width) of each level's section, take the z interval that maximises the volume, refine its
ends by bisection, then check the solid by sampling its caps, side and inside (shrinking it if a
sample is outside). Membership is :func:`~delta_pin.workspace_limits.effective_mask` (IK-based, the grid's
constraints); the levels span :func:`~delta_pin.analysis.volume.cartesian_domain`.

* the **largest cylinder** — vertical, centred on the z axis, largest by volume;
* the **largest box** — axis-aligned, centred on the z axis, with a **square** cross-section
  (the delta is three-fold symmetric), largest by volume.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from ..params import DeltaParams
from ..workspace_limits import effective_mask
from .chunked import Progress, chunk_bounds, chunk_runner, map_chunks
from .volume import DEFAULT_CELL_M, cartesian_domain, cell_centres, check_cell

RAYS = 72
"""Search azimuths of the solids, 5° apart: a multiple of 12 holds the motor and mid-plane directions."""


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


def _finite_or_none(values: dict) -> dict:
    """JSON has no NaN: an undefined length (no solid found) becomes ``None``."""
    return {k: (float(v) if math.isfinite(v) else None) for k, v in values.items()}


def largest_cylinder(params: DeltaParams, cell_m: float = DEFAULT_CELL_M, *, workers: int | None = None,
                     executor: Executor | None = None) -> UsableCylinder:
    """The largest-volume vertical cylinder centred on the z axis inside the effective workspace.

    Searched on z levels ``cell_m`` apart along 72 rays (see the module doc) and checked by
    sampling its caps and side every ``cell_m`` and its inside every 2·cell_m; radius and z
    ends are resolved to cell_m/100 and then pulled in by cell_m/20 as a safety margin, so the
    result is a slightly conservative estimate of the optimum (within about one ``cell_m``).
    ``workers``, ``executor``: what evaluates the chunks (see :func:`~delta_pin.analysis.workspace.analyze_workspace`).
    """
    check_cell(cell_m)
    with chunk_runner(workers, executor) as pool:
        return pooled_cylinder(params, cell_m, pool)


def pooled_cylinder(params: DeltaParams, cell_m: float, pool: Executor | None,
                    progress: Progress | None = None) -> UsableCylinder:
    """:func:`largest_cylinder` on an executor the caller holds (``None``: inline), with ``progress(done,
    total)`` over the ray samples (the total grows as the search refines); ``cell_m`` already checked."""
    angle = np.arange(RAYS) * (2.0 * np.pi / RAYS)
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
    ``workers``, ``executor``: what evaluates the chunks (see :func:`~delta_pin.analysis.workspace.analyze_workspace`).
    """
    check_cell(cell_m)
    with chunk_runner(workers, executor) as pool:
        return pooled_box(params, cell_m, pool)


def pooled_box(params: DeltaParams, cell_m: float, pool: Executor | None,
               progress: Progress | None = None) -> UsableBox:
    """:func:`largest_box` on an executor the caller holds (``None``: inline), with ``progress`` as
    :func:`pooled_cylinder`'s; ``cell_m`` already checked."""
    angle = np.arange(RAYS) * (2.0 * np.pi / RAYS)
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
    check_cell(cell_m)
    z_lo, z_hi = cartesian_domain(params)[2]
    z, _ = cell_centres(z_lo, z_hi, cell_m)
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
    reach = section_reach(params) / np.min(np.linalg.norm(rays, axis=1))  # beyond it: outside the domain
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


def section_reach(params: DeltaParams) -> float:
    """A distance from the axis beyond which no point of the domain lies [m] (the domain:
    :func:`~delta_pin.analysis.volume.cartesian_domain`): how far the rays march."""
    (x0, x1), (y0, y1), _ = cartesian_domain(params)
    return math.hypot(max(abs(x0), abs(x1)), max(abs(y0), abs(y1)))


def _rayeffective_mask(params: DeltaParams, z: np.ndarray, rays: np.ndarray, t: np.ndarray,
                       pool: Executor | None, progress: Progress | None = None) -> np.ndarray:
    """Membership of the points (t·d, z) for levels z (L,), rays d (K, 2) and t (M,) or (L, K, M).

    The points are made chunk by chunk from their flat index (:func:`_ray_chunk`): the (L, K, M)
    flags are the only array of the full size.
    """
    shape = (len(z), len(rays), t.shape[-1])
    parts = map_chunks(partial(_ray_chunk, params, z, rays, t, shape), chunk_bounds(math.prod(shape)), pool, progress)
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
