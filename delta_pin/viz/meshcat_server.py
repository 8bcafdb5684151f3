"""The live delta viewer's server: a meshcat server subprocess whose HTTP/websocket and ZeroMQ sockets
listen on 127.0.0.1 only (:class:`MeshcatServer`, a context manager).

:meth:`MeshcatServer.visualizer` gives a ``meshcat.Visualizer`` connected to it, on which a
:class:`~delta_pin.viz.scene.DeltaScene` draws and :meth:`~delta_pin.viz.scene.DeltaScene.play` steps the
robot in real time. The subprocess runs this module's ``_serve`` and stops with its parent, however the
parent ends. Times in s.
"""

from __future__ import annotations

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
from pathlib import Path
from typing import IO, TYPE_CHECKING

from ..errors import DeltaPinError, InvalidParametersError, as_real
from .meshcat_import import MeshcatCommand, import_meshcat

if TYPE_CHECKING:  # imported where they are used: meshcat and zmq are slow to import
    import meshcat
    import zmq

LOOPBACK = "127.0.0.1"
"""The only address the live server listens on."""

_SERVER_START_TIMEOUT = 30.0  # s; a cold start imports pinocchio, tornado and zmq
_SERVER_REPLY_TIMEOUT = 20.0  # s; a stuck server must raise, not hang the client forever


class ViewerServerError(DeltaPinError, RuntimeError):
    """The live meshcat server could not be started or stopped answering."""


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
        # the child must import this very delta_pin (a source checkout as well as an install): the directory
        # that holds the package (this file is delta_pin/viz/meshcat_server.py)
        package_root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = os.pathsep.join([package_root, *filter(None, [env.get("PYTHONPATH")])])
        code = "import sys; from delta_pin.viz.meshcat_server import _serve; _serve(int(sys.argv[1]))"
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

        Its ZeroMQ sockets belong to this server's own context, with reply timeouts, no linger and no
        reconnection, so :meth:`close` can close them whatever state an interruption left them in, and a
        server that exits is never replaced by another one that takes its port.
        """
        import zmq

        meshcat = import_meshcat()
        from meshcat.visualizer import ViewerWindow

        if not self.running:
            raise ViewerServerError(f"the meshcat server has exited (code {self.process.returncode})")
        if self._context is None:
            self._context = zmq.Context()
            # no reconnection: meshcat's servers take the first free port from 6000 up, so a client of a server
            # that died would silently reconnect to the next one started on its port (another program's viewer)
            for option, value in ((zmq.RCVTIMEO, round(1000 * self.reply_timeout)),
                                  (zmq.SNDTIMEO, round(1000 * self.reply_timeout)), (zmq.LINGER, 0),
                                  (zmq.RECONNECT_IVL, -1)):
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


def _answered(send: Callable[[MeshcatCommand], bytes], server: MeshcatServer) -> Callable[[MeshcatCommand], bytes]:
    """Wrap a meshcat window's ``send`` (it returns the server's reply) so a server that stops answering
    raises ViewerServerError."""
    import zmq

    def guarded(command: MeshcatCommand) -> bytes:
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
