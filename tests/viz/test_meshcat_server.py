"""The live server: loopback only, real-time playback whose scene keeps the loops closed, a server that stops
answering raises, and no server is left behind however its parent ends (also from the command line)."""

from __future__ import annotations

import base64
import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import umsgpack
from helpers import REPO_ROOT
from viewer_helpers import FPS, VISUALS, run, sockets, static_transforms

import delta_pin
from delta_pin import ViewerServerError
from delta_pin.straight_line import line_trajectory
from delta_pin.viz.meshcat_import import import_drawing_modules
from delta_pin.viz.meshcat_server import MeshcatServer
from delta_pin.viz.scene import DeltaScene

# meshcat servers take the first free port from 7000: the tests that start them and check a port closed run on one
# worker, one after another, else another worker's server can hold the port a test checks (a clean CI run failed so)
pytestmark = pytest.mark.xdist_group("meshcat-server")

ROOT = REPO_ROOT


# ---------------------------------------------------------------------------- processes and sockets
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
        entry_point = b"delta_pin.viz.meshcat_server import _serve"
        if ppid == parent and entry_point in cmdline and process_alive(int(entry.name)):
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
@pytest.fixture
def server():
    srv = MeshcatServer()
    try:
        yield srv
    finally:
        srv.close()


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


@linux_only
def test_the_server_runs_this_very_delta_pin(server):
    """The child's PYTHONPATH starts with the directory that holds this delta_pin package, so a source
    checkout's server runs that checkout's code, not an installed copy's."""
    environ = Path(f"/proc/{server.pid}/environ").read_bytes().split(b"\0")
    (path,) = [entry.split(b"=", 1)[1].decode() for entry in environ if entry.startswith(b"PYTHONPATH=")]
    assert Path(path.split(os.pathsep)[0]) == Path(delta_pin.__file__).resolve().parents[1]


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
    """A client of a server that died waits its reply timeout (0.5 s here), then raises, saying the server exited.

    Only that wait is timed, and nothing waits on a fixed wall-clock time that a loaded machine can overrun:
    the drawing modules are imported before the clock starts (≈ 1 s, several on a busy machine), and the
    healthy server's first answer is awaited until a generous deadline (a busy machine may not schedule
    the fresh server within 0.5 s).
    """
    import_drawing_modules()
    srv = MeshcatServer(reply_timeout=0.5)
    try:
        viewer = connected_visualizer(srv, within=60.0)
        os.kill(srv.pid, signal.SIGKILL)
        srv.process.wait(60)  # returns as soon as the killed server is reaped
        started = time.monotonic()
        with pytest.raises(ViewerServerError, match=r"did not answer within 0.5 s \(it exited"):
            DeltaScene(model, viewer)
        # 0.5 s and the scene's set-up (≈ 0.1 s); a client without the reply timeout would wait forever
        assert time.monotonic() - started < 5.0
        with pytest.raises(ViewerServerError, match="has exited"):
            srv.visualizer()
    finally:
        srv.close()


def test_a_client_of_a_dead_server_never_talks_to_the_next_one_on_its_port(model):
    """meshcat's servers take the first free port from 6000 up, so the next server started (by this program or by
    another) gets a dead one's port. ZeroMQ would reconnect the old client to it and draw into another viewer; the
    client refuses to reconnect and raises instead. Here a stranger that answers every request binds the freed
    port the moment the server is reaped (a parallel test run did the same with a whole server)."""
    import zmq

    import_drawing_modules()
    first = MeshcatServer(reply_timeout=0.5)
    context = zmq.Context()
    stranger = context.socket(zmq.REP)
    stranger.setsockopt(zmq.LINGER, 0)
    stop = threading.Event()

    def answer() -> None:
        while not stop.is_set():
            if stranger.poll(50):
                stranger.recv_multipart()
                stranger.send(b"ok")

    answering = threading.Thread(target=answer, daemon=True)
    try:
        viewer = connected_visualizer(first, within=60.0)
        os.kill(first.pid, signal.SIGKILL)
        first.process.wait(60)
        try:
            stranger.bind(first.zmq_url)
        except zmq.ZMQError:
            pytest.skip(f"another program took {first.zmq_url} within milliseconds; the case needs the port")
        answering.start()
        with pytest.raises(ViewerServerError, match=r"did not answer within 0.5 s \(it exited"):
            DeltaScene(model, viewer)
    finally:
        stop.set()
        if answering.ident is not None:
            answering.join(5)  # it polls in steps of 50 ms: done before its socket is closed
        first.close()
        context.destroy(linger=0)


def connected_visualizer(server: MeshcatServer, within: float):
    """``server.visualizer()``, asked again while the running server's first answer is later than its reply
    timeout, for up to ``within`` s."""
    deadline = time.monotonic() + within
    while server.running and time.monotonic() < deadline:
        with contextlib.suppress(ViewerServerError):
            return server.visualizer()
    return server.visualizer()  # the last try: its error says what went wrong


@linux_only
@pytest.mark.slow
def test_server_exits_when_its_parent_dies(tmp_path):
    """Killing the process that started the server (no chance to clean up) still stops the server."""
    script = ("import sys; sys.path.insert(0, sys.argv[1]); from delta_pin.viz.meshcat_server import MeshcatServer; "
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
    script = ("import sys; sys.path.insert(0, sys.argv[1]); from delta_pin.viz.meshcat_server import MeshcatServer; "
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
