"""meshcat viewing of the delta: the robot, its frames and the platform's path, live or as one HTML file.

The robot is drawn by Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` from the primitive
visuals of the generated URDF (cylinders and spheres: base, motors, arms, elbows, forearm centre
lines, tips, platform). Every configuration it is given comes from the closed-form kinematics
(:func:`~delta_pin.kinematics.joint_motion` → :meth:`DeltaModel.to_generalized`), so each forearm tip
coincides with its platform socket in every frame: the open chains look closed.

Two back-ends share the scene code (:class:`DeltaScene` drives any ``meshcat.Visualizer``):

* **offline** (:func:`offline_visualizer`, :func:`scene_html`, :func:`write_html`): the visualizer's
  window records the commands into a scene tree, as the meshcat server would, and the tree becomes
  one self-contained HTML file — meshcat's JavaScript inline, the commands as base64 msgpack, the
  motion as a meshcat animation with its play controls. No server, no network.
* **live** (:class:`MeshcatServer`, a context manager): a meshcat server subprocess whose
  HTTP/websocket and ZeroMQ sockets listen on 127.0.0.1 only; :meth:`DeltaScene.play` steps the
  robot in real time.

Anything that is a :class:`~delta_pin.motion.Motion` can be shown: a line
(:class:`~delta_pin.straight_line.Trajectory`), a pick-and-place :class:`~delta_pin.cycle.planner.Cycle`, …
It is evaluated at the frame times and at its segment boundaries (a cycle's place instant), so the
animation passes through the pose where the payload is released.

Units: SI (m, s); frame rates in frames per second [1/s]. meshcat's heavy imports (meshcat,
``pinocchio.visualize``, tornado) happen inside the functions that need them, so importing
:mod:`delta_pin` stays fast.
"""

from __future__ import annotations

import base64
import contextlib
import io
import math
import os
import queue
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import ModuleType
from typing import IO, TYPE_CHECKING, Any, Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import DeltaPinError, InvalidParametersError, MissingDependencyError, as_real, check_point
from ..export.tf_tree import quaternions_xyzw
from ..kinematics import joint_motion, leg_axes
from ..motion import GEOMETRY, Motion, MotionSamples, check_motion, same_geometry, sample, segment_starts
from ..params import DeltaParams
from ..pinocchio_model import DeltaModel
from .mechanism import LEGS, SIDES, MechanismStyle, part_poses, rod_ends, static_part_poses, tube_mesh

if TYPE_CHECKING:  # imported where they are used: meshcat and zmq are slow to import
    import meshcat
    import zmq

ROOT_NODE = "delta"
"""meshcat path (under ``/meshcat``) of the robot; visuals under ``delta/visuals/<geometry name>``."""
PATH_NODE = "path"
"""meshcat path (under ``/meshcat``) of the platform's path line."""
DEFAULT_FPS = 30.0
"""Default animation frame rate [1/s]."""
LOOPBACK = "127.0.0.1"
"""The only address the live server listens on."""

FLOOR_NODE = "floor"
"""meshcat path (under ``/meshcat``) of the floor grid."""
MECHANISM_NODE = "mechanism"
"""meshcat path (under ``/meshcat/delta``) of the drawn mechanism's parts (:mod:`delta_pin.viz.mechanism`)."""
WORKSPACE_NODE = "workspace"
"""meshcat path (under ``/meshcat``) of the workspace overlay (``box``, ``cylinder``)."""
KEPT_URDF_VISUALS = ("base_link", "platform")
"""Links whose URDF visuals stay visible; the mechanism replaces the others' (arm, centre line, …)."""
MESHCAT_FOV_DEG = 75.0
"""meshcat 0.3's default camera: vertical field of view [°]."""
VIEW_ASPECT = 4.0 / 3.0
"""Width / height of the view the camera is framed for (a page of another shape: see :func:`view_point`)."""
VIEW_FILL = 0.95
"""Fraction of the view's half-width and half-height the framed robot may reach."""

_VIEW_DIRECTION = np.array([0.5, -1.0, 1.3])  # front, right, well above: all legs, the platform, the base
_BASE_MARGIN = 0.04  # m: the URDF's base disc reaches RA + 0.04
_PATH_SAMPLES = 401  # times the path's tube is sampled at (plus the segment boundaries)
_OVERLAY_OPACITY = 0.22
_PATH_COLOR = 0xD62728  # red: stands out against the grey/orange robot and the blue background
_FLOOR_COLOR = 0xA0A8B4  # light grey lines, quieter than the robot
_ARM_COLOR = 0xED7519  # the URDF's arm_orange
_ROD_COLOR = 0xBFC7D1  # the URDF's forearm_steel
_JOINT_COLOR = 0x262626  # the URDF's joint_dark
_MOTOR_COLOR = 0x3C4046  # dark grey housings
_PLATFORM_COLOR = 0x2666CC  # the URDF's platform_blue
_BOX_COLOR = 0x2CA02C  # green
_CYLINDER_COLOR = 0x9467BD  # purple
_SERVER_START_TIMEOUT = 30.0  # s; a cold start imports pinocchio, tornado and zmq
_SERVER_REPLY_TIMEOUT = 20.0  # s; a stuck server must raise, not hang the client forever


class ViewerServerError(DeltaPinError, RuntimeError):
    """The live meshcat server could not be started or stopped answering."""


