"""The line's figures and its animation: files written; the animation drawn by a real headless Chromium with every
robot and the products visible."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers import DevToolsChromium

from delta_pin.line.description import Line
from delta_pin.line.durations import DurationTable
from delta_pin.line.results import LineResult
from delta_pin.line.simulate import simulate_line
from delta_pin.line.sweep import SweepPoint
from delta_pin.viz.line_plots import gantt_figure, line_html, robot_platform, sweep_figure, tolerance_figure


@pytest.fixture(scope="module")
def run() -> tuple[Line, LineResult]:
    line = Line()
    line = line.replace(stream=dataclasses.replace(line.stream, count=40, rate_per_min=400.0))
    table = DurationTable.constant(0.18, 0.25, 0.5, (-0.38, 0.36))
    return line, simulate_line(line, [table] * 3)


def test_figures_are_written(run: tuple[Line, LineResult], tmp_path: Path) -> None:
    _, res = run
    for name, draw in (("g.png", lambda p: gantt_figure(res, p)),
                       ("s.svg", lambda p: sweep_figure([SweepPoint(r, 1, "share", 0.1 * r / 300, 0.0, r, (0.5,), 1.0)
                                                         for r in (100.0, 200.0, 300.0)], p)),
                       ("t.png", lambda p: tolerance_figure([(0.005, 0.002, 0.04), (0.005, 0.004, 0.45)], p))):
        assert draw(tmp_path / name).stat().st_size > 5000


def test_platform_follows_the_picks(run: tuple[Line, LineResult]) -> None:
    line, res = run
    a = next(x for x in res.attempts if x.robot == 0)
    p = robot_platform(line, res, 0, np.array([a.launch - 1e-3 if a.launch > 1e-3 else 0.0, a.pick + 1e-9]))
    # at the pick instant the platform is at the gripper's point on the belt (robot frame)
    assert np.allclose(p[1], [line.belt.centre_x + a.gripper_u, a.gripper_y, line.belt.z], atol=1e-6)


WINDOW = (1000, 700)  # CSS px
ANSWER_S = 30.0
"""The longest a DevTools answer may take [s]: the slowest (the first page's load) took 1.3 s on a 2-core machine
shared with other work, 1.6 s beside a busy loop and 3.3 s beside three; a page that never gets ready fails after
this instead of hanging."""

# the page's animation stopped at its end (the run's last animated instant), the scene drawn once more, and two
# frames presented; the animation's length [s] back
AT_THE_END = """(async () => {
  const animator = window.viewer.animator;
  animator.pause();
  animator.seek(animator.duration);
  window.viewer.render();
  await new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)));
  return animator.duration;
})()"""


def _screenshot(browser: DevToolsChromium, page: Path, span: float) -> np.ndarray:
    """``page`` in ``browser`` at the end of its animation of ``span`` [s], RGB in [0, 1]. The picture is taken
    when the page is at that instant (set, not waited for: the same picture however loaded the machine is), so
    that neither the page's clock nor a virtual-time budget decides what it shows."""
    browser.open(page.resolve().as_uri())
    duration = browser.evaluate(AT_THE_END)
    assert duration == pytest.approx(span), duration  # the page holds the run's animation, all of it
    return browser.screenshot()


def _colours(pixels: np.ndarray) -> tuple[int, int]:
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    orange = (r > 0.6) & (g > 0.2) & (g < 0.6) & (b < 0.3)  # the arms (0xED7519, shaded)
    green = (g > r + 0.15) & (g > b + 0.15)  # the picked products (0x2CA02C)
    return int(orange.sum()), int(green.sum())


@pytest.mark.browser
@pytest.mark.xdist_group("browser")
@pytest.mark.slow
def test_chromium_draws_every_robot_and_the_products(run: tuple[Line, LineResult], tmp_path: Path) -> None:
    """The animation in headless Chromium at its end, against the same scene with only its first robot drawn: the
    nearest robot alone shows the arms' orange, and the two farther ones add at least a quarter to it (measured:
    60 %; they are smaller, farther from the camera, and partly behind the first); the products' green shows.

    Chromium is driven over DevTools and the page set to its animation's end before the picture, not given a
    ``--virtual-time-budget``: with the page's requestAnimationFrame loop rendering, that budget never expired on
    one run in eight here (the render waited out its timeout); the pictures taken now are the same pixels as those
    of the runs whose budget did expire."""
    line, res = run
    with DevToolsChromium(WINDOW, timeout=ANSWER_S) as browser:
        three = _colours(_screenshot(browser, line_html(line, res, tmp_path / "line.html", span=2.0), 2.0))
        first = _colours(_screenshot(browser, line_html(line, res, tmp_path / "1.html", span=2.0, robots=[0]), 2.0))
    assert first[0] > 100
    assert three[0] > 1.25 * first[0]
    assert three[1] > 20
