"""Progress (#26 item 8, the progress half): anything over a second shows progress on a terminal, and nothing
else changes.

As written: "`ik`/`fk` on 1e6 rows take 33–37 s and the jerk-limited cycle ~33 s with no progress, even on a
terminal". The terminal here is a real pseudo-terminal (``pty``) on stderr, which reports no size, as the one
the issue was found on: tqdm drew a bar of no rows there, nothing at all.

| check | tolerance | reason |
|---|---|---|
| chunked ik/fk against one call | bit for bit | every step is row by row |
| rate-limited law with and without the iteration callback | bit for bit | the callback only counts |
"""

from __future__ import annotations

import io
import os
import pty
import sys
import threading

import numpy as np
import pytest
from helpers import HELD_OUT_ROBOTS, asymmetric_robot

from delta_pin.cli import main
from delta_pin.commands import _progress
from delta_pin.params import DeltaParams


class PseudoTerminal:
    """A pty whose slave end is ``sys.stderr`` (a real terminal: ``isatty``, a file descriptor, no size set);
    a thread drains the master end, so that a full buffer never blocks the writer."""

    def __init__(self, monkeypatch) -> None:
        self.master, slave = pty.openpty()
        self.stderr = open(slave, "w", encoding="utf-8", buffering=1)  # noqa: SIM115  # closed in text()
        self.chunks: list[bytes] = []
        self.reader = threading.Thread(target=self._drain, daemon=True)
        self.reader.start()
        monkeypatch.setattr(sys, "stderr", self.stderr)

    def _drain(self) -> None:
        while True:
            try:
                data = os.read(self.master, 65536)
            except OSError:  # the slave end closed
                return
            if not data:
                return
            self.chunks.append(data)

    def text(self) -> str:
        self.stderr.flush()
        self.stderr.close()
        self.reader.join(timeout=5)
        os.close(self.master)
        return b"".join(self.chunks).decode("utf-8", "replace")


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rng = np.random.default_rng(7)  # inside the workspace limits (no warning), but for the rows out of reach
    points = np.column_stack([rng.uniform(-0.15, 0.15, 50_000), rng.uniform(-0.15, 0.15, 50_000),
                              rng.uniform(-0.7, -0.45, 50_000)])
    points[::997] = (0.0, 0.0, -2.0)  # out of reach (not beyond twice the reach, refused as no position): empty cells
    np.savetxt(tmp_path / "points.csv", points, delimiter=",", header="x,y,z", comments="", fmt="%.9f")
    angles = rng.uniform(-0.1, 0.4, (50_000, 3))
    np.savetxt(tmp_path / "angles.csv", angles, delimiter=",", header="theta1,theta2,theta3", comments="", fmt="%.9f")
    return tmp_path


POINT_FILES = {"ik": ["ik", "--input", "points.csv", "-o", "out.csv"],
               "fk": ["fk", "--input", "angles.csv", "-o", "out.csv"]}


@pytest.mark.parametrize("command", sorted(POINT_FILES))
@pytest.mark.slow
def test_a_file_of_points_shows_its_stages_on_a_terminal_and_nothing_off_it(command, cwd, capsys, monkeypatch):
    """Reading, the points, writing: each a bar on a pseudo-terminal; off it stderr stays empty, and the CSV and
    stdout are the same either way."""
    argv = POINT_FILES[command]
    assert main(argv) == 0
    quiet_out, quiet_err = capsys.readouterr()
    quiet_csv = (cwd / "out.csv").read_bytes()
    assert quiet_err == ""
    monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", 0.0)  # as if each stage took longer than the delay
    terminal = PseudoTerminal(monkeypatch)
    assert main(argv) == 0
    shown = terminal.text()
    assert capsys.readouterr().out == quiet_out and (cwd / "out.csv").read_bytes() == quiet_csv
    assert f"reading {argv[2]}" in shown and f"{command}: " in shown and "writing out.csv" in shown
    assert "50.0k/50.0k" in shown  # the points' bar reached its total, chunk by chunk