def _meshcat() -> ModuleType:
    """Import meshcat, without the DeprecationWarning its server module raises on import (pyzmq ≥ 17)."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
        try:
            import meshcat
            import meshcat.servers.zmqserver
        except ImportError as err:  # a dependency, but an installation can still lack it (or zmq, tornado)
            install = "pip install 'meshcat>=0.3.2,<0.4'"
            raise MissingDependencyError(f"the viewer needs meshcat, which failed to import ({err}): {install}",
                                         "meshcat", install) from err
    return meshcat


def import_drawing_modules() -> None:
    """Import meshcat and ``pinocchio.visualize`` now (≈ 1 s: Pinocchio loads all its back-ends).

    They are otherwise imported on first use; a caller can do it at a moment of its choosing, e.g.
    where an interrupt would not leave a half-imported library behind.
    """
    _meshcat()
    import pinocchio.visualize  # noqa: F401


# ---------------------------------------------------------------------------- configurations
def configurations(model: DeltaModel, p: ArrayLike) -> np.ndarray:
    """Generalized configurations q (N, nq) of ``model`` for platform positions ``p`` (N, 3) or (3,) [m].

    From the closed-form kinematics, so the three closures hold to rounding in every row.

    Raises:
        UnreachableError: a position is out of reach (naming it and the leg).
    """
    q, _, _ = model.to_generalized(joint_motion(model.params, p))  # it checks p's shape and type
    return q


def frame_count(duration: float, fps: float = DEFAULT_FPS) -> float:
    """How many frames :func:`frame_times` gives, without making them (a float: it may be huge)."""
    check_fps(fps)
    count = duration * fps
    return (max(1, math.ceil(count - 1e-9)) + 1.0) if count < 1e18 else count


def frame_times(duration: float, fps: float = DEFAULT_FPS) -> np.ndarray:
    """Uniform frame times over [0, duration] [s], both ends included, step ≤ 1/fps (up to rounding).

    The step is ``duration / ceil(duration·fps)``, so the last frame is exactly the end of the motion.
    """
    check_fps(fps)
    count = max(1, math.ceil(duration * fps - 1e-9))  # 1e-9: T·fps an integer up to rounding
    return np.linspace(0.0, duration, count + 1)


def animation_samples(model: DeltaModel, motion: Motion, fps: float = DEFAULT_FPS) -> MotionSamples:
    """``motion`` evaluated at the frame times :func:`frame_times` and at its segment boundaries (its own
    time law, exactly).

    Raises:
        InvalidParametersError: a malformed motion, a bad fps, or a motion of a robot with another
            geometry than ``model``'s (its forearms would not reach the drawn platform).
    """
    motion = check_motion(motion)
    robot = motion.segments[0].params
    if not same_geometry(robot, model.params):
        raise InvalidParametersError(
            f"the motion's robot differs from the model's in its geometry ({', '.join(GEOMETRY)})", "motion", robot)
    t = np.union1d(frame_times(motion.duration, fps), segment_starts(motion))
    return sample(motion, t)


def check_fps(fps: float) -> None:
    """Raise :class:`InvalidParametersError` unless ``fps`` [1/s] is finite and > 0."""
    if not (math.isfinite(as_real(fps, "fps", "frames/s")) and fps > 0.0):
        raise InvalidParametersError(f"frame rate must be > 0 frames/s, got {fps}", "fps", fps)


# ---------------------------------------------------------------------------- the scene
@dataclass(frozen=True)
class Recording:
    """An animation recorded into a scene.

    Attributes:
        t: (F,) frame times [s].
        q: (F, nq) configuration drawn at each frame.
        p: (F, 3) platform position at each frame [m].
        tau: (F, 3) motor torques at each frame [N·m] when the arms show them (``torque_colors``), else None.
    """

    t: np.ndarray
    q: np.ndarray
    p: np.ndarray
    tau: np.ndarray | None = None


@dataclass(frozen=True)
class LegendEntry:
    """One line of the page's legend: a colour swatch (``#rrggbb``, or a CSS gradient) and its label."""

    swatch: str
    label: str


