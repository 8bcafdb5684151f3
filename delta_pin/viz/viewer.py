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
(:class:`~delta_pin.trajectory.Trajectory`), a pick-and-place :class:`~delta_pin.cycle.plan.Cycle`, …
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
from ..kinematics import joint_motion
from ..model import DeltaModel
from ..motion import GEOMETRY, Motion, MotionSamples, check_motion, same_geometry, sample, segment_starts
from ..params import DeltaParams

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

_PATH_COLOR = 0xD62728  # red: stands out against the grey/orange robot and the blue background
_FLOOR_COLOR = 0xA0A8B4  # light grey lines, quieter than the robot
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
    """

    t: np.ndarray
    q: np.ndarray
    p: np.ndarray


class DeltaScene:
    """A delta robot in a meshcat visualizer, drawn by Pinocchio's ``MeshcatVisualizer``.

    Args:
        model: the robot (its URDF's primitive visuals are drawn).
        viewer: a ``meshcat.Visualizer`` (live, from :meth:`MeshcatServer.visualizer`, or
            :func:`offline_visualizer`).
        frames: draw the link frames as RGB triads (x red, y green, z blue; the thesis's tf view).
        axis_length: triad length [m] (default 1/15 of L1 + L2).

    The scene also aims the camera at the robot and replaces meshcat's grid, which would cut
    through the base, by a floor under the workspace (:func:`stage`).
    """

    def __init__(self, model: DeltaModel, viewer: meshcat.Visualizer, *, frames: bool = False,
                 axis_length: float | None = None) -> None:
        if axis_length is not None and not (math.isfinite(as_real(axis_length, "axis_length", "m"))
                                            and axis_length > 0.0):
            raise InvalidParametersError(f"axis_length must be a length > 0 m, got {axis_length}", "axis_length",
                                         axis_length)
        _meshcat()
        from pinocchio.visualize import MeshcatVisualizer  # heavy import, only when drawing

        self.model = model
        self.viewer = viewer
        size = model.params.L1 + model.params.L2
        self.frame_ids = displayed_frames(model)
        visuals = pin.buildGeomFromUrdfString(model.model, model.urdf, pin.GeometryType.VISUAL)
        self._viz = MeshcatVisualizer(model.model, None, visuals)
        self._viz.initViewer(viewer=viewer)
        self._viz.loadViewerModel(rootNodeName=ROOT_NODE)
        if frames:
            self._viz.displayFrames(True, frame_ids=self.frame_ids,
                                    axis_length=size / 15.0 if axis_length is None else axis_length, axis_width=3)
        stage(viewer, model.params)

    # -------------------------------------------------------------- poses
    def show(self, q: np.ndarray) -> None:
        """Draw the robot at configuration ``q`` (nq,) (positions from the caller: keep it closed-loop)."""
        self._viz.display(np.asarray(q, dtype=float))

    def show_position(self, p: object) -> np.ndarray:
        """Draw the robot with its platform at ``p`` (3,) [m]; return the configuration q (nq,).

        Raises:
            UnreachableError: ``p`` is out of reach.
        """
        q = configurations(self.model, check_point(p, "position"))[0]
        self.show(q)
        return q

    def draw_path(self, points: ArrayLike) -> None:
        """Draw the polyline through ``points`` (N, 3) [m] (the platform's path), and its two ends.

        WebGL draws lines one pixel wide whatever their width, so small spheres mark the ends.
        """
        import meshcat.geometry as mg
        import meshcat.transformations as tf

        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        node = self.viewer[PATH_NODE]
        node["line"].set_object(mg.Line(mg.PointsGeometry(pts.astype(np.float32).T),
                                        mg.LineBasicMaterial(color=_PATH_COLOR)))
        radius = 0.01 * (self.model.params.L1 + self.model.params.L2)
        for name, point in (("start", pts[0]), ("end", pts[-1])):
            node[name].set_object(mg.Sphere(radius), mg.MeshLambertMaterial(color=_PATH_COLOR))
            node[name].set_transform(tf.translation_matrix(point))

    # -------------------------------------------------------------- motion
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
        from meshcat.animation import Animation

        samples = animation_samples(self.model, motion, fps)
        q = self.model.to_generalized(samples.joints)[0]
        self.draw_path(samples.p)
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
        self.show(q[0])
        live.set_animation(animation, play=play, repetitions=repetitions)
        return Recording(t=samples.t, q=q, p=samples.p)

    def play(self, motion: Motion, fps: float = DEFAULT_FPS, *, speed: float = 1.0,
             clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep) -> Recording:
        """Step the robot along ``motion`` in real time (``speed`` × real time), frame by frame.

        Each frame waits for its own wall-clock instant, so slow drawing drops no time. Draws the
        platform's path first.
        """
        if not (math.isfinite(speed) and speed > 0.0):
            raise InvalidParametersError(f"playback speed must be > 0, got {speed}", "speed", speed)
        samples = animation_samples(self.model, motion, fps)
        q = self.model.to_generalized(samples.joints)[0]
        self.draw_path(samples.p)
        start = clock()
        for t, qk in zip(samples.t, q, strict=True):
            delay = start + t / speed - clock()
            if delay > 0.0:
                sleep(delay)
            self.show(qk)
        return Recording(t=samples.t, q=q, p=samples.p)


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


def view_point(params: DeltaParams) -> tuple[np.ndarray, np.ndarray]:
    """Where the default camera looks from: the robot's middle (3,) [m, robot frame] and the eye's
    offset from it (3,) [m, world axes].

    The middle is halfway down from the base (z = 0) to the workspace's ``z_min``; the eye is in
    front, to the right and above, at a distance proportional to L1 + L2.
    """
    size = params.L1 + params.L2
    return np.array([0.0, 0.0, 0.5 * params.z_min]), size * np.array([0.8, -1.0, 0.6])


def stage(viewer: meshcat.Visualizer, params: DeltaParams) -> None:
    """Camera on the robot, and a floor grid under the workspace instead of meshcat's 20 m grid.

    meshcat 0.3's orbit controls always aim at the world origin, so instead of aiming the camera at
    the robot's middle (:func:`view_point`) the scene content (``/meshcat`` and meshcat's world
    axes) is shifted so that the middle *is* the origin. Drawn transforms under ``/meshcat`` stay
    in the robot's frame.
    """
    import meshcat.geometry as mg
    import meshcat.transformations as tf

    size = params.L1 + params.L2
    centre, eye = view_point(params)
    shift = tf.translation_matrix(-centre)
    viewer["/meshcat"].set_transform(shift)
    viewer["/Axes"].set_transform(shift)
    # meshcat's grid lies in z = 0, through the base: hide it, draw a floor just below the workspace
    viewer["/Grid"].set_property("visible", False)
    viewer[FLOOR_NODE].set_object(mg.LineSegments(
        mg.PointsGeometry(floor_grid(params.RA + params.L1 + 0.1 * size, size / 15.0,
                                     params.z_min - 0.1 * size).astype(np.float32).T),
        mg.LineBasicMaterial(color=_FLOOR_COLOR)))
    # meshcat's camera sits in a frame turned +90° about x (three.js is y-up): world (x, y, z) is
    # (x, z, −y) there.
    viewer["/Cameras/default/rotated/<object>"].set_property("position", [eye[0], eye[2], -eye[1]])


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
</style>
</head>
<body>
<div id="meshcat-pane"></div>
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


def scene_html(viewer: meshcat.Visualizer, title: str = "delta_pin") -> str:
    """One self-contained HTML page (no network needed) showing an :func:`offline_visualizer`'s scene."""
    window = viewer.window
    if not isinstance(window, _SceneRecorder):
        raise InvalidParametersError("scene_html needs an offline_visualizer(); a live one has static_html()",
                                     "viewer", viewer)
    lines = ",\n".join(f'    "{base64.b64encode(c).decode("ascii")}"' for c in window.commands())
    return _HTML.format(title=_escape(title), viewer_js=viewer_javascript(), commands=lines)


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def write_html(path: str | os.PathLike[str], model: DeltaModel, *, position: ArrayLike | None = None,
               motion: Motion | None = None, trajectory: Motion | None = None, frames: bool = False,
               fps: float = DEFAULT_FPS, play: bool = True, title: str = "delta_pin",
               progress: Callable[[int, int], None] | None = None) -> Recording | None:
    """Write a self-contained HTML file: the robot at ``position`` [m], or animating ``motion``.

    With a motion (a line, a cycle, …; ``trajectory`` is the same argument under its older name) the
    file holds a meshcat animation (play/pause/reset, time scrubber, speed) resampled at ``fps``
    [1/s] and the platform's path; the page starts playing if ``play``. ``progress(done, total)``
    follows the frames recorded (:meth:`DeltaScene.record`).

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
    scene = DeltaScene(model, viewer, frames=frames)
    recording = None
    if motion is not None:
        recording = scene.record(motion, fps, play=play, progress=progress)
    else:
        scene.show_position(position)
    Path(path).write_text(scene_html(viewer, title), encoding="utf-8")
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
