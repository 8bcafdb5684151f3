"""Pick-and-place paths in the vertical plane through pick and place, built from planar PH quintics.

Planar Pythagorean-hodograph (PH) quintics
------------------------------------------
A point of the path's plane is a complex number ``h + i·z``: h [m] the horizontal distance along
the unit vector ``e`` from pick towards place (projected on xy), z [m] the height (the global z).
A PH quintic has the hodograph ``r′(t) = w(t)²``, t ∈ [0, 1], with the complex quadratic

    w(t) = w0·(1 − t)² + w1·2(1 − t)t + w2·t² = A + B·t + C·t²,   A = w0, B = 2(w1 − w0), C = w0 − 2w1 + w2,

so the parametric speed ``σ(t) = |r′(t)| = |w(t)|²`` is a *polynomial* (a quartic) and the arc length
``s(t) = ∫σ`` a quintic in closed form. The unit tangent is ``w²/|w|²`` and the signed curvature
``κ = 2·Im(w̄·w′)/|w|⁴``. In Bernstein form the control points satisfy ``p1 − p0 = w0²/5``,
``p2 − p1 = w0w1/5``, ``p3 − p2 = (2w1² + w0w2)/15``, ``p4 − p3 = w1w2/5``, ``p5 − p4 = w2²/5``.

* a straight segment is the PH quintic with ``w0 = w1 = w2`` (constant w: constant direction and speed);
* the κ = 0 condition at t = 0 is ``w1 ∥ w0`` (real ratio), at t = 1 ``w1 ∥ w2``; ``w1 = 0`` satisfies both.

The pick-and-place path
-----------------------
Pick and place are joined through the *travel height* ``z_top = max(z_pick, z_place) + height``:

    vertical line up → fillet → horizontal line → fillet → vertical line down

Each fillet is the PH quintic with ``w1 = 0``, ``w0 = c·e^{iπ/4}`` (``w0² = i·c²``: vertical) and
``w2 = d`` (``w2² = d²``: horizontal) — the second fillet is its mirror image. It turns through 90°
with zero curvature at both ends, so every joint of the path is G2 (position, unit tangent and
curvature κ = 0 continuous) and the ends are vertical. Its displacement
``(w0² + w0·w2/3 + w2²)/5`` spans ``fillet_rise`` vertically and ``fillet_width`` horizontally; both
fix (c, d) in closed form (:func:`ph_fillet`).

The default fillet is the **largest that fits**: it rises the whole lift ``height`` (the vertical
line at the higher end has zero length; at the lower end it covers the height difference) and
spans half the horizontal distance, so the two fillets meet at the apex (G2 there too: both have
κ = 0 and a horizontal tangent) and the path is just two PH quintics. It still leaves almost
vertically — on the 25/305/25 mm benchmark it has risen 15 mm within 3 mm of horizontal travel and
20 mm within 12 mm — and its largest curvature (98 1/m there) is far below that of a fillet as
wide as it is tall (154 1/m), which makes the minimum-time cycle about 12 % shorter. A narrower
fillet (``fillet_width``) keeps closer to the corner path, with a straight line between the fillets.

The thesis-style **corner path** (up, across, down: three straight lines meeting at right angles)
is :func:`corner_path`; it is only G0 at its corners, so a timing must stop there (its
:meth:`PlanarPath.legs` are the three lines).

All lengths in metres; shapes: ``(N,)`` arc lengths in, ``(N, 3)`` points/derivatives out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..errors import InvalidParametersError, UnreachableError, as_real, check_point, format_point
from ..params import DeltaParams

_K = 1.0 / (3.0 * math.sqrt(2.0))  # Re(e^{iπ/4})/3: the cross term of a fillet's displacement
_E45 = complex(math.sqrt(0.5), math.sqrt(0.5))  # e^{iπ/4}
_EM45 = _E45.conjugate()

#: Default number of arc-length samples per metre for the workspace check (1 mm spacing).
WORKSPACE_SAMPLES_PER_M = 1000.0

#: The smallest lift height, horizontal distance and fillet width [m]. Below a millimetre a fillet's
#: curvature (about 1/height) outgrows what a timing grid resolves, and at 1e-9 m the arc-length
#: inversion divides by a parametric speed that rounds to zero: a degenerate path, not a lift.
MIN_FEATURE_M = 1e-3

#: The largest lift height and |coordinate| of pick and place [m]: the robot's lengths are at most
#: 100 m (:class:`~delta_pin.params.DeltaParams`), so farther points are unreachable anyway, and the
#: workspace check's 1 mm samples of the path stay below a million.
MAX_EXTENT_M = 100.0


# ---------------------------------------------------------------------------- one PH quintic
@dataclass(frozen=True)
class PHQuintic:
    """A planar PH quintic ``r(t) = start + ∫₀ᵗ w(u)² du``, t ∈ [0, 1] (complex plane h + i·z) [m].

    Attributes:
        w0, w1, w2: Bernstein coefficients of the quadratic preimage w(t) [√m].
        start: r(0) [m].
    """

    w0: complex
    w1: complex
    w2: complex
    start: complex = 0j
    _poly: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a, b, c = self.w0, 2.0 * (self.w1 - self.w0), self.w0 - 2.0 * self.w1 + self.w2
        # σ(t) = |A + Bt + Ct²|² in the power basis, then s(t) = ∫σ (closed form, exact up to rounding)
        sigma = (abs(a) ** 2, 2.0 * (a * b.conjugate()).real, abs(b) ** 2 + 2.0 * (a * c.conjugate()).real,
                 2.0 * (b * c.conjugate()).real, abs(c) ** 2)
        arc = (0.0, *(sk / (k + 1) for k, sk in enumerate(sigma)))
        # r(t) = start + ∫ w² = start + A²t + ABt² + (B² + 2AC)t³/3 + BCt⁴/2 + C²t⁵/5
        pos = (self.start, a * a, a * b, (b * b + 2.0 * a * c) / 3.0, b * c / 2.0, c * c / 5.0)
        object.__setattr__(self, "_poly", ((a, b, c), sigma, arc, pos))
        if self.length <= 0.0:
            raise InvalidParametersError("a PH quintic needs a non-zero preimage w(t)", "w",
                                         (self.w0, self.w1, self.w2))

    # -- closed-form quantities ----------------------------------------------------------
    @property
    def length(self) -> float:
        """Arc length s(1) [m] = (σ0 + … + σ4)/5 in Bernstein terms."""
        return float(sum(self._poly[2]))

    @property
    def end(self) -> complex:
        return complex(sum(self._poly[3]))

    def control_points(self) -> np.ndarray:
        """The six Bernstein control points p0 … p5 (complex) [m], from the PH recurrence."""
        w0, w1, w2 = self.w0, self.w1, self.w2
        steps = [w0 * w0 / 5.0, w0 * w1 / 5.0, (2.0 * w1 * w1 + w0 * w2) / 15.0, w1 * w2 / 5.0, w2 * w2 / 5.0]
        return self.start + np.concatenate([[0.0], np.cumsum(steps)])

    def preimage(self, t: npt.ArrayLike) -> np.ndarray:
        """w(t) (complex) [√m] at parameters t ∈ [0, 1] (same shape)."""
        (a, b, c), _, _, _ = self._poly
        t = np.asarray(t, dtype=float)
        return a + t * (b + t * c)

    def speed(self, t: npt.ArrayLike) -> np.ndarray:
        """Parametric speed σ(t) = |r′(t)| = |w(t)|² [m], a quartic polynomial in t."""
        return _horner(self._poly[1], np.asarray(t, dtype=float))

    def arc_length(self, t: npt.ArrayLike) -> np.ndarray:
        """s(t) = ∫₀ᵗ σ [m], a quintic polynomial in t (closed form)."""
        return _horner(self._poly[2], np.asarray(t, dtype=float))

    def point(self, t: npt.ArrayLike) -> np.ndarray:
        """r(t) (complex) [m]."""
        return _horner(self._poly[3], np.asarray(t, dtype=float))

    def hodograph(self, t: npt.ArrayLike) -> np.ndarray:
        """r′(t) = w(t)² (complex) [m]."""
        return self.preimage(t) ** 2

    def curvature(self, t: npt.ArrayLike) -> np.ndarray:
        """Signed curvature κ(t) = 2·Im(w̄·w′)/|w|⁴ [1/m] (positive turning counter-clockwise in (h, z))."""
        (a, b, c), _, _, _ = self._poly
        t = np.asarray(t, dtype=float)
        w = a + t * (b + t * c)
        dw = b + 2.0 * c * t
        return 2.0 * (np.conj(w) * dw).imag / np.abs(w) ** 4

    def parameter(self, s: npt.ArrayLike) -> np.ndarray:
        """t(s): the inverse of the arc length, by safeguarded Newton on the closed-form quintic.

        Args:
            s: arc lengths in [0, length] [m].
        """
        arc = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        t = arc / self.length
        lo, hi = np.zeros_like(t), np.ones_like(t)
        for _ in range(60):
            f = self.arc_length(t) - arc
            lo = np.where(f <= 0.0, t, lo)  # s(t) is increasing: keep a bracket
            hi = np.where(f >= 0.0, t, hi)
            step = f / self.speed(t)
            t_new = t - step
            outside = (t_new <= lo) | (t_new >= hi)
            t_new = np.where(outside, 0.5 * (lo + hi), t_new)
            done = np.max(np.abs(t_new - t), initial=0.0) <= 4e-16
            t = t_new
            if done:
                break
        return t

    def reversed(self) -> PHQuintic:
        """The same curve traversed backwards: r̃(t) = r(1 − t), i.e. w̃ = i·w(1 − t)."""
        return PHQuintic(1j * self.w2, 1j * self.w1, 1j * self.w0, self.end)

    def is_line(self) -> bool:
        return self.w0 == self.w1 == self.w2


def _horner(coeffs: Sequence[complex], t: np.ndarray) -> np.ndarray:
    """The polynomial Σ coeffs[k]·tᵏ (power basis, real or complex coefficients) at t, by Horner's rule."""
    dtype = complex if any(isinstance(c, complex) for c in coeffs) else float
    out: np.ndarray = np.zeros_like(t, dtype=dtype) + coeffs[-1]
    for c in reversed(coeffs[:-1]):
        out = out * t + c
    return out


