"""The required workspace: a vertical cylinder on the robot's axis, its vertical placement free.

Usable points
-------------
A platform position is *usable* (:func:`usable`) when its elbow-out inverse kinematics exists with
every motor angle in [theta1_min, theta1_max] on the lower assembly branch (what
:func:`delta_pin.workspace_limits.in_effective_workspace` calls reachable), the passive angles θ2, θ3 lie
strictly inside the robot's limits, and the **dexterity** — the inverse condition number
σ_min/σ_max of J = J_x⁻¹·J_θ (θ̇ → v, both sides in metres: a homogeneous matrix;
:func:`delta_pin.workspace_limits.inverse_condition`, the workspace's ``dexterity`` constraint) — is at least
the floor. The floor replaces the thesis's determinant thresholds; the box is not used (the
cylinder is the requirement). Each point gets the code of the first test it fails (:data:`CODES`).

Sampling (:func:`place_cylinder`)
---------------------------------
All lengths [m]; ``sector`` is 2π/3 when the three motors are 120° apart (the constraints are then
invariant under a third of a turn, so one third of every ring is sampled) and 2π otherwise.

1. **Profile**: layers every :data:`LAYER_M` = 5 mm from z = −5 mm down to −(L1 + L2); in each, the
   axis point, the rim circle every :data:`PROFILE_M` = 2 cm of arc, then rays every 30° of the
   sector sampled every 2 cm up to the radius R. A layer *holds the disc* when all of them are
   usable; r_ok is the largest ray radius up to which every ray is usable. The profile only proposes
   placements: the certificate (3.) decides.
2. **Placement**: the longest run of consecutive layers that hold the disc; the cylinder is centred
   in it (the most clearance above and below). None long enough: infeasible, with the shortfall.
3. **Certificate**: the placed cylinder itself, sampled so that **every point of its surface lies
   within 3.6 mm of a sample** (lateral surface: layers ≤ 5 mm apart, arcs ≤ 5 mm; both caps: rings
   ≤ 5 mm apart with arcs ≤ 5 mm at the ring's outer half-spacing, :func:`disc_samples`), and its
   inside on rings and layers ≤ 2 cm apart (every inside point within 1.8 cm of a sample). So an
   infeasible region that reaches the surface with a patch containing a 1 cm disc — a **1 cm bump**
   — contains a sample, and so does any hole inside that holds a 4 cm ball (tests inject both into a
   synthetic workspace and check the covering radii by a k-d tree). A failing sample splits the run
   at its layer, and the placement is searched again (at most :data:`MAX_ROUNDS` times).

Shortfall: with a run of height h < H, ``H − h`` [m]; with no layer holding the disc,
``H + D − 2·max r_ok`` [m] (continuous where the two meet). It ranks infeasible designs (the closest
one is the least short).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import format_point
from ..kinematics import inverse_kinematics_masked, leg_axes
from ..params import DeltaParams
from ..workspace_limits import dexterity as dexterity  # the core's measure, re-exported as design's
from ..workspace_limits import inverse_condition

LAYER_M = 0.005
"""Spacing of the profile's layers and of the certificate's lateral layers [m]."""
SURFACE_M = 0.005
"""Arc and ring spacing on the cylinder's surface [m]: covering radius √2·2.5 mm = 3.54 mm."""
INSIDE_M = 0.02
"""Ring and layer spacing of the inside samples [m]: covering radius √3·1 cm = 1.73 cm."""
PROFILE_M = 0.02
"""Radial spacing of the profile's rays and arc spacing of its rims [m] (the certificate checks densely)."""
RAY_DEG = 30.0
"""Angle between the profile's rays [°]."""
MAX_ROUNDS = 8
"""Placements tried before giving up on a design whose certificate keeps failing."""

OK, REACH, THETA2, THETA3, DEXTERITY = 0, 1, 2, 3, 4
CODES = {REACH: "reach", THETA2: "theta2", THETA3: "theta3", DEXTERITY: "dexterity"}
"""The code of each failed test → its name (0: usable)."""