class DeltaScene:
    """A delta robot in a meshcat visualizer: the mechanism as built, over the URDF's visuals.

    Pinocchio's ``MeshcatVisualizer`` draws the URDF's base and platform (and, with ``frames``, every
    link frame); the parts the URDF only models are drawn as built (:mod:`delta_pin.viz.mechanism`):
    each forearm as its parallelogram's two rods with a ball joint at each end, the arms as boxes, the
    motors as housings on their shafts. The URDF's arm, forearm centre line, elbow, tip and mount visuals
    are kept in the scene tree but hidden.

    Args:
        model: the robot.
        viewer: a ``meshcat.Visualizer`` (live, from :meth:`MeshcatServer.visualizer`, or
            :func:`offline_visualizer`).
        frames: draw the link frames as RGB triads (x red, y green, z blue; the thesis's tf view).
        axis_length: triad length [m] (default 1/15 of L1 + L2).
        workspace: overlay the largest usable box and cylinder of the effective workspace
            (:func:`~delta_pin.analysis.workspace.largest_box`, :func:`~delta_pin.analysis.workspace.largest_cylinder`),
            translucent.
        torque_colors: colour each arm by its motor's torque (a diverging scale, symmetric about 0 N·m,
            from the model's mass model), frame by frame.
        style: sizes of the drawn parts (default :meth:`MechanismStyle.for_robot`).

    The scene aims the camera at the robot (re-aimed at what is shown: :func:`view_point`) and
    replaces meshcat's grid, which would cut through the base, by a floor under the workspace
    (:func:`stage`). :attr:`legend` lists what the colours mean (:func:`scene_html` draws it).
    """

    def __init__(self, model: DeltaModel, viewer: meshcat.Visualizer, *, frames: bool = False,
                 axis_length: float | None = None, workspace: bool = False, torque_colors: bool = False,
                 style: MechanismStyle | None = None) -> None:
        if axis_length is not None and not (math.isfinite(as_real(axis_length, "axis_length", "m"))
                                            and axis_length > 0.0):
            raise InvalidParametersError(f"axis_length must be a length > 0 m, got {axis_length}", "axis_length",
                                         axis_length)
        _meshcat()
        from pinocchio.visualize import MeshcatVisualizer  # heavy import, only when drawing

        self.model = model
        self.viewer = viewer
        self.style = MechanismStyle.for_robot(model.params) if style is None else style
        self.torque_colors = bool(torque_colors)
        self.torque_scale: float | None = None  # N·m at the ends of the colour scale, once a torque is shown
        self.legend: list[LegendEntry] = []
        self._arm_mesh: dict[int, str] = {}
        self.view: tuple[np.ndarray, np.ndarray] = view_point(model.params)
        size = model.params.L1 + model.params.L2
        self.frame_ids = displayed_frames(model)
        visuals = pin.buildGeomFromUrdfString(model.model, model.urdf, pin.GeometryType.VISUAL)
        self._viz = MeshcatVisualizer(model.model, None, visuals)
        self._viz.initViewer(viewer=viewer)
        self._viz.loadViewerModel(rootNodeName=ROOT_NODE)
        for obj in visuals.geometryObjects:
            link = obj.name.rsplit("_", 1)[0]
            if link not in KEPT_URDF_VISUALS:
                viewer[f"{ROOT_NODE}/visuals/{obj.name}"].set_property("visible", False)
        if frames:
            self._viz.displayFrames(True, frame_ids=self.frame_ids,
                                    axis_length=size / 15.0 if axis_length is None else axis_length, axis_width=3)
        self._draw_parts()
        stage(viewer, model.params)
        if workspace:
            self.show_workspace()

    # -------------------------------------------------------------- the drawn mechanism
    def _part(self, name: str) -> meshcat.Visualizer:
        return self.viewer[f"{ROOT_NODE}/{MECHANISM_NODE}/{name}"]

    def _draw_parts(self) -> None:
        import meshcat.geometry as mg

        s, params = self.style, self.model.params
        shapes = {"rod": (mg.Cylinder(params.L2, s.rod_radius), _ROD_COLOR),
                  "ball": (mg.Sphere(s.ball_radius), _JOINT_COLOR),
                  "elbow_axle": (mg.Cylinder(s.rod_spacing, 0.8 * s.ball_radius), _JOINT_COLOR),
                  "platform_axle": (mg.Cylinder(s.rod_spacing, 0.8 * s.ball_radius), _PLATFORM_COLOR)}
        for leg in LEGS:
            self._set_arm(leg, _ARM_COLOR)
            for kind in ("elbow_axle", "platform_axle"):
                geometry, color = shapes[kind]
                self._part(f"{kind}{leg}").set_object(geometry, mg.MeshLambertMaterial(color=color))
            for side in SIDES:
                geometry, color = shapes["rod"]
                self._part(f"rod{leg}{side}").set_object(geometry, mg.MeshLambertMaterial(color=color))
                for end in ("elbow", "platform"):
                    geometry, color = shapes["ball"]
                    self._part(f"ball{leg}{side}_{end}").set_object(geometry, mg.MeshLambertMaterial(color=color))
        for name, pose in static_part_poses(params, s).items():
            radius, length = ((s.motor_radius, s.motor_length) if name.startswith("motor")
                              else (0.6 * s.motor_radius, 1.6 * s.arm_width))
            self._part(name).set_object(mg.Cylinder(length, radius), mg.MeshLambertMaterial(color=_MOTOR_COLOR))
            self._part(name).set_transform(pose)

    def _set_arm(self, leg: int, color: int) -> None:
        import meshcat.geometry as mg

        s = self.style
        mesh = mg.Mesh(mg.Box([self.model.params.L1, s.arm_width, s.arm_depth]), mg.MeshLambertMaterial(color=color))
        self._part(f"arm{leg}").set_object(mesh)
        self._arm_mesh[leg] = mesh.uuid  # a colour track binds to the mesh by its uuid (see _color_track)

    def part_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Pose (F, 4, 4) of every moving drawn part for configurations q (F, nq) (robot frame, meshcat's
        geometry conventions; see :func:`delta_pin.viz.mechanism.part_poses`)."""
        q = np.atleast_2d(q)
        return part_poses(self.model.params, q[:, self.model.leg_q[:, 0]], q[:, self.model.platform_q], self.style)

    def _frame(self, q: np.ndarray, tau: np.ndarray | None = None) -> None:
        """Draw configuration q (nq,) now: Pinocchio's visuals, the mechanism, and the arms' torque colours."""
        self._viz.display(np.asarray(q, dtype=float))
        for name, pose in self.part_poses(q).items():
            self._part(name).set_transform(pose[0])
        if tau is not None and self.torque_scale is not None:
            for leg, color in zip(LEGS, torque_rgb(tau, self.torque_scale), strict=True):
                self._set_arm(leg, _rgb_int(color))
                self._part(f"arm{leg}").set_transform(self.part_poses(q)[f"arm{leg}"][0])

    # -------------------------------------------------------------- poses
    def show(self, q: np.ndarray) -> None:
        """Draw the robot at configuration ``q`` (nq,) (positions from the caller: keep it closed-loop)."""
        self._frame(q)

    def show_position(self, p: object) -> np.ndarray:
        """Draw the robot with its platform at ``p`` (3,) [m], the camera framed on it; return q (nq,).

        With ``torque_colors`` the arms show the static torques that hold the pose (v = a = 0).

        Raises:
            UnreachableError: ``p`` is out of reach.
        """
        point = check_point(p, "position")
        q = configurations(self.model, point)[0]
        self.frame_camera(q[None])
        tau = None
        if self.torque_colors:
            from ..dynamics.dispatch import torques

            tau = torques(self.model.params, joint_motion(self.model.params, point), "pinocchio",
                          self.model.mass_model)[0]
            self._torque_legend(np.abs(tau).max(), "holding torque")
        self._frame(q, tau)
        return q

    def frame_camera(self, q: np.ndarray) -> None:
        """Aim the camera so that the robot in every configuration of q (F, nq) fills the view (:func:`view_point`)."""
        self.view = view_point(self.model.params, robot_extent(self.model, q, self.style))
        aim(self.viewer, *self.view)

    def draw_path(self, points: ArrayLike) -> None:
        """Draw the platform's path through ``points`` (N, 3) [m] as a tube, and its two ends as spheres.

        WebGL draws lines one pixel wide whatever their width, so the path is a mesh
        (:func:`~delta_pin.viz.mechanism.tube_mesh`), 0.4 % of L1 + L2 in radius.
        """
        import meshcat.geometry as mg
        import meshcat.transformations as tf

        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        size = self.model.params.L1 + self.model.params.L2
        node = self.viewer[PATH_NODE]
        vertices, faces = tube_mesh(pts, 0.004 * size)
        if len(faces):
            node["tube"].set_object(mg.TriangularMeshGeometry(vertices, faces),
                                    mg.MeshLambertMaterial(color=_PATH_COLOR))
        for name, point in (("start", pts[0]), ("end", pts[-1])):
            node[name].set_object(mg.Sphere(0.01 * size), mg.MeshLambertMaterial(color=_PATH_COLOR))
            node[name].set_transform(tf.translation_matrix(point))
        if not any(e.label == "platform path" for e in self.legend):
            self.legend.insert(0, LegendEntry(_css(_PATH_COLOR), "platform path"))

    def show_workspace(self) -> None:
        """Overlay the largest usable box and cylinder of the effective workspace, translucent, with their
        sizes in the legend (a robot without one gets a legend line saying so)."""
        import meshcat.geometry as mg
        import meshcat.transformations as tf

        from ..analysis.inscribed import largest_box, largest_cylinder

        params = self.model.params
        node = self.viewer[WORKSPACE_NODE]
        box, cylinder = largest_box(params), largest_cylinder(params)
        if box.width_m > 0.0:
            node["box"].set_object(mg.Box([box.width_m, box.width_m, box.height_m]), _translucent(_BOX_COLOR))
            node["box"].set_transform(tf.translation_matrix([0.0, 0.0, 0.5 * (box.z_min_m + box.z_max_m)]))
            self.legend.append(LegendEntry(_css(_BOX_COLOR), f"usable box {box.width_m:.3f} × {box.width_m:.3f} × "
                                                            f"{box.height_m:.3f} m"))
        else:
            self.legend.append(LegendEntry("transparent", "no usable box"))
        if cylinder.diameter_m > 0.0:
            node["cylinder"].set_object(mg.Cylinder(cylinder.height_m, cylinder.radius_m),
                                        _translucent(_CYLINDER_COLOR))
            centre = tf.translation_matrix([0.0, 0.0, 0.5 * (cylinder.z_min_m + cylinder.z_max_m)])
            node["cylinder"].set_transform(centre @ tf.rotation_matrix(0.5 * math.pi, [1.0, 0.0, 0.0]))
            self.legend.append(LegendEntry(_css(_CYLINDER_COLOR), f"usable cylinder ⌀ {cylinder.diameter_m:.3f} × "
                                                                 f"{cylinder.height_m:.3f} m"))
        else:
            self.legend.append(LegendEntry("transparent", "no usable cylinder"))

    def _torque_legend(self, peak: float, what: str) -> None:
        self.torque_scale = nice_ceiling(peak)
        stops = ", ".join(f"{_css(_rgb_int(c))} {100 * f:.0f}%" for f, c in
                          zip(np.linspace(0, 1, 9), torque_rgb(np.linspace(-1, 1, 9) * self.torque_scale,
                                                               self.torque_scale), strict=True))
        self.legend.append(LegendEntry(f"linear-gradient(to right, {stops})",
                                       f"arm colour: motor {what}, −{self.torque_scale:g} … 0 … "
                                       f"+{self.torque_scale:g} N·m (+: drives the arm down)"))

    # -------------------------------------------------------------- motion
    def _motion_frames(self, motion: Motion, fps: float) -> tuple[MotionSamples, np.ndarray, np.ndarray | None]:
        """Samples, configurations (F, nq) and, with torque colours, torques (F, 3) [N·m] of a motion's frames;
        the camera framed on it and its path drawn."""
        samples = animation_samples(self.model, motion, fps)
        q = self.model.to_generalized(samples.joints)[0]
        self.frame_camera(q)
        dense = np.union1d(np.linspace(0.0, motion.duration, _PATH_SAMPLES), segment_starts(motion))
        self.draw_path(np.vstack([motion.evaluate(dense).p, samples.p[-1:]]))
        tau = None
        if self.torque_colors:
            from ..dynamics.dispatch import sampled_torques

            tau = sampled_torques(motion, samples, "pinocchio", self.model.mass_model)
            self._torque_legend(float(np.abs(tau).max()), "torque")
        return samples, q, tau

    def record(self, motion: Motion, fps: float = DEFAULT_FPS, *, play: bool = True,
               repetitions: int = 1, progress: Callable[[int, int], None] | None = None) -> Recording:
        """Record ``motion`` as a meshcat animation (with play controls) resampled at ``fps`` [1/s]
        (:func:`animation_samples`).

        The robot is also drawn at the first frame, the pose shown before playing (a played
        animation rests on its last frame), and the platform's path is drawn.

        Args:
            play: start playing as soon as a browser loads the scene.
            repetitions: how many times it plays when started.
            progress: ``progress(done, total)`` with the frames recorded so far (every 100 frames).
        """
        from meshcat.animation import Animation, AnimationTrack

        samples, q, tau = self._motion_frames(motion, fps)
        animation = Animation(default_framerate=fps)
        live = self._viz.viewer
        try:
            for k, (t, qk) in enumerate(zip(samples.t, q, strict=True)):
                # Pinocchio's display() writes set_transform to self.viewer: aim it at one keyframe.
                # The keyframe index is t·fps, fractional where needed, so playback is real time.
                self._viz.viewer = animation.at_frame(live, float(t * fps))
                self._viz.display(qk)
                if progress is not None and (k % 100 == 99 or k == len(q) - 1):
                    progress(k + 1, len(q))
        finally:
            self._viz.viewer = live
        self._frame(q[0], None if tau is None else tau[0])  # the pose before playing (and the final arm meshes)
        keys = (samples.t * fps).tolist()
        colors = None if tau is None else torque_rgb(tau, float(self.torque_scale or 1.0))
        for name, poses in self.part_poses(q).items():  # the mechanism's tracks, written whole (vectorized)
            clip = animation.at_frame(self._part(name), 0.0).get_clip()
            clip.tracks["position"] = AnimationTrack("position", "vector3", list(keys), poses[:, :3, 3].tolist())
            clip.tracks["quaternion"] = AnimationTrack("quaternion", "quaternion", list(keys),
                                                       quaternions_xyzw(poses[:, :3, :3]).tolist())
            if colors is not None and name.startswith("arm"):
                leg = int(name[3:])
                track = color_track_name(self._arm_mesh[leg])
                clip.tracks[track] = _ChildTrack(track, "color", list(keys), colors[:, LEGS.index(leg)].tolist())
        live.set_animation(animation, play=play, repetitions=repetitions)
        return Recording(t=samples.t, q=q, p=samples.p, tau=tau)

    def play(self, motion: Motion, fps: float = DEFAULT_FPS, *, speed: float = 1.0,
             clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep) -> Recording:
        """Step the robot along ``motion`` in real time (``speed`` × real time), frame by frame.

        Each frame waits for its own wall-clock instant, so slow drawing drops no time. Draws the
        platform's path first.
        """
        if not (math.isfinite(speed) and speed > 0.0):
            raise InvalidParametersError(f"playback speed must be > 0, got {speed}", "speed", speed)
        samples, q, tau = self._motion_frames(motion, fps)
        start = clock()
        for k, (t, qk) in enumerate(zip(samples.t, q, strict=True)):
            delay = start + t / speed - clock()
            if delay > 0.0:
                sleep(delay)
            self._frame(qk, None if tau is None else tau[k])
        return Recording(t=samples.t, q=q, p=samples.p, tau=tau)

    def legend_html(self) -> str:
        """The legend as an HTML fragment (empty without entries)."""
        return legend_html(self.legend)


def color_track_name(mesh_uuid: str) -> str:
    """The three.js keyframe track of a drawn part's colour, for the animation clip of the part's path.

    meshcat puts a path's mesh in a child scene node (``<path>/<object>``) but the mesh keeps its own name
    (none), so three.js's property binding, which looks nodes up by name or uuid, finds it by its uuid:
    ``<uuid>.material.color``.
    """
    return f"{mesh_uuid}.material.color"


def _child_track_type() -> type:
    from meshcat.animation import AnimationTrack

    class ChildTrack(AnimationTrack):
        """A keyframe track named as given: meshcat's own prefixes a ".", which three.js would read as part
        of the node's name."""

        def lower(self) -> dict[str, Any]:
            lowered: dict[str, Any] = super().lower()
            lowered["name"] = self.name
            return lowered

    return ChildTrack