def ph_line(start: complex, end: complex) -> PHQuintic:
    """A straight segment as a PH quintic: constant preimage ``w = √(end − start)``."""
    w = complex(np.sqrt(complex(end - start)))
    return PHQuintic(w, w, w, start)


def ph_fillet(start: complex, rise: float, width: float, *, down: bool = False) -> PHQuintic:
    """A 90° PH-quintic fillet with zero end curvatures (w1 = 0).

    ``down=False``: from vertical (up, +z) to horizontal (+h), spanning ``width`` in h and ``rise`` in z:
    ``w0 = c·e^{iπ/4}``, ``w2 = d``. ``down=True``: the mirror image, from horizontal to vertical down
    (it spans ``width`` in h and drops ``rise``): ``w0 = d``, ``w2 = c·e^{−iπ/4}``.

    With the displacement ``(w0² + w0w2/3 + w2²)/5`` the spans are width = (d² + k·cd)/5 and
    rise = (c² + k·cd)/5 with k = 1/(3√2); d = λc with λ the positive root of
    ``λ² + k(1 − q)λ − q = 0`` for q = width/rise.
    """
    if not (rise > 0.0 and width > 0.0):
        raise InvalidParametersError(f"fillet rise and width must be > 0 m, got {rise} and {width}", "fillet",
                                     (rise, width))
    q = width / rise
    lam = 0.5 * (-_K * (1.0 - q) + math.sqrt((_K * (1.0 - q)) ** 2 + 4.0 * q))
    c = math.sqrt(5.0 * rise / (1.0 + _K * lam))
    d = lam * c
    if down:
        return PHQuintic(complex(d), 0j, c * _EM45, start)
    return PHQuintic(c * _E45, 0j, complex(d), start)


