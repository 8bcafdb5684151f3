"""``delta-pin design``: its files, the independent re-check of the best design, bad input.

Tolerances: ``delta-pin cycle`` on ``best.toml`` runs the planner on the same parameters and grids as
the study's evaluation, so the cycle time and energy agree to 1e-6 relative (the issue's bound; in
practice bit for bit). The workspace's 1° grid check uses the same floor as the design (0.2).
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers import REPO_ROOT

from delta_pin import CycleTask, DeltaParams, MotorParams, SolverOptions, inverse_kinematics, jacobians
from delta_pin.cli import main
from delta_pin.commands._parallel import available_cpus
from delta_pin.design import DESIGN_OPTIONS

ROOT = REPO_ROOT
# the command's fewest planner points (20 each): the runs below check the command's files, messages, signals and
# clusters, none a number against a stored one (each compares a run with itself or with the library on the same
# grids), and 20/20 takes about half of 40/30's CPU time per design (ten random L1, L2 designs)
FAST = ["--points", "20", "--energy-points", "20"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A two-trial study over L1 and L2 with its files (shared by the re-check tests)."""
    tmp = tmp_path_factory.mktemp("design")
    argv = ["design", "--vary", "L1,L2", "--trials", "2", "--batch", "2", "-o", str(tmp / "designs.csv"),
            "--best", str(tmp / "best.toml"), "--plot", str(tmp / "design.png"), "--json"]
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(argv) == 0
    return tmp, json.loads(buf.getvalue())


