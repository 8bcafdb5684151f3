"""meshcat viewing: closed loops in every drawn frame, self-contained HTML that Chromium renders,
and a loopback-only live server that leaves no process behind."""

from __future__ import annotations

import base64
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from helpers import REPO_ROOT

from delta_pin import (
    CycleTask,
    DeltaModel,
    DeltaParams,
    InvalidParametersError,
    MotorParams,
    UnreachableError,
    ViewerServerError,
    elbow_positions,
    leg_axes,
    plan_cycle,
)
from delta_pin.cli import main
from delta_pin.straight_line import builtin_trajectory, line_trajectory
from delta_pin.viz.mechanism import MechanismStyle, rod_ends, tube_mesh
from delta_pin.viz.viewer import (
    FLOOR_NODE,
    MECHANISM_NODE,
    PATH_NODE,
    ROOT_NODE,
    WORKSPACE_NODE,
    DeltaScene,
    MeshcatServer,
    animation_samples,
    color_track_name,
    configurations,
    displayed_frames,
    floor_grid,
    frame_times,
    nice_ceiling,
    offline_visualizer,
    robot_extent,
    scene_html,
    stage,
    torque_rgb,
    view_point,
    write_html,
)

ROOT = REPO_ROOT
VISUALS = f"/meshcat/{ROOT_NODE}/visuals"
PARTS = f"/meshcat/{ROOT_NODE}/{MECHANISM_NODE}"
FPS = 30.0


# ---------------------------------------------------------------------------- helpers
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


