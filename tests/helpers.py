"""Shared test helpers: the thesis robot, hypothesis strategies, a conditioning filter, held-out robots, the
command line's promise for a bad input (:func:`refused`).

Imported by the test modules (``from helpers import …``); ``conftest.py`` keeps only fixtures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from hypothesis import strategies as st

from delta_pin import CycleTask, DeltaParams, MotorParams, forward_kinematics, passive_angles

THESIS = DeltaParams()
REPO_ROOT = Path(__file__).resolve().parent.parent  # the repository: README.md, scripts/, docs/


@st.composite
def geometries(draw) -> DeltaParams:
    """Random valid rotary-delta geometries around realistic proportions (SI)."""
    l1 = draw(st.floats(0.15, 1.0))
    l2 = draw(st.floats(1.2, 2.5)) * l1
    ra = draw(st.floats(0.1, 0.5)) * l1
    rb = draw(st.floats(0.05, 0.9)) * ra
    return THESIS.replace(L1=l1, L2=l2, RA=ra, RB=rb)


def well_conditioned(params: DeltaParams, theta: np.ndarray) -> bool:
    """Motor angles whose FK exists and whose legs stay away from singularities.

    Round-trip tolerances of 1e-12 only make sense where the IK/FK maps are well conditioned:
    passive angles inside the thesis's joint limits, with a margin.
    """
    try:
        p = forward_kinematics(params, theta)
    except Exception:
        return False
    t2, t3 = passive_angles(params, p, theta)
    return bool(np.all((t2 > np.radians(20)) & (t2 < np.radians(160)) & (t3 > np.radians(55)) & (t3 < np.radians(125))))


motor_angles = st.tuples(*[st.floats(-np.radians(60), np.radians(85))] * 3).map(np.array)


def asymmetric_robot() -> DeltaParams:
    """The shipped illustrative asymmetric robot (``data/robots/asymmetric_example.toml``): legs ±5 mm,
    azimuths ±1°, encoder offsets ~0.5°, non-zero friction."""
    from importlib import resources

    return DeltaParams.from_toml(str(resources.files("delta_pin").joinpath("data/robots/asymmetric_example.toml")))


@st.composite
def asymmetric_geometries(draw) -> DeltaParams:
    """Random asymmetric robots: a random symmetric geometry (:func:`geometries`) with every leg's L1, L2,
    RA, RB off by up to ±2 % of L1 (±12 mm on the thesis robot; at most ±40 % of the nominal, within the
    factor 2 DeltaParams requires), azimuths off by up to ±2°, encoder offsets up to ±1°."""
    base = draw(geometries())
    dev = st.floats(-0.02, 0.02)
    values = {}
    for name in ("L1", "L2", "RA", "RB"):
        cap = 0.4 * getattr(base, name)
        values[f"d{name}"] = tuple(float(np.clip(draw(dev) * base.L1, -cap, cap)) for _ in range(3))
    values["motor_azimuths"] = tuple(a + np.radians(draw(st.floats(-2.0, 2.0))) for a in base.motor_azimuths)
    values["encoder_offsets"] = tuple(np.radians(draw(st.floats(-1.0, 1.0))) for _ in range(3))
    return base.replace(**values)


# ---------------------------------------------------------------------------- held-out robots
@dataclass(frozen=True)
class HeldOutRobot:
    """A rotary delta that is not the thesis's, given by its geometry and masses only: every workspace limit
    of ``delta_pin.derived_limits.ROBOT_LIMITS`` is derived from it (README "Workspace"). Masses are plausible
    guesses for its size, not data of any product.

    Attributes:
        name: a label (also the pytest id); params: the robot; payload: the product it picks [kg];
        source: where the geometry comes from.
    """

    name: str
    params: DeltaParams
    payload: float
    source: str

    @property
    def size(self) -> float:
        """L1 + L2 [m]: the length every tolerance and grid of these tests scales with."""
        return self.params.L1 + self.params.L2

    @property
    def cell_m(self) -> float:
        """Cartesian resolution for its volume and cylinder [m]: size/60 (2.5 cm on the thesis robot's 1.5 m)."""
        return self.size / 60.0

    def axis_interval(self) -> tuple[float, float]:
        """The z range [m] of the effective workspace on the robot's axis (400 samples over the box's z)."""
        from delta_pin.workspace_limits import effective_mask

        p = self.params
        z = np.linspace(p.z_min, p.z_max, 400)
        inside = effective_mask(p, np.column_stack([np.zeros_like(z), np.zeros_like(z), z]))
        return float(z[inside].min()), float(z[inside].max())

    def task(self) -> CycleTask:
        """A pick-and-place cycle scaled to the robot: 0.2·size across x through the axis at the middle of the
        axis's effective range, lift 0.02·size (the thesis's standard cycle, 305 mm and 25 mm on 1.5 m), the
        payload from pick to place."""
        z0, z1 = self.axis_interval()
        half, z = 0.1 * self.size, 0.5 * (z0 + z1)
        return CycleTask(pick=(-half, 0.0, z), place=(half, 0.0, z), height=0.02 * self.size, payload=self.payload)


HELD_OUT_ROBOTS = (
    HeldOutRobot("irb360", THESIS.replace(L1=0.524, L2=1.244, RA=0.1637, RB=0.0439, m1=1.6, m2=0.25, mp=0.5), 1.0,
                 "ABB IRB 360-1/1600-sized (Williams's published dimensions); carbon-fibre arms"),
    HeldOutRobot("desktop", THESIS.replace(L1=0.10, L2=0.24, RA=0.06, RB=0.025, m1=0.05, m2=0.01, mp=0.05), 0.05,
                 "a 10 cm desktop delta, printed arms and rods"),
    HeldOutRobot("large", THESIS.replace(L1=1.0, L2=2.0, RA=0.35, RB=0.10, m1=8.0, m2=1.5, mp=4.0), 10.0,
                 "a 1 m-arm palletizing delta, aluminium arms"),
    HeldOutRobot("short_forearm", THESIS.replace(L1=0.5, L2=0.4, RA=0.2, RB=0.05, m1=1.5, m2=0.3, mp=0.5), 0.5,
                 "L2 < L1 (the issue's near-singular geometry of item 3)"),
)
"""Four robots that are not the thesis's: IRB 360-sized, desktop (L1 0.1 m), large (L1 1 m), L2 < L1."""

#: The example motor's arm-side no-load speed on the thesis robot's L1 (17.45 rad/s on 0.62 m) [rad/s, m].
_EXAMPLE_ARM_SPEED, _EXAMPLE_L1 = 17.45, 0.62


def sized_motor(robot: HeldOutRobot, headroom: float = 8.0, gear_ratio: float = 30.0) -> MotorParams:
    """An illustrative servo + gearbox sized for ``robot`` (not a product), derived from its holding torque.

    * peak torque at the arm: ``headroom`` × the largest torque holding the platform and the payload at rest at
      the task's pick, place and lift apex (the example motor gives the thesis robot about 10×); continuous:
      a third of it, as the example's;
    * no-load arm speed: the example's 17.45 rad/s scaled by √(0.62 m / L1) (Froude similarity: under the same
      gravity a robot k times larger moves k^½ times slower);
    * reflected rotor inertia 0.2 × the lumped arm inertia (the example's 0.117 on 0.536 kg·m²); motor constant
      the example's 0.35 N·m/√W scaled by (τ_peak/7.16 N·m)^¾, the rough catalogue trend.
    """
    from delta_pin import joint_motion, torques

    p, task = robot.params, robot.task()
    top = np.add(task.pick, [0.0, 0.0, task.height])
    points = np.array([task.pick, task.place, top])
    hold = float(np.max(np.abs(torques(p.replace(payload=p.payload + robot.payload), joint_motion(p, points),
                                       "pinocchio", "lumped"))))
    peak = headroom * hold / gear_ratio
    speed = _EXAMPLE_ARM_SPEED * math.sqrt(_EXAMPLE_L1 / p.L1) * gear_ratio
    return MotorParams(peak_torque=peak, continuous_torque=peak / 3.0, no_load_speed=speed,
                       motor_constant=0.35 * (peak / 7.16) ** 0.75, gear_ratio=gear_ratio,
                       rotor_inertia=0.2 * p.lumped_arm_inertia / gear_ratio**2, name=f"sized for {robot.name}")


def fk_jacobian_differences(params: DeltaParams, theta: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """∂p/∂θ (3, 3) [m/rad] of forward kinematics by central differences with step ``h`` [rad]: an independent
    Jacobian (truncation O(h²) ≈ 1e-12 relative, rounding O(ε/h) ≈ 1e-10 relative at the default step)."""
    return np.column_stack([(forward_kinematics(params, theta + h * e) - forward_kinematics(params, theta - h * e))
                            / (2 * h) for e in np.eye(3)])


def assert_barrier_derivatives(problem, x: np.ndarray, weight: float) -> np.ndarray:
    """A barrier problem's gradient and tridiagonal Hessian (diagonal and first off-diagonal) at ``x`` against
    central differences of its value and gradient (step 1e-6·x_j) at the interior points: 1e-6 relative, the
    O(h²) truncation and O(ε/h) rounding of that step. Returns the differenced Hessian's interior block."""
    n = len(x)
    grad, diag, off = problem.derivatives(x, weight)
    hess, fd = np.zeros((n, n)), np.zeros(n)
    for j in range(1, n - 1):
        h = 1e-6 * x[j]
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        hess[:, j] = (problem.derivatives(xp, weight)[0] - problem.derivatives(xm, weight)[0]) / (2 * h)
        fd[j] = (problem.value(xp, weight) - problem.value(xm, weight)) / (2 * h)
    assert np.max(np.abs(fd - grad)[1:-1]) <= 1e-6 * np.max(np.abs(grad))
    inner = hess[1:-1, 1:-1]
    np.testing.assert_allclose(np.diag(inner), diag[1:-1], rtol=1e-6)
    np.testing.assert_allclose(np.diag(inner, 1), off[1:-1], rtol=1e-6, atol=1e-9 * np.abs(off).max())
    return inner


def resampled_law(robot: DeltaParams, motor, path, law) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A timed path resampled at ten instants of every interval of ``law``, each instant's stencil inside its
    interval (the law is smooth there): the jerk norm (M,) [m/s³] and the rate (M, 3) [N·m/s] of the torques less
    their Coulomb step c_f·sign θ̇ (no timing can ramp that step) by fourth-order central differences in time
    (step 1e-4·Δt), the torques (M, 3) [N·m, Pinocchio, lumped] and the motor's available torques (M, 3) [N·m]."""
    from delta_pin.dynamics import torques
    from delta_pin.kinematics import joint_motion

    n = len(law.s) - 1
    idx = np.repeat(np.arange(n), 10)
    dt = law.dt[idx]
    tau0 = (np.tile(np.arange(10), n) + 0.5) / 10 * dt
    eps = 1e-4 * dt

    def motion(tau):
        s, sd, sdd = law.local(idx, tau)
        p, dp, ddp = path.evaluate(s)
        return joint_motion(robot, p, dp * sd[:, None], dp * sdd[:, None] + ddp * (sd**2)[:, None])

    def smooth_torque(tau):
        m = motion(tau)
        return torques(robot, m, "pinocchio", "lumped") - np.asarray(robot.coulomb_friction) * np.sign(m.theta_dot)

    def derivative(f):
        e = eps[:, None]
        return (f(tau0 - 2 * eps) - 8 * f(tau0 - eps) + 8 * f(tau0 + eps) - f(tau0 + 2 * eps)) / (12 * e)

    m = motion(tau0)
    return (np.linalg.norm(derivative(lambda t: motion(t).a), axis=1), derivative(smooth_torque),
            torques(robot, m, "pinocchio", "lumped"), motor.available_torque(m.theta_dot))


# ---------------------------------------------------------------------------- the command line's promise
def tree(directory: Path) -> dict[str, bytes | None]:
    """Every entry below ``directory``: a file's relative path → its bytes, a directory's → None."""
    return {str(p.relative_to(directory)): None if p.is_dir() else p.read_bytes() for p in directory.rglob("*")}


def refused(argv: list[str], cwd: Path, capsys, *fragments: str, state=tree) -> str:
    """Run ``argv`` in-process; assert the promise for a bad input (exit 2, one line on stderr holding each of
    ``fragments``, no traceback, nothing below ``cwd`` made, changed or removed: ``state(cwd)`` the same before
    and after) and return the line."""
    from delta_pin.cli import main

    before = state(cwd)
    code = main(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code == 2, (argv, out, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    after = state(cwd)
    assert after == before, f"{argv} changed {sorted(set(after) ^ set(before)) or 'a file'}"
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def ran(argv: list[str], capsys) -> tuple[str, str]:
    """Run ``argv`` in-process, assert it succeeded, and return its stdout and stderr."""
    from delta_pin.cli import main

    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, err
    return out, err


DOCS = REPO_ROOT / "docs"
#: What the documentation build generates under docs/ (the HTML, sphinx-gallery's tutorials): not pages of the
#: repository, so no test reads them.
GENERATED_DOCS = ("_build", "tutorials")


def setup_commands() -> list[str]:
    """The README's two set-up commands (the bash blocks of its "Set-up: two commands" section): the main job's
    install-and-run, then the tests'."""
    import re

    text = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Set-up: two commands", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.+?)\n```", section)


def doc_pages() -> list[Path]:
    """The README and every Markdown page of the documentation site (``docs/**/*.md``, generated ones left out)."""
    pages = [p for p in sorted(DOCS.rglob("*.md")) if p.relative_to(DOCS).parts[0] not in GENERATED_DOCS]
    return [REPO_ROOT / "README.md", *pages]


def doc_page(path: str) -> str:
    """The text of a documentation page, named from the repository root (``"docs/guide/cycles.md"``)."""
    return (REPO_ROOT / path).read_text(encoding="utf-8")


def machine_tool(names: tuple[str, ...], install: str) -> str:
    """The path of the first of ``names`` on PATH (a program the test command installs with apt, e.g. Chromium):
    without it the calling test skips, saying how to install it (``install``), and on CI (``CI`` set) it fails, since
    there the test command has installed it and a skip would pass a check that never ran."""
    import os
    import shutil

    import pytest

    for name in names:
        if (exe := shutil.which(name)) is not None:
            return exe
    message = f"{names[0]} not found ({install})"
    if os.environ.get("CI"):
        pytest.fail(message)
    pytest.skip(message)


def chromium() -> str:
    """Debian's headless-capable Chromium, for the tests that render HTML (see :func:`machine_tool`)."""
    return machine_tool(("chromium", "chromium-browser"), "install Debian's chromium: apt-get install -y chromium")


_PLACE_FDS = "import os, sys; os.dup2(int(sys.argv[1]), 3); os.dup2(int(sys.argv[2]), 4); " \
             "os.close(int(sys.argv[1])); os.close(int(sys.argv[2])); os.execv(sys.argv[3], sys.argv[3:])"


class DevToolsChromium:
    """Headless :func:`chromium` with software WebGL and no network, driven over the DevTools protocol on a pipe
    (``--remote-debugging-pipe``: commands on the child's fd 3, answers on its fd 4, each a JSON message ended by a
    NUL byte, as ``tests/docs/test_site.py`` drives it); one page of ``size`` (width, height) CSS px.

    Nothing waits on the page's own clock (no ``--virtual-time-budget``, which never expires on some runs of a page
    whose ``requestAnimationFrame`` loop keeps rendering): the test says when the page is ready (:meth:`evaluate`)
    and then takes the picture. Every answer is awaited at most ``timeout`` s of real time, after which
    ``TimeoutError``: a page that never answers fails in seconds instead of hanging. A context manager."""

    def __init__(self, size: tuple[int, int], timeout: float = 30.0, loopback: bool = False):
        import fcntl
        import os
        import subprocess
        import sys
        import tempfile

        self.size, self.timeout = size, timeout
        self._profile = tempfile.TemporaryDirectory()
        to_child, self._to_chrome = os.pipe()
        self._from_chrome, from_child = os.pipe()
        # the child's ends, moved above 3 and 4, are put at 3 and 4 by a small Python that then becomes Chromium (no
        # preexec_fn, which is unsafe when the test process runs threads)
        high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_child, from_child)]
        for fd in (to_child, from_child):
            os.close(fd)
        cmd = [chromium(), "--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
               "--disable-gpu", "--remote-debugging-pipe", "--no-first-run", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--disable-extensions", "--disable-dev-shm-usage",
               # any host fails to resolve (but this machine with ``loopback``, for a page served here)
               "--hide-scrollbars", "--mute-audio",
               "--host-resolver-rules=MAP * ~NOTFOUND" + (", EXCLUDE 127.0.0.1" if loopback else ""),
               f"--user-data-dir={self._profile.name}", f"--window-size={size[0]},{size[1]}", "about:blank"]
        self.process = subprocess.Popen([sys.executable, "-c", _PLACE_FDS, *map(str, high), *cmd],
                                        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, pass_fds=tuple(high))
        for fd in high:
            os.close(fd)
        self._buffer = b""
        self._next_id = 0
        self._closed = False
        self.events: list[dict] = []
        try:
            target = self.call("Target.createTarget", url="about:blank")["targetId"]
            self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
            for domain in ("Page", "Runtime"):
                self.call(f"{domain}.enable", session=True)
            self.call("Emulation.setDeviceMetricsOverride", session=True, width=size[0], height=size[1],
                      deviceScaleFactor=1, mobile=False)
        except BaseException:
            self.close()
            raise

    def __enter__(self) -> DevToolsChromium:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _read(self, deadline: float) -> dict:
        import json
        import os
        import select
        import time

        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            # select, not a bare read: a read blocks for as long as Chromium stays silent
            if left <= 0.0 or not select.select([self._from_chrome], [], [], left)[0]:
                raise TimeoutError(f"Chromium did not answer within {self.timeout:g} s")
            chunk = os.read(self._from_chrome, 1 << 16)
            if not chunk:
                raise RuntimeError("Chromium closed the pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, session: bool = False, **params: object) -> dict:
        """One DevTools command (``session``: to the page); its result. The events read meanwhile are kept."""
        import json
        import os
        import time

        self._next_id += 1
        message: dict = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        os.write(self._to_chrome, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def open(self, url: str) -> None:
        """Navigate to ``url`` and wait for its load event."""
        import time

        self.events.clear()
        self.call("Page.navigate", session=True, url=url)
        deadline = time.monotonic() + self.timeout
        while not any(e.get("method") == "Page.loadEventFired" for e in self.events):
            self.events.append(self._read(deadline))

    def evaluate(self, expression: str) -> object:
        """The value of a JavaScript expression in the page (a promise is awaited)."""
        result = self.call("Runtime.evaluate", session=True, expression=expression, returnByValue=True,
                           awaitPromise=True)
        if "exceptionDetails" in result:
            raise RuntimeError(result["exceptionDetails"])
        return result["result"].get("value")

    def png(self, full_page: bool = False, max_height: int = 16000) -> bytes:
        """The page's viewport as PNG bytes; ``full_page``: the whole page, up to ``max_height`` CSS px, at the
        viewport's width."""
        import base64

        clip = {}
        if full_page:
            height = self.call("Page.getLayoutMetrics", session=True)["cssContentSize"]["height"]
            clip = {"clip": {"x": 0, "y": 0, "width": self.size[0], "height": min(height, max_height), "scale": 1},
                    "captureBeyondViewport": True}
        return base64.b64decode(self.call("Page.captureScreenshot", session=True, format="png", **clip)["data"])

    def screenshot(self, full_page: bool = False) -> np.ndarray:
        """The page's viewport (``full_page``: the whole page) as RGB pixels (height, width, 3) in [0, 1]."""
        import io

        import matplotlib.image

        return matplotlib.image.imread(io.BytesIO(self.png(full_page)), format="png")[..., :3]

    def close(self) -> None:
        import contextlib
        import os
        import subprocess

        if self._closed:  # its descriptors' numbers may belong to other files by now
            return
        self._closed = True
        with contextlib.suppress(RuntimeError, TimeoutError, OSError):  # it may be gone already
            self.timeout = min(self.timeout, 10.0)
            self.call("Browser.close")
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        for fd in (self._to_chrome, self._from_chrome):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._profile.cleanup()


_LIBRARY: dict[tuple[str, str], object] = {}
_ONCE: dict[tuple[str, str, str], object] = {}
PROGRESS = ("progress", "on_iteration")
"""The planner's progress callbacks: not part of a cycle's key (a repeat calls none of them)."""


def _library(module, name: str):
    """The library's own ``module.name`` as first seen in this process: the function to call once a test has
    patched the name with its once-per-process stand-in."""
    return _LIBRARY.setdefault((module.__name__, name), getattr(module, name))


def _by_value(value: object) -> object:
    """A call argument as its cache key sees it: arrays and tuples or lists of numbers by their float values (a
    point given as a tuple or as an array is one point), anything else by its repr."""
    import numbers

    if isinstance(value, np.ndarray) or (isinstance(value, (tuple, list)) and value
                                         and all(isinstance(v, numbers.Real) for v in value)):
        return np.asarray(value, dtype=float).tolist()
    return value


def _once(solve, args: tuple, kwargs: dict, ignore: tuple[str, ...] = (), cache: dict | None = None) -> object:
    """``solve(*args, **kwargs)`` once per distinct call in ``cache`` (default: this process's): the arguments bound
    to its signature (a default given or left out is one call), ``ignore`` left out of the key. For deterministic
    library calls that several tests, or several runs of one test, make with the same arguments."""
    import inspect

    cache = _ONCE if cache is None else cache
    call = inspect.signature(solve).bind(*args, **kwargs)
    call.apply_defaults()
    key = (solve.__module__, solve.__qualname__,
           repr({name: _by_value(v) for name, v in call.arguments.items() if name not in ignore}))
    if key not in cache:
        cache[key] = solve(*args, **kwargs)
    return cache[key]


def corner_lspb_once(*args, **kwargs) -> list:
    """:func:`delta_pin.cycle.timing.lspb.corner_lspb_cycle` once per distinct call in this process: the corner
    path's LSPB baseline of the default cycle is ~4 s, and the planner's comparison and the cycles page's sentence
    both time it. A fresh list of the same segments on each call."""
    from delta_pin.cycle.timing import lspb

    return list(_once(_library(lspb, "corner_lspb_cycle"), args, kwargs))


def plan_cycle_once(*args, **kwargs):
    """:func:`delta_pin.cycle.planner.plan_cycle` once per distinct cycle in this process, the progress callbacks
    left out of the key (a repeat calls none of them): the same :class:`Cycle` it would plan again, for the tests
    that plan the same default cycles (the planner's, the cycles page's)."""
    from delta_pin.cycle import planner

    return _once(_library(planner, "plan_cycle"), args, kwargs, PROGRESS)


def plan_each_cycle_once(monkeypatch) -> dict:
    """Within the calling test, let :func:`delta_pin.cycle.planner.plan_cycle` plan each distinct cycle once: a
    repeat of the same robot, motor, task, objective and options gets the first call's :class:`Cycle` (the planner
    is deterministic, so the same object it would plan again), whoever asks (the commands import it from its module
    at each run). For a test that runs one command several times to read what each prints; the progress callbacks
    of a repeat are not called. Returns this test's cache, whose keys are the cycles planned, in order (a test can
    count them); :func:`plan_cycle_once` keeps one for the whole process instead."""
    from delta_pin.cycle import planner

    plan, cycles = _library(planner, "plan_cycle"), {}
    monkeypatch.setattr(planner, "plan_cycle", lambda *args, **kwargs: _once(plan, args, kwargs, PROGRESS, cycles))
    return cycles


def share_plans(monkeypatch) -> None:
    """Within the calling test, every ``plan_cycle`` (the library's, the commands', ``from delta_pin import
    plan_cycle``) is :func:`plan_cycle_once`, and every ``lspb.corner_lspb_cycle`` :func:`corner_lspb_once`."""
    import delta_pin
    from delta_pin.cycle import planner
    from delta_pin.cycle.timing import lspb

    _library(planner, "plan_cycle")  # the real ones, before they are patched
    _library(lspb, "corner_lspb_cycle")
    monkeypatch.setattr(planner, "plan_cycle", plan_cycle_once)
    monkeypatch.setattr(delta_pin, "plan_cycle", plan_cycle_once)
    monkeypatch.setattr(lspb, "corner_lspb_cycle", corner_lspb_once)
