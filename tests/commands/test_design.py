"""``delta-pin design``: its files, the independent re-check of the best design, bad input.

Tolerances: ``delta-pin cycle`` on ``best.toml`` runs the planner on the same parameters and grids as
the study's evaluation, so the cycle time and energy agree to 1e-6 relative (the issue's bound; in
practice bit for bit). The workspace's 1° grid check uses the same floor as the design (0.2).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from helpers import REPO_ROOT

from delta_pin import DeltaParams, MotorParams, inverse_kinematics, jacobians
from delta_pin.cli import main
from delta_pin.design import DESIGN_OPTIONS

ROOT = REPO_ROOT
FAST = ["--points", "40", "--energy-points", "30"]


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


@pytest.mark.slow
def test_workspace_confirms_the_best_design_s_cylinder_on_the_1_degree_grid(study, capsys):
    """``delta-pin workspace --params best.toml --step-deg 1``: every grid configuration inside the placed
    cylinder satisfies every constraint and the dexterity floor (recomputed here by an SVD), and the grid
    covers the cylinder (each point of a 2 cm lattice in it has a grid point within 2 cm)."""
    from scipy.spatial import cKDTree

    tmp, summary = study
    cyl = summary["best"]["cylinder"]
    code, out, _ = run(capsys, "workspace", "--params", str(tmp / "best.toml"), "--step-deg", "1", "--json",
                       "-o", str(tmp / "grid.npz"))
    assert code == 0
    data = np.load(tmp / "grid.npz")
    pts, theta, flags = data["points_m"], data["theta_rad"], data["violations"]
    inside = (np.hypot(pts[:, 0], pts[:, 1]) <= 0.5 * cyl["diameter_m"]) & (pts[:, 2] >= cyl["z_bottom_m"]) \
        & (pts[:, 2] <= cyl["z_top_m"])
    assert inside.sum() > 10_000
    assert np.all(flags[inside] == 0)
    j_x, j_theta = jacobians(DeltaParams.from_toml(tmp / "best.toml"), pts[inside], theta[inside])
    sv = np.linalg.svd(np.linalg.solve(j_x, j_theta[:, :, None] * np.eye(3)), compute_uv=False)
    assert (sv[:, 2] / sv[:, 0]).min() >= 0.2
    g = np.arange(-0.4, 0.41, 0.02)
    x, y, zz = np.meshgrid(g, g, np.linspace(cyl["z_bottom_m"], cyl["z_top_m"], 16), indexing="ij")
    lattice = np.column_stack([x.ravel(), y.ravel(), zz.ravel()])
    lattice = lattice[np.hypot(lattice[:, 0], lattice[:, 1]) <= 0.4]
    assert cKDTree(pts[inside]).query(lattice)[0].max() <= 0.02
    # and the robot reaches every lattice point (the IK raises for one out of reach)
    inverse_kinematics(DeltaParams.from_toml(tmp / "best.toml"), lattice)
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
])
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, argv, match):
    out_csv = tmp_path / "d.csv"
    code, _, err = run(capsys, "design", "--trials", "1", *FAST, "-o", str(out_csv), *argv)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert __import__("re").search(match, err), err
    assert not out_csv.exists()


@pytest.mark.slow
def test_an_unreachable_scheduler_is_named(capsys, tmp_path, monkeypatch):
    import delta_pin.design.parallel as parallel

    monkeypatch.setattr(parallel, "CONNECT_TIMEOUT_S", 2.0)
    monkeypatch.setattr(parallel.DaskEvaluator.__init__, "__defaults__", (2, None, 2.0))
    code, _, err = run(capsys, "design", "--trials", "1", *FAST, "--scheduler", "tcp://127.0.0.1:9",
                       "--storage", f"sqlite:///{tmp_path / 's.db'}")
    assert code == 2 and "tcp://127.0.0.1:9" in err and err.count("\n") == 1


@pytest.mark.slow
def test_a_cylinder_no_design_holds_exits_1_with_the_closest_shortfall(capsys, tmp_path):
    """A valid study whose answer is no: exit 1 (not a bad input), the trials' CSV written, no best.toml."""
    code, out, err = run(capsys, "design", "--vary", "L1", "--trials", "2", "--batch", "2", *FAST,
                         "--cylinder", "3.0", "0.3", "--storage", f"sqlite:///{tmp_path / 'n.db'}", "--json",
                         "--best", str(tmp_path / "best.toml"), "-o", str(tmp_path / "d.csv"))
    assert code == 1 and json.loads(out)["best"] is None and not (tmp_path / "best.toml").exists()
    assert len((tmp_path / "d.csv").read_text().splitlines()) == 3  # header + the two trials
    assert "no design in the bounds holds the Ø 3 × 0.3 m cylinder" in err and "is short by" in err
    short = float(err.split("is short by ")[1].split(" m")[0])
    assert math.isfinite(short) and short > 0.3  # no layer holds a 3 m disc: the shortfall exceeds H