def rotation_from_js_quaternion(xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = xyzw
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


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


def process_alive(pid: int) -> bool:
    """True while ``pid`` runs (a zombie counts as gone: it no longer runs or listens)."""
    stat = Path(f"/proc/{pid}/stat")
    if Path("/proc/self").exists():
        try:
            return stat.read_text().rsplit(")", 1)[1].split()[0] != "Z"
        except (FileNotFoundError, ProcessLookupError):
            return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def wait_gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while process_alive(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def server_children(parent: int) -> list[int]:
    """Live processes whose parent is ``parent`` and that run the meshcat server entry point."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == parent and b"delta_pin.viz.viewer import _serve" in cmdline and process_alive(int(entry.name)):
            found.append(int(entry.name))
    return found


def listening_addresses(pid: int) -> list[str]:
    """``host:port`` of every TCP socket ``pid`` listens on (Linux /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[len("socket:["):-1])
    found = []
    for table in ("tcp", "tcp6"):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            if state != "0A" or inode not in inodes:  # 0A: LISTEN
                continue
            host_hex, port_hex = local.split(":")
            # any IPv6 listener is a failure: report it raw
            host = ".".join(str(b) for b in reversed(bytes.fromhex(host_hex))) if table == "tcp" else f"[{host_hex}]"
            found.append(f"{host}:{int(port_hex, 16)}")
    return found


def port_open(url: str) -> bool:
    host, port = re.match(r"https?://([^:/]+):(\d+)", url).groups()
    with socket.socket() as s:
        s.settimeout(1.0)
        return s.connect_ex((host, int(port))) == 0


linux_only = pytest.mark.skipif(not Path("/proc/self/fd").exists(), reason="needs Linux /proc")


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def model() -> DeltaModel:
    return DeltaModel()


@pytest.fixture(scope="module")
def t3(model):
    return builtin_trajectory(3, model.params)


@pytest.fixture(scope="module")
def t3_page(model, t3, tmp_path_factory):
    """Thesis trajectory 3 written as HTML (not playing on load: the first frame is shown)."""
    path = tmp_path_factory.mktemp("html") / "t3.html"
    recording = write_html(path, model, trajectory=t3, fps=FPS, play=False)
    return path, recording


@pytest.fixture
def server():
    srv = MeshcatServer()
    try:
        yield srv
    finally:
        srv.close()


# ---------------------------------------------------------------------------- sampling
def test_frame_times_cover_the_motion_at_the_frame_rate():
    t = frame_times(0.41742346141747666, 30.0)
    assert t[0] == 0.0 and t[-1] == 0.41742346141747666
    assert np.all(np.diff(t) <= 1.0 / 30.0 + 1e-15) and np.allclose(np.diff(t), np.diff(t)[0])
    assert len(t) == math.ceil(0.41742346141747666 * 30.0) + 1
    assert len(frame_times(1.0, 30.0)) == 31  # an exact multiple gets no extra frame
    for bad in (0.0, -5.0, float("nan"), float("inf")):
        with pytest.raises(InvalidParametersError, match="frame rate must be > 0"):
            frame_times(1.0, bad)


def test_animation_samples_follow_the_trajectory_time_law(model, t3):
    samples = animation_samples(model, t3, 60.0)
    assert np.allclose(samples.p[0], t3.start, atol=1e-15) and np.allclose(samples.p[-1], t3.end, atol=1e-12)
    # same time law as the 1 ms trajectory: compare at the common end points and one interior time
    k = np.argmin(np.abs(t3.t - samples.t[7]))
    assert abs(t3.t[k] - samples.t[7]) < 5e-4
    assert np.linalg.norm(samples.p[7] - t3.p[k]) < 5e-4 * np.max(np.linalg.norm(t3.v, axis=1))


def test_configurations_close_the_loops(model):
    points = np.array([[0.0, 0.0, -0.6], [0.3, -0.15, -0.45], [-0.35, 0.2, -0.72]])
    q = configurations(model, points)
    assert q.shape == (3, model.nq)
    assert closure_gaps(model, q).max() <= 1e-9
    with pytest.raises(UnreachableError, match="out of reach"):
        configurations(model, [0.0, 0.0, -0.1])


def test_floor_grid_is_square_and_covers_the_half_width():
    ends = floor_grid(0.95, 0.1, -0.9)
    assert ends.shape == (2 * 2 * 21, 3) and np.all(ends[:, 2] == -0.9)
    assert np.isclose(np.abs(ends[:, :2]).max(), 1.0)  # 0.95 rounded up to whole cells


def test_displayed_frames_are_the_links_without_mass_carriers(model):
    names = {model.model.frames[i].name for i in displayed_frames(model)}
    assert {"base_link", "platform", "leg1_arm", "leg2_forearm", "leg3_loop_a", "leg3_loop_b"} <= names
    assert not any(n.endswith("_mass") or n.startswith("platform_slide") for n in names)
    assert all(model.model.frames[i].type == pin.FrameType.BODY for i in displayed_frames(model))


# ---------------------------------------------------------------------------- exported animation
def test_exported_animation_keeps_every_loop_closed(model, t3, t3_page):
    path, recording = t3_page
    tracks = animation_tracks(html_commands(path.read_text(encoding="utf-8")))
    # the q sent to meshcat: Pinocchio puts each forearm tip on its socket
    assert closure_gaps(model, recording.q).max() <= 1e-9
    # what the page draws: keyframes at t·fps, so the animation plays in real time
    platform = tracks[f"{VISUALS}/platform_0"]
    times, p = platform["position"]
    assert platform["fps"] == FPS
    assert np.allclose(times / FPS, recording.t, rtol=0, atol=1e-12)
    assert np.allclose(p[0], t3.start, atol=1e-12) and np.allclose(p[-1], t3.end, atol=1e-12)
    want = sockets(model, p)  # (K, leg, 3)
    half = 0.5 * model.params.L2
    for leg in range(3):
        tip_times, tip = tracks[f"{VISUALS}/leg{leg + 1}_loop_a_0"]["position"]
        assert np.array_equal(tip_times, times)
        assert np.abs(tip - want[:, leg]).max() <= 1e-9
        # the drawn forearm rod (a cylinder of length L2 along its local z) ends on the socket
        centre = tracks[f"{VISUALS}/leg{leg + 1}_forearm_0"]["position"][1]
        quats = tracks[f"{VISUALS}/leg{leg + 1}_forearm_0"]["quaternion"][1]
        for k in range(len(times)):
            axis = rotation_from_js_quaternion(quats[k])[:, 2]
            end = min((centre[k] + s * half * axis for s in (1.0, -1.0)),
                      key=lambda e: np.linalg.norm(e - want[k, leg]))
            assert np.linalg.norm(end - want[k, leg]) <= 1e-9


def test_the_forearms_are_two_parallel_rods_whose_ball_joints_meet_the_platform(model, t3_page):
    """The drawn parallelogram: in every keyframe each forearm's two rods run parallel to the centre line
    P_i − E_i, rod_spacing apart along the motor shaft w_i, from ball joints at E_i ± s/2·w_i to ball joints
    at the platform P_i ± s/2·w_i (1e-9 m: the closed-form kinematics close to ~1e-15 m; meshcat stores
    positions as floats of msgpack, doubles)."""
    path, recording = t3_page
    tracks = animation_tracks(html_commands(path.read_text(encoding="utf-8")))
    style = MechanismStyle.for_robot(model.params)
    _, w = leg_axes(model.params)
    theta = recording.q[:, model.leg_q[:, 0]]
    elbows = elbow_positions(model.params, theta)  # (F, leg, 3)
    joints = sockets(model, recording.p)
    for leg in range(3):
        for side in "ab":
            sign = -1.0 if side == "a" else 1.0
            elbow_ball = tracks[f"{PARTS}/ball{leg + 1}{side}_elbow"]["position"][1]
            platform_ball = tracks[f"{PARTS}/ball{leg + 1}{side}_platform"]["position"][1]
            assert np.abs(elbow_ball - (elbows[:, leg] + sign * 0.5 * style.rod_spacing * w[leg])).max() <= 1e-9
            assert np.abs(platform_ball - (joints[:, leg] + sign * 0.5 * style.rod_spacing * w[leg])).max() <= 1e-9
            rod = tracks[f"{PARTS}/rod{leg + 1}{side}"]
            centre, quats = rod["position"][1], rod["quaternion"][1]
            for k in range(len(recording.t)):
                axis = rotation_from_js_quaternion(quats[k])[:, 1]  # a meshcat cylinder runs along its local y
                ends = sorted((centre[k] + f * 0.5 * model.params.L2 * axis for f in (-1.0, 1.0)),
                              key=lambda e: np.linalg.norm(e - elbow_ball[k]))
                assert np.linalg.norm(ends[0] - elbow_ball[k]) <= 1e-9
                assert np.linalg.norm(ends[1] - platform_ball[k]) <= 1e-9
        a = tracks[f"{PARTS}/rod{leg + 1}a"]["position"][1]
        b = tracks[f"{PARTS}/rod{leg + 1}b"]["position"][1]
        np.testing.assert_allclose(b - a, np.broadcast_to(style.rod_spacing * w[leg], a.shape), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(rod_ends(model.params, theta, recording.p, style)[:, 0, 1, 1],
                                  joints[:, 0] + 0.5 * style.rod_spacing * w[0])


def test_tube_vertices_ring_the_path_at_its_radius():
    rng = np.random.default_rng(3)
    points = np.cumsum(rng.normal(size=(40, 3)) * 0.05, axis=0)
    points = np.vstack([points[:5], points[4:5], points[5:]])  # a repeated point is merged, not a NaN ring
    vertices, faces = tube_mesh(points, 0.01, sides=8)
    distinct = np.vstack([points[:5], points[6:]])
    rings = vertices.reshape(len(distinct), 8, 3)
    np.testing.assert_allclose(np.linalg.norm(rings - distinct[:, None], axis=2), 0.01, rtol=1e-12)
    tangent = np.diff(distinct, axis=0)
    # each ring lies across the path: ⟂ the bisector of its two segments (the ends: their one segment)
    assert np.all(np.isfinite(vertices)) and faces.max() == len(vertices) - 1
    centred = rings[0] - distinct[0]
    np.testing.assert_allclose(centred @ (tangent[0] / np.linalg.norm(tangent[0])), 0.0, atol=1e-14)
    assert tube_mesh(np.zeros((3, 3)), 0.01)[0].shape == (0, 3)  # a resting platform: no tube


def test_torque_colours_animate_the_arms_with_the_motion_torques(model, tmp_path):
    """--torque-colors: each arm's colour keyframes are its motor's torque (Pinocchio, the model's mass
    model, at the frame times) on the diverging scale whose round end the legend states."""
    from delta_pin.dynamics.dispatch import motion_torques

    t1 = builtin_trajectory(1, model.params)
    path = tmp_path / "torques.html"
    recording = write_html(path, model, motion=t1, fps=FPS, play=False, torque_colors=True)
    html = path.read_text(encoding="utf-8")
    commands = html_commands(html)
    np.testing.assert_array_equal(recording.tau, motion_torques(t1, recording.t))
    scale = nice_ceiling(np.abs(recording.tau).max())
    assert np.abs(recording.tau).max() <= scale <= 1.25 * np.abs(recording.tau).max()
    assert f"−{scale:g} … 0 … +{scale:g} N·m" in html
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    for leg in (1, 2, 3):
        mesh_uuid = objects[f"{PARTS}/arm{leg}"]["object"]["uuid"]
        (entry,) = [e for e in anim["animations"] if e["path"] == f"{PARTS}/arm{leg}"]
        (track,) = [t for t in entry["clip"]["tracks"] if t["name"] == color_track_name(mesh_uuid)]
        assert track["type"] == "color"
        colors = np.array([k["value"] for k in track["keys"]])
        np.testing.assert_allclose(colors, torque_rgb(recording.tau[:, leg - 1], scale), rtol=0, atol=1e-12)
    # the colours do change along the motion: trajectory 1 swings the torques through tens of N·m
    assert np.ptp(torque_rgb(recording.tau, scale), axis=0).max() > 0.2


def test_workspace_overlay_draws_the_usable_box_and_cylinder_only_when_asked(model, tmp_path):
    from delta_pin.analysis.inscribed import largest_box, largest_cylinder

    with_overlay, without = tmp_path / "ws.html", tmp_path / "plain.html"
    write_html(with_overlay, model, position=[0.0, 0.0, -0.6], workspace=True)
    write_html(without, model, position=[0.0, 0.0, -0.6])
    on = {c["path"]: c for c in html_commands(with_overlay.read_text(encoding="utf-8")) if c["type"] == "set_object"}
    off = {c["path"] for c in html_commands(without.read_text(encoding="utf-8"))}
    assert not any(p.startswith(f"/meshcat/{WORKSPACE_NODE}") for p in off)
    box, cylinder = largest_box(model.params), largest_cylinder(model.params)
    geometry = on[f"/meshcat/{WORKSPACE_NODE}/box"]["object"]["geometries"][0]
    dims = [geometry["width"], geometry["height"], geometry["depth"]]
    assert dims == pytest.approx([box.width_m, box.width_m, box.height_m])
    material = on[f"/meshcat/{WORKSPACE_NODE}/cylinder"]["object"]["materials"][0]
    assert material["transparent"] and 0.0 < material["opacity"] < 0.5
    html = with_overlay.read_text(encoding="utf-8")
    assert f"usable cylinder ⌀ {cylinder.diameter_m:.3f}" in html and "usable box" in html
    assert '<div id="delta-legend">' not in without.read_text(encoding="utf-8")  # a plain pose: no legend


def test_the_camera_frames_everything_shown(model):
    """Every point of the robot's extent projects inside the view, and the extreme one reaches the fill
    fraction: the camera is as close as it can be (perspective projection with meshcat's 75° field of view)."""
    from delta_pin.viz.viewer import VIEW_FILL

    q = configurations(model, [[0.3, -0.2, -0.7], [-0.3, 0.3, -0.35]])
    extent = robot_extent(model, q)
    view = view_point(model.params, extent)
    px = project(model.params, extent, view)
    half = np.array(WINDOW) / 2.0
    reach = np.abs(px - half) / half
    assert reach.max() == pytest.approx(VIEW_FILL, abs=1e-9)
    assert np.all(reach <= VIEW_FILL + 1e-9)


def test_exported_page_draws_path_start_pose_and_hidden_frames(model, t3, t3_page):
    path, recording = t3_page
    commands = html_commands(path.read_text(encoding="utf-8"))
    assert commands[-1]["type"] == "set_animation"  # after the objects it animates
    assert commands[-1]["options"] == {"play": False, "repetitions": 1}
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    tube = objects[f"/meshcat/{PATH_NODE}/tube"]
    assert tube["object"]["type"] == "Mesh"  # a tube: WebGL ignores line widths
    assert f"/meshcat/{FLOOR_NODE}" in objects
    transforms = static_transforms(commands)
    # the pose shown before playing is the first frame, closed as well
    assert np.allclose(transforms[f"{VISUALS}/platform_0"][:3, 3], t3.start, atol=1e-12)
    tips = np.array([transforms[f"{VISUALS}/leg{i}_loop_a_0"][:3, 3] for i in (1, 2, 3)])
    assert np.abs(tips - sockets(model, recording.p[:1])[0]).max() <= 1e-9
    props = [(c["path"], c["property"], c["value"]) for c in commands if c["type"] == "set_property"]
    assert (f"/meshcat/{ROOT_NODE}/frames", "visible", False) in props
    # the URDF's centre lines, arms, elbow and tip balls are replaced by the mechanism; base and platform stay
    for leg in (1, 2, 3):
        for link in ("arm", "forearm", "elbow", "loop_a", "mount"):
            assert (f"{VISUALS}/leg{leg}_{link}_0", "visible", False) in props
    assert not any(p[0] in (f"{VISUALS}/base_link_0", f"{VISUALS}/platform_0") for p in props)
    assert ("/Grid", "visible", False) in props
    assert not any(p.startswith(f"/meshcat/{ROOT_NODE}/frames/") for p in objects)


def test_frames_option_draws_a_triad_per_link(model, tmp_path):
    out = tmp_path / "frames.html"
    write_html(out, model, position=[0.1, -0.05, -0.6], frames=True)
    commands = html_commands(out.read_text(encoding="utf-8"))
    assert not any(c["type"] == "set_animation" for c in commands)
    triads = {c["path"].rsplit("/", 1)[1] for c in commands
              if c["type"] == "set_object" and c["path"].startswith(f"/meshcat/{ROOT_NODE}/frames/")}
    assert triads == {model.model.frames[i].name for i in displayed_frames(model)}
    transforms = static_transforms(commands)
    a = transforms[f"/meshcat/{ROOT_NODE}/frames/leg1_loop_a"][:3, 3]
    b = transforms[f"/meshcat/{ROOT_NODE}/frames/leg1_loop_b"][:3, 3]
    assert np.linalg.norm(a - b) <= 1e-9 and np.allclose(b, [0.1 + model.params.RB * leg_axes(model.params)[0][0, 0],
                                                             -0.05 + model.params.RB * leg_axes(model.params)[0][0, 1],
                                                             -0.6])


def test_a_pick_and_place_cycle_animates_with_its_place_pose(model, tmp_path):
    """A Motion other than a line: the default cycle with 1 kg (pick → place → pick). Its place instant,
    where the robot drops the payload, is a keyframe at the place point; every frame keeps the loops closed."""
    pick, place = [-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6]
    cycle = plan_cycle(model.params, MotorParams.example(), CycleTask(pick, place, payload=1.0))
    path = tmp_path / "cycle.html"
    recording = write_html(path, model, motion=cycle, fps=FPS, play=False)
    t_place = cycle.starts[1]
    assert t_place in recording.t and recording.t[-1] == cycle.duration
    assert np.all(np.diff(recording.t) <= 1.0 / FPS + 1e-12)
    tracks = animation_tracks(html_commands(path.read_text(encoding="utf-8")))
    times, p = tracks[f"{VISUALS}/platform_0"]["position"]
    np.testing.assert_allclose(times / FPS, recording.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p[[0, -1]], [pick, pick], rtol=0, atol=1e-12)  # there and back
    np.testing.assert_allclose(p[np.flatnonzero(recording.t == t_place)[0]], place, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p, cycle.evaluate(recording.t).p, rtol=0, atol=1e-12)  # the cycle's own time law
    assert closure_gaps(model, recording.q).max() <= 1e-9
    for leg in range(3):
        tips = tracks[f"{VISUALS}/leg{leg + 1}_loop_a_0"]["position"][1]
        assert np.abs(tips - sockets(model, p)[:, leg]).max() <= 1e-9
    with pytest.raises(InvalidParametersError, match="geometry"):
        write_html(tmp_path / "other.html", DeltaModel(model.params.replace(L1=0.6)), motion=cycle)


def test_write_html_needs_exactly_one_motion(model, t3, tmp_path):
    with pytest.raises(InvalidParametersError, match="exactly one"):
        write_html(tmp_path / "x.html", model)
    with pytest.raises(InvalidParametersError, match="exactly one"):
        write_html(tmp_path / "x.html", model, position=[0, 0, -0.6], trajectory=t3)
    with pytest.raises(InvalidParametersError, match="exactly one"):
        write_html(tmp_path / "x.html", model, motion=t3, trajectory=t3)
    with pytest.raises(UnreachableError):
        write_html(tmp_path / "x.html", model, position=[0, 0, -0.1])
    assert not (tmp_path / "x.html").exists()


# ---------------------------------------------------------------------------- self-contained HTML
_REMOTE = re.compile(
    r"""(?:\bsrc\s*=|\bhref\s*=|\burl\s*\(|@import|\bimport\s*\(?|importScripts\s*\(|fetch\s*\(|\baction\s*=|
          \bXMLHttpRequest|\bWebSocket\s*\(|\.open\s*\(\s*["']GET)\s*["']?\s*(?:https?:)?//""",
    re.IGNORECASE | re.VERBOSE,
)


def test_html_has_no_remote_reference(t3_page):
    html = t3_page[0].read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in html and len(html) > 500_000  # meshcat's viewer is inline
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, re.IGNORECASE)
    assert not re.search(r"<link\b", html, re.IGNORECASE)
    assert not _REMOTE.search(html), _REMOTE.search(html)
    # the only absolute URLs in the file are XML namespace names (createElementNS), never fetched
    urls = set(re.findall(r"https?://[^\s\"'`)]*", html, re.IGNORECASE))
    assert all(u.startswith("http://www.w3.org/") for u in urls), sorted(urls)


def test_remote_reference_pattern_catches_remote_assets():
    for bad in ('<script src="https://cdn.example.com/three.js">', "<img src='//example.com/a.png'>",
                'background: url(https://example.com/x.png)', 'import("https://esm.sh/three")',
                '<link href="http://example.com/a.css">', 'fetch("https://example.com/scene.bin")'):
        assert _REMOTE.search(bad), bad
    assert not _REMOTE.search('background:#000 url(data:image/gif;base64,R0lG)')


# ---------------------------------------------------------------------------- Chromium
WINDOW = (800, 600)
MESHCAT_FOV_DEG = 75.0  # meshcat 0.3's default PerspectiveCamera (vertical field of view)
assert WINDOW[0] / WINDOW[1] == pytest.approx(4.0 / 3.0)  # the aspect the viewer frames for (VIEW_ASPECT)


def chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        message = "Chromium not found (install Debian's chromium: apt-get install -y chromium)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return exe


def screenshot(exe: str, page: Path, out: Path) -> np.ndarray:
    """Render ``page`` in headless Chromium (software WebGL, no network) and return its RGB pixels."""
    with tempfile.TemporaryDirectory() as profile:
        cmd = [exe, "--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
               "--disable-gpu", "--disable-background-networking", "--disable-component-update",
               "--disable-sync", "--no-first-run", "--disable-quic", "--disable-extensions",
               "--disable-dev-shm-usage", "--hide-scrollbars", "--mute-audio",
               "--host-resolver-rules=MAP * ~NOTFOUND",  # any remote host would fail to resolve
               f"--user-data-dir={profile}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
               "--virtual-time-budget=5000", f"--screenshot={out}", page.resolve().as_uri()]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and out.exists(), done.stderr[-2000:]
    import matplotlib.image

    pixels = matplotlib.image.imread(str(out))[..., :3]
    assert pixels.shape == (WINDOW[1], WINDOW[0], 3)
    return pixels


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


def robot_points(model: DeltaModel, p: np.ndarray) -> np.ndarray:
    """Points on the arms and on both rods of every forearm (at 30, 50, 70 % of each) and the platform
    centre, (28, 3) [m]."""
    theta = configurations(model, p)[0, model.leg_q[:, 0]]
    shafts = model.params.RA * leg_axes(model.params)[0]
    elbows = elbow_positions(model.params, theta)
    ends = rod_ends(model.params, theta[None], np.atleast_2d(p), MechanismStyle.for_robot(model.params))[0]
    pts = [np.asarray(p, dtype=float)]
    segments = [(shafts, elbows)] + [(ends[:, s, 0], ends[:, s, 1]) for s in (0, 1)]
    for a, b in segments:
        for f in (0.3, 0.5, 0.7):
            pts.extend(a + f * (b - a))
    return np.array(pts)


def drawn_at(diff: np.ndarray, pixels: np.ndarray, radius: int = 4) -> np.ndarray:
    """For each (column, row), whether a pixel within ``radius`` differs from the empty scene."""
    hits = []
    for col, row in np.rint(pixels).astype(int):
        window = diff[max(row - radius, 0):row + radius + 1, max(col - radius, 0):col + radius + 1]
        hits.append(window.size > 0 and bool(window.any()))
    return np.array(hits)


@pytest.mark.browser
@pytest.mark.xdist_group("browser")
@pytest.mark.slow
def test_chromium_draws_the_robot_where_it_stands(model, t3, t3_page, tmp_path):
    """Thesis trajectory 3 in a real headless Chromium: the robot is drawn, first and after playing.

    Criterion: against a screenshot of the same stage without the robot, pixels change (max RGB
    difference > 0.1) within 4 px of every projected point on the arms, forearms and platform, and
    the changed pixels are a plausible share of the picture for a thin robot.
    """
    exe = chromium()
    started = time.monotonic()
    empty_page = tmp_path / "empty.html"
    viewer = offline_visualizer()
    view = view_point(model.params, robot_extent(model, t3_page[1].q))  # framed on the whole motion
    stage(viewer, model.params, robot_extent(model, t3_page[1].q))
    empty_page.write_text(scene_html(viewer), encoding="utf-8")
    played_page = tmp_path / "played.html"
    write_html(played_page, model, trajectory=t3, fps=FPS, play=True)

    empty = screenshot(exe, empty_page, tmp_path / "empty.png")
    first = screenshot(exe, t3_page[0], tmp_path / "first.png")
    played = screenshot(exe, played_page, tmp_path / "played.png")
    elapsed = time.monotonic() - started

    for pixels, pose in ((first, t3.start), (played, t3.end)):  # a played animation rests at its end
        diff = np.abs(pixels - empty).max(axis=2) > 0.1
        points = project(model.params, robot_points(model, pose), view)
        assert np.all((points >= 0) & (points < WINDOW)), "the robot must be in view"
        hits = drawn_at(diff, points)
        assert hits.all(), f"robot missing at {points[~hits]} (changed {diff.mean():.4f} of the pixels)"
        assert 0.03 < diff.mean() < 0.5, diff.mean()  # framed on the robot: a good share of the page
    moved = np.abs(played - first).max(axis=2) > 0.1
    assert moved.mean() > 0.002, "playing must move the robot"
    print(f"changed pixels: first {np.mean(np.abs(first - empty).max(axis=2) > 0.1):.4f}, "
          f"played {np.mean(np.abs(played - empty).max(axis=2) > 0.1):.4f}, moved {moved.mean():.4f}; "
          f"Chromium {elapsed:.1f} s")
    assert elapsed < 60.0


def render_pair(exe: str, model: DeltaModel, position: list[float], tmp_path: Path, name: str,
                **options) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Screenshots of the robot at ``position`` (no legend) and of the same stage without it, and the view."""
    viewer = offline_visualizer()
    scene = DeltaScene(model, viewer, **options)
    scene.show_position(position)
    page = tmp_path / f"{name}.html"
    page.write_text(scene_html(viewer), encoding="utf-8")  # no legend: only the scene's own pixels
    empty = offline_visualizer()
    q = configurations(model, position)
    stage(empty, model.params, robot_extent(model, q))
    empty_page = tmp_path / f"{name}_empty.html"
    empty_page.write_text(scene_html(empty), encoding="utf-8")
    return (screenshot(exe, page, tmp_path / f"{name}.png"), screenshot(exe, empty_page, tmp_path / f"{name}_e.png"),
            scene.view)


@pytest.mark.browser
@pytest.mark.xdist_group("browser")
@pytest.mark.slow
def test_chromium_shows_both_rods_of_every_forearm_and_the_robot_fills_the_view(model, tmp_path):
    """A pose in headless Chromium. Criteria (pixels differing from the empty stage by > 0.1 in some
    channel): within 2 px of the projected midpoint of each of the six rods (the rods are ≥ 8 px apart
    there, so each is seen on its own), and on ≥ 15 % of the page (the issue's share)."""
    exe = chromium()
    position = [0.1, 0.0, -0.6]
    shot, empty, view = render_pair(exe, model, position, tmp_path, "pose")
    diff = np.abs(shot - empty).max(axis=2) > 0.1
    theta = configurations(model, position)[0, model.leg_q[:, 0]]
    ends = rod_ends(model.params, theta[None], np.array([position]), MechanismStyle.for_robot(model.params))[0]
    middles = project(model.params, 0.5 * (ends[:, :, 0] + ends[:, :, 1]).reshape(-1, 3), view).reshape(3, 2, 2)
    assert np.all(np.linalg.norm(middles[:, 0] - middles[:, 1], axis=1) >= 8.0), middles
    hits = drawn_at(diff, middles.reshape(-1, 2), radius=2)
    assert hits.all(), f"rods missing at {middles.reshape(-1, 2)[~hits]}"
    print(f"robot covers {diff.mean():.3f} of the page")
    assert diff.mean() >= 0.15, diff.mean()


@pytest.mark.browser
@pytest.mark.xdist_group("browser")
@pytest.mark.slow
def test_chromium_workspace_overlay_changes_pixels_only_when_enabled(model, tmp_path):
    """Two renders without the overlay are the same picture; with it, pixels change, and only where the
    usable box and cylinder project (their corners' bounding rectangle, 3 px margin)."""
    from delta_pin.analysis.inscribed import largest_box

    exe = chromium()
    position = [0.0, 0.0, -0.6]
    plain, _, view = render_pair(exe, model, position, tmp_path, "plain")
    again, _, _ = render_pair(exe, model, position, tmp_path, "again")
    overlay, _, view_ws = render_pair(exe, model, position, tmp_path, "overlay", workspace=True)
    assert np.array_equal(plain, again)  # rendering is deterministic: a difference below is the overlay
    np.testing.assert_array_equal(view_ws[1], view[1])  # the overlay does not move the camera
    changed = np.abs(overlay - plain).max(axis=2) > 0.02
    assert changed.mean() > 0.01, changed.mean()
    box = largest_box(model.params)
    half = 0.5 * box.width_m
    corners = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (box.z_min_m, box.z_max_m)])
    px = project(model.params, corners, view)
    rows, cols = np.nonzero(changed)
    assert cols.min() >= px[:, 0].min() - 3 and cols.max() <= px[:, 0].max() + 3
    assert rows.min() >= px[:, 1].min() - 3 and rows.max() <= px[:, 1].max() + 3


# ---------------------------------------------------------------------------- live server
@linux_only
def test_live_server_listens_on_loopback_only_and_stops(server):
    assert server.url.startswith("http://127.0.0.1:") and server.zmq_url.startswith("tcp://127.0.0.1:")
    addresses = listening_addresses(server.pid)
    assert len(addresses) >= 2 and all(a.startswith("127.0.0.1:") for a in addresses), addresses
    with urllib.request.urlopen(server.url, timeout=10) as reply:  # the viewer page itself
        assert reply.status == 200 and b"main.min.js" in reply.read()
    pid = server.pid
    server.close()
    assert not server.running and wait_gone(pid, 5.0)
    assert not port_open(server.url)
    server.close()  # idempotent


@pytest.mark.slow
def test_live_scene_plays_in_real_time_and_the_server_keeps_it_closed(model, server):
    trajectory = line_trajectory(model.params, [0.2, 0.0, -0.55], [-0.2, 0.1, -0.65], 1.0, 10.0)
    scene = DeltaScene(model, server.visualizer(), frames=True)
    started = time.monotonic()
    recording = scene.play(trajectory, fps=FPS)
    elapsed = time.monotonic() - started
    duration = trajectory.profile.duration
    assert duration - 1e-3 <= elapsed < duration + 2.0
    assert np.allclose(recording.p[-1], trajectory.end)
    # meshcat's own static_html() of the live scene holds the last pose sent, loops closed
    html = scene.viewer.static_html()
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    commands = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    transforms = static_transforms(commands)
    tips = np.array([transforms[f"{VISUALS}/leg{i}_loop_a_0"][:3, 3] for i in (1, 2, 3)])
    assert np.allclose(transforms[f"{VISUALS}/platform_0"][:3, 3], trajectory.end, atol=1e-12)
    assert np.abs(tips - sockets(model, trajectory.end[None])[0]).max() <= 1e-9


@pytest.mark.slow
def test_a_server_that_stops_answering_raises_instead_of_hanging(model):
    srv = MeshcatServer(reply_timeout=0.5)
    try:
        viewer = srv.visualizer()
        os.kill(srv.pid, signal.SIGKILL)
        srv.process.wait(5)
        started = time.monotonic()
        with pytest.raises(ViewerServerError, match=r"did not answer within 0.5 s \(it exited"):
            DeltaScene(model, viewer)
        assert time.monotonic() - started < 5.0
        with pytest.raises(ViewerServerError, match="has exited"):
            srv.visualizer()
    finally:
        srv.close()


def test_fake_clock_playback_waits_for_each_frame(model):
    now = [0.0]
    waits = []

    def sleep(dt):
        waits.append(dt)
        now[0] += dt

    trajectory = line_trajectory(model.params, [0.0, 0.0, -0.5], [0.0, 0.0, -0.7], 0.5, 5.0)
    scene = DeltaScene(model, offline_visualizer())
    recording = scene.play(trajectory, fps=20.0, clock=lambda: now[0], sleep=sleep, speed=2.0)
    assert now[0] == pytest.approx(trajectory.profile.duration / 2.0)
    assert len(waits) == len(recording.t) - 1 and all(w > 0 for w in waits)
    with pytest.raises(InvalidParametersError, match="speed"):
        scene.play(trajectory, speed=0.0)


@linux_only
@pytest.mark.slow
def test_server_exits_when_its_parent_dies(tmp_path):
    """Killing the process that started the server (no chance to clean up) still stops the server."""
    script = ("import sys; sys.path.insert(0, sys.argv[1]); from delta_pin.viz.viewer import MeshcatServer; "
              "s = MeshcatServer(); print(s.pid, flush=True); import time; time.sleep(60)")
    parent = subprocess.Popen([sys.executable, "-c", script, str(ROOT)], stdout=subprocess.PIPE, text=True)
    pid = None
    try:
        pid = int(parent.stdout.readline())
        assert process_alive(pid)
        parent.kill()
        parent.wait(10)
        assert wait_gone(pid, 10.0), "the orphaned server must stop by itself"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
        if pid is not None and process_alive(pid):
            os.kill(pid, signal.SIGKILL)
        parent.stdout.close()


@linux_only
@pytest.mark.slow
def test_an_unclosed_server_stops_when_its_process_exits(tmp_path):
    """No exit hook: a process that ends normally without closing its server leaves no server behind
    (the server sees its parent gone within its 1 s watch period)."""
    script = ("import sys; sys.path.insert(0, sys.argv[1]); from delta_pin.viz.viewer import MeshcatServer; "
              "s = MeshcatServer(); print(s.pid, flush=True)")
    done = subprocess.run([sys.executable, "-c", script, str(ROOT)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    pid = int(done.stdout.split()[0])
    try:
        assert wait_gone(pid, 10.0), "the unclosed server must stop by itself"
    finally:
        if process_alive(pid):
            os.kill(pid, signal.SIGKILL)


# ---------------------------------------------------------------------------- command line
def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@linux_only
@pytest.mark.slow
def test_cli_live_no_wait_starts_and_stops_its_server(capsys):
    code, out, err = run(["view", "--trajectory", "3", "--frames", "--no-wait"], capsys)
    assert code == 0 and "Traceback" not in err
    assert re.fullmatch(r"http://127\.0\.0\.1:\d+/static/\n", out), out
    assert server_children(os.getpid()) == []
    assert not port_open(out.strip())


@linux_only
@pytest.mark.slow
def test_cli_live_pose_no_wait(capsys):
    code, out, _ = run(["view", "--position", "0.1", "0", "-0.6", "--no-wait"], capsys)
    assert code == 0 and out.startswith("http://127.0.0.1:")
    assert server_children(os.getpid()) == []


@linux_only
@pytest.mark.slow
def test_cli_ctrl_c_stops_the_viewer_and_its_server():
    """The live viewer repeats until Ctrl-C; SIGINT exits cleanly, with no traceback and no server left."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "delta_pin", "view", "--trajectory", "7"], cwd=ROOT, env=env,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        # a shell's background job may inherit an ignored SIGINT: give the child the default back
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    servers = []
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:"), url
        deadline = time.monotonic() + 30.0
        while not servers and time.monotonic() < deadline:
            servers = server_children(proc.pid)
            time.sleep(0.05)
        assert len(servers) == 1
        time.sleep(1.0)  # let it draw and play a little
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)  # generous: a loaded machine imports slowly
        assert proc.returncode in (0, 130), err
        assert "Traceback" not in err and "stopped" in err
        assert wait_gone(servers[0], 5.0) and not port_open(url)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        for pid in servers:
            if process_alive(pid):
                os.kill(pid, signal.SIGKILL)


@pytest.mark.skipif(not hasattr(signal, "SIGTERM") or os.name != "posix", reason="POSIX signals")
def test_cli_writes_html_for_a_line_and_a_pose(tmp_path, capsys):
    line = tmp_path / "line.html"
    code, out, err = run(["view", "--start", "0.2", "0", "-0.5", "--end", "-0.2", "0.1", "-0.7", "--vmax", "1",
                          "--amax", "10", "--fps", "20", "--html", str(line)], capsys)
    assert (code, out, err) == (0, "", "")
    tracks = animation_tracks(html_commands(line.read_text(encoding="utf-8")))
    times, p = tracks[f"{VISUALS}/platform_0"]["position"]
    assert tracks[f"{VISUALS}/platform_0"]["fps"] == 20.0
    assert np.allclose(p[0], [0.2, 0.0, -0.5]) and np.allclose(p[-1], [-0.2, 0.1, -0.7])
    assert np.all(np.diff(times) <= 1.0 + 1e-9)  # one key per frame at most 1/20 s apart
    pose = tmp_path / "pose.html"
    code, _, _ = run(["view", "--html", str(pose), "--set", "L1=0.6"], capsys)
    commands = html_commands(pose.read_text(encoding="utf-8"))
    assert code == 0 and not any(c["type"] == "set_animation" for c in commands)
    platform = static_transforms(commands)[f"{VISUALS}/platform_0"][:3, 3]
    robot = DeltaParams().replace(L1=0.6)  # another L1: its own box (README "Workspace"), z from −1.48 m to 0
    assert np.allclose(platform, [0.0, 0.0, 0.5 * (robot.z_min + robot.z_max)])  # default: the workspace box centre


def test_cli_workspace_and_torque_colours(tmp_path, capsys):
    page = tmp_path / "t1.html"
    code, out, err = run(["view", "--trajectory", "1", "--workspace", "--torque-colors", "--html", str(page)], capsys)
    assert (code, out, err) == (0, "", "")
    html = page.read_text(encoding="utf-8")
    commands = html_commands(html)
    assert any(c["type"] == "set_object" and c["path"] == f"/meshcat/{WORKSPACE_NODE}/box" for c in commands)
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    colour_tracks = [t for e in anim["animations"] for t in e["clip"]["tracks"] if t["type"] == "color"]
    assert len(colour_tracks) == 3  # one per arm
    for words in ("usable box", "usable cylinder", "arm colour: motor torque", "platform path"):
        assert words in html
    plain = tmp_path / "plain.html"
    assert run(["view", "--trajectory", "1", "--html", str(plain)], capsys)[0] == 0
    plain_commands = html_commands(plain.read_text(encoding="utf-8"))
    assert not any(c["path"].startswith(f"/meshcat/{WORKSPACE_NODE}") for c in plain_commands)
    (anim,) = [c for c in plain_commands if c["type"] == "set_animation"]
    assert not any(t["type"] == "color" for e in anim["animations"] for t in e["clip"]["tracks"])


@pytest.mark.parametrize(
    "argv, fragments",
    [
        (["--position", "0", "0", "-0.6", "--trajectory", "3"], ["choose one of", "--position and --trajectory"]),
        (["--trajectory", "3", "--start", "0", "0", "-0.6"], ["choose one of", "--trajectory and --start"]),
        (["--start", "0", "0", "-0.6", "--end", "0.1", "0", "-0.6", "--vmax", "1"], ["missing --amax"]),
        (["--vmax", "1", "--amax", "2"], ["missing --start, --end"]),
        (["--position", "0", "0", "-0.1", "--html", "x.html"], ["out of reach of leg", "(0, 0, -0.1)"]),
        (["--position", "0", "0", "-0.1"], ["out of reach of leg"]),
        (["--trajectory", "9", "--html", "x.html"], ["trajectory 9", "available: 1, 2, 3"]),
        (["--trajectory", "3", "--fps", "0", "--html", "x.html"], ["--fps must lie in (0, 1000] frames/s", "got 0"]),
        (["--start", "0", "0", "-0.6", "--end", "0", "0", "-0.6", "--vmax", "1", "--amax", "2", "--html", "x.html"],
         ["zero-length path"]),
        (["--start", "0", "0", "-0.6", "--end", "0.1", "0", "-0.6", "--vmax", "-1", "--amax", "2",
          "--html", "x.html"], ["vmax must be > 0 m/s, got -1.0"]),
        (["--trajectory", "3", "--html", "x.html", "--no-wait"], ["--no-wait and --open are for the live viewer"]),
        (["--position", "0", "0"], ["expected 3 arguments"]),
        (["--set", "L2=-1", "--html", "x.html"], ["L2 must lie in [0.0001, 100] m"]),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(argv, fragments, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(["view", *argv], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert not (tmp_path / "x.html").exists()


def test_cli_unwritable_html_is_a_usage_error(tmp_path, capsys):
    code, _, err = run(["view", "--html", str(tmp_path / "missing" / "x.html")], capsys)
    assert code == 2 and err.count("\n") == 1 and "no such directory" in err


def test_importing_the_package_does_not_import_meshcat():
    done = subprocess.run([sys.executable, "-c", "import sys, delta_pin, delta_pin.viz.viewer; "
                           "print(any(m.startswith(('meshcat', 'pinocchio.visualize')) for m in sys.modules))"],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "False", done.stderr



def test_nice_ceiling_is_round_and_close():
    for x in (0.013, 0.9, 1.0, 1.01, 7.3, 90.8, 214.8, 999.0, 1e6 + 1):
        c = nice_ceiling(x)
        mantissa = c / 10.0 ** math.floor(math.log10(c) + 1e-12)
        assert x <= c <= 1.25 * x and round(mantissa, 9) in (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0), (x, c)
    assert nice_ceiling(0.0) == nice_ceiling(float("nan")) == 1.0