def test_a_bar_draws_on_a_terminal_that_reports_no_size(monkeypatch):
    """The issue's terminal: tqdm takes its size for zero rows and draws nothing unless given one."""
    monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", 0.0)
    terminal = PseudoTerminal(monkeypatch)
    assert sys.stderr.isatty() and os.get_terminal_size(sys.stderr.fileno()).lines == 0
    with _progress.progress_bar("task", 10, "step") as update:
        threading.Event().wait(0.15)  # tqdm draws at most every 0.1 s
        update(4)
    assert "task:  40%" in terminal.text()


def test_a_note_and_the_ticker_redraw_after_the_first_updates(monkeypatch):
    """tqdm stops drawing ``update(0)`` once its first updates have raised ``miniters``: a note (the solver's
    iteration) and the ticker redraw anyway, so a long solve between two updates still moves."""
    monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", 0.0)
    terminal = PseudoTerminal(monkeypatch)
    with _progress.progress_bar("planning", 4, "solve") as update:
        for k in range(1, 3):
            update(k)
        for k in range(1, 4):
            threading.Event().wait(0.12)  # the redraws are at most every 0.1 s
            update(None, note=f"IPOPT iteration {k}")
    shown = terminal.text()
    assert "IPOPT iteration 1" in shown and "IPOPT iteration 3" in shown