Predicate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""points (N, 3) [m] → (codes (N,) uint8, dexterity (N,) [1]): what :func:`place_cylinder` samples."""


# ---------------------------------------------------------------------------- usable points
def usable(params: DeltaParams, min_dexterity: float, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which points are usable and why not: codes (N,) uint8 (:data:`CODES`, 0 usable) and the dexterity (N,)
    [1] (0 where the point is not reachable).

    Args:
        points: (N, 3) platform positions [m]; min_dexterity: the floor of σ_min/σ_max [1].
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    codes = np.full(len(p), REACH, dtype=np.uint8)
    dex = np.zeros(len(p))
    theta, closes = inverse_kinematics_masked(params, p)
    lo, hi = params.theta1_min, params.theta1_max
    in_range = np.mod(theta - (lo - 1e-12), 2.0 * np.pi) <= hi - lo + 2e-12  # as limits.in_effective_workspace
    idx = np.flatnonzero(np.all(closes & in_range, axis=1))
    q, th = p[idx], theta[idx]
    u, w = leg_axes(params)
    cos_t, sin_t = np.cos(th), np.sin(th)
    # elbows E_i = (RA + L1 cos θ)·u_i − L1 sin θ·ẑ, forearms s_i = p + RB·u_i − E_i (the kinematics' conventions)
    l1 = params.leg_array("L1")
    radial = params.leg_array("RB") - params.leg_array("RA") - l1 * cos_t  # (N, 3): the forearm's u_i part less p's
    s = q[:, None, :] + radial[:, :, None] * u[None]
    s[:, :, 2] += l1 * sin_t
    # FK's (lower) sphere intersection: p below the plane of the sphere centres p − s_i
    c = q[:, None, :] - s
    normal = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    normal *= np.where(normal[:, 2] < 0.0, -1.0, 1.0)[:, None]
    lower = np.einsum("ij,ij->i", q - c[:, 0], normal) <= 0.0
    idx, s, th = idx[lower], s[lower], th[lower]
    f = s / np.linalg.norm(s, axis=-1, keepdims=True)
    fu = np.einsum("nij,ij->ni", f, u)
    fw = np.einsum("nij,ij->ni", f, w)
    fd = -f[:, :, 2]
    theta3 = np.arctan2(np.hypot(fu, fd), fw)
    theta2 = np.angle(np.exp(1j * (np.arctan2(fd, fu) - th)))  # wrapped to (−π, π]
    ok2 = np.all((theta2 > params.theta2_min) & (theta2 < params.theta2_max), axis=1)
    ok3 = np.all((theta3 > params.theta3_min) & (theta3 < params.theta3_max), axis=1)
    d = inverse_condition(f, l1 * np.sin(theta2) * np.sin(theta3))
    dex[idx] = d
    codes[idx] = np.where(~ok2, THETA2, np.where(~ok3, THETA3, np.where(d >= min_dexterity, OK, DEXTERITY)))
    return codes, dex


def sector_of(params: DeltaParams) -> float:
    """2π/3 when the motors sit 120° apart and the legs are equal (the usable set is then invariant under a
    third of a turn), else 2π."""
    az = np.sort(np.mod(np.asarray(params.motor_azimuths), 2.0 * np.pi))
    gaps = np.diff(np.concatenate([az, [az[0] + 2.0 * np.pi]]))
    symmetric = params.is_symmetric and np.allclose(gaps, 2.0 * np.pi / 3.0, rtol=0.0, atol=1e-12)
    return 2.0 * np.pi / 3.0 if symmetric else 2.0 * np.pi


# ---------------------------------------------------------------------------- samples
def ring(radius: float, spacing: float, sector: float) -> np.ndarray:
    """(M, 2) points of a circle of ``radius`` [m] over ``sector`` [rad], arcs ≤ ``spacing`` [m] apart."""
    if radius <= 0.0:
        return np.zeros((1, 2))
    full = sector >= 2.0 * np.pi - 1e-12
    m = max(1, math.ceil(sector * radius / spacing))
    phi = np.arange(m) * (sector / m) if full else np.linspace(0.0, sector, m + 1)
    return radius * np.column_stack([np.cos(phi), np.sin(phi)])


def disc_samples(radius: float, spacing: float, sector: float) -> np.ndarray:
    """(M, 2) points of a disc [m]: rings ≤ ``spacing`` apart (the centre and the rim included), each with
    arcs ≤ ``spacing`` at half a spacing outside it, so every point of the disc lies within
    spacing/√2 of a sample."""
    n = max(1, math.ceil(radius / spacing))
    parts = [np.zeros((1, 2))]
    for k in range(1, n + 1):
        r = radius * k / n
        pts = ring(r + 0.5 * radius / n, spacing, sector)  # the angular spacing of the ring's outer half-band
        parts.append(pts * (r / (r + 0.5 * radius / n)))
    return np.concatenate(parts)


def _levels(z0: float, z1: float, spacing: float) -> np.ndarray:
    n = max(1, math.ceil((z1 - z0) / spacing - 1e-9))
    return np.linspace(z0, z1, n + 1)


def _stack(section: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The (M, 2) section at every level z (K,) → (K·M, 3), level by level."""
    xy = np.tile(section, (len(z), 1))
    return np.column_stack([xy, np.repeat(z, len(section))])


