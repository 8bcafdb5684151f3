"""The stage of a delta scene: a camera framed on what is shown, and a floor grid under the workspace.

The camera looks from in front, to the right and above, at the smallest distance at which the robot in
every shown configuration fills :data:`VIEW_FILL` of a 4:3 view (:func:`view_point`); meshcat's own
20 m grid, which would cut through the base, gives way to a floor just below the workspace
(:func:`stage`). Units: m, robot frame unless stated.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..kinematics import leg_axes
from ..params import DeltaParams
from ..pinocchio_model import DeltaModel
from .frame_sampling import configurations
from .mechanism import MechanismStyle, rod_ends

if TYPE_CHECKING:  # imported where it is used: meshcat is slow to import
    import meshcat

FLOOR_NODE = "floor"
"""meshcat path (under ``/meshcat``) of the floor grid."""
MESHCAT_FOV_DEG = 75.0
"""meshcat 0.3's default camera: vertical field of view [°]."""
VIEW_ASPECT = 4.0 / 3.0
"""Width / height of the view the camera is framed for (a page of another shape: see :func:`view_point`)."""
VIEW_FILL = 0.95
"""Fraction of the view's half-width and half-height the framed robot may reach."""

_VIEW_DIRECTION = np.array([0.5, -1.0, 1.3])  # front, right, well above: all legs, the platform, the base
_BASE_MARGIN = 0.04  # m: the URDF's base disc reaches RA + 0.04
_FLOOR_COLOR = 0xA0A8B4  # light grey lines, quieter than the robot


def robot_extent(model: DeltaModel, q: np.ndarray, style: MechanismStyle | None = None) -> np.ndarray:
    """Points (M, 3) [m] the view must hold to show the robot in every configuration of q (F, nq): the base's
    rim, the motor housings' ends, and every frame's elbows, rod ends and platform rim."""
    params = model.params
    style = MechanismStyle.for_robot(params) if style is None else style
    q = np.atleast_2d(q)
    theta, p = q[:, model.leg_q[:, 0]], q[:, model.platform_q]
    angle = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
    rim = (params.RA + _BASE_MARGIN) * np.column_stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)])
    ends = rod_ends(params, theta, p, style).reshape(-1, 3)
    u, w = leg_axes(params)
    reach = np.array([0.0, style.arm_width + style.motor_length])  # the housings' ends along −w
    motors = (params.leg_array("RA")[:, None] * u)[:, None] - reach[None, :, None] * w[:, None]
    platform = (p[:, None] + (params.RB + 0.02) * rim[None, ::3] / (params.RA + _BASE_MARGIN)).reshape(-1, 3)
    arm_pad = max(0.5 * math.hypot(style.arm_width, style.arm_depth), style.ball_radius)
    groups = ((np.vstack([rim, rim + np.array([0.0, 0.0, 0.02])]), 0.0), (motors.reshape(-1, 3), style.motor_radius),
              (ends, arm_pad), (platform, style.ball_radius))  # points and the parts' thickness around them
    cube = np.vstack([np.eye(3), -np.eye(3)])
    return np.vstack([(pts[:, None] + pad * cube[None]).reshape(-1, 3) for pts, pad in groups])


