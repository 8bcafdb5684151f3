"""ROS 2 recordings (rosbag2, MCAP or SQLite 3) of the robot's states: what Foxglove, RViz and ``ros2 bag play`` open.

DESIGN. A recording holds a time series of robot states, :class:`RobotStates`: the platform's position
and velocity, every leg joint's angle and rate, and the motor torques applied, at N instants. Where
they come from is the caller's business: a planned motion and its inverse-dynamics torques
(:func:`states_from_motion`, what ``delta-pin record --trajectory/--cycle`` does), or a closed-loop
simulation's measured states and applied torques (:meth:`RobotStates.from_generalized` takes
Pinocchio-ordered q, v of any simulation). :func:`write_recording` then writes, for that robot's URDF:

* ``/joint_states`` (``sensor_msgs/msg/JointState``), one per sample: every movable joint of the
  URDF in the URDF's order, passive ones and the platform's three slides included (a
  ``robot_state_publisher`` cannot close loops, so it needs them all), with positions [rad, m],
  velocities [rad/s, m/s] and efforts: the applied motor torque [N·m] for the motors, 0 for every
  joint no actuator drives (that is the force there, not a missing value);
* ``/tf`` (``tf2_msgs/msg/TFMessage``), one per sample: each movable joint's child link in its
  parent link, as ``robot_state_publisher`` would publish them from those joint states, so the
  platform and the forearm tips move with no node running;
* ``/tf_static`` (``tf2_msgs/msg/TFMessage``), once: the fixed joints, the closure frames
  ``leg<i>_loop_a`` (forearm tips) and ``leg<i>_loop_b`` (platform sockets) among them;
* ``/robot_description`` (``std_msgs/msg/String``), once: the URDF text;
* ``/platform_path`` (``visualization_msgs/msg/Marker``), once: the platform's path as a LINE_STRIP
  in ``base_link``.

The three one-off topics are offered **transient local** (reliable, keep last 1), as
``robot_state_publisher`` offers ``/robot_description`` and tf2 offers ``/tf_static``: ``ros2 bag play``
re-offers the recorded QoS, so a subscriber that joins later (RViz's RobotModel, a late TF listener)
still receives them; Foxglove reads them from the file. ``/joint_states`` and ``/tf`` are reliable and
volatile, like their usual publishers.

Time stamps: sample k is stamped ``start_time + t_k`` [s] (header stamp and bag time alike), with
``start_time`` 0 by default so that a recording is reproducible byte for byte; play it with
``ros2 bag play --clock`` and ``use_sim_time:=true``. The message definitions are ROS 2 Jazzy's
(JointState, TFMessage and String are the same in every ROS 2 distribution since Humble).

The writer is ``rosbags`` (pure Python, the optional extra ``ros``: ``pip install "delta_pin[ros]"``);
the library imports without it and :func:`write_recording` raises :class:`MissingDependencyError`.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .. import interrupts
from ..description import actuated_joints, check_mass_model
from ..errors import InvalidParametersError, MissingDependencyError, as_float_array, as_real
from ..kinematics import JointMotion
from ..motion import Motion, check_motion
from ..params import DeltaParams
from ..pinocchio_model import LEG_JOINTS, DeltaModel
from .tf_tree import joint_transforms, quaternions_xyzw, urdf_joints

if TYPE_CHECKING:  # rosbags is optional: imported where it is used
    from rosbags.typesys.store import Typestore

TOPIC_JOINT_STATES = "/joint_states"
TOPIC_TF = "/tf"
TOPIC_TF_STATIC = "/tf_static"
TOPIC_DESCRIPTION = "/robot_description"
TOPIC_PATH = "/platform_path"
TOPIC_TYPES = {
    TOPIC_JOINT_STATES: "sensor_msgs/msg/JointState",
    TOPIC_TF: "tf2_msgs/msg/TFMessage",
    TOPIC_TF_STATIC: "tf2_msgs/msg/TFMessage",
    TOPIC_DESCRIPTION: "std_msgs/msg/String",
    TOPIC_PATH: "visualization_msgs/msg/Marker",
}
"""Every topic of a recording and its message type."""
LATCHED = (TOPIC_TF_STATIC, TOPIC_DESCRIPTION, TOPIC_PATH)
"""The topics written once and offered transient local."""

FORMATS = ("mcap", "sqlite3")
"""rosbag2 storage formats: MCAP (what Foxglove opens) and SQLite 3 (rosbag2's former default)."""
SUFFIXES = {".mcap": "mcap", ".db3": "sqlite3"}
"""File suffix → storage format: such a path is written as one storage file."""
BAG_VERSION = 9
"""rosbag2 metadata version written (ROS 2 Jazzy's)."""
BASE_FRAME = "base_link"
PATH_WIDTH = 0.005
"""Line width of the path marker [m] (RViz draws LINE_STRIP widths, unlike WebGL lines)."""
MARKER_LINE_STRIP, MARKER_ADD = 4, 0
"""visualization_msgs/msg/Marker constants: type LINE_STRIP, action ADD."""
_PATH_RGBA = (0.84, 0.15, 0.16, 1.0)  # the viewer's path red
_INSTALL = 'pip install "delta_pin[ros]"'


@dataclass(frozen=True)
class RobotStates:
    """The robot's state at N instants and the motor torques applied: what a recording holds.

    Attributes:
        t: (N,) times [s], finite, ≥ 0 and strictly increasing.
        p: (N, 3) platform positions [m]; v: (N, 3) platform velocities [m/s].
        q: (N, 3, 3) leg joint positions (leg, joint as :data:`~delta_pin.pinocchio_model.LEG_JOINTS`: motor,
            elbow_a, elbow_b) [rad]; qd: (N, 3, 3) their rates [rad/s].
        tau: (N, 3) motor torques applied [N·m], motor order.
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray

    def __post_init__(self) -> None:
        t = _finite(self.t, "t")
        if t.ndim != 1 or t.size == 0:
            raise InvalidParametersError(f"t must be a non-empty (N,) array of times in s, got shape {t.shape}",
                                         "t", t.shape)
        if t[0] < 0.0 or np.any(np.diff(t) <= 0.0):
            k = 0 if t[0] < 0.0 else int(np.argmax(np.diff(t) <= 0.0)) + 1
            raise InvalidParametersError(f"sample times must be ≥ 0 s and strictly increasing; t[{k}] = {t[k]!r} s",
                                         "t", float(t[k]))
        shapes = {"p": (3,), "v": (3,), "q": (3, len(LEG_JOINTS)), "qd": (3, len(LEG_JOINTS)), "tau": (3,)}
        arrays = {"t": t}
        for name, tail in shapes.items():
            x = _finite(getattr(self, name), name)
            if x.shape != (len(t), *tail):
                raise InvalidParametersError(f"{name} must have shape {(len(t), *tail)} for {len(t)} samples, got "
                                             f"{x.shape}", name, x.shape)
            arrays[name] = x
        for name, x in arrays.items():
            x.setflags(write=False)
            object.__setattr__(self, name, x)

    def __len__(self) -> int:
        return int(self.t.size)

    @classmethod
    def from_joint_motion(cls, t: ArrayLike, joints: JointMotion, tau: ArrayLike) -> RobotStates:
        """States of a closure-consistent joint motion (:class:`JointMotion`) at times t (N,) [s] with the
        torques tau (N, 3) [N·m] that drive it."""
        return cls(t=np.asarray(t, dtype=float), p=joints.p, v=joints.v, q=joints.q, qd=joints.qd,
                   tau=np.asarray(tau, dtype=float))

    @classmethod
    def from_generalized(cls, model: DeltaModel, t: ArrayLike, q: ArrayLike, v: ArrayLike,
                         tau: ArrayLike) -> RobotStates:
        """States from Pinocchio-ordered configurations q (N, nq) and velocities v (N, nv) of ``model``
        (a simulation's output, e.g. a closed-loop run), with the torques tau (N, 3) [N·m] it applied."""
        q_arr, v_arr = _finite(q, "q"), _finite(v, "v")
        for name, x in (("q", q_arr), ("v", v_arr)):
            if x.ndim != 2 or x.shape[1] != model.nq:
                raise InvalidParametersError(f"{name} must have shape (N, {model.nq}), got {x.shape}", name, x.shape)
        return cls(t=np.asarray(t, dtype=float), p=q_arr[:, model.platform_q], v=v_arr[:, model.platform_q],
                   q=q_arr[:, model.leg_q], qd=v_arr[:, model.leg_q], tau=np.asarray(tau, dtype=float))

    def generalized(self, model: DeltaModel) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio-ordered q (N, nq) and v (N, nv) of ``model`` (its joint names: the URDF's)."""
        q, v = np.empty((len(self), model.nq)), np.empty((len(self), model.nq))
        for out, plat, leg in ((q, self.p, self.q), (v, self.v, self.qd)):
            out[:, model.leg_q] = leg
            out[:, model.platform_q] = plat
        return q, v


def _finite(x: object, name: str) -> np.ndarray:
    arr = np.array(as_float_array(x, name), dtype=float)  # a copy: the states are frozen
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise InvalidParametersError(f"{name} must be finite; {name}[{', '.join(map(str, bad))}] is "
                                     f"{arr[tuple(bad)]}", name, arr[tuple(bad)])
    return arr


def states_from_motion(motion: Motion, t: ArrayLike, tau: ArrayLike, side: str = "right") -> RobotStates:
    """A motion's states at times t (N,) [s] (``motion.evaluate(t, side)``), with the torques tau (N, 3)
    [N·m] computed for it (e.g. :func:`~delta_pin.dynamics.dispatch.motion_torques` at the same times)."""
    motion = check_motion(motion)
    times = _finite(t, "t").reshape(-1)
    if times.size and (times[0] < 0.0 or times[-1] > motion.duration):
        raise InvalidParametersError(f"sample times must lie in [0, {motion.duration:.9g}] s, got "
                                     f"[{times[0]:.9g}, {times[-1]:.9g}] s", "t", float(times[-1]))
    return RobotStates.from_joint_motion(times, motion.evaluate(times, side), tau)


@dataclass(frozen=True)
class RecordingInfo:
    """What :func:`write_recording` wrote.

    Attributes:
        path: the file (or bag directory) written.
        storage: ``"mcap"`` or ``"sqlite3"``.
        counts: messages per topic.
        joint_names: the JointState names (the URDF's movable joints, in its order).
        start_ns, end_ns: first and last time stamp [ns].
    """

    path: Path
    storage: str
    counts: dict[str, int]
    joint_names: tuple[str, ...]
    start_ns: int
    end_ns: int


def storage_of(path: str | os.PathLike[str], storage: str | None = None) -> tuple[str, bool]:
    """The storage format for ``path`` and whether it is one file (suffix ``.mcap`` or ``.db3``) rather than
    a rosbag2 bag directory.

    Raises:
        InvalidParametersError: an unknown format, or one that contradicts the file's suffix.
    """
    suffix = Path(path).suffix.lower()
    implied = SUFFIXES.get(suffix)
    if storage is not None and (not isinstance(storage, str) or storage not in FORMATS):
        raise InvalidParametersError(f"unknown recording format {storage!r}; expected one of {', '.join(FORMATS)}",
                                     "storage", storage)
    if storage is not None and implied is not None and storage != implied:
        raise InvalidParametersError(f"format {storage} does not match the file suffix {suffix} (a {implied} file)",
                                     "storage", storage)
    return storage or implied or "mcap", implied is not None


def write_recording(path: str | os.PathLike[str], states: RobotStates, params: DeltaParams | None = None,
                    mass_model: str = "lumped", *, storage: str | None = None,
                    start_time: float = 0.0) -> RecordingInfo:
    """Write ``states`` of the robot ``params`` (with its ``mass_model`` URDF) as a rosbag2 recording.

    Args:
        path: ``OUT.mcap`` or ``OUT.db3``: one storage file (what Foxglove opens, and what
            ``ros2 bag play`` plays); any other name: a rosbag2 bag directory (``metadata.yaml`` and the
            storage file), which must not exist yet. An existing file is replaced; nothing is left at
            ``path`` if the writing fails.
        storage: ``"mcap"`` or ``"sqlite3"`` (default: from the suffix, else MCAP).
        start_time: time stamp of t = 0 [s] (see the module docstring).

    Raises:
        InvalidParametersError: unknown format or mass model, a start time < 0 or not finite, an existing
            bag directory, or samples closer than 1 ns (their stamps would coincide).
        MissingDependencyError: ``rosbags`` is not installed (the ``ros`` extra).
    """
    params = DeltaParams() if params is None else params
    check_mass_model(mass_model)
    fmt, single_file = storage_of(path, storage)
    if not (np.isfinite(as_real(start_time, "start_time", "s")) and start_time >= 0.0):
        raise InvalidParametersError(f"start_time must be a finite time ≥ 0 s, got {start_time}", "start_time",
                                     start_time)
    stamps = np.rint((start_time + states.t) * 1e9).astype(np.int64)
    if np.any(np.diff(stamps) <= 0):
        k = int(np.argmax(np.diff(stamps) <= 0)) + 1
        raise InvalidParametersError(f"samples {k - 1} and {k} are less than 1 ns apart: their time stamps "
                                     "would coincide", "t", float(states.t[k]))
    target = Path(path)
    if not single_file and target.exists():
        raise InvalidParametersError(f"{target} exists: a bag directory is written new (remove it, or name an "
                                     ".mcap or .db3 file)", "path", str(target))
    rosbags = _rosbags()
    from ..dynamics.dispatch import delta_model

    model = delta_model(params, mass_model)
    messages = _messages(rosbags.typestore, model, states, stamps)
    parent = target.parent if str(target.parent) else Path(".")
    with interrupts.deferred():  # made and recorded, or not made: a signal cannot leave it behind
        scratch = Path(tempfile.mkdtemp(prefix=".delta-pin-record-", dir=parent))
    try:
        bag = scratch / (target.stem if single_file else target.name)
        counts = _write_bag(rosbags, bag, fmt, messages)
        if single_file:
            (written,) = [f for f in bag.iterdir() if f.name != "metadata.yaml"]
            os.replace(written, target)
        else:
            os.replace(bag, target)
    finally:
        with interrupts.deferred():
            shutil.rmtree(scratch, ignore_errors=True)
    return RecordingInfo(path=target, storage=fmt, counts=counts, joint_names=tuple(messages.joint_names),
                         start_ns=int(stamps[0]), end_ns=int(stamps[-1]))


# ---------------------------------------------------------------------------- rosbags
@dataclass(frozen=True)
class _Rosbags:
    """The rosbags parts the writer uses (imported on first use)."""

    module: Any
    typestore: Typestore


def _rosbags() -> _Rosbags:
    try:
        import rosbags.rosbag2
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise MissingDependencyError(f"writing a ROS 2 recording needs rosbags: {_INSTALL}", "rosbags",
                                     _INSTALL) from None
    return _Rosbags(module=rosbags.rosbag2, typestore=get_typestore(Stores.ROS2_JAZZY))


@dataclass(frozen=True)
class _Messages:
    """Serialized messages per topic, each (stamp [ns], CDR bytes), in time order."""

    joint_names: list[str]
    by_topic: dict[str, list[tuple[int, bytes]]]


def _messages(ts: Typestore, model: DeltaModel, states: RobotStates, stamps: np.ndarray) -> _Messages:
    """Every message of the recording, serialized."""
    types = ts.types
    header, time = types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Time"]
    transform_stamped = types["geometry_msgs/msg/TransformStamped"]
    transform, vector3 = types["geometry_msgs/msg/Transform"], types["geometry_msgs/msg/Vector3"]
    quaternion, tf_message = types["geometry_msgs/msg/Quaternion"], types["tf2_msgs/msg/TFMessage"]
    joint_state = types["sensor_msgs/msg/JointState"]

    def stamp(ns: int) -> Any:
        return time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))

    def transforms(ns: int, parents: Sequence[str], children: Sequence[str], xyz: np.ndarray,
                   xyzw: np.ndarray) -> bytes:
        items = [transform_stamped(header=header(stamp=stamp(ns), frame_id=parent), child_frame_id=child,
                                   transform=transform(translation=vector3(x=p[0], y=p[1], z=p[2]),
                                                       rotation=quaternion(x=r[0], y=r[1], z=r[2], w=r[3])))
                 for parent, child, p, r in zip(parents, children, xyz.tolist(), xyzw.tolist(), strict=True)]
        return bytes(ts.serialize_cdr(tf_message(transforms=items), "tf2_msgs/msg/TFMessage"))

    joints = urdf_joints(model.urdf)
    movable = [j for j in joints if j.movable]
    fixed = [j for j in joints if not j.movable]
    q, v = states.generalized(model)
    index = np.array([model.model.idx_qs[model.model.getJointId(j.name)] for j in movable])
    effort = np.zeros((len(states), model.nq))
    effort[:, model.actuated_v] = states.tau  # actuated_v is in motor order, the order of tau's columns
    # C-contiguous rows: the CDR serializer views each row's memory as bytes
    positions, velocities, efforts = (np.ascontiguousarray(x[:, index]) for x in (q, v, effort))
    names = [j.name for j in movable]
    if actuated_joints(model.urdf) != list(model.actuated_joint_names):  # pragma: no cover - one URDF, one order
        raise InvalidParametersError("the URDF's actuated joints changed order", "urdf", None)

    # Each movable joint's transform at every sample, (N, J, ...), in one numpy pass per joint.
    rot = np.empty((len(states), len(movable), 3, 3))
    xyz = np.empty((len(states), len(movable), 3))
    for k, joint in enumerate(movable):
        rot[:, k], xyz[:, k] = joint_transforms(joint, positions[:, k])
    xyzw = quaternions_xyzw(rot.reshape(-1, 3, 3)).reshape(len(states), len(movable), 4)
    parents, children = [j.parent for j in movable], [j.child for j in movable]

    by_topic: dict[str, list[tuple[int, bytes]]] = {topic: [] for topic in TOPIC_TYPES}
    for k, ns in enumerate(stamps.tolist()):
        msg = joint_state(header=header(stamp=stamp(ns), frame_id=""), name=names, position=positions[k],
                          velocity=velocities[k], effort=efforts[k])
        by_topic[TOPIC_JOINT_STATES].append((ns, bytes(ts.serialize_cdr(msg, "sensor_msgs/msg/JointState"))))
        by_topic[TOPIC_TF].append((ns, transforms(ns, parents, children, xyz[k], xyzw[k])))

    first = int(stamps[0])
    static = [joint_transforms(j) for j in fixed]
    by_topic[TOPIC_TF_STATIC].append((first, transforms(
        first, [j.parent for j in fixed], [j.child for j in fixed], np.array([s[1][0] for s in static]),
        quaternions_xyzw(np.array([s[0][0] for s in static])))))
    description = types["std_msgs/msg/String"](data=model.urdf)
    by_topic[TOPIC_DESCRIPTION].append((first, bytes(ts.serialize_cdr(description, "std_msgs/msg/String"))))
    by_topic[TOPIC_PATH].append((first, _path_marker(ts, stamp(first), states.p)))
    return _Messages(joint_names=names, by_topic=by_topic)


def _path_marker(ts: Typestore, stamp: Any, points: np.ndarray) -> bytes:
    """The platform's path (N, 3) [m] as a red LINE_STRIP marker in the base frame."""
    types = ts.types
    marker_type = types["visualization_msgs/msg/Marker"]
    point, pose = types["geometry_msgs/msg/Point"], types["geometry_msgs/msg/Pose"]
    marker = marker_type(
        header=types["std_msgs/msg/Header"](stamp=stamp, frame_id=BASE_FRAME), ns="delta_pin", id=0,
        type=MARKER_LINE_STRIP, action=MARKER_ADD,
        pose=pose(position=point(x=0.0, y=0.0, z=0.0),
                  orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
        scale=types["geometry_msgs/msg/Vector3"](x=PATH_WIDTH, y=0.0, z=0.0),
        color=types["std_msgs/msg/ColorRGBA"](r=_PATH_RGBA[0], g=_PATH_RGBA[1], b=_PATH_RGBA[2], a=_PATH_RGBA[3]),
        lifetime=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0), frame_locked=False,
        points=[point(x=x, y=y, z=z) for x, y, z in np.asarray(points).tolist()], colors=[],
        texture_resource="", texture=types["sensor_msgs/msg/CompressedImage"](
            header=types["std_msgs/msg/Header"](stamp=stamp, frame_id=""), format="",
            data=np.zeros(0, dtype=np.uint8)),
        uv_coordinates=[], text="", mesh_resource="",
        mesh_file=types["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, dtype=np.uint8)),
        mesh_use_embedded_materials=False)
    return bytes(ts.serialize_cdr(marker, "visualization_msgs/msg/Marker"))


def _qos(module: Any, latched: bool) -> list[Any]:
    """The offered QoS of a topic: reliable; transient local with depth 1 for the one-off topics."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(sec=0, nsec=0)
    return [Qos(history=QosHistory.KEEP_LAST, depth=1 if latched else 10, reliability=QosReliability.RELIABLE,
                durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE, deadline=zero,
                lifespan=zero, liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=zero,
                avoid_ros_namespace_conventions=False)]


def _write_bag(rosbags: _Rosbags, bag: Path, fmt: str, messages: _Messages) -> dict[str, int]:
    """Write the messages into a new bag directory ``bag`` in time order; return the count per topic."""
    module = rosbags.module
    plugin = module.StoragePlugin.MCAP if fmt == "mcap" else module.StoragePlugin.SQLITE3
    writer = module.Writer(bag, version=BAG_VERSION, storage_plugin=plugin)
    writer.open()
    try:
        connections = {topic: writer.add_connection(topic, msgtype, typestore=rosbags.typestore,
                                                    offered_qos_profiles=_qos(module, topic in LATCHED))
                       for topic, msgtype in TOPIC_TYPES.items()}
        # The one-off topics first, then the samples: a reader meets the description before the states.
        order = sorted(((ns, rank, topic, data) for rank, topic in enumerate(TOPIC_TYPES)
                        for ns, data in messages.by_topic[topic]),
                       key=lambda m: (m[0], m[2] not in LATCHED, m[1]))
        for ns, _, topic, data in order:
            writer.write(connections[topic], ns, data)
    except BaseException:
        writer.abort()
        raise
    writer.close()
    return {topic: len(messages.by_topic[topic]) for topic in TOPIC_TYPES}