def _ChildTrack(name: str, jstype: str, frames: list[float], values: list[Any]) -> Any:
    return _child_track_type()(name, jstype, frames, values)


def legend_html(entries: list[LegendEntry]) -> str:
    """An HTML fragment listing ``entries`` (a swatch and a label each), for :func:`scene_html`."""
    if not entries:
        return ""
    rows = "".join(f'<div class="row"><span class="swatch" style="background: {_escape(e.swatch)}"></span>'
                   f"{_escape(e.label)}</div>" for e in entries)
    return f'<div id="delta-legend">{rows}</div>'


def torque_rgb(tau: ArrayLike, scale: float) -> np.ndarray:
    """Colours (…, 3) in [0, 1] of torques tau [N·m] on a diverging scale from −scale (blue) through 0 (light
    grey) to +scale (red): matplotlib's ``coolwarm``; beyond ±scale the end colours."""
    import matplotlib

    values = np.clip(0.5 + 0.5 * np.asarray(tau, dtype=float) / scale, 0.0, 1.0)
    return np.asarray(matplotlib.colormaps["coolwarm"](values))[..., :3]


def nice_ceiling(x: float) -> float:
    """The smallest round number ≥ x (x > 0): 1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 × 10ᵏ, at most 25 % above
    x; 1 for x ≤ 0 or not finite. A colour scale's end."""
    if not (math.isfinite(x) and x > 0.0):
        return 1.0
    exponent = math.floor(math.log10(x))
    for step in (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0):
        if step * 10.0**exponent >= x * (1.0 - 1e-12):
            return step * 10.0**exponent
    return 10.0 ** (exponent + 1)  # pragma: no cover - the loop ends at 10