def view_point(params: DeltaParams, points: ArrayLike | None = None,
               aspect: float = VIEW_ASPECT) -> tuple[np.ndarray, np.ndarray]:
    """Where the camera looks from: the middle of what it shows (3,) [m, robot frame] and the eye's offset
    from it (3,) [m, world axes].

    The eye is in front, to the right and above (direction (0.5, −1, 1.3)), at the smallest distance at
    which every one of ``points`` (M, 3) [m] projects within :data:`VIEW_FILL` of the half-width and
    half-height of a meshcat view of ``aspect`` (width / height; meshcat's vertical field of view is 75°):
    for a point at depth D − s along the view and offsets r, u across it, D ≥ s + |r|/tan_h and
    D ≥ s + |u|/tan_v. A wider page is framed by its height, a narrower one crops the sides. Without
    points, the robot at the centre of its workspace box.
    """
    pts = default_extent(params) if points is None else np.asarray(points, dtype=float).reshape(-1, 3)
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    toward_eye = _VIEW_DIRECTION / np.linalg.norm(_VIEW_DIRECTION)
    right = np.cross(-toward_eye, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -toward_eye)
    rel = pts - centre
    tan_v = math.tan(math.radians(MESHCAT_FOV_DEG) / 2.0) * VIEW_FILL
    tan_h = tan_v * aspect
    depth = rel @ toward_eye
    distance = float(np.max(np.concatenate([depth + np.abs(rel @ right) / tan_h, depth + np.abs(rel @ up) / tan_v])))
    return centre, distance * toward_eye


def default_extent(params: DeltaParams) -> np.ndarray:
    """:func:`robot_extent` of the robot with its platform at the centre of the workspace box."""
    from ..dynamics.dispatch import delta_model

    model = delta_model(params)
    centre = [0.5 * (params.x_min + params.x_max), 0.5 * (params.y_min + params.y_max),
              0.5 * (params.z_min + params.z_max)]
    return robot_extent(model, configurations(model, centre))


def aim(viewer: meshcat.Visualizer, centre: np.ndarray, eye: np.ndarray) -> None:
    """Look at ``centre`` [m, robot frame] from ``centre + eye`` (see :func:`stage` for how)."""
    import meshcat.transformations as tf

    shift = tf.translation_matrix(-np.asarray(centre, dtype=float))
    viewer["/meshcat"].set_transform(shift)
    viewer["/Axes"].set_transform(shift)
    # meshcat's camera sits in a frame turned +90° about x (three.js is y-up): world (x, y, z) is
    # (x, z, −y) there.
    viewer["/Cameras/default/rotated/<object>"].set_property("position", [eye[0], eye[2], -eye[1]])


def stage(viewer: meshcat.Visualizer, params: DeltaParams, points: ArrayLike | None = None) -> None:
    """Camera on the robot (:func:`view_point` of ``points``), and a floor grid under the workspace instead of
    meshcat's 20 m grid.

    meshcat 0.3's orbit controls always aim at the world origin, so instead of aiming the camera at
    the middle of the view the scene content (``/meshcat`` and meshcat's world axes) is shifted so
    that the middle *is* the origin. Drawn transforms under ``/meshcat`` stay in the robot's frame.
    """
    import meshcat.geometry as mg

    size = params.L1 + params.L2
    aim(viewer, *view_point(params, points))
    # meshcat's grid lies in z = 0, through the base: hide it, draw a floor just below the workspace; its
    # world axes would stick out of the base's centre: hidden too
    viewer["/Grid"].set_property("visible", False)
    viewer["/Axes"].set_property("visible", False)
    viewer[FLOOR_NODE].set_object(mg.LineSegments(
        mg.PointsGeometry(floor_grid(params.RA + params.L1 + 0.1 * size, size / 15.0,
                                     params.z_min - 0.1 * size).astype(np.float32).T),
        mg.LineBasicMaterial(color=_FLOOR_COLOR)))


def floor_grid(half_width: float, spacing: float, z: float) -> np.ndarray:
    """End points (2·L, 3) [m] of the L segments of a square grid centred on the z axis at height z.

    Lines every ``spacing`` [m], covering at least [−half_width, half_width]² [m].
    """
    n = math.ceil(half_width / spacing - 1e-9)
    ticks = spacing * np.arange(-n, n + 1)
    edge = np.full_like(ticks, n * spacing)
    along_x = np.stack([np.stack([-edge, ticks], 1), np.stack([edge, ticks], 1)], 1)  # (lines, 2 ends, xy)
    along_y = along_x[..., ::-1]
    xy = np.concatenate([along_x, along_y]).reshape(-1, 2)
    return np.column_stack([xy, np.full(len(xy), z)])