def certificate_samples(diameter: float, z_bottom: float, z_top: float, sector: float) -> np.ndarray:
    """The samples that certify a placed cylinder [m] (see the module doc), (M, 3)."""
    radius = 0.5 * diameter
    lateral = _stack(ring(radius, SURFACE_M, sector), _levels(z_bottom, z_top, LAYER_M))
    caps = _stack(disc_samples(radius, SURFACE_M, sector), np.array([z_bottom, z_top]))
    inside = _stack(disc_samples(radius, INSIDE_M, sector), _levels(z_bottom, z_top, INSIDE_M))
    return np.concatenate([lateral, caps, inside])


def _ring_count(radius: float, spacing: float, sector: float) -> int:
    """How many points :func:`ring` gives, without making them."""
    if radius <= 0.0:
        return 1
    m = max(1, math.ceil(sector * radius / spacing))
    return m if sector >= 2.0 * np.pi - 1e-12 else m + 1


def _disc_count(radius: float, spacing: float, sector: float) -> int:
    """How many points :func:`disc_samples` gives, without making them."""
    n = max(1, math.ceil(radius / spacing))
    return 1 + sum(_ring_count(radius * k / n + 0.5 * radius / n, spacing, sector) for k in range(1, n + 1))


def certificate_count(diameter: float, height: float, sector: float) -> int:
    """How many samples :func:`certificate_samples` gives for a cylinder of ``diameter`` × ``height`` [m],
    counted without making them (a resource estimate before any allocation)."""
    radius = 0.5 * diameter

    def levels(spacing: float) -> int:
        return max(1, math.ceil(height / spacing - 1e-9)) + 1

    return (_ring_count(radius, SURFACE_M, sector) * levels(LAYER_M) + 2 * _disc_count(radius, SURFACE_M, sector)
            + _disc_count(radius, INSIDE_M, sector) * levels(INSIDE_M))


# ---------------------------------------------------------------------------- placement
@dataclass(frozen=True)
class Placement:
    """Whether and where the cylinder fits.

    Attributes:
        feasible: a placement puts the whole cylinder in the usable workspace.
        diameter, height: the cylinder [m]; z_bottom, z_top: its placement [m] (None when infeasible).
        min_dexterity: the worst dexterity over the certificate's samples [1] (None when infeasible).
        shortfall_m: 0 when feasible, else how much the cylinder is short (module doc) [m].
        constraint: the failed test limiting it (``reach``, ``theta2``, ``theta3``, ``dexterity``) or None;
        point: where (3,) [m], or None; reason: one sentence, or "" when feasible.
        samples: points evaluated [1].
    """

    feasible: bool
    diameter: float
    height: float
    z_bottom: float | None
    z_top: float | None
    min_dexterity: float | None
    shortfall_m: float
    constraint: str | None
    point: tuple[float, float, float] | None
    reason: str
    samples: int

    @property
    def z_mid(self) -> float | None:
        return None if self.z_bottom is None or self.z_top is None else 0.5 * (self.z_bottom + self.z_top)


