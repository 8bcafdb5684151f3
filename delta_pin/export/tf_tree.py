"""The URDF's joint tree as TF transforms: what ``robot_state_publisher`` computes, vectorized over samples.

Each URDF joint places its child link in its parent link: first the joint's ``<origin>`` (translation
``xyz``, then the fixed-axis roll–pitch–yaw rotation R = Rz(yaw)·Ry(pitch)·Rx(roll)), then the joint's
own motion along or about its ``<axis>`` (a unit vector in the joint frame): a rotation by q [rad]
for ``revolute`` and ``continuous`` joints, a translation by q [m] for ``prismatic`` ones, nothing for
``fixed`` ones. A recording publishes the movable joints' transforms on ``/tf`` and the fixed ones once
on ``/tf_static``, exactly as ``robot_state_publisher`` would from the same joint positions, so a
viewer needs no node to draw the robot.

Units: m, rad. Quaternions are (x, y, z, w), the order of ``geometry_msgs/msg/Quaternion``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParametersError

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
"""Joint types with a position (one degree of freedom)."""
SUPPORTED_TYPES = (*MOVABLE_TYPES, "fixed")


@dataclass(frozen=True)
class UrdfJoint:
    """One joint of a URDF.

    Attributes:
        name, type, parent, child: as in the URDF (parent and child are link names).
        xyz: (3,) origin translation [m]; rpy: (3,) origin roll, pitch, yaw [rad].
        axis: (3,) unit axis in the joint frame (URDF default (1, 0, 0)).
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES


def _floats(text: str | None, default: tuple[float, float, float], what: str) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    try:
        values = np.array([float(x) for x in text.split()], dtype=float)
    except ValueError:
        raise InvalidParametersError(f"URDF {what} must be three numbers, got {text!r}", "urdf", text) from None
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise InvalidParametersError(f"URDF {what} must be three finite numbers, got {text!r}", "urdf", text)
    return values


def urdf_joints(urdf: str) -> tuple[UrdfJoint, ...]:
    """The URDF's joints in document order.

    Raises:
        InvalidParametersError: malformed XML, a joint without name, type, parent or child, a type other
            than revolute, continuous, prismatic or fixed, a malformed origin, or a zero axis.
    """
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as err:
        raise InvalidParametersError(f"the URDF is not well-formed XML: {err}", "urdf", None) from None
    joints = []
    for element in root.findall("joint"):
        name, kind = element.get("name"), element.get("type")
        parent, child = element.find("parent"), element.find("child")
        if name is None or kind is None or parent is None or child is None \
                or parent.get("link") is None or child.get("link") is None:
            raise InvalidParametersError("a URDF joint needs a name, a type, a parent link and a child link",
                                         "urdf", ET.tostring(element, encoding="unicode")[:200])
        if kind not in SUPPORTED_TYPES:
            raise InvalidParametersError(
                f"URDF joint {name} has type {kind!r}; supported: {', '.join(SUPPORTED_TYPES)}", "urdf", kind)
        origin = element.find("origin")
        xyz = _floats(None if origin is None else origin.get("xyz"), (0.0, 0.0, 0.0), f"joint {name} origin xyz")
        rpy = _floats(None if origin is None else origin.get("rpy"), (0.0, 0.0, 0.0), f"joint {name} origin rpy")
        axis_element = element.find("axis")
        axis = _floats(None if axis_element is None else axis_element.get("xyz"), (1.0, 0.0, 0.0),
                       f"joint {name} axis")
        norm = float(np.linalg.norm(axis))
        if kind in MOVABLE_TYPES and norm == 0.0:
            raise InvalidParametersError(f"URDF joint {name} has a zero axis", "urdf", name)
        joints.append(UrdfJoint(name, kind, str(parent.get("link")), str(child.get("link")), xyz, rpy,
                                axis / norm if norm > 0.0 else axis))
    return tuple(joints)


def movable_joint_names(urdf: str) -> list[str]:
    """Names of the URDF's movable (non-fixed) joints, in document order: a JointState's ``name``."""
    return [j.name for j in urdf_joints(urdf) if j.movable]


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF fixed-axis roll, pitch, yaw [rad] (3,) → rotation matrix Rz(yaw)·Ry(pitch)·Rx(roll) (3, 3)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def axis_rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotations by ``angle`` (N,) [rad] about the unit ``axis`` (3,), (N, 3, 3) (Rodrigues' formula)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def joint_transforms(joint: UrdfJoint, q: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The child link's pose in the parent link for joint positions q (N,) [rad or m]: rotations (N, 3, 3)
    and translations (N, 3). A fixed joint takes no q and gives N = 1."""
    origin = rpy_matrix(joint.rpy)
    if not joint.movable:
        return origin[None], joint.xyz[None].copy()
    if q is None:
        raise InvalidParametersError(f"joint {joint.name} is {joint.type}: it needs positions", "q", None)
    q = np.asarray(q, dtype=float).reshape(-1)
    if joint.type == "prismatic":
        rotation = np.broadcast_to(origin, (len(q), 3, 3)).copy()
        translation = joint.xyz + q[:, None] * (origin @ joint.axis)
        return rotation, translation
    return origin @ axis_rotations(joint.axis, q), np.broadcast_to(joint.xyz, (len(q), 3)).copy()


def quaternions_xyzw(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) as (x, y, z, w) of rotation matrices (N, 3, 3), with w ≥ 0.

    Shepperd's method: each row uses the largest of the four squared components, so no division is by
    a small number whatever the rotation.
    """
    r = np.asarray(rotation, dtype=float).reshape(-1, 3, 3)
    trace = np.trace(r, axis1=1, axis2=2)
    diag = np.stack([trace, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    pick = np.argmax(diag, axis=1)
    q = np.empty((len(r), 4))  # (w, x, y, z)
    for case in range(4):
        rows = pick == case
        if not rows.any():
            continue
        m = r[rows]
        if case == 0:
            s = 2.0 * np.sqrt(1.0 + trace[rows])
            q[rows] = np.stack([0.25 * s, (m[:, 2, 1] - m[:, 1, 2]) / s, (m[:, 0, 2] - m[:, 2, 0]) / s,
                                (m[:, 1, 0] - m[:, 0, 1]) / s], axis=1)
        else:
            i, j, k = (case - 1, case % 3, (case + 1) % 3)
            s = 2.0 * np.sqrt(np.maximum(1.0 + m[:, i, i] - m[:, j, j] - m[:, k, k], 0.0))
            out = np.empty((len(m), 4))
            out[:, 0] = (m[:, k, j] - m[:, j, k]) / s
            out[:, 1 + i] = 0.25 * s
            out[:, 1 + j] = (m[:, j, i] + m[:, i, j]) / s
            out[:, 1 + k] = (m[:, k, i] + m[:, i, k]) / s
            q[rows] = out
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0.0] *= -1.0
    return q[:, [1, 2, 3, 0]]
