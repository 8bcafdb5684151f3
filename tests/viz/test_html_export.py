"""Offline scenes as one self-contained HTML file: exactly one pose or motion, no remote reference, drawn by
a real headless Chromium where the robot stands; and ``delta-pin view --html``."""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import DevToolsChromium, chromium
from viewer_helpers import FPS, VISUALS, WINDOW, animation_tracks, html_commands, project, run, static_transforms

from delta_pin import DeltaModel, DeltaParams, InvalidParametersError, UnreachableError, elbow_positions, leg_axes
from delta_pin.viz.frame_sampling import configurations
from delta_pin.viz.html_export import offline_visualizer, scene_html, write_html
from delta_pin.viz.mechanism import MechanismStyle, rod_ends
from delta_pin.viz.scene import WORKSPACE_NODE, DeltaScene
from delta_pin.viz.staging import robot_extent, stage, view_point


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
#: The page drawn once more and two frames presented; with ``true`` first, its animation stopped at its end (a
#: played animation rests there).
DRAWN = """(async (atEnd) => {
  const animator = window.viewer.animator;
  if (atEnd) { animator.pause(); animator.seek(animator.duration); }
  window.viewer.render();
  await new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)));
  return true;
})(%s)"""


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module's renders (each opens its page anew): starting one costs about 1.5 s, a
    page about 3 s."""
    chromium()  # skips (fails on CI) without Chromium
    with DevToolsChromium(WINDOW, timeout=30.0) as b:
        yield b


def screenshot(browser: DevToolsChromium, page: Path, out: Path, at_end: bool = False) -> np.ndarray:
    """Render ``page`` in headless Chromium (software WebGL, no network) and return its RGB pixels, also written
    to ``out``. Driven over DevTools (``helpers.DevToolsChromium``), the picture taken once the page is drawn (at its
    animation's end with ``at_end``): a ``--virtual-time-budget`` can wait forever on a page whose animation plays."""
    import matplotlib.image

    browser.open(page.resolve().as_uri())
    assert browser.evaluate(DRAWN % ("true" if at_end else "false")) is True
    pixels = browser.screenshot()
    matplotlib.image.imsave(str(out), pixels)
    assert pixels.shape == (WINDOW[1], WINDOW[0], 3)
    return pixels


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
def test_chromium_draws_the_robot_where_it_stands(model, t3, t3_page, tmp_path, browser):
    """Thesis trajectory 3 in a real headless Chromium: the robot is drawn, first and after playing.

    Criterion: against a screenshot of the same stage without the robot, pixels change (max RGB
    difference > 0.1) within 4 px of every projected point on the arms, forearms and platform, and
    the changed pixels are a plausible share of the picture for a thin robot.
    """
    started = time.monotonic()
    empty_page = tmp_path / "empty.html"
    viewer = offline_visualizer()
    view = view_point(model.params, robot_extent(model, t3_page[1].q))  # framed on the whole motion
    stage(viewer, model.params, robot_extent(model, t3_page[1].q))
    empty_page.write_text(scene_html(viewer), encoding="utf-8")
    played_page = tmp_path / "played.html"
    write_html(played_page, model, trajectory=t3, fps=FPS, play=True)

    empty = screenshot(browser, empty_page, tmp_path / "empty.png")
    first = screenshot(browser, t3_page[0], tmp_path / "first.png")
    played = screenshot(browser, played_page, tmp_path / "played.png", at_end=True)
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


def render_pair(browser: DevToolsChromium, model: DeltaModel, position: list[float], tmp_path: Path, name: str,
                empty: bool = True, **options) -> tuple[np.ndarray, np.ndarray | None, tuple[np.ndarray, np.ndarray]]:
    """Screenshots of the robot at ``position`` (no legend) and, with ``empty``, of the same stage without it (else
    None), and the view."""
    viewer = offline_visualizer()
    scene = DeltaScene(model, viewer, **options)
    scene.show_position(position)
    page = tmp_path / f"{name}.html"
    page.write_text(scene_html(viewer), encoding="utf-8")  # no legend: only the scene's own pixels
    shot = screenshot(browser, page, tmp_path / f"{name}.png")
    if not empty:
        return shot, None, scene.view
    stage_only = offline_visualizer()
    q = configurations(model, position)
    stage(stage_only, model.params, robot_extent(model, q))
    empty_page = tmp_path / f"{name}_empty.html"
    empty_page.write_text(scene_html(stage_only), encoding="utf-8")
    return shot, screenshot(browser, empty_page, tmp_path / f"{name}_e.png"), scene.view


@pytest.mark.browser
@pytest.mark.xdist_group("browser")
@pytest.mark.slow
def test_chromium_shows_both_rods_of_every_forearm_and_the_robot_fills_the_view(model, tmp_path, browser):
    """A pose in headless Chromium. Criteria (pixels differing from the empty stage by > 0.1 in some
    channel): within 2 px of the projected midpoint of each of the six rods (the rods are ≥ 8 px apart
    there, so each is seen on its own), and on ≥ 15 % of the page (the issue's share)."""
    position = [0.1, 0.0, -0.6]
    shot, empty, view = render_pair(browser, model, position, tmp_path, "pose")
    assert empty is not None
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
def test_chromium_workspace_overlay_changes_pixels_only_when_enabled(model, tmp_path, browser):
    """Two renders without the overlay are the same picture; with it, pixels change, and only where the
    usable box and cylinder project (their corners' bounding rectangle, 3 px margin)."""
    from delta_pin.analysis.inscribed import largest_box

    position = [0.0, 0.0, -0.6]
    plain, _, view = render_pair(browser, model, position, tmp_path, "plain", empty=False)
    again, _, _ = render_pair(browser, model, position, tmp_path, "again", empty=False)
    overlay, _, view_ws = render_pair(browser, model, position, tmp_path, "overlay", empty=False, workspace=True)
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


# ---------------------------------------------------------------------------- command line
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
    robot = DeltaParams().replace(L1=0.6)  # another L1: its own box (docs/guide/workspace.md), z from −1.48 m to 0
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
