"""Helpers of the viewer's tests (``tests/viz/test_scene.py``, ``test_html_export.py``,
``test_meshcat_server.py``, …): what a page or a live scene drew, read back from its meshcat commands; the
loops' closure gaps Pinocchio computes; where a robot-frame point lands in a page of the viewer's shape;
the command line run in process."""

from __future__ import annotations

import base64
import math
import re

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from delta_pin import DeltaModel, leg_axes
from delta_pin.cli import main
from delta_pin.viz.scene import MECHANISM_NODE, ROOT_NODE
from delta_pin.viz.staging import view_point

VISUALS = f"/meshcat/{ROOT_NODE}/visuals"
PARTS = f"/meshcat/{ROOT_NODE}/{MECHANISM_NODE}"
FPS = 30.0


def html_commands(html: str) -> list[dict]:
    """The meshcat commands embedded in a page written by scene_html, decoded, in order."""
    block = html.split("var commands = [", 1)[1].split("];", 1)[0]
    return [umsgpack.unpackb(base64.b64decode(text)) for text in re.findall(r'"([A-Za-z0-9+/=]+)"', block)]


def animation_tracks(commands: list[dict]) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """{node path: {property: (key times [frames], values (K, n))}} of the page's one animation."""
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    out = {}
    for entry in anim["animations"]:
        clip = entry["clip"]
        out[entry["path"]] = {
            track["name"].lstrip("."): (np.array([k["time"] for k in track["keys"]]),
                                        np.array([k["value"] for k in track["keys"]], dtype=float))
            for track in clip["tracks"]
        }
        out[entry["path"]]["fps"] = clip["fps"]
    return out


def static_transforms(commands: list[dict]) -> dict[str, np.ndarray]:
    """{node path: 4×4 matrix} of the page's last set_transform per node."""
    return {c["path"]: np.array(c["matrix"], dtype=float).reshape(4, 4).T
            for c in commands if c["type"] == "set_transform"}


def sockets(model: DeltaModel, platform: np.ndarray) -> np.ndarray:
    """Platform sockets P_i = p + RB·u_i (K, 3, 3) [m] for platform positions (K, 3)."""
    u, _ = leg_axes(model.params)
    return platform[:, None, :] + model.params.RB * u[None]


def closure_gaps(model: DeltaModel, q: np.ndarray) -> np.ndarray:
    """|oMf(leg_i_loop_a) − oMf(leg_i_loop_b)| (K, 3) [m] computed by Pinocchio for each row of q."""
    data = model.model.createData()
    gaps = np.empty((len(q), 3))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model.model, data, qk)
        for leg in range(3):
            a = data.oMf[model.model.getFrameId(f"leg{leg + 1}_loop_a")].translation
            b = data.oMf[model.model.getFrameId(f"leg{leg + 1}_loop_b")].translation
            gaps[k, leg] = np.linalg.norm(a - b)
    return gaps


WINDOW = (800, 600)
MESHCAT_FOV_DEG = 75.0  # meshcat 0.3's default PerspectiveCamera (vertical field of view)
assert WINDOW[0] / WINDOW[1] == pytest.approx(4.0 / 3.0)  # the aspect the viewer frames for (VIEW_ASPECT)


def project(params, points: np.ndarray, view: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Pixel (column, row) of robot-frame points (N, 3) [m] seen from ``view`` (centre, eye offset: what
    :func:`view_point` returns; default: the default view) in a WINDOW-sized page."""
    centre, eye = view_point(params) if view is None else view
    forward = -eye / np.linalg.norm(eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = np.atleast_2d(points) - centre - eye
    depth = rel @ forward
    half_h = math.tan(math.radians(MESHCAT_FOV_DEG) / 2.0)
    half_w = half_h * WINDOW[0] / WINDOW[1]
    col = WINDOW[0] / 2.0 * (1.0 + (rel @ right) / (depth * half_w))
    row = WINDOW[1] / 2.0 * (1.0 - (rel @ up) / (depth * half_h))
    return np.column_stack([col, row])


def run(argv, capsys):
    """``delta-pin argv`` in this process: (exit code, stdout, stderr)."""
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err