def _rgb_int(rgb: np.ndarray) -> int:
    r, g, b = (round(255 * float(c)) for c in rgb)
    return (r << 16) | (g << 8) | b


def _css(color: int) -> str:
    return f"#{color:06x}"


def _translucent(color: int) -> Any:
    import meshcat.geometry as mg

    return mg.MeshLambertMaterial(color=color, transparent=True, opacity=_OVERLAY_OPACITY)


def displayed_frames(model: DeltaModel) -> list[int]:
    """Frame ids drawn as triads: the URDF's links (as RViz's tf view shows them).

    Left out: the universe, the mass-only links of a mass model (``*_mass``) and the platform's
    intermediate slide links, which sit on the platform frame with the same orientation.
    """
    ids = []
    for fid, frame in enumerate(model.model.frames):
        if frame.type != pin.FrameType.BODY:
            continue
        if frame.name.endswith("_mass") or frame.name.startswith("platform_slide"):
            continue
        ids.append(fid)
    return ids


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


# ---------------------------------------------------------------------------- offline scenes → HTML
class _Command(Protocol):
    """A meshcat command (``meshcat.commands.SetObject``, ``SetTransform``, …): its message as a dict."""

    def lower(self) -> dict[str, Any]: ...


class _SceneRecorder:
    """Stands in for meshcat's ``ViewerWindow`` without a server: keeps the scene tree the server keeps.

    Each node holds its last object, its properties since that object, its last transform and its
    animation, as msgpack bytes, exactly what the server would replay to a browser.
    """

    def __init__(self) -> None:
        _meshcat()
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()

    def send(self, command: _Command) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        kind = data["type"]
        path = [part for part in data["path"].split("/") if part]
        packed = umsgpack.packb(data)
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        elif kind == "delete":
            if path:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:  # pragma: no cover - meshcat's command set is closed
            raise ValueError(f"unsupported meshcat command {kind!r}")

    def commands(self) -> list[bytes]:
        """The scene as msgpack commands: objects, properties and transforms first, animations last.

        Animations go last so the browser binds them to nodes that already hold their objects.
        """
        from meshcat.servers.tree import walk

        nodes = list(walk(self.tree))
        scene = []
        for node in nodes:
            if node.object is not None:
                scene.append(node.object)
            scene.extend(node.properties)
            if node.transform is not None:
                scene.append(node.transform)
        return scene + [node.animation for node in nodes if node.animation is not None]


