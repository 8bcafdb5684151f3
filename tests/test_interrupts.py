"""SIGINT and SIGTERM (``delta_pin/interrupts.py`` and the command line's entry): one line, exit 130/143, no
temporary or partial file, at any instant of a run, the package's import included.

The module's rules are checked in this process with signals sent to itself; the promise of the command line
on real processes (the ``delta-pin`` entry) sent a signal at several instants: during the interpreter's import
of the package and the subcommand (the first ~1 s), during the computation, and while the outputs are
written (made long on purpose by a slow writer, in this process).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import REPO_ROOT, THESIS

from delta_pin import interrupts, inverse_kinematics
from delta_pin.commands._outputs import Outputs, staged_dir

WORDS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}


def send(signum: int) -> None:
    os.kill(os.getpid(), signum)
    time.sleep(0.01)  # the handler runs at the next bytecode of the main thread: give it one


# ---------------------------------------------------------------------------- the module, in this process
@pytest.mark.parametrize("signum, kind", [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, interrupts.Terminated)])
def test_each_signal_raises_its_exception_once(signum, kind):
    with interrupts.installed():
        with pytest.raises(kind) as info:
            send(signum)
        assert type(info.value) is kind and interrupts.received() == signum
        send(signal.SIGINT)  # a second signal while the first one's unwinding runs: recorded, not raised
        send(signal.SIGTERM)
        assert interrupts.received() == signum
        assert interrupts.signal_of(RuntimeError("a library's rewording of the interrupt")) == signum
    assert interrupts.received() is None  # the state of before the block is back, and the handlers
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_deferred_block_runs_to_its_end_then_raises():
    steps = []
    with interrupts.installed(), pytest.raises(interrupts.Terminated):
        with interrupts.deferred():
            send(signal.SIGTERM)
            with interrupts.deferred():  # nested: only the outermost block's end raises
                steps.append("inner")
            steps.append("after the signal")
        steps.append("not reached")
    assert steps == ["inner", "after the signal"]


def test_a_signal_inside_a_finalizer_lands_after_it(capsys):
    # Python prints an exception raised in __del__ (or a gc callback) and goes on: the signal would be lost
    class Finalized:
        def __del__(self) -> None:
            send(signal.SIGTERM)

    steps = []
    with interrupts.installed(), pytest.raises(interrupts.Terminated):
        thing = Finalized()
        del thing  # the handler raises inside __del__
        steps.append("after the finalizer")
        time.sleep(1.0)  # sent again from a timer: raised here
        steps.append("not reached")
    assert steps == ["after the finalizer"]
    assert capsys.readouterr().err == ""  # no "Exception ignored in …" traceback


def test_a_signal_sent_again_never_lands_inside_the_hook(monkeypatch, capsys):
    # On a loaded machine the main thread may stay in the hook well after the sending thread started (starting a
    # thread waits for it to run): the signal sent again must wait until the hook has returned, or it is lost
    # the same way ("Exception ignored in sys.unraisablehook"). Starting threads is slowed here to force that.
    start = threading.Thread.start

    def slow_start(self: threading.Thread) -> None:
        start(self)
        time.sleep(0.05)  # 50 × the delay before the signal is sent again

    class Finalized:
        def __del__(self) -> None:
            send(signal.SIGTERM)

    steps = []
    with interrupts.installed(), pytest.raises(interrupts.Terminated):
        monkeypatch.setattr(threading.Thread, "start", slow_start)
        thing = Finalized()
        del thing
        steps.append("after the finalizer")
        time.sleep(1.0)
        steps.append("not reached")
    assert steps == ["after the finalizer"]
    assert capsys.readouterr().err == ""


def test_signal_of_without_a_signal():
    assert interrupts.signal_of(ValueError()) is None
    assert interrupts.signal_of(KeyboardInterrupt()) == signal.SIGINT
    assert interrupts.signal_of(interrupts.Terminated()) == signal.SIGTERM


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_writing_leaves_no_file(tmp_path, signum):
    target = tmp_path / "out.csv"
    target.write_text("the previous run's file\n")
    outputs = Outputs()
    csv = outputs.add(target, "-o", "csv")
    plot = outputs.add(tmp_path / "out.png", "--plot", "figure")

    def slow_writer(path):
        path.write_text("half a table")
        send(signum)  # the signal lands in the middle of the first file

    with interrupts.installed(), pytest.raises(KeyboardInterrupt), outputs:
        outputs.write(csv, slow_writer)
        outputs.write(plot, lambda path: path.write_text("never"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]
    assert target.read_text() == "the previous run's file\n"


def test_a_signal_while_the_outputs_move_in_waits_for_all_of_them(tmp_path, monkeypatch):
    # the renames run in a deferred block: the signal lands after the last one, every file is in place
    outputs = Outputs()
    files = [outputs.add(tmp_path / f"f{k}.csv", f"--f{k}", "csv") for k in range(3)]
    replace = os.replace
    calls = []

    def replace_then_signal(src, dst):
        replace(src, dst)
        calls.append(dst)
        if len(calls) == 1:
            send(signal.SIGTERM)

    monkeypatch.setattr(os, "replace", replace_then_signal)
    with interrupts.installed(), pytest.raises(interrupts.Terminated), outputs:
        for k, spec in enumerate(files):
            outputs.write(spec, lambda path, k=k: path.write_text(f"file {k}\n"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f0.csv", "f1.csv", "f2.csv"]
    assert [(tmp_path / f"f{k}.csv").read_text() for k in range(3)] == [f"file {k}\n" for k in range(3)]


def test_a_signal_inside_a_staged_report_removes_it(tmp_path):
    with interrupts.installed(), pytest.raises(KeyboardInterrupt), staged_dir(tmp_path / "report") as scratch:
        (scratch / "figure.png").write_bytes(b"drawn")
        send(signal.SIGINT)
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- the command line, real processes
def entry() -> list[str]:
    """The installed ``delta-pin`` script when it is this checkout's, else ``python -m delta_pin``."""
    exe = shutil.which("delta-pin")
    return [exe] if exe and "run" in Path(exe).read_text() else [sys.executable, "-m", "delta_pin"]


