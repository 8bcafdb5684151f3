"""The mechanism as it is built, for drawing: motors, arms, the forearms' parallelogram rods and ball joints.

The URDF models each forearm pair by its centre line (two elbow revolutes are the exact equivalent of the
parallelogram while the platform translates). A real delta has two parallel rods per forearm, ``rod_spacing``
apart along the motor shaft direction wᵢ, each with a ball joint at both ends: from Eᵢ ± (s/2)·wᵢ at the
elbow to Pᵢ ± (s/2)·wᵢ at the platform. Both rods stay parallel to the centre line Pᵢ − Eᵢ (the platform
only translates), so their placements follow from the closed-form positions alone: the shaft
Sᵢ = RA·uᵢ, the elbow Eᵢ(θᵢ) and the platform joint Pᵢ = p + RB·uᵢ.

:func:`part_poses` gives every part's pose for F frames at once, in the robot frame and in meshcat's
geometry conventions: a ``Box`` centred on its origin, a ``Cylinder`` along its local y axis and centred,
a ``Sphere`` centred. Units: m, rad. No meshcat here: :mod:`delta_pin.viz.scene` draws the parts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics import elbow_positions, leg_axes
from ..params import DeltaParams

LEGS = (1, 2, 3)
SIDES = ("a", "b")  # the rod at −s/2·w ("a") and at +s/2·w ("b")


@dataclass(frozen=True)
class MechanismStyle:
    """Sizes of the drawn parts [m] (drawing only: the kinematics and dynamics do not depend on them).

    Attributes:
        rod_spacing: distance between a forearm's two rods, along the motor shaft.
        rod_radius, ball_radius: the rods and their ball joints.
        arm_width, arm_depth: the arm's box section, along the shaft and across it.
        motor_radius, motor_length: the motor housing, a cylinder on the shaft beside the arm.
    """

    rod_spacing: float
    rod_radius: float
    ball_radius: float
    arm_width: float
    arm_depth: float
    motor_radius: float
    motor_length: float

    @classmethod
    def for_robot(cls, params: DeltaParams) -> MechanismStyle:
        """Proportions of the thesis robot's hardware: rods 1.6·RB apart (so their platform joints sit on
        the platform's rim), the rest scaled by the robot's size L1 + L2."""
        size = params.L1 + params.L2
        return cls(rod_spacing=1.6 * params.RB, rod_radius=0.011 * size, ball_radius=0.018 * size,
                   arm_width=0.065 * size, arm_depth=0.045 * size, motor_radius=0.055 * size,
                   motor_length=0.11 * size)


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def _poses(rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
    """(F, 4, 4) homogeneous transforms from rotations (F, 3, 3) (or (3, 3)) and positions (F, 3)."""
    out = np.zeros((len(position), 4, 4))
    out[:, :3, :3] = rotation
    out[:, :3, 3] = position
    out[:, 3, 3] = 1.0
    return out


def leg_points(params: DeltaParams, theta: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shafts S (3, 3), elbows E (F, 3, 3) and platform joints P (F, 3, 3) [m] for motor angles theta (F, 3)
    [rad] and platform positions p (F, 3) [m]; axis 1 is the leg."""
    u, _ = leg_axes(params)
    ra, rb = params.leg_array("RA")[:, None], params.leg_array("RB")[:, None]
    return ra * u, elbow_positions(params, theta), p[:, None, :] + (rb * u)[None]


def rod_ends(params: DeltaParams, theta: np.ndarray, p: np.ndarray, style: MechanismStyle) -> np.ndarray:
    """End points of every rod, (F, leg, side, end, 3) [m]: end 0 at the elbow, end 1 at the platform."""
    _, w = leg_axes(params)
    _, elbows, joints = leg_points(params, theta, p)
    sides = 0.5 * style.rod_spacing * np.stack([-w, w], axis=1)  # (leg, side, 3)
    return np.stack([elbows[:, :, None, :] + sides[None], joints[:, :, None, :] + sides[None]], axis=3)