@pytest.mark.slow
@pytest.mark.xdist_group("design-study")  # one worker plans the study the four share
def test_the_command_writes_its_files(study):
    tmp, summary = study
    assert summary["trials"] == 2 and summary["feasible_trials"] >= 1 and summary["designs_per_s"] > 0
    assert (tmp / "design.db").exists()  # the default storage sits next to the output
    for key in ("L1", "L2", "feasible", "energy_J", "cycle_time_s", "picks_per_min", "min_dexterity",
                "moving_mass_kg", "cylinder"):
        assert key in summary["best"] and key in summary["baseline"]
    assert set(summary["best"]["cylinder"]) == {"diameter_m", "height_m", "z_bottom_m", "z_top_m"}
    with open(tmp / "designs.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and {"trial", "L1", "L2", "energy_J", "feasible", "reason"} <= set(rows[0])
    assert (tmp / "design.png").stat().st_size > 10_000
    # best.toml is a parameter file every command takes, best_motor.toml a motor file
    params = DeltaParams.from_toml(tmp / "best.toml")
    assert summary["best"]["L1"] == params.L1 and params.m1 == pytest.approx(3.569 * params.L1, rel=2e-4)
    assert MotorParams.from_toml(tmp / "best_motor.toml") == MotorParams.example()


@pytest.mark.slow
@pytest.mark.xdist_group("design-study")  # one worker plans the study the four share
def test_cycle_reproduces_the_best_design_s_time_and_energy(study, capsys, tmp_path):
    tmp, summary = study
    best = summary["best"]
    z = 0.5 * (best["cylinder"]["z_bottom_m"] + best["cylinder"]["z_top_m"])
    common = ["cycle", "--params", str(tmp / "best.toml"), "--motor", str(tmp / "best_motor.toml"),
              "--pick", "-0.1525", "0", str(z), "--place", "0.1525", "0", str(z), "--payload", "1",
              "--points", str(DESIGN_OPTIONS.n_points), "--energy-points", str(DESIGN_OPTIONS.n_energy),
              "-o", str(tmp_path / "c.csv"), "--json"]
    code, out, _ = run(capsys, *common, "--objective", "time")
    assert code == 0 and json.loads(out)["cycle_time_s"] == pytest.approx(best["cycle_time_s"], rel=1e-6)
    code, out, _ = run(capsys, *common, "--objective", "energy", "--cycle-time", "0.4")
    assert code == 0 and json.loads(out)["energy_J"] == pytest.approx(best["energy_J"], rel=1e-6)


def motor_angle_span_deg(params: DeltaParams, cyl: dict, spacing: float = 0.01) -> tuple[float, float]:
    """The motor angles [deg] (lowest, highest over the three motors) of the elbow-out IK of a ``spacing`` lattice
    of the cylinder ``cyl`` (its boundary included). Asserts what makes the range the whole grid's share in the
    cylinder: the lattice's neighbours differ by under 1° (so the angles between them stay within 1° of the
    lattice's), and no cylinder point has an elbow-in root in the full grid's −90° … 90° (the other root of
    θ = φ0 ± δ, 2·φ0 − θ with φ0 = atan2(z, −c) of :func:`delta_pin.kinematics.inverse_kinematics_masked`), so every
    grid configuration whose platform lies in the cylinder is the elbow-out IK of its position."""
    r = 0.5 * cyl["diameter_m"]
    g = np.linspace(-r, r, round(2 * r / spacing) + 1)
    zs = np.linspace(cyl["z_bottom_m"], cyl["z_top_m"], round(cyl["height_m"] / spacing) + 1)
    x, y, z = np.meshgrid(g, g, zs, indexing="ij")
    inside = np.hypot(x, y) <= r * (1 + 1e-12)
    theta = np.full((*x.shape, 3), np.nan)
    points = np.stack([x[inside], y[inside], z[inside]], axis=1)
    theta[inside] = inverse_kinematics(params, points)
    for axis in range(3):  # neighbours along each axis, both in the cylinder
        step = np.abs(np.diff(theta, axis=axis))
        assert np.nanmax(step) < np.radians(1.0)
    legs = params.leg_arrays
    phi0 = np.arctan2(points[:, 2:3], -(points @ legs.u.T + (legs.RB - legs.RA)))
    elbow_in = np.angle(np.exp(1j * (2.0 * phi0 - theta[inside])))  # wrapped to (−π, π]
    assert np.abs(elbow_in).min() > np.radians(90.0 + 1.0)
    return float(np.degrees(np.nanmin(theta))), float(np.degrees(np.nanmax(theta)))


@pytest.mark.slow
@pytest.mark.xdist_group("design-study")  # one worker plans the study the four share
def test_workspace_confirms_the_best_design_s_cylinder_on_the_1_degree_grid(study, capsys):
    """``delta-pin workspace --params best.toml --step-deg 1``: every grid configuration inside the placed
    cylinder satisfies every constraint and the dexterity floor (recomputed here by an SVD), and the grid
    covers the cylinder (each point of a 2 cm lattice in it has a grid point within 2 cm).

    The grid is the 1° grid's share that can reach the cylinder: the same 1° lattice of motor angles (whole
    degrees, so the same values), over the cylinder's elbow-out angles (:func:`motor_angle_span_deg`) widened by 3°
    each way, instead of −90° … 90° (for the study's best when this was written, −17° … 64°: 82³ = 551 368
    configurations instead of 181³ = 5 929 741, whose FK made the test's cost, and the same 126 529 in the
    cylinder). The configurations left out cannot land in the cylinder: there every leg's other root lies beyond
    ±91° (asserted), outside even the full grid, and the elbow-out angles between the 1 cm lattice's points lie
    within 1° of theirs (asserted), inside the 3° margin. The Cartesian estimate of the largest cylinder applies
    the same θ1 range, which holds the placed cylinder."""
    from scipy.spatial import cKDTree

    tmp, summary = study
    cyl = summary["best"]["cylinder"]
    best = DeltaParams.from_toml(tmp / "best.toml")
    low, high = motor_angle_span_deg(best, cyl)
    low, high = math.floor(low) - 3, math.ceil(high) + 3
    assert low > -90 and high < 90  # a share of the full grid, not more
    code, out, _ = run(capsys, "workspace", "--params", str(tmp / "best.toml"), "--step-deg", "1",
                       "--set", f"theta1_min_deg={low}", "--set", f"theta1_max_deg={high}", "--json",
                       "-o", str(tmp / "grid.npz"))
    assert code == 0
    data = np.load(tmp / "grid.npz")
    pts, theta, flags = data["points_m"], data["theta_rad"], data["violations"]
    assert len(data["grid_rad"]) == high - low + 1 and np.allclose(np.diff(np.degrees(data["grid_rad"])), 1.0)
    inside = (np.hypot(pts[:, 0], pts[:, 1]) <= 0.5 * cyl["diameter_m"]) & (pts[:, 2] >= cyl["z_bottom_m"]) \
        & (pts[:, 2] <= cyl["z_top_m"])
    assert inside.sum() > 10_000
    assert np.all(flags[inside] == 0)
    j_x, j_theta = jacobians(best, pts[inside], theta[inside])
    sv = np.linalg.svd(np.linalg.solve(j_x, j_theta[:, :, None] * np.eye(3)), compute_uv=False)
    assert (sv[:, 2] / sv[:, 0]).min() >= 0.2
    g = np.arange(-0.4, 0.41, 0.02)
    x, y, zz = np.meshgrid(g, g, np.linspace(cyl["z_bottom_m"], cyl["z_top_m"], 16), indexing="ij")
    lattice = np.column_stack([x.ravel(), y.ravel(), zz.ravel()])
    lattice = lattice[np.hypot(lattice[:, 0], lattice[:, 1]) <= 0.4]
    assert cKDTree(pts[inside]).query(lattice)[0].max() <= 0.02
    # and the robot reaches every lattice point (the IK raises for one out of reach)
    inverse_kinematics(best, lattice)
    reported = json.loads(out)["cylinder"]
    assert reported["diameter_m"] >= 0.8 - 0.02 and reported["height_m"] >= 0.3 - 0.02  # within the 2 cm cells


@pytest.mark.parametrize(("argv", "match"), [
    (["--bounds", "L1=0.9:0.3"], "LO .* must be smaller than HI"),
    (["--bounds", "L2=-1:1"], "LO must be > 0"),
    (["--vary", "L1,L9"], "unknown design variable 'L9'"),
    (["--bounds", "RB=0.1:0.2"], "unknown design variable 'RB'"),
    (["--trials", "0"], "--trials must be between 1 and 1000000, got 0"),
    (["--workers", "0"], "--workers must be at least 1, got 0"),
    (["--cylinder", "0", "0.3"], "--cylinder D must lie in \\(0, 100\\] m"),
    (["--storage", "nosuchdb://x"], "storage URL 'nosuchdb://x' rejected"),
    # issue 26, item 3: the seed and each bound against its variable's physical range, before any work
    (["--seed", "-1"], "--seed must be between 0 and 4294967295, got -1"),
    (["--seed", "4294967296"], "--seed must be between 0 and 4294967295, got 4294967296"),
    (["--bounds", "gear_ratio=10:20000"],
     r"bounds of gear_ratio: HI = 20000 lies outside the physical range of the motor's gear_ratio, \[0\.001, 10000\]"),
    (["--bounds", "gear_ratio=1:1e300"], r"HI = 1e\+300 lies outside .* gear_ratio, \[0\.001, 10000\]"),
    (["--bounds", "L1=0.3:200"], r"HI = 200 m lies outside the physical range of the robot's L1, \[0\.0001, 100\] m"),
    (["--bounds", "L2=0.6:inf"], "the high bound of L2 must be a finite number, got inf"),
    (["--bounds", "L2=nan:1"], "the low bound of L2 must be a finite number, got nan"),
    (["--vary", "RA", "--bounds", "RA=0.1:50"],
     r"the bounds hold designs the robot model refuses: at RA = 50, the loops cannot close: \|RA − RB\| = 49\.95 m "
     r"exceeds L1 \+ L2 = 1\.5 m"),
    (["--storage", "sqlite:///nodir/x.db"], "storage URL 'sqlite:///nodir/x.db': no such directory nodir"),
    (["--storage", "sqlite:///."], r"storage URL 'sqlite:///\.': \. is a directory, not a database file"),
    (["--study="], "--study needs a name, got ''"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, monkeypatch, argv, match):
    """Refused before any design is evaluated (the evaluation is replaced by a failure), with nothing left in
    the folder: no output, no storage."""
    import delta_pin.design.evaluate as evaluate

    def no_evaluation(*args, **kwargs):
        raise AssertionError("a design was evaluated before the options were checked")

    monkeypatch.setattr(evaluate, "evaluate_design", no_evaluation)
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "design", "--trials", "1", *FAST, "-o", "d.csv", *argv)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert __import__("re").search(match, err), err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_an_unreachable_scheduler_is_named(capsys, tmp_path, monkeypatch):
    import delta_pin.design.parallel as parallel

    # nothing listens on port 9 (discard): refused at once, then retried until the timeout, which is all it costs
    monkeypatch.setattr(parallel, "CONNECT_TIMEOUT_S", 0.5)
    monkeypatch.setattr(parallel.DaskEvaluator.__init__, "__defaults__", (2, None, 0.5))
    code, _, err = run(capsys, "design", "--trials", "1", *FAST, "--scheduler", "tcp://127.0.0.1:9",
                       "--storage", f"sqlite:///{tmp_path / 's.db'}")
    assert code == 2 and "tcp://127.0.0.1:9" in err and err.count("\n") == 1


WEAK_MOTOR = "[motor]\npeak_torque = 0.3\ncontinuous_torque = 0.1\nno_load_speed_rpm = 5000\nmotor_constant = 0.35\n"


@pytest.mark.slow
@pytest.mark.parametrize(("argv", "cause"), [
    (["--cylinder", "3.0", "0.3"],
     r"fails on the workspace \((reach|theta2|theta3|dexterity) constraint\): no height holds a Ø 3 m disc \(the "
     r"widest usable disc is about Ø [0-9.]+ m, at z = -?[0-9.]+ m\)"),
    (["--picks-per-min", "400", "--bounds", "L1=0.55:0.7"],
     r"fails on the cycle rate: the minimum cycle time (?P<time>[0-9.]+) s exceeds the rate's 0\.15 s "
     r"\(400 picks/min\)"),
    (["--motor", "weak.toml"],
     r"fails on the holding torque: motor [123] is too weak to hold the platform with .* it needs [0-9.]+ N·m at the "
     r"arm, the envelope gives [0-9.]+ N·m at standstill"),
], ids=["workspace", "rate", "holding"])
def test_no_feasible_design_exits_1_naming_the_binding_cause(capsys, tmp_path, argv, cause):
    """A valid study whose answer is no: exit 1 (not a bad input), the trials' CSV written, no best.toml, and one
    line saying what made the closest trial infeasible, with its number and limit (issue 26, item 3: not always
    "short by … s of cycle time")."""
    (tmp_path / "weak.toml").write_text(WEAK_MOTOR, encoding="utf-8")
    argv = [a.replace("weak.toml", str(tmp_path / "weak.toml")) for a in argv]
    code, out, err = run(capsys, "design", "--vary", "L1", "--trials", "2", "--batch", "2", *FAST, *argv,
                         "--storage", f"sqlite:///{tmp_path / 'n.db'}", "--json",
                         "--best", str(tmp_path / "best.toml"), "-o", str(tmp_path / "d.csv"))
    assert code == 1 and json.loads(out)["best"] is None and not (tmp_path / "best.toml").exists()
    with open(tmp_path / "d.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and err.count("\n") == 1
    assert "delta-pin design: no design in the bounds holds the Ø" in err
    found = __import__("re").search(cause, err)
    assert found, err
    if "time" in found.groupdict():  # the number is the closest trial's own
        closest = min(rows, key=lambda r: float(r["rate_shortfall_s"]))
        assert float(found["time"]) == pytest.approx(float(closest["cycle_time_s"]), rel=1e-3)  # printed to 4 digits


def test_the_design_s_motor_is_labelled_by_its_values(tmp_path):
    """Issue 26, item 3: a varied gear ratio gives the motor a label made of its values (not the example's "30:1
    gearbox"), and best_motor.toml's comment is made of them too; the file reads back to the same motor."""
    from delta_pin.commands.design import motor_toml
    from delta_pin.design import DesignSpace

    example = MotorParams.example()
    assert "30:1 gearbox" in example.name
    _, motor = DesignSpace.create(["gear_ratio"]).apply(DeltaParams(), example, {"gear_ratio": 54.59})
    assert motor.name == "design: servo, 7.16 N·m peak, 2.39 N·m continuous, 5000 rpm, 54.59:1 gearbox"
    text = motor_toml(motor)
    assert "30:1" not in text and "# At the arm (× 54.59): peak 390.9 N·m, continuous 130.5 N·m" in text
    (tmp_path / "m.toml").write_text(text, encoding="utf-8")
    assert MotorParams.from_toml(tmp_path / "m.toml") == motor
    # an unchanged gear ratio keeps the motor as given, label and all
    _, same = DesignSpace.create(["gear_ratio"]).apply(DeltaParams(), example, {"gear_ratio": 30.0})
    assert same == example


@pytest.mark.slow
@pytest.mark.xdist_group("design-study")  # one worker plans the study the four share
def test_best_toml_s_comments_are_its_values(study):
    """best.toml names the motor file beside it and states its box and thresholds as the file holds them."""
    tmp, _ = study
    text = (tmp / "best.toml").read_text(encoding="utf-8")
    params = DeltaParams.from_toml(tmp / "best.toml")
    assert "its motor: best_motor.toml." in text
    assert (f"(+1 cm: x, y within ±{params.x_max:.6g} m, z {params.z_min:.6g} … {params.z_max:.6g} m), det_jx_min = "
            f"{params.det_jx_min:g} and det_jtheta_min = {params.det_jtheta_min:g}:") in text
    assert f"dexterity_min = {params.dexterity_min:g}, replaces" in text and params.dexterity_min == 0.2


@pytest.mark.slow
def test_a_varied_gear_ratio_s_best_motor_file_says_its_ratio(capsys, tmp_path):
    """The issue's case as written: ``--best`` of a study varying the gear ratio; best_motor.toml's label gives the
    file's own ratio, and another --best name gets its own motor file, named in best.toml."""
    code, _, err = run(capsys, "design", "--vary", "gear_ratio", "--trials", "2", "--batch", "2", *FAST,
                       "--storage", f"sqlite:///{tmp_path / 'g.db'}", "--best", str(tmp_path / "mine.toml"))
    assert code == 0, err
    motor = MotorParams.from_toml(tmp_path / "mine_motor.toml")
    assert motor.gear_ratio != 30.0  # a trial's ratio, not the baseline's
    assert motor.name.endswith(f", {motor.gear_ratio:.4g}:1 gearbox") and "30:1" not in motor.name
    assert "its motor: mine_motor.toml." in (tmp_path / "mine.toml").read_text(encoding="utf-8")


# ---------------------------------------------------------------------------- issue 26: interrupted studies
def session_processes(session: int) -> list[str]:
    """The live processes of a session (Linux's /proc), as ``PID: command``: what a run started and left behind."""
    alive = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as fh:
                stat = fh.read()
        except OSError:  # ended meanwhile
            continue
        state, _ppid, _group, sid = stat[stat.rindex(")") + 2:].split()[:4]
        if int(sid) == session and state != "Z":
            with contextlib.suppress(OSError), open(f"/proc/{entry}/cmdline", "rb") as fh:
                alive.append(f"{entry}: {fh.read().replace(bytes(1), b' ').decode(errors='replace')[:120]}")
    return alive


def children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as fh:
                    stat = fh.read()
            except OSError:
                continue
            if int(stat[stat.rindex(")") + 2:].split()[1]) == pid:
                out.append(int(entry))
    return out


def trial_states(db) -> list[str]:
    """The states of the study's trials, read without creating the file or waiting for the writer's lock."""
    if not db.exists():
        return []
    try:
        with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=0.1)) as con:
            return [row[0] for row in con.execute("SELECT state FROM trials ORDER BY number")]
    except sqlite3.Error:  # tables not made yet, or locked by the run: ask again
        return []


INSTANTS = {  # three of them are tested (the study's making is between the first two: test_search.py covers it)
    # the LocalCluster's start: this process has its first child (multiprocessing's resource tracker, started
    # just before the cluster), no storage yet
    "cluster start": lambda proc, db: bool(children(proc.pid)),
    # the storage's file appears: the study is being made
    "storage made": lambda proc, db: db.exists(),
    # the first batch is being evaluated: a trial is running, none has finished
    "first trial": lambda proc, db: "RUNNING" in trial_states(db),
    # a later batch: a trial has finished
    "later": lambda proc, db: "COMPLETE" in trial_states(db),
}


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process table from /proc")
@pytest.mark.skipif(available_cpus() < 2, reason="two Dask workers need two CPUs (--workers is capped by them)")
@pytest.mark.parametrize(("instant", "to_group"), [("cluster start", True), ("first trial", True), ("later", True)],
                         ids=["cluster-start", "first-trial", "later"])
def test_an_interrupted_study_stops_cleanly_and_resumes(tmp_path, capsys, instant, to_group):
    """Issue 26, item 2: SIGINT (to the process group, as Ctrl-C at a terminal sends it, or to the command only) at
    several instants of a run on two Dask workers (the import's instants are the entry point's, tested with it):
    exit 130 and one line, no traceback and no leaked-semaphore warning, no process of the run left, no output or
    temporary file; a storage only once a trial has finished, then with no trial left running, and a second run
    resumes it."""
    db = tmp_path / "s.db"
    argv = ["design", "--vary", "L1", "--trials", "6", "--batch", "2", "--workers", "2", *FAST, "--storage",
            f"sqlite:///{db}", "-o", "designs.csv", "--best", "best.toml"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "delta_pin", *argv], cwd=tmp_path, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 180
        while not INSTANTS[instant](proc, db):
            assert proc.poll() is None, f"the run ended before the instant: {proc.communicate()}"
            assert time.monotonic() < deadline, "the instant never came"
            time.sleep(0.02)
        if to_group:
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)  # stderr's end: every process holding it has ended
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and err.startswith("delta-pin:") and "interrupt" in err and "Traceback" not in err, err
    grace = time.monotonic() + 5  # a process that has closed stderr may still be tearing down
    while session_processes(proc.pid) and time.monotonic() < grace:
        time.sleep(0.05)
    assert session_processes(proc.pid) == []
    left = sorted(p.name for p in tmp_path.iterdir())
    states = trial_states(db)
    if instant == "later":
        assert left == ["s.db"]  # no designs.csv, best.toml or temporary file
        assert "COMPLETE" in states and "RUNNING" not in states, states
        done = states.count("COMPLETE")
        code = main([*argv[:-4], "--workers", "1", "--trials", "2"])
        capsys.readouterr()
        assert code == 0
        after = trial_states(db)
        assert after.count("COMPLETE") == done + 2 and {"RUNNING", "WAITING"}.isdisjoint(after), after
    else:
        assert left == [], left  # no trial finished: no storage either


