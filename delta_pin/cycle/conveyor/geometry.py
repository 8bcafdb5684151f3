"""The paths of a conveyor cycle: the tracking fillets and the grip line in the belt's plane, the legs' paths
joined where the tangent is vertical, the belt line's reachable interval and the pick window.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import UnreachableError, format_point
from ...params import DeltaParams
from ...workspace_limits import in_effective_workspace
from ..path import PHQuintic, PlanarPath, join_paths, ph_fillet, ph_line, pick_place_path
from .task import REACH_SPACING_M, TRACK_RISE, ConveyorTask


def _belt_plane(point: np.ndarray, start_y: float) -> tuple[tuple[float, float], tuple[float, float]]:
    return (float(point[0]), float(start_y)), (0.0, 1.0)


def descent(point: np.ndarray, rise: float, span: float) -> PlanarPath:
    """The fillet from vertical down to +y ending at ``point`` (3,) [m], dropping ``rise`` over ``span`` along y."""
    up = ph_fillet(0j, rise, span)  # vertical up → +h; mirrored in z: vertical down → +h
    piece = PHQuintic(up.w0.conjugate(), up.w1.conjugate(), up.w2.conjugate(), complex(0.0, point[2] + rise))
    origin, direction = _belt_plane(point, point[1] - span)
    return PlanarPath((piece,), origin, direction, "ph")


def ascent(point: np.ndarray, rise: float, span: float) -> PlanarPath:
    """The fillet from +y at ``point`` (3,) [m] to vertical up, rising ``rise`` over ``span`` along y."""
    down = ph_fillet(0j, rise, span, down=True)  # +h → vertical down; mirrored in z: +h → vertical up
    piece = PHQuintic(down.w0.conjugate(), down.w1.conjugate(), down.w2.conjugate(), complex(0.0, point[2]))
    origin, direction = _belt_plane(point, point[1])
    return PlanarPath((piece,), origin, direction, "ph")


def belt_line(point: np.ndarray, length: float) -> PlanarPath:
    """The straight stretch from ``point`` (3,) [m] along +y of ``length`` [m]."""
    origin, direction = _belt_plane(point, point[1])
    return PlanarPath((ph_line(complex(0.0, point[2]), complex(length, point[2])),), origin, direction, "ph")


def leg_path(start: np.ndarray, start_moving: bool, end: np.ndarray, end_moving: bool, height: float,
             span: float, fillet_width: float | None = None, *, reverse_middle: bool = False,
             rise: float | None = None) -> PlanarPath:
    """A leg from ``start`` to ``end`` (3,) [m]: rising off a belt at a moving start, descending onto one at a
    moving end (tracking fillets of ``rise`` [m], default :data:`TRACK_RISE` × ``height``, over ``span`` [m]
    along the belt), and between them the static PH path lifting the rest of ``height`` [m], so that the travel
    height stays the static path's (built from its far end and reversed when ``reverse_middle``, which is how
    the static cycle's return leg is built)."""
    rise = TRACK_RISE * height if rise is None else rise
    parts: list[PlanarPath] = []
    a, b = start, end
    if start_moving:
        parts.append(ascent(start, rise, span))
        a = parts[-1].end
    tail = descent(end, rise, span) if end_moving else None
    if tail is not None:
        b = tail.start
    lift = height - rise if start_moving or end_moving else height
    parts.append(pick_place_path(b, a, lift, fillet_width=fillet_width).reversed() if reverse_middle
                 else pick_place_path(a, b, lift, fillet_width=fillet_width))
    if tail is not None:
        parts.append(tail)
    return join_paths(parts)


# ---------------------------------------------------------------------------- the belt line's reach
def belt_reach(params: DeltaParams, task: ConveyorTask) -> tuple[float, float]:
    """The reachable interval [y_a, y_b] [m] of the belt line (x, z of the pick) that holds y₀: every point of
    it in the effective workspace (joint, singularity and box limits); its ends to 1e-10 m.

    Raises:
        UnreachableError: the product's start point (x_pick, y₀, z_pick) is outside the effective workspace.
    """
    y0 = task.y0
    if not bool(in_effective_workspace(params, task.pick_point(y0))):
        raise UnreachableError(f"the belt line's point {format_point(task.pick_point(y0))} m (y₀ = {y0:g} m) lies "
                               "outside the effective workspace", task.pick_point(y0))
    reach = params.L1 + params.L2 + params.RA + params.RB  # no point farther than this is reachable

    def end(direction: float) -> float:
        n = max(2, math.ceil(reach / REACH_SPACING_M) + 1)
        ys = y0 + direction * np.linspace(0.0, reach, n)
        inside = np.asarray(in_effective_workspace(params, np.column_stack(
            [np.full(n, task.task.pick[0]), ys, np.full(n, task.task.pick[2])])))
        k = int(np.argmin(inside)) if not inside.all() else n - 1
        lo, hi = ys[k - 1], ys[k]  # the first point outside lies within one sample of the last inside
        for _ in range(60):
            if abs(hi - lo) <= 1e-10:
                break
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if in_effective_workspace(params, task.pick_point(mid)) else (lo, mid)
        return float(lo)

    return end(-1.0), end(1.0)


def pick_window(reach: tuple[float, float], task: ConveyorTask, speed: float | None = None) -> tuple[float, float]:
    """The pick points y_k [m] whose tracking stretch lies on the reachable belt line ``reach``: the descent's span
    before the pick, the grip line U·T and the rise's span after it (at ``speed``, default the belt speed)."""
    u = task.belt_speed if speed is None else speed
    w = task.span if u > 0.0 else 0.0
    return reach[0] + w, reach[1] - w - task.grip_length(u)


def return_path(task: ConveyorTask, pick_y: float) -> PlanarPath:
    ctask, u, u2 = task.task, task.belt_speed, task.place_belt_speed
    place = np.asarray(ctask.place)
    start = place + np.array([0.0, task.grip_length(u2), 0.0]) if u2 > 0.0 else place
    return leg_path(start, u2 > 0.0, task.pick_point(pick_y), u > 0.0, ctask.height, task.span,
                    ctask.fillet_width, reverse_middle=True)


def outward_path(task: ConveyorTask, pick_y: float) -> PlanarPath:
    ctask, u, u2 = task.task, task.belt_speed, task.place_belt_speed
    start = task.pick_point(pick_y) + np.array([0.0, task.grip_length(), 0.0])
    return leg_path(start, u > 0.0, np.asarray(ctask.place), u2 > 0.0, ctask.height, task.span, ctask.fillet_width)