def part_poses(params: DeltaParams, theta: np.ndarray, p: np.ndarray,
               style: MechanismStyle) -> dict[str, np.ndarray]:
    """Pose (F, 4, 4) of every moving part for motor angles theta (F, 3) [rad] and platform positions p (F, 3)
    [m], by name: ``arm<i>`` (box), ``elbow_axle<i>`` and ``platform_axle<i>`` (cylinders along wᵢ),
    ``rod<i><side>`` (cylinders along the forearm) and ``ball<i><side>_elbow`` / ``ball<i><side>_platform``."""
    theta, p = np.atleast_2d(theta), np.atleast_2d(p)
    u, w = leg_axes(params)
    shafts, elbows, joints = leg_points(params, theta, p)
    ends = rod_ends(params, theta, p, style)
    out: dict[str, np.ndarray] = {}
    identity = np.eye(3)
    for k, leg in enumerate(LEGS):
        along = _unit(elbows[:, k] - shafts[k])  # (F, 3): the arm's direction, ⟂ w
        arm = np.stack([along, np.broadcast_to(w[k], along.shape), np.cross(along, w[k])], axis=2)
        out[f"arm{leg}"] = _poses(arm, 0.5 * (shafts[k] + elbows[:, k]))
        out[f"elbow_axle{leg}"] = _poses(arm, elbows[:, k])
        mount = np.stack([u[k], w[k], np.cross(u[k], w[k])], axis=1)
        out[f"platform_axle{leg}"] = _poses(mount, joints[:, k])
        forearm = _unit(joints[:, k] - elbows[:, k])
        x = _unit(np.cross(forearm, w[k]))
        rod = np.stack([x, forearm, np.cross(x, forearm)], axis=2)
        for s, side in enumerate(SIDES):
            out[f"rod{leg}{side}"] = _poses(rod, 0.5 * (ends[:, k, s, 0] + ends[:, k, s, 1]))
            out[f"ball{leg}{side}_elbow"] = _poses(identity, ends[:, k, s, 0])
            out[f"ball{leg}{side}_platform"] = _poses(identity, ends[:, k, s, 1])
    return out


def static_part_poses(params: DeltaParams, style: MechanismStyle) -> dict[str, np.ndarray]:
    """Pose (4, 4) of the parts fixed to the base: ``motor<i>`` (the housing, beside the arm on the shaft's −w
    side) and ``hub<i>`` (the shaft through the arm's pivot)."""
    u, w = leg_axes(params)
    out = {}
    for k, leg in enumerate(LEGS):
        rotation = np.stack([u[k], w[k], np.cross(u[k], w[k])], axis=1)
        shaft = params.legs[k].RA * u[k]
        side = shaft - (0.5 * style.arm_width + 0.5 * style.motor_length) * w[k]
        out[f"motor{leg}"] = _poses(rotation, side[None])[0]
        out[f"hub{leg}"] = _poses(rotation, shaft[None])[0]
    return out


def tube_mesh(points: np.ndarray, radius: float, sides: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A tube of ``radius`` [m] around the polyline through ``points`` (N, 3) [m]: vertices (N·sides, 3) and
    triangles (2·(N − 1)·sides, 3) (vertex indices, counter-clockwise seen from outside).

    WebGL draws lines one pixel wide whatever their width, so a path meant to be seen is a mesh. The
    cross-sections are carried along by parallel transport (each ring's frame is the previous one turned
    by the smallest rotation onto the new tangent), so the tube does not twist. Consecutive points closer
    than 1e-9·radius are merged first; fewer than two distinct points give no tube (empty arrays).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9 * radius])
    pts = pts[keep]
    if len(pts) < 2:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32)
    seg = _unit(np.diff(pts, axis=0))
    tangent = _unit(np.concatenate([seg[:1], seg[:-1] + seg[1:], seg[-1:]]))  # bisectors at the inner points
    seed = np.eye(3)[int(np.argmin(np.abs(tangent[0])))]
    normal = np.empty_like(tangent)
    normal[0] = _unit(np.cross(tangent[0], seed))
    for k in range(1, len(pts)):  # parallel transport: a sequential recurrence, N small (a drawn path)
        n = normal[k - 1] - np.dot(normal[k - 1], tangent[k]) * tangent[k]
        normal[k] = n / np.linalg.norm(n)
    binormal = np.cross(tangent, normal)
    angle = 2.0 * np.pi * np.arange(sides) / sides
    ring = np.cos(angle)[None, :, None] * normal[:, None] + np.sin(angle)[None, :, None] * binormal[:, None]
    vertices = (pts[:, None] + radius * ring).reshape(-1, 3)
    i = np.arange(len(pts) - 1)[:, None] * sides
    j = np.arange(sides)[None, :]
    a, b = i + j, i + (j + 1) % sides
    c, d = a + sides, b + sides
    faces = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    return vertices, faces.astype(np.uint32)