def _profile(predicate: Predicate, radius: float, layers: np.ndarray, sector: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Per layer: holds the disc (K,) bool, r_ok (K,) [m], the first failing sample's code (K,) and point (K, 3)."""
    k = len(layers)
    holds = np.zeros(k, dtype=bool)
    r_ok = np.zeros(k)
    code = np.zeros(k, dtype=np.uint8)
    where = np.full((k, 3), np.nan)
    count = 0

    def record(rows: np.ndarray, codes: np.ndarray, pts: np.ndarray, per: int) -> np.ndarray:
        bad = (codes != OK).reshape(len(rows), per)
        first = np.argmax(bad, axis=1)
        failed = bad.any(axis=1)
        hit = rows[failed]
        code[hit] = codes.reshape(len(rows), per)[failed, first[failed]]
        where[hit] = pts.reshape(len(rows), per, 3)[failed, first[failed]]
        return ~failed

    # 1. the axis
    axis = np.column_stack([np.zeros(k), np.zeros(k), layers])
    codes, _ = predicate(axis)
    count += k
    alive = np.flatnonzero(codes == OK)
    code[codes != OK] = codes[codes != OK]
    where[codes != OK] = axis[codes != OK]
    if alive.size == 0:
        return holds, r_ok, code, where, count
    # 2. the rim, densely (it settles most layers)
    rim = ring(radius, PROFILE_M, sector)
    pts = _stack(rim, layers[alive])
    codes, _ = predicate(pts)
    count += len(pts)
    ok_rim = record(alive, codes, pts, len(rim))
    # 3. rays from the axis out to the rim: on the layers whose rim holds (the inside) — or, when none does,
    # on every layer whose axis holds, only to measure r_ok for the shortfall
    n_rays = max(1, round(math.degrees(sector) / RAY_DEG))
    phi = np.arange(n_rays) * (sector / n_rays) if sector >= 2.0 * np.pi - 1e-12 else np.linspace(0.0, sector,
                                                                                                  n_rays + 1)
    n_r = max(1, math.ceil(radius / PROFILE_M))
    radii = radius * np.arange(1, n_r + 1) / n_r
    section = (radii[None, :, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)[:, None, :]).reshape(-1, 2)
    rows = alive[ok_rim] if np.any(ok_rim) else alive
    pts = _stack(section, layers[rows])
    codes, _ = predicate(pts)
    count += len(pts)
    bad = (codes != OK).reshape(len(rows), len(phi), n_r)
    first_bad = np.where(bad.any(axis=2), np.argmax(bad, axis=2), n_r)  # per layer and ray
    reach = first_bad.min(axis=1)
    r_ok[rows] = np.where(reach > 0, radii[np.maximum(reach - 1, 0)], 0.0)
    if np.any(ok_rim):
        holds[rows[record(rows, codes, pts, len(section))]] = True
    else:
        r_ok[rows] = np.minimum(r_ok[rows], radius - PROFILE_M)  # the rim failed everywhere
    return holds, r_ok, code, where, count


def _runs(holds: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs [i, j] (inclusive) of consecutive True, longest first (ties: the upper one first)."""
    runs, start = [], None
    for i, h in enumerate([*holds.tolist(), False]):
        if h and start is None:
            start = i
        elif not h and start is not None:
            runs.append((start, i - 1))
            start = None
    return sorted(runs, key=lambda r: (-(r[1] - r[0]), r[0]))


def place_cylinder(predicate: Predicate, diameter: float, height: float, z_lowest: float, sector: float = 2 * np.pi
                   ) -> Placement:
    """Find a vertical placement of the cylinder Ø ``diameter`` × ``height`` [m] on the z axis whose every
    sample the predicate accepts, searching layers from z = −:data:`LAYER_M` down to ``z_lowest`` [m].

    Args:
        predicate: points (N, 3) → (codes, dexterity), e.g. ``functools.partial(usable, params, floor)``.
        sector: the angular period of the predicate [rad] (2π/3 for a symmetric delta, see :func:`sector_of`).
    """
    radius = 0.5 * diameter
    n = max(1, math.floor(-z_lowest / LAYER_M))
    layers = -LAYER_M * np.arange(1, n + 1)  # top down
    holds, r_ok, code, where, count = _profile(predicate, radius, layers, sector)
    for _ in range(MAX_ROUNDS):
        runs = _runs(holds)
        tall = runs[0] if runs else None
        span = 0.0 if tall is None else (tall[1] - tall[0]) * LAYER_M
        if tall is None or span < height:
            return _short(diameter, height, layers, holds, r_ok, code, where, tall, span, count)
        z_hi, z_lo = layers[tall[0]], layers[tall[1]]
        z_mid = 0.5 * (z_hi + z_lo)
        z_bottom, z_top = z_mid - 0.5 * height, z_mid + 0.5 * height
        pts = certificate_samples(diameter, z_bottom, z_top, sector)
        codes, dex = predicate(pts)
        count += len(pts)
        bad = codes != OK
        if not np.any(bad):
            return Placement(True, diameter, height, float(z_bottom), float(z_top), float(dex.min()), 0.0, None,
                             None, "", count)
        # split the run where the certificate failed, and search again
        for z in np.unique(pts[bad, 2]):
            i = int(np.clip(np.round(-z / LAYER_M) - 1, 0, n - 1))
            holds[i] = False
            first = int(np.argmax(bad & (pts[:, 2] == z)))
            code[i], where[i] = codes[first], pts[first]
    runs = _runs(holds)
    tall = runs[0] if runs else None
    span = 0.0 if tall is None else (tall[1] - tall[0]) * LAYER_M
    return _short(diameter, height, layers, holds, r_ok, code, where, tall, min(span, height * (1 - 1e-9)), count)


def _short(diameter: float, height: float, layers: np.ndarray, holds: np.ndarray, r_ok: np.ndarray, code: np.ndarray,
           where: np.ndarray, tall: tuple[int, int] | None, span: float, count: int) -> Placement:
    """The infeasible placement: shortfall, the limiting constraint and point, a sentence."""
    if tall is not None:
        shortfall = height - span
        # the layers just above and below the tallest run limit it
        ends = [i for i in (tall[0] - 1, tall[1] + 1) if 0 <= i < len(layers) and code[i] != OK]
        limit = ends[0] if ends else tall[0]
        text = (f"the Ø {diameter:.4g} m disc is usable over {span:.4g} m of height only (z {layers[tall[1]]:.4g} … "
                f"{layers[tall[0]]:.4g} m), {shortfall:.4g} m short of {height:.4g} m")
    else:
        best = int(np.argmax(r_ok))
        shortfall = height + diameter - 2.0 * float(r_ok[best])
        limit = best
        text = (f"no height holds a Ø {diameter:.4g} m disc (the widest usable disc is about "
                f"Ø {2.0 * r_ok[best]:.3g} m, at z = {layers[best]:.4g} m)")
    name = CODES.get(int(code[limit]))
    point = where[limit]
    if name is not None and np.all(np.isfinite(point)):
        text += f"; limited by the {name} constraint at {format_point(point)} m"
        at: tuple[float, float, float] | None = (float(point[0]), float(point[1]), float(point[2]))
    else:
        at = None
    return Placement(False, diameter, height, None, None, None, float(shortfall), name, at, text, count)