def offline_visualizer() -> meshcat.Visualizer:
    """A ``meshcat.Visualizer`` that needs no server: it records the scene for :func:`scene_html`."""
    return _meshcat().Visualizer(window=_SceneRecorder())


_HTML = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
html, body {{ margin: 0; height: 100%; overflow: hidden; }}
#meshcat-pane {{ width: 100vw; height: 100vh; }}
#delta-legend {{ position: absolute; left: 10px; bottom: 10px; padding: 6px 9px; border-radius: 4px;
  background: rgba(255, 255, 255, 0.85); font: 13px/1.45 sans-serif; color: #222; pointer-events: none; }}
#delta-legend .swatch {{ display: inline-block; width: 36px; height: 10px; margin-right: 7px;
  border: 1px solid #888; vertical-align: middle; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{legend}
<script>
{viewer_js}
</script>
<script>
(function () {{
  // The scene: meshcat commands as base64 msgpack, decoded synchronously so they apply in order.
  var commands = [
{commands}
  ];
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  commands.forEach(function (text) {{
    var raw = atob(text);
    var bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) {{ bytes[i] = raw.charCodeAt(i); }}
    viewer.handle_command_bytearray(bytes);
  }});
  window.viewer = viewer;
}})();
</script>
</body>
</html>
"""


def viewer_javascript() -> str:
    """meshcat's bundled browser viewer (three.js included), as shipped in the meshcat package."""
    js = resources.files("meshcat").joinpath("viewer").joinpath("dist").joinpath("main.min.js").read_text("utf-8")
    # Inline in <script>: a literal "</script" would end the element early ("<\\/" is the same JS text).
    return js.replace("</script", "<\\/script")


