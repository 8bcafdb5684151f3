"""Offline delta scenes as one self-contained HTML file: no server, no network.

The visualizer's window records the commands into a scene tree, as the meshcat server would
(:func:`offline_visualizer`), and the tree becomes one HTML page (:func:`scene_html`): meshcat's JavaScript
inline, the commands as base64 msgpack, a motion as a meshcat animation with its play controls.
:func:`write_html` draws a :class:`~delta_pin.viz.scene.DeltaScene` at a pose or along a motion and writes
its page.

Units: SI (m, s); frame rates in frames per second [1/s].
"""

from __future__ import annotations

import base64
import os
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from numpy.typing import ArrayLike

from ..errors import InvalidParametersError
from ..motion import Motion
from ..pinocchio_model import DeltaModel
from .frame_sampling import DEFAULT_FPS
from .legend import escape_html
from .meshcat_import import MeshcatCommand, import_meshcat
from .scene import DeltaScene, Recording

if TYPE_CHECKING:  # imported where it is used: meshcat is slow to import
    import meshcat


class _SceneRecorder:
    """Stands in for meshcat's ``ViewerWindow`` without a server: keeps the scene tree the server keeps.

    Each node holds its last object, its properties since that object, its last transform and its
    animation, as msgpack bytes, exactly what the server would replay to a browser.
    """

    def __init__(self) -> None:
        import_meshcat()
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()

    def send(self, command: MeshcatCommand) -> None:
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
    return import_meshcat().Visualizer(window=_SceneRecorder())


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
    return _HTML.format(title=escape_html(title), viewer_js=viewer_javascript(), commands=lines, legend=legend)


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