# ---------------------------------------------------------------------------- a path of pieces
@dataclass(frozen=True)
class PlanarPath:
    """A path of PH-quintic pieces in the vertical plane through ``origin`` along ``direction``.

    The plane point ``h + i·z`` is the global point ``(origin_x + h·e_x, origin_y + h·e_y, z)``.
    A path joined from paths in different vertical planes (:func:`join_paths`, the conveyor's legs)
    gives each piece its own plane in ``planes``; they meet where the tangent is vertical, the one
    direction all vertical planes share.

    Attributes:
        pieces: the PH quintics, each starting where the previous one ends.
        origin: (2,) xy of the point h = 0 [m].
        direction: (2,) horizontal unit vector e (xy).
        name: "ph" or "corner" (for reports).
        planes: per piece its own (origin, direction), or empty: every piece in (origin, direction).
    """

    pieces: tuple[PHQuintic, ...]
    origin: tuple[float, float]
    direction: tuple[float, float]
    name: str = "ph"
    planes: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = ()

    def plane(self, k: int) -> tuple[tuple[float, float], tuple[float, float]]:
        """(origin, direction) of piece k's vertical plane."""
        return self.planes[k] if self.planes else (self.origin, self.direction)

    @property
    def breaks(self) -> np.ndarray:
        """Arc lengths of the piece joints, including 0 and the total length [m], (len(pieces) + 1,)."""
        return np.concatenate([[0.0], np.cumsum([pc.length for pc in self.pieces])])

    @property
    def length(self) -> float:
        return float(self.breaks[-1])

    @property
    def start(self) -> np.ndarray:
        return self._embed(np.array([self.pieces[0].start]), True, 0)[0]

    @property
    def end(self) -> np.ndarray:
        return self._embed(np.array([self.pieces[-1].end]), True, len(self.pieces) - 1)[0]

    def _embed(self, z: np.ndarray, translate: bool = True, k: int = 0) -> np.ndarray:
        origin, direction = self.plane(k)
        e = np.asarray(direction)
        out = np.empty((*z.shape, 3))
        out[..., 0] = z.real * e[0] + (origin[0] if translate else 0.0)
        out[..., 1] = z.real * e[1] + (origin[1] if translate else 0.0)
        out[..., 2] = z.imag
        return out

    def locate(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Piece index and piece parameter t of arc lengths s [m], each (N,)."""
        s = np.asarray(s, dtype=float)
        breaks = self.breaks
        if np.any(s < -1e-12 * self.length) or np.any(s > self.length * (1 + 1e-12)):
            raise InvalidParametersError(f"arc length outside [0, {self.length:.6g}] m", "s", s)
        idx = np.clip(np.searchsorted(breaks, s, side="right") - 1, 0, len(self.pieces) - 1)
        t = np.empty_like(s)
        for k, piece in enumerate(self.pieces):
            m = idx == k
            if np.any(m):
                t[m] = piece.parameter(s[m] - breaks[k])
        return idx, t

    def evaluate(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position p(s) [m], unit tangent p′(s) [1] and curvature vector p″(s) [1/m], each (N, 3).

        s is the arc length from the start; p′ = r′/σ, p″ = κ·n with n the left normal (|p′| = 1, p′ ⊥ p″).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        idx, t = self.locate(s)
        p, dp, ddp = (np.empty((*s.shape, 3)) for _ in range(3))
        for k, piece in enumerate(self.pieces):
            m = idx == k
            if np.any(m):
                w = piece.preimage(t[m])
                tangent = w * w / np.abs(w) ** 2
                p[m] = self._embed(piece.point(t[m]), True, k)
                dp[m] = self._embed(tangent, False, k)
                ddp[m] = self._embed(1j * piece.curvature(t[m]) * tangent, False, k)
        return p, dp, ddp

    def curvature(self, s: npt.ArrayLike) -> np.ndarray:
        """Signed curvature κ(s) [1/m] in the (h, z) plane, (N,)."""
        idx, t = self.locate(np.atleast_1d(np.asarray(s, dtype=float)))
        out = np.empty(t.shape)
        for k, piece in enumerate(self.pieces):
            m = idx == k
            if np.any(m):
                out[m] = piece.curvature(t[m])
        return out

    def turning(self, s: npt.ArrayLike, samples_per_piece: int = 2000) -> np.ndarray:
        """Cumulative absolute turning of the tangent ∫|κ| ds [rad] at arc lengths s [m], (N,).

        From the tangent angle 2·arg w(t) of every piece sampled in t (exact at the samples),
        interpolated in s.
        """
        t = np.linspace(0.0, 1.0, samples_per_piece)
        arcs, turns, offset, total = [], [], 0.0, 0.0
        for piece in self.pieces:
            angle = np.unwrap(2.0 * np.angle(piece.preimage(t)))
            turn = total + np.concatenate([[0.0], np.cumsum(np.abs(np.diff(angle)))])
            arcs.append(offset + piece.arc_length(t))
            turns.append(turn)
            offset += piece.length
            total = turn[-1]
        return np.interp(np.asarray(s, dtype=float), np.concatenate(arcs), np.concatenate(turns))

    def reversed(self) -> PlanarPath:
        """The same geometry from end to start (the return leg of a cycle)."""
        return PlanarPath(tuple(pc.reversed() for pc in reversed(self.pieces)), self.origin, self.direction,
                          self.name, self.planes[::-1])

    def legs(self) -> list[PlanarPath]:
        """Sub-paths between tangent discontinuities: a timing must come to rest at each corner.

        A smooth (G1) path is one leg; the corner path has three.
        """
        groups, current = [], [0]
        for k in range(1, len(self.pieces)):
            t_out = self._embed(np.array([self.pieces[k - 1].hodograph(1.0)]), False, k - 1)[0]
            t_in = self._embed(np.array([self.pieces[k].hodograph(0.0)]), False, k)[0]
            cross = np.linalg.norm(np.cross(t_out, t_in)) / (np.linalg.norm(t_out) * np.linalg.norm(t_in))
            if cross > 1e-9 or float(t_out @ t_in) <= 0.0:
                groups.append(current)
                current = []
            current.append(k)
        groups.append(current)
        return [PlanarPath(tuple(self.pieces[k] for k in g), self.origin, self.direction, self.name,
                           tuple(self.planes[k] for k in g) if self.planes else ()) for g in groups]

    def sample(self, spacing: float = 1.0 / WORKSPACE_SAMPLES_PER_M) -> PathSamples:
        """The path at arc lengths about ``spacing`` [m] apart (every joint included)."""
        n = max(2, math.ceil(self.length / spacing) + 1)
        s = np.unique(np.concatenate([np.linspace(0.0, self.length, n), self.breaks]))
        return PathSamples(s, self.evaluate(s)[0])


@dataclass(frozen=True)
class PathSamples:
    """A path at M arc lengths: s (M,) [m] and the points p (M, 3) [m] there."""

    s: np.ndarray
    p: np.ndarray

    def __len__(self) -> int:
        return int(self.s.size)


def join_paths(paths: Sequence[PlanarPath], name: str = "ph") -> PlanarPath:
    """One path through ``paths`` in order, each piece keeping its own vertical plane.

    Raises:
        InvalidParametersError: a path that does not start where the previous one ends (1e-12 m), or a
            tangent that turns at a joint (the joined path must be G1: it is timed as one leg).
    """
    pieces, planes = [], []
    for k, path in enumerate(paths):
        if k and np.linalg.norm(path.start - paths[k - 1].end) > 1e-12 * max(1.0, path.length):
            raise InvalidParametersError(f"path {k} starts at {format_point(path.start)} m, not where path {k - 1} "
                                         f"ends ({format_point(paths[k - 1].end)} m)", "paths", k)
        pieces += list(path.pieces)
        planes += [path.plane(j) for j in range(len(path.pieces))]
    if not pieces:
        raise InvalidParametersError("join_paths needs at least one path", "paths", paths)
    joined = PlanarPath(tuple(pieces), planes[0][0], planes[0][1], name, tuple(planes))
    if len(joined.legs()) != 1:
        raise InvalidParametersError("the joined path's tangent turns at a joint: it must be G1", "paths", paths)
    return joined


# ---------------------------------------------------------------------------- constructors
def _plane(pick: npt.ArrayLike, place: npt.ArrayLike
           ) -> tuple[np.ndarray, np.ndarray, float, tuple[float, float], tuple[float, float]]:
    """Pick and place (3,) [m] checked, their horizontal distance [m], and the path plane's origin (pick's xy)
    and horizontal unit direction (towards place)."""
    pick = check_point(pick, "pick")
    place = check_point(place, "place")
    for name, point in (("pick", pick), ("place", place)):
        if not np.all(np.abs(point) <= MAX_EXTENT_M):
            raise InvalidParametersError(f"{name} must lie within ±{MAX_EXTENT_M:g} m in x, y and z, got "
                                         f"{format_point(point)} m", name, point)
    if np.array_equal(pick, place):
        raise InvalidParametersError(f"pick and place coincide at {format_point(pick)} m", "place", place)
    dxy = place[:2] - pick[:2]
    distance = float(np.hypot(*dxy))
    if distance < MIN_FEATURE_M:
        raise InvalidParametersError(
            f"pick {format_point(pick)} m and place {format_point(place)} m are {distance:.3g} m apart "
            f"horizontally; a pick-and-place path needs them at least {MIN_FEATURE_M:g} m apart", "place", place)
    return pick, place, distance, (float(pick[0]), float(pick[1])), (float(dxy[0] / distance), float(dxy[1] / distance))


def _height(height: float) -> float:
    height = as_real(height, "height", "m")
    if not (math.isfinite(height) and height > 0.0):
        raise InvalidParametersError(f"lift height must be > 0 m, got {height}", "height", height)
    if not (MIN_FEATURE_M <= height <= MAX_EXTENT_M):
        raise InvalidParametersError(f"lift height must lie in [{MIN_FEATURE_M:g}, {MAX_EXTENT_M:g}] m (below a "
                                     f"millimetre the path degenerates), got {height:.6g} m", "height", height)
    return height


def pick_place_path(pick: npt.ArrayLike, place: npt.ArrayLike, height: float = 0.025, *,
                    fillet_width: float | None = None) -> PlanarPath:
    """The smooth (G2) pick-to-place path of PH quintics through the travel height (see the module doc).

    Args:
        pick, place: (3,) points [m]; they must differ in their horizontal position.
        height: lift above the higher of the two points [m], in [:data:`MIN_FEATURE_M`, :data:`MAX_EXTENT_M`].
        fillet_width: horizontal span of each fillet [m], at least :data:`MIN_FEATURE_M` and at most (and
            by default) half the horizontal distance.

    Raises:
        InvalidParametersError: equal points, points less than :data:`MIN_FEATURE_M` apart horizontally
            or beyond :data:`MAX_EXTENT_M`, a degenerate or absurd height, a bad fillet width.
    """
    pick, place, distance, origin, direction = _plane(pick, place)
    height = _height(height)
    z_top = max(pick[2], place[2]) + height
    rise = height
    width = 0.5 * distance if fillet_width is None else as_real(fillet_width, "fillet_width", "m")
    if not (math.isfinite(width) and min(MIN_FEATURE_M, 0.5 * distance) <= width <= 0.5 * distance * (1.0 + 1e-12)):
        raise InvalidParametersError(
            f"fillet width must lie in [{min(MIN_FEATURE_M, 0.5 * distance):.6g}, {0.5 * distance:.6g}] m (half the "
            f"horizontal distance), got {width}", "fillet_width", width)
    width = min(width, 0.5 * distance)
    pieces = []
    z = complex(0.0, pick[2])
    up = z_top - rise - pick[2]  # the vertical line below the first fillet (0 at the higher end)
    if up > 1e-12:
        pieces.append(ph_line(z, z + 1j * up))
        z = pieces[-1].end
    z = complex(0.0, z_top - rise)  # exact corner coordinates: no drift from rounding
    pieces.append(ph_fillet(z, rise, width))
    across = distance - 2.0 * width
    if across > 1e-12:
        start = complex(width, z_top)
        pieces.append(ph_line(start, complex(distance - width, z_top)))
    pieces.append(ph_fillet(complex(distance - width, z_top), rise, width, down=True))
    down = z_top - rise - place[2]
    if down > 1e-12:
        pieces.append(ph_line(complex(distance, z_top - rise), complex(distance, place[2])))
    return PlanarPath(tuple(pieces), origin, direction, "ph")


def corner_path(pick: npt.ArrayLike, place: npt.ArrayLike, height: float = 0.025) -> PlanarPath:
    """The thesis-style corner path: straight up to the travel height, across, straight down [m].

    Raises:
        InvalidParametersError: as :func:`pick_place_path`.
    """
    pick, place, distance, origin, direction = _plane(pick, place)
    height = _height(height)
    z_top = max(pick[2], place[2]) + height
    a, b = complex(0.0, pick[2]), complex(0.0, z_top)
    c, d = complex(distance, z_top), complex(distance, place[2])
    return PlanarPath((ph_line(a, b), ph_line(b, c), ph_line(c, d)), origin, direction, "corner")


def check_in_workspace(params: DeltaParams, path: PlanarPath, spacing: float = 1.0 / WORKSPACE_SAMPLES_PER_M) -> None:
    """Raise if any point of the path (sampled every ``spacing`` m) leaves the effective workspace.

    Uses :func:`delta_pin.workspace_limits.in_effective_workspace` (the Workspace issue's constraints).

    Raises:
        UnreachableError: naming the first point along the path that leaves it, its arc length and why.
    """
    from ..workspace_limits import in_effective_workspace

    samples = path.sample(spacing)
    s, points = samples.s, samples.p
    inside = in_effective_workspace(params, points)
    if not np.all(inside):
        k = int(np.argmax(~inside))
        raise UnreachableError(
            f"the {path.name} path leaves the effective workspace at {format_point(points[k])} m "
            f"(arc length {s[k]:.6g} m of {path.length:.6g} m): {_why_outside(params, points[k])}",
            points[k], None, k)


def _why_outside(params: DeltaParams, point: np.ndarray) -> str:
    """Which workspace constraint a point violates, in words (for the error message)."""
    from ..kinematics import inverse_kinematics_masked
    from ..workspace_limits import CONSTRAINTS, constraint_violations

    theta, closes = inverse_kinematics_masked(params, point[None])
    if not np.all(closes):
        return f"leg {int(np.argmin(closes[0])) + 1} cannot reach it"
    flags = int(constraint_violations(params, point[None], theta)[0])
    names = [name for k, name in enumerate(CONSTRAINTS) if flags & (1 << k)]
    if "box" in names:
        return (f"outside the box x ∈ ({params.x_min}, {params.x_max}), y ∈ ({params.y_min}, {params.y_max}), "
                f"z ∈ ({params.z_min}, {params.z_max}) m")
    if names:
        return "violates the " + ", ".join(names) + " limit" + ("s" if len(names) > 1 else "")
    return "outside the motor-angle range or on the upper assembly branch"

PATHS = ("ph", "corner")
"""The path kinds of a cycle: smooth PH quintics, or the thesis-style corner path."""


def cycle_legs(pick: npt.ArrayLike, place: npt.ArrayLike, height: float = 0.025, path: str = "ph",
               fillet_width: float | None = None) -> tuple[list[tuple[str, PlanarPath, bool]], PlanarPath]:
    """The legs (name, path, loaded) of a cycle, and the pick → place path.

    Args:
        pick, place: (3,) points [m]; height: lift [m]; path: ``"ph"`` or ``"corner"``;
        fillet_width: of the ``"ph"`` path [m] (None: the largest).

    Raises:
        InvalidParametersError: bad points, height, path kind.
    """
    if not isinstance(path, str) or path not in PATHS:
        raise InvalidParametersError(f"unknown path {path!r}; expected one of {', '.join(PATHS)}", "path", path)
    out = pick_place_path(pick, place, height, fillet_width=fillet_width) if path == "ph" \
        else corner_path(pick, place, height)
    back = out.reversed()
    legs: list[tuple[str, PlanarPath, bool]] = []
    for name, p, loaded in (("pick→place", out, True), ("place→pick", back, False)):
        pieces = p.legs()
        for k, piece in enumerate(pieces):
            label = name if len(pieces) == 1 else f"{name} {k + 1}/{len(pieces)}"
            legs.append((label, piece, loaded))
    return legs, out