def test_off_a_terminal_a_bar_says_nothing(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", 0.0)
    with _progress.progress_bar("task", 3) as update:
        update(1, note="x")
        update(None, 3, note="y")
    assert sys.stderr.getvalue() == ""


# ---------------------------------------------------------------------------- chunks keep the numbers
ROBOTS = {"thesis": DeltaParams(), "asymmetric": asymmetric_robot(), "short_forearm": HELD_OUT_ROBOTS[3].params}


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_ik_in_chunks_is_one_call_bit_for_bit(robot):
    from delta_pin.commands._limits import LimitWatch, from_row
    from delta_pin.commands.ik import solve_rows

    params = ROBOTS[robot]
    rng = np.random.default_rng(3)
    p = np.column_stack([rng.uniform(-0.4, 0.4, 3001), rng.uniform(-0.4, 0.4, 3001), rng.uniform(-1.2, 0.2, 3001)])
    reports = []
    results = []
    for chunk in (len(p), 7, 1000):
        watch = LimitWatch(params, from_row)
        done: list[int] = []
        results.append(solve_rows(params, p, watch, chunk=chunk, progress=done.append))
        reports.append((watch.report(), watch.outside))
        assert done[-1] == len(p) and done == sorted(done)
    (one, refused), *others = results
    assert refused.unreachable.any() and (~refused.unreachable).any()  # both kinds of row are in the sample
    for encoder, other in others:
        assert encoder.tobytes() == one.tobytes()
        for name in ("unreachable", "upper", "singular"):
            assert np.array_equal(getattr(other, name), getattr(refused, name))
    assert reports[1] == reports[0] and reports[2] == reports[0]


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_fk_in_chunks_is_one_call_bit_for_bit(robot):
    from delta_pin.commands.fk import solve_rows

    params = ROBOTS[robot]
    theta = np.random.default_rng(4).uniform(-1.5, 2.0, (3001, 3))
    (p, closes, singular), *others = [solve_rows(params, theta, chunk=chunk) for chunk in (len(theta), 7, 1000)]
    assert closes.any() and (~closes).any()
    for q, c, s in others:
        assert q.tobytes() == p.tobytes() and np.array_equal(c, closes) and np.array_equal(s, singular)


@pytest.mark.slow
def test_the_command_s_file_is_the_same_for_any_chunk(cwd, capsys, monkeypatch):
    from delta_pin.commands import fk, ik

    # the first 5000 rows (five of them out of reach): three chunks of 2000 (the last short) against sixteen of 333
    # (the last of five rows), as 50 000 rows were three of 20 000 against 151 of 333; a tenth of the solves
    for name in ("points.csv", "angles.csv"):
        lines = (cwd / name).read_text().splitlines(keepends=True)
        (cwd / name).write_text("".join(lines[:5001]))
    outputs = {}
    for chunk in (2_000, 333):
        monkeypatch.setattr(ik.solve_rows, "__kwdefaults__", {"chunk": chunk})
        monkeypatch.setattr(fk.solve_rows, "__kwdefaults__", {"chunk": chunk})
        for command, argv in POINT_FILES.items():
            assert main(argv) == 0
            outputs[command, chunk] = (cwd / "out.csv").read_bytes()
    capsys.readouterr()
    assert outputs["ik", 333] == outputs["ik", 2_000] and outputs["fk", 333] == outputs["fk", 2_000]
    assert outputs["ik", 333].count(b"\n") == 5001 and b",," in outputs["ik", 333]  # every row, empty cells too


# ---------------------------------------------------------------------------- the rate-limited timing
@pytest.fixture(scope="module")
def leg():
    pytest.importorskip("casadi")
    from delta_pin import CycleTask, MotorParams
    from delta_pin.cycle.timing.constraints import Limits
    from delta_pin.cycle.timing.phase_plane import time_optimal

    motor = MotorParams.example()
    _, path, _ = CycleTask((-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6)).legs[0]
    return time_optimal(motor.apply_to(DeltaParams()), path, Limits.from_motor(motor), 60)


@pytest.mark.slow
def test_the_rate_limited_timing_reports_each_iteration_and_keeps_its_law(leg):
    from delta_pin import jerk_limited_time

    counts: list[int] = []
    watched = jerk_limited_time(leg.dyn, leg.limits, bang_bang=leg, max_jerk=8000.0, on_iteration=counts.append)
    plain = jerk_limited_time(leg.dyn, leg.limits, bang_bang=leg, max_jerk=8000.0)
    assert counts == list(range(1, len(counts) + 1)) and len(counts) >= 5  # every iteration, over every round
    for name in ("s", "v", "acc", "durations"):
        assert getattr(watched.law, name).tobytes() == getattr(plain.law, name).tobytes()


@pytest.mark.slow
def test_ctrl_c_during_the_rate_limited_timing_stops_ipopt_at_once(leg):
    """Ctrl-C lands in the first Python code to run, the iteration callback: IPOPT stops there and the interrupt
    is raised when the solve returns, not taken for a solution (nor waited out for the solve's seconds)."""
    from delta_pin import jerk_limited_time

    counts: list[int] = []

    def interrupt(k: int) -> None:
        counts.append(k)
        if k == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        jerk_limited_time(leg.dyn, leg.limits, bang_bang=leg, max_jerk=8000.0, on_iteration=interrupt)
    assert counts == [1, 2, 3]


@pytest.mark.slow
def test_the_jerk_limited_cycle_shows_its_iterations_on_a_terminal(tmp_path, monkeypatch, capsys):
    """As written: "the jerk-limited cycle ~33 s with no progress"; here on a small grid."""
    pytest.importorskip("casadi")
    monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", 0.0)
    argv = ["cycle", "--max-jerk", "8000", "--points", "60", "-o", str(tmp_path / "c.csv")]
    terminal = PseudoTerminal(monkeypatch)
    assert main(argv) == 0
    shown = terminal.text()
    assert "planning: " in shown and "IPOPT iteration 1" in shown and "4.00/4.00" in shown
    assert capsys.readouterr().out.startswith("cycle time ")


class _StringTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_only_on_a_terminal_and_only_after_the_delay(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())  # not a terminal: nothing, whatever the delay
    monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", 0.0)
    with _progress.progress_bar("task", 10) as update:
        update(10)
    assert sys.stderr.getvalue() == ""
    for delay, drawn in ((0.0, True), (3600.0, False)):
        monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", delay)
        terminal = _StringTerminal()
        monkeypatch.setattr(sys, "stderr", terminal)
        with _progress.progress_bar("task", None, "solve") as update:  # an unknown total, set later
            update(3, 10)
            update(10)
        assert ("task" in terminal.getvalue()) is drawn