# ---------------------------------------------------------------------------- a cluster started as a user would
DASK = os.path.join(os.path.dirname(sys.executable), "dask")  # the entry point of this environment's distributed


def port_open(address: str) -> bool:
    """Whether something listens at ``tcp://host:port`` (or ``host:port``)."""
    import socket

    host, _, port = address.removeprefix("tcp://").rpartition(":")
    with contextlib.closing(socket.socket()) as sock:
        sock.settimeout(1.0)
        return sock.connect_ex((host, int(port))) == 0


@pytest.fixture
def dask_cluster(tmp_path):
    """Starts ``dask scheduler`` and ``dask worker`` processes from the command line on 127.0.0.1, each in its own
    session as from its own terminal; ``start(workers, preload=None)`` returns (address, a Client to it). At the end
    each command gets SIGTERM (as a service manager stops it; Ctrl-C to a worker's whole group makes its nanny wait
    8 s and kill the worker process, distributed's own behaviour), workers first, and the fixture checks that every
    process of every session ended without SIGKILL and that no port the cluster listened on is still open."""
    distributed = pytest.importorskip("distributed")
    procs: list[subprocess.Popen] = []
    clients: list = []
    ports: list[str] = []
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}

    def spawn(*argv: str, log: str) -> subprocess.Popen:
        with open(tmp_path / log, "w", encoding="utf-8") as out:
            proc = subprocess.Popen([DASK, *argv], cwd=tmp_path, env=env, stdout=out, stderr=subprocess.STDOUT,
                                    start_new_session=True)
        procs.append(proc)
        return proc

    def start(workers: int, preload: str | None = None):
        info = tmp_path / "scheduler.json"
        # port 0: the scheduler picks a free one and writes it to the scheduler file; its HTTP routes (served
        # even without the dashboard) likewise, instead of taking 8787
        scheduler = spawn("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                          "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(info), log="scheduler.log")
        deadline = time.monotonic() + 60
        while not info.exists() or not info.read_text(encoding="utf-8").strip().endswith("}"):
            assert scheduler.poll() is None, (tmp_path / "scheduler.log").read_text(encoding="utf-8")
            assert time.monotonic() < deadline, "the scheduler never wrote its file"
            time.sleep(0.05)
        written = json.loads(info.read_text(encoding="utf-8"))
        address = written["address"]
        ports.extend([address, *(f"127.0.0.1:{p}" for p in written["services"].values())])
        for k in range(workers):
            spawn("worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                  *(["--preload", preload] if preload else []), log=f"worker{k}.log")
        client = distributed.Client(address, timeout=30, set_as_default=False)
        clients.append(client)
        client.wait_for_workers(workers, timeout=60)
        for worker, state in client.scheduler_info(n_workers=-1)["workers"].items():
            ports.extend([worker, state["nanny"]])
        return address, client

    yield start
    for client in clients:
        client.close()
    killed = []
    # the workers, each to its end, then the scheduler: a worker told to stop by both at once races its own close
    # and its nanny kills it after 8 s
    for proc in procs[::-1]:
        if proc.poll() is None:
            proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            killed.append(proc.args)
    for proc in procs:  # whatever is left of each session, so that a failure leaves no orphan either
        left = session_processes(proc.pid)
        if left:
            killed.append(left)
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert killed == [], f"not ended by SIGTERM: {killed}"
    for log in sorted(tmp_path.glob("worker*.log")):  # nor killed by its nanny
        assert "killed by signal" not in log.read_text(encoding="utf-8"), log.name
    still = [p for p in ports if port_open(p)]
    assert still == [], f"ports still open: {still}"


def stored_trials(db):
    """Each trial of the study in ``db``: number, parameters, objective values and attributes (the metrics)."""
    import optuna

    study = optuna.load_study(study_name="design", storage=f"sqlite:///{db}")
    return [(t.number, t.state.name, t.params, t.values, t.user_attrs) for t in study.get_trials(deepcopy=False)]


def executed(client) -> dict[str, int]:
    """Design evaluations each worker of the cluster has run (its transition log, default 100 000 entries)."""
    # a lambda is sent by value: a function of this module could not be unpickled on a worker
    return client.run(lambda dask_worker: sum(1 for key, start, finish, *_ in dask_worker.state.log
                                              if str(key).startswith("evaluate_design") and start == "executing"
                                              and finish == "memory"))


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process table from /proc")
def test_a_command_line_dask_cluster_runs_the_local_study(dask_cluster, tmp_path, capsys):
    """Issue 29, item 5: ``dask scheduler`` and two ``dask worker`` processes, then ``design --scheduler``: the
    trials of the in-process run with the same seed and batch, bit for bit (the same code on the same numbers; the
    workers' one BLAS thread, like the LocalCluster's, keeps the summation order), evaluated on both workers."""
    address, client = dask_cluster(2)
    argv = ["design", "--vary", "L1,L2", "--trials", "4", "--batch", "2", "--seed", "7", "--cylinder", "0.4", "0.1",
            *FAST]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-m", "delta_pin", *argv, "--scheduler", address, "--storage",
                           f"sqlite:///{tmp_path / 'cluster.db'}", "--json"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["trials"] == 4
    counts = executed(client)
    assert len(counts) == 2 and all(n >= 1 for n in counts.values()) and sum(counts.values()) == 4, counts
    code, _, err = run(capsys, *argv, "--storage", f"sqlite:///{tmp_path / 'local.db'}")
    assert code == 0, err
    cluster, local = stored_trials(tmp_path / "cluster.db"), stored_trials(tmp_path / "local.db")
    assert len(cluster) == 4 and all(t[1] == "COMPLETE" for t in cluster)
    assert cluster == local


WRONG_ENVIRONMENTS = {  # a preload run in the worker before it serves: what the worker's environment lacks
    "without delta_pin": ('import sys\n\nsys.modules["delta_pin"] = None  # as if it were not installed\n',
                          "cannot import delta_pin"),
    "another version": ('import sys\nimport types\n\nsys.modules["delta_pin"] = types.ModuleType("delta_pin")\n'
                        'sys.modules["delta_pin"].__version__ = "0.0.1"\n', "has delta_pin 0.0.1, this process"),
}


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process table from /proc")
@pytest.mark.parametrize("case", sorted(WRONG_ENVIRONMENTS))
def test_a_worker_in_another_environment_is_named_before_any_work(dask_cluster, tmp_path, capsys, case):
    """A worker started in an environment without delta_pin, or with another version (here made by a preload):
    one line naming the worker and what to install, exit 2, no storage made, rather than a traceback from its
    unpickling or numbers of two versions mixed."""
    code_text, says = WRONG_ENVIRONMENTS[case]
    preload = tmp_path / "environment.py"
    preload.write_text(code_text, encoding="utf-8")
    address, client = dask_cluster(1, preload=str(preload))
    worker = next(iter(client.scheduler_info(n_workers=-1)["workers"]))
    code, out, err = run(capsys, "design", "--trials", "1", *FAST, "--scheduler", address, "--storage",
                         f"sqlite:///{tmp_path / 's.db'}")
    assert code == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    assert f"Dask worker {worker} {says}" in err and "every worker" in err, err
    assert not (tmp_path / "s.db").exists()


@pytest.mark.slow
def test_a_sustained_study_reports_the_sustained_rate_and_the_bounds_it_sits_on(tmp_path, capsys):
    """``--objective sustained``: the best design's sustained rate is the library's for that design (the sustained
    search re-run on its robot and motor), it is the study's fastest sustained trial, and a best design pressed
    against a bound is flagged in the JSON and the table (bounds made narrow around the baseline so it must)."""
    from delta_pin.commands.design import summary_table
    from delta_pin.cycle.sustained import sustained_rate
    from delta_pin.design import DesignProblem, DesignSpace, evaluate_design
    from delta_pin.design.evaluate import ACROSS_M, LIFT_M
    from delta_pin.design.search import for_objective

    argv = ["design", "--objective", "sustained", "--vary", "L1", "--bounds", "L1=0.60:0.64", "--trials", "2",
            "--batch", "2", "--storage", f"sqlite:///{tmp_path / 's.db'}", *FAST]
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    s = json.loads(out)
    best = s["best"]
    assert s["objective"] == "sustained" and best["sustained_cycle_time_s"] >= best["cycle_time_s"]
    problem = for_objective(DesignProblem(space=DesignSpace.create(["L1"], {"L1": (0.60, 0.64)}),
                                          options=SolverOptions(20, 20)), "sustained")  # FAST's grids
    # the design's robot, motor and placed cylinder, evaluated without the sustained search (which the next line
    # runs by itself): they do not depend on the objective
    again = evaluate_design(for_objective(problem, "energy"), {"L1": best["L1"]})
    half = 0.5 * ACROSS_M
    z = 0.5 * (again.z_bottom_m + again.z_top_m)
    task = CycleTask(pick=(-half, 0.0, z), place=(half, 0.0, z), height=LIFT_M, payload=problem.payload)
    rate = sustained_rate(again.params, again.motor, task, options=problem.options)
    assert again.sustained_cycle_time_s is None  # not searched twice
    assert best["sustained_cycle_time_s"] == rate.cycle_time_s
    assert best["sustained_binding"] == f"{rate.binding_limit}, motor {rate.binding_motor}"
    width = 0.04
    side = "lower" if best["L1"] - 0.60 <= 0.05 * width else "upper" if 0.64 - best["L1"] <= 0.05 * width else None
    assert best["at_bound"] == ({} if side is None else {"L1": side})
    assert s["bounds"] == {"L1": [0.60, 0.64]}
    table = summary_table(s)
    assert f"sustained {best['sustained_cycle_time_s']:.4f} s ({best['sustained_picks_per_min']:.1f} picks/min, " \
           f"{best['sustained_binding']})" in table
    assert ("at bound" in table) == (side is not None)


def test_at_bound_flags_what_lies_within_its_share_of_a_bound():
    from delta_pin.design import DesignSpace
    from delta_pin.design.space import AT_BOUND_SHARE

    space = DesignSpace.create(["L1", "L2"], {"L1": (0.3, 0.9), "L2": (0.6, 1.4)})
    near = AT_BOUND_SHARE * 0.6
    assert space.at_bound({"L1": 0.3216, "L2": 1.0}) == {"L1": "lower"}  # the default-study best
    assert space.at_bound({"L1": 0.3 + 1.01 * near, "L2": 1.4 - 0.01}) == {"L2": "upper"}
    assert space.at_bound({"L1": 0.6, "L2": 1.0}) == {}
