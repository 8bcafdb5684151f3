"""A delta robot in a meshcat visualizer (:class:`DeltaScene`): the robot, its frames and the platform's path,
a pose or a motion.

The robot is drawn by Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` from the primitive
visuals of the generated URDF (its base and platform), with the parts the URDF only models drawn as built
(:mod:`delta_pin.viz.mechanism`). Every configuration it is given comes from the closed-form kinematics
(:mod:`delta_pin.viz.frame_sampling`), so each forearm tip coincides with its platform socket in every
frame: the open chains look closed.

One scene drives any ``meshcat.Visualizer``: offline, recorded into one self-contained HTML file
(:mod:`delta_pin.viz.html_export`), or live, served on the loopback (:mod:`delta_pin.viz.meshcat_server`),
where :meth:`DeltaScene.play` steps the robot in real time. The camera and the floor are the stage's
(:mod:`delta_pin.viz.staging`); what the colours mean, the legend's (:mod:`delta_pin.viz.legend`).

Units: SI (m, s); frame rates in frames per second [1/s]. meshcat's heavy imports (meshcat,
``pinocchio.visualize``, tornado) happen inside the functions that need them, so importing
:mod:`delta_pin` stays fast.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import InvalidParametersError, as_real, check_point
from ..export.tf_tree import quaternions_xyzw
from ..kinematics import joint_motion
from ..motion import Motion, MotionSamples, segment_starts
from ..pinocchio_model import DeltaModel
from .frame_sampling import DEFAULT_FPS, animation_samples, configurations
from .legend import LegendEntry, css_color, legend_html, nice_ceiling, rgb_int, torque_rgb
from .mechanism import LEGS, SIDES, MechanismStyle, part_poses, static_part_poses, tube_mesh
from .meshcat_import import import_meshcat
from .staging import aim, robot_extent, stage, view_point

if TYPE_CHECKING:  # imported where it is used: meshcat is slow to import
    import meshcat

ROOT_NODE = "delta"
"""meshcat path (under ``/meshcat``) of the robot; visuals under ``delta/visuals/<geometry name>``."""
PATH_NODE = "path"
"""meshcat path (under ``/meshcat``) of the platform's path line."""
MECHANISM_NODE = "mechanism"
"""meshcat path (under ``/meshcat/delta``) of the drawn mechanism's parts (:mod:`delta_pin.viz.mechanism`)."""
WORKSPACE_NODE = "workspace"
"""meshcat path (under ``/meshcat``) of the workspace overlay (``box``, ``cylinder``)."""
KEPT_URDF_VISUALS = ("base_link", "platform")
"""Links whose URDF visuals stay visible; the mechanism replaces the others' (arm, centre line, …)."""

_PATH_SAMPLES = 401  # times the path's tube is sampled at (plus the segment boundaries)
_OVERLAY_OPACITY = 0.22
_PATH_COLOR = 0xD62728  # red: stands out against the grey/orange robot and the blue background
_ARM_COLOR = 0xED7519  # the URDF's arm_orange
_ROD_COLOR = 0xBFC7D1  # the URDF's forearm_steel
_JOINT_COLOR = 0x262626  # the URDF's joint_dark
_MOTOR_COLOR = 0x3C4046  # dark grey housings
_PLATFORM_COLOR = 0x2666CC  # the URDF's platform_blue
_BOX_COLOR = 0x2CA02C  # green
_CYLINDER_COLOR = 0x9467BD  # purple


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


class DeltaScene:
    """A delta robot in a meshcat visualizer: the mechanism as built, over the URDF's visuals.

    Pinocchio's ``MeshcatVisualizer`` draws the URDF's base and platform (and, with ``frames``, every
    link frame); the parts the URDF only models are drawn as built (:mod:`delta_pin.viz.mechanism`):
    each forearm as its parallelogram's two rods with a ball joint at each end, the arms as boxes, the
    motors as housings on their shafts. The URDF's arm, forearm centre line, elbow, tip and mount visuals
    are kept in the scene tree but hidden.

    Args:
        model: the robot.
        viewer: a ``meshcat.Visualizer`` (live, from
            :meth:`~delta_pin.viz.meshcat_server.MeshcatServer.visualizer`, or
            :func:`~delta_pin.viz.html_export.offline_visualizer`).
        frames: draw the link frames as RGB triads (x red, y green, z blue; the thesis's tf view).
        axis_length: triad length [m] (default 1/15 of L1 + L2).
        workspace: overlay the largest usable box and cylinder of the effective workspace
            (:func:`~delta_pin.analysis.inscribed.largest_box`, :func:`~delta_pin.analysis.inscribed.largest_cylinder`),
            translucent.
        torque_colors: colour each arm by its motor's torque (a diverging scale, symmetric about 0 N·m,
            from the model's mass model), frame by frame.
        style: sizes of the drawn parts (default :meth:`MechanismStyle.for_robot`).

    The scene aims the camera at the robot (re-aimed at what is shown:
    :func:`~delta_pin.viz.staging.view_point`) and replaces meshcat's grid, which would cut through the
    base, by a floor under the workspace (:func:`~delta_pin.viz.staging.stage`). :attr:`legend` lists what
    the colours mean (:func:`~delta_pin.viz.html_export.scene_html` draws it).
    """

    def __init__(self, model: DeltaModel, viewer: meshcat.Visualizer, *, frames: bool = False,
                 axis_length: float | None = None, workspace: bool = False, torque_colors: bool = False,
                 style: MechanismStyle | None = None) -> None:
        if axis_length is not None and not (math.isfinite(as_real(axis_length, "axis_length", "m"))
                                            and axis_length > 0.0):
            raise InvalidParametersError(f"axis_length must be a length > 0 m, got {axis_length}", "axis_length",
                                         axis_length)
        import_meshcat()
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
                self._set_arm(leg, rgb_int(color))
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
            self.legend.insert(0, LegendEntry(css_color(_PATH_COLOR), "platform path"))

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
            self.legend.append(LegendEntry(css_color(_BOX_COLOR), f"usable box {box.width_m:.3f} × "
                                                                 f"{box.width_m:.3f} × {box.height_m:.3f} m"))
        else:
            self.legend.append(LegendEntry("transparent", "no usable box"))
        if cylinder.diameter_m > 0.0:
            node["cylinder"].set_object(mg.Cylinder(cylinder.height_m, cylinder.radius_m),
                                        _translucent(_CYLINDER_COLOR))
            centre = tf.translation_matrix([0.0, 0.0, 0.5 * (cylinder.z_min_m + cylinder.z_max_m)])
            node["cylinder"].set_transform(centre @ tf.rotation_matrix(0.5 * math.pi, [1.0, 0.0, 0.0]))
            self.legend.append(LegendEntry(css_color(_CYLINDER_COLOR), f"usable cylinder ⌀ "
                                                                      f"{cylinder.diameter_m:.3f} × "
                                                                      f"{cylinder.height_m:.3f} m"))
        else:
            self.legend.append(LegendEntry("transparent", "no usable cylinder"))

    def _torque_legend(self, peak: float, what: str) -> None:
        self.torque_scale = nice_ceiling(peak)
        stops = ", ".join(f"{css_color(rgb_int(c))} {100 * f:.0f}%" for f, c in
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