def scene_html(viewer: meshcat.Visualizer, title: str = "delta_pin", legend: str = "") -> str:
    """One self-contained HTML page (no network needed) showing an :func:`offline_visualizer`'s scene, with
    ``legend`` (an HTML fragment, e.g. :meth:`DeltaScene.legend_html`) over its lower left corner."""
    window = viewer.window
    if not isinstance(window, _SceneRecorder):
        raise InvalidParametersError("scene_html needs an offline_visualizer(); a live one has static_html()",
                                     "viewer", viewer)
    lines = ",\n".join(f'    "{base64.b64encode(c).decode("ascii")}"' for c in window.commands())
    return _HTML.format(title=_escape(title), viewer_js=viewer_javascript(), commands=lines, legend=legend)


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def write_html(path: str | os.PathLike[str], model: DeltaModel, *, position: ArrayLike | None = None,
               motion: Motion | None = None, trajectory: Motion | None = None, frames: bool = False,
               fps: float = DEFAULT_FPS, play: bool = True, title: str = "delta_pin", workspace: bool = False,
               torque_colors: bool = False, progress: Callable[[int, int], None] | None = None) -> Recording | None:
    """Write a self-contained HTML file: the robot at ``position`` [m], or animating ``motion``.

    With a motion (a line, a cycle, …; ``trajectory`` is the same argument under its older name) the
    file holds a meshcat animation (play/pause/reset, time scrubber, speed) resampled at ``fps``
    [1/s] and the platform's path; the page starts playing if ``play``. ``workspace`` and
    ``torque_colors`` add the overlays of :class:`DeltaScene`; the page's legend says what the colours are.
    ``progress(done, total)`` follows the frames recorded (:meth:`DeltaScene.record`).

    Returns:
        The :class:`Recording` of the animation (None for a static pose).

    Raises:
        InvalidParametersError: not exactly one of position and motion, or a bad fps.
        UnreachableError: the position is out of reach.
    """
    if motion is not None and trajectory is not None:
        raise InvalidParametersError("write_html needs exactly one of position and motion (motion and trajectory "
                                     "are one argument)", "trajectory", None)
    motion = trajectory if motion is None else motion
    if (position is None) == (motion is None):
        raise InvalidParametersError("write_html needs exactly one of position and motion", None, None)
    viewer = offline_visualizer()
    scene = DeltaScene(model, viewer, frames=frames, workspace=workspace, torque_colors=torque_colors)
    recording = None
    if motion is not None:
        recording = scene.record(motion, fps, play=play, progress=progress)
    else:
        scene.show_position(position)
    Path(path).write_text(scene_html(viewer, title, scene.legend_html()), encoding="utf-8")
    return recording