ROWS = 200_000
"""Rows of the ``ik``/``fk`` inputs: ≈ 6 s of work at this package's speed, past the last instant below."""


@pytest.fixture(scope="module")
def tables(tmp_path_factory) -> Path:
    """The ``ik`` and ``fk`` inputs, written once: points of the thesis robot's box, the angles of points inside it."""
    folder = tmp_path_factory.mktemp("tables")
    rng = np.random.default_rng(0)
    lo = np.array([THESIS.x_min, THESIS.y_min, THESIS.z_min])
    hi = np.array([THESIS.x_max, THESIS.y_max, THESIS.z_max])
    np.savetxt(folder / "points.csv", lo + (hi - lo) * rng.random((ROWS, 3)), delimiter=",", header="x,y,z",
               comments="", fmt="%.6f")
    inner = lo + (hi - lo) * (0.25 + 0.5 * rng.random((ROWS, 3)))  # well inside: fk has no limit to warn of
    np.savetxt(folder / "angles.csv", inverse_kinematics(THESIS, inner), delimiter=",",
               header="theta1,theta2,theta3", comments="", fmt="%.9f")
    return folder


def ik_points(folder: Path, tables: Path) -> list[str]:
    shutil.copy(tables / "points.csv", folder)
    return ["ik", "--input", "points.csv", "-o", "angles.csv"]


def fk_angles(folder: Path, tables: Path) -> list[str]:
    shutil.copy(tables / "angles.csv", folder)
    return ["fk", "--input", "angles.csv", "-o", "points.csv"]


def jerk_cycle(folder: Path, tables: Path) -> list[str]:
    """The jerk-limited cycle of the issue (its IPOPT solve takes tens of seconds), a CSV and a figure."""
    return ["cycle", "--pick", "-0.1525", "0", "-0.6", "--place", "0.1525", "0", "-0.6", "--max-jerk", "5000",
            "-o", "jt.csv", "--plot", "jt.png"]


SIGINT, SIGTERM = signal.SIGINT, signal.SIGTERM
CASES = [
    *[(ik_points, signum, t) for signum, t in ((SIGINT, 0.15), (SIGTERM, 1.0), (SIGINT, 2.5))],
    *[(fk_angles, signum, t) for signum, t in ((SIGTERM, 0.15), (SIGINT, 0.5), (SIGTERM, 2.5))],
    (jerk_cycle, SIGINT, 0.5), (jerk_cycle, SIGTERM, 3.0),
]
"""(command, signal, the process's CPU time when it is sent [s]): at 0.15, 0.5 and 1.0 s Python is importing the
package, the subcommand and Pinocchio (≈ 1.3 s of CPU in all), at 2.5 and 3.0 s the work runs (the IPOPT solve
for the cycle). Each command gets both signals. The instants are the child's CPU time, not the wall clock, so
that a loaded machine (the other tests) moves none of them out of its phase. Before ≈ 0.05 s: the interpreter's
own start-up (its ``site`` module and the environment's ``.pth`` files) runs before any line of the package,
and a Ctrl-C there is Python's to report; from the package's first line on, the promise holds."""


def wait_for_cpu(proc: subprocess.Popen, seconds: float) -> None:
    """Return once ``proc`` has used ``seconds`` of CPU time (user + system, from /proc)."""
    tick = os.sysconf("SC_CLK_TCK")
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the run ended before the signal: make its work longer"
        fields = Path(f"/proc/{proc.pid}/stat").read_text().rpartition(")")[2].split()
        if (int(fields[11]) + int(fields[12])) / tick >= seconds:  # utime, stime: the 14th and 15th fields
            return
        time.sleep(0.005)
    raise AssertionError(f"the run used less than {seconds} s of CPU in 120 s")


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="the instants are read from Linux's /proc")
@pytest.mark.xdist_group("interrupt-tables")  # one worker writes the 200 000-row tables they share
@pytest.mark.parametrize(("command", "signum", "instant_s"), CASES,
                         ids=[f"{c.__name__}-{signal.Signals(s).name}-{t}s" for c, s, t in CASES])
def test_a_signal_at_any_instant_ends_the_run_in_one_line(tmp_path, tables, command, signum, instant_s):
    argv = command(tmp_path, tables)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    proc = subprocess.Popen([*entry(), *argv], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    wait_for_cpu(proc, instant_s)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert (proc.returncode, err) == (128 + signum, f"delta-pin: {WORDS[signum]}\n")
    assert out == ""
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert after == before  # nothing made (no temporary, no partial output), nothing changed