# ---------------------------------------------------------------------------- live server
class MeshcatServer:
    """A meshcat server subprocess listening on 127.0.0.1 only: a context manager (or stop it with :meth:`close`).

    meshcat's own launcher binds ZeroMQ to 127.0.0.1 but its tornado web server to every interface;
    this one runs meshcat's bridge with the web server bound to the loopback address too. No exit
    hook is registered: a server that is never closed still stops within about a second of this
    process ending, however it ends (the subprocess watches its parent, see ``_serve``), so it
    cannot be orphaned.

    Use as a context manager::

        with MeshcatServer() as server:
            scene = DeltaScene(model, server.visualizer())
            print(server.url)

    Args:
        timeout: how long to wait for the server to start [s].
        reply_timeout: how long a client waits for each reply before raising [s].

    Attributes:
        url: the viewer's address (``http://127.0.0.1:<port>/static/``).
        zmq_url: the command socket (``tcp://127.0.0.1:<port>``).
        process: the ``subprocess.Popen`` of the server.
    """

    def __init__(self, timeout: float = _SERVER_START_TIMEOUT, reply_timeout: float = _SERVER_REPLY_TIMEOUT):
        for name, value in (("timeout", timeout), ("reply_timeout", reply_timeout)):
            if not (math.isfinite(as_real(value, name, "s")) and value > 0.0):  # before a server is started
                raise InvalidParametersError(f"{name} must be a finite time > 0 s, got {value}", name, value)
        self.reply_timeout = reply_timeout
        self._stderr = tempfile.TemporaryFile()  # noqa: SIM115 - open for the server's lifetime, closed by close()
        self._context: zmq.Context[zmq.Socket[bytes]] | None = None  # the clients', made by the first visualizer()
        env = dict(os.environ)
        # the child must import this very delta_pin (a source checkout as well as an install)
        package_root = str(Path(__file__).resolve().parent.parent)
        env["PYTHONPATH"] = os.pathsep.join([package_root, *filter(None, [env.get("PYTHONPATH")])])
        code = "import sys; from delta_pin.viz.viewer import _serve; _serve(int(sys.argv[1]))"
        self.process = subprocess.Popen(
            [sys.executable, "-u", "-c", code, str(os.getpid())],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=self._stderr, env=env,
            # own session: a Ctrl-C in the terminal reaches only us, and we stop the server in order
            start_new_session=True,
        )
        try:
            self.zmq_url, self.url = self._read_urls(timeout)
        except BaseException:
            self.close()
            raise

    def _read_urls(self, timeout: float) -> tuple[str, str]:
        lines: queue.Queue[str | None] = queue.Queue()

        def pump(stream: IO[bytes]) -> None:  # a thread, so the wait has a timeout on every platform
            for raw in stream:
                lines.put(raw.decode("utf-8", "replace").strip())
            lines.put(None)

        self._pump = threading.Thread(target=pump, args=(self.process.stdout,), daemon=True)
        self._pump.start()
        found: dict[str, str] = {}
        deadline = time.monotonic() + timeout
        while len(found) < 2:
            try:
                line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise ViewerServerError(f"the meshcat server did not start within {timeout:g} s") from None
            if line is None:
                raise ViewerServerError(f"the meshcat server exited at start-up: {self._stderr_tail()}")
            key, sep, value = line.partition("=")
            if sep and key in ("zmq_url", "web_url"):
                found[key] = value
        return found["zmq_url"], found["web_url"]

    def _stderr_tail(self, size: int = 400) -> str:
        with contextlib.suppress(OSError, ValueError):
            self._stderr.seek(0)
            text = self._stderr.read().decode("utf-8", "replace").strip()
            return " ".join(text[-size:].split()) or "no error output"
        return "no error output"

    @property
    def pid(self) -> int:
        return self.process.pid

    @property
    def running(self) -> bool:
        return self.process.poll() is None

    def visualizer(self) -> meshcat.Visualizer:
        """A ``meshcat.Visualizer`` connected to this server (quiet: meshcat's URL banner is dropped).

        Its ZeroMQ sockets belong to this server's own context, with reply timeouts and no linger,
        so :meth:`close` can close them whatever state an interruption left them in.
        """
        import zmq

        meshcat = _meshcat()
        from meshcat.visualizer import ViewerWindow

        if not self.running:
            raise ViewerServerError(f"the meshcat server has exited (code {self.process.returncode})")
        if self._context is None:
            self._context = zmq.Context()
            for option, value in ((zmq.RCVTIMEO, round(1000 * self.reply_timeout)),
                                  (zmq.SNDTIMEO, round(1000 * self.reply_timeout)), (zmq.LINGER, 0)):
                self._context.setsockopt(option, value)  # the default of every socket made from it
        window_type = type("_ServerWindow", (ViewerWindow,), {"context": self._context})
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                window = window_type(zmq_url=self.zmq_url, start_server=False, server_args=[])
        except zmq.error.Again:
            raise ViewerServerError(f"the meshcat server did not answer within {self.reply_timeout:g} s") from None
        window.send = _answered(window.send, self)
        return meshcat.Visualizer(window=window)

    def close(self, timeout: float = 5.0) -> None:
        """Stop the server (terminate, then kill after ``timeout`` s) and release its resources. Idempotent."""
        if self._context is not None:
            with contextlib.suppress(Exception):
                self._context.destroy(linger=0)  # closes every client socket, then terminates
            self._context = None
        proc = self.process
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout)
            except (subprocess.TimeoutExpired, KeyboardInterrupt):
                proc.kill()  # a second Ctrl-C while stopping still must not leave it running
                proc.wait()
        pump = getattr(self, "_pump", None)
        if pump is not None:
            pump.join(timeout)  # the pipe is at EOF now; let the reader finish before closing it
        if proc.stdout is not None:
            with contextlib.suppress(Exception):
                proc.stdout.close()
        with contextlib.suppress(Exception):
            self._stderr.close()

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _answered(send: Callable[[_Command], bytes], server: MeshcatServer) -> Callable[[_Command], bytes]:
    """Wrap a meshcat window's ``send`` (it returns the server's reply) so a server that stops answering
    raises ViewerServerError."""
    import zmq

    def guarded(command: _Command) -> bytes:
        try:
            return send(command)
        except zmq.error.Again:
            raise ViewerServerError(
                f"the meshcat server did not answer within {server.reply_timeout:g} s"
                + ("" if server.running else f" (it exited with code {server.process.returncode})")) from None

    return guarded


def _serve(parent_pid: int) -> None:  # pragma: no cover - runs in the server subprocess
    """Entry point of the server subprocess: meshcat's bridge with every socket on 127.0.0.1."""
    import signal

    import tornado.ioloop
    import tornado.web
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        def make_app(self) -> tornado.web.Application:
            app = super().make_app()
            listen = app.listen
            # meshcat calls app.listen(port): tornado would then listen on every interface
            app.listen = lambda port, **kwargs: listen(port, address=self.host, **kwargs)
            return app

    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)

    def orphaned() -> None:  # the parent died without stopping us: stop too
        if os.getppid() != parent_pid:
            tornado.ioloop.IOLoop.current().stop()

    tornado.ioloop.PeriodicCallback(orphaned, 1000).start()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # stopped by the parent (SIGTERM), not by a stray Ctrl-C
    bridge.run()
