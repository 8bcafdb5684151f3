"""``delta-pin ik``, ``fk`` and ``calibrate`` on the command line: round trips, the calibrated file accepted by the
other commands, the residual applied by ``fk``, and bad input (exit 2, one line, no file left).

Tolerances: ik∘fk of the command line's printed numbers 1e-12 (17 significant digits in the CSV, ~1e-16
relative); a calibration of synthetic measurements ≤ 3 × 20 µm held out (the issue's bound; the library
test measures it on 500 poses, here 200 keep it short).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from delta_pin import DeltaParams
from delta_pin.calibrate import Measurements, write_measurements
from delta_pin.calibrate.legs import parameter_vector
from delta_pin.calibrate.model import platform_positions
from delta_pin.calibrate.plan import workspace_poses
from delta_pin.calibrate.synthetic import measure, perturbed_robot
from delta_pin.cli import main

NOMINAL = DeltaParams()


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(code, err):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("delta-pin"), err
    return lines[0]


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """A synthetic robot (±2 mm, ±0.5°), 40 planned poses measured with 20 µm noise, its calibration files."""
    root = tmp_path_factory.mktemp("calibration")
    assert main(["calibrate", "--plan", "40", "-o", str(root / "poses.csv")]) == 0
    from delta_pin import read_measurements

    plan = read_measurements(root / "poses.csv")
    rng = np.random.default_rng(4)
    truth = perturbed_robot(NOMINAL, rng)
    data, _ = measure(truth, plan.theta, rng, noise=2e-5, compliance=3e-5)
    write_measurements(root / "meas.csv", data)
    return root, truth


def test_ik_and_fk_are_inverse_on_the_command_line_and_in_files(tmp_path, capsys):
    code, out, _ = run(["ik", "0.1", "-0.05", "-0.6", "--json"], capsys)
    assert code == 0
    theta = json.loads(out)["encoder_angles_rad"]
    code, out, _ = run(["fk", *theta, "--json"], capsys)
    assert code == 0 and np.allclose(json.loads(out)["position_m"], [0.1, -0.05, -0.6], atol=1e-12, rtol=0)
    points = tmp_path / "p.csv"
    points.write_text("x,y,z\n0.1,0,-0.6\n0,0,-3\n-0.2,0.1,-0.5\n", encoding="utf-8")
    code, out, _ = run(["ik", "--input", points, "-o", tmp_path / "a.csv", "--json"], capsys)
    assert code == 0 and json.loads(out) == {"points": 3, "reachable": 2, "unreachable_rows": [2],
                                             "upper_branch_rows": [], "singular_rows": [],
                                             "output": str(tmp_path / "a.csv")}
    rows = (tmp_path / "a.csv").read_text().splitlines()
    assert rows[0] == "x,y,z,theta1,theta2,theta3,reachable"
    assert rows[2].split(",")[3:] == ["", "", "", "0"]  # unreachable: no numbers, never NaN
    assert "nan" not in (tmp_path / "a.csv").read_text().lower()
    code, _, _ = run(["fk", "--input", tmp_path / "a.csv", "-o", tmp_path / "b.csv"], capsys)
    assert code == 2  # the empty cells of the unreachable row are not numbers: refused, not guessed
    reachable = tmp_path / "r.csv"
    reachable.write_text("\n".join(r for r in rows if not r.endswith(",0")) + "\n", encoding="utf-8")
    assert run(["fk", "--input", reachable, "-o", tmp_path / "b.csv"], capsys)[0] == 0
    back = np.loadtxt(tmp_path / "b.csv", delimiter=",", skiprows=1)
    assert np.abs(back[:, 3:6] - [[0.1, 0, -0.6], [-0.2, 0.1, -0.5]]).max() < 1e-12


def test_calibrate_writes_a_parameter_file_every_command_accepts(synthetic, tmp_path, capsys):
    root, truth = synthetic
    cal = tmp_path / "CAL.toml"
    code, out, err = run(["calibrate", root / "meas.csv", "-o", cal, "--residual", "gp", "--report", tmp_path / "rep",
                          "--json"], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["fixed"] == ["leg1.RB", "leg2.RB", "leg3.RB"] and summary["identifiable"] == 15
    assert summary["rms_error_before_m"] > 1e-3 and summary["rms_error_after_m"] < 2e-4
    assert sorted(p.name for p in (tmp_path / "rep").iterdir()) == sorted(
        ["residuals.png", "parameters.png", "singular_values.png", "summary.md", "summary.json"])
    assert (tmp_path / "CAL.residual.npz").is_file()
    calibrated = DeltaParams.from_toml(cal)
    assert not calibrated.is_symmetric
    # every other command takes it
    assert run(["torques", "--trajectory", "1", "--params", cal, "-o", tmp_path / "t.csv"], capsys)[0] == 0
    assert run(["workspace", "--params", cal, "--step-deg", "30", "--json"], capsys)[0] == 0
    assert run(["cycle", "--pick", "-0.1525", "0", "-0.6", "--place", "0.1525", "0", "-0.6", "--points", "40",
                "--params", cal, "--json"], capsys)[0] == 0
    code, out, _ = run(["ik", "0", "0", "-0.6", "--params", cal, "--json"], capsys)
    assert code == 0
    theta = np.array(json.loads(out)["encoder_angles_rad"])
    # the calibrated ik against the truth: within the calibration's accuracy plus the deflection it cannot see
    p_true, _ = platform_positions(parameter_vector(truth), theta[None])
    assert np.linalg.norm(p_true[0] - [0, 0, -0.6]) < 1e-3
    # fk --residual adds the learned correction: held-out poses closer to the deflected truth than geometry alone
    _, theta_h = workspace_poses(NOMINAL, 200, np.random.default_rng(8))
    _, exact = measure(truth, theta_h, np.random.default_rng(0), noise=0.0, compliance=3e-5)
    write_measurements(tmp_path / "h.csv", Measurements(theta_h, exact))
    errors = {}
    for label, extra in (("geometry", []), ("residual", ["--residual", tmp_path / "CAL.residual.npz"])):
        assert run(["fk", "--input", tmp_path / "h.csv", "--params", cal, "-o", tmp_path / f"{label}.csv",
                    *extra], capsys)[0] == 0
        p = np.loadtxt(tmp_path / f"{label}.csv", delimiter=",", skiprows=1)[:, 3:6]
        errors[label] = np.sqrt(np.mean(np.sum((p - exact) ** 2, axis=1)))
    assert errors["residual"] <= 0.5 * errors["geometry"], errors
    # the residual belongs to the calibrated robot: refused with another one
    line = one_error_line(*run(["fk", "0.2", "0.2", "0.2", "--residual", tmp_path / "CAL.residual.npz"], capsys)[::2])
    assert "another robot" in line


def test_the_plan_command_reports_o1_against_random_poses(tmp_path, capsys):
    code, out, _ = run(["calibrate", "--plan", "12", "--candidates", "300", "-o", tmp_path / "p.csv", "--json"],
                       capsys)
    summary = json.loads(out)
    assert code == 0 and summary["poses"] == 12 and summary["o1_gain"] > 1.0
    assert len((tmp_path / "p.csv").read_text().splitlines()) == 13


@pytest.mark.parametrize("content, fragment", [
    ("theta1,theta2,theta3,x,y,z\n" + "0.1,0.2,0.3,0,0,-0.6\n" * 5, "at least 6 poses"),
    ("theta1,theta2,theta3,x,y\n0.1,0.2,0.3,0,0\n", "missing column z"),
    ("theta1,theta2,theta3,x,y,z\n0.1,nan,0.3,0,0,-0.6\n", "must be finite"),
    ("theta1,theta2,theta3,x,y,z\n0.1,inf,0.3,0,0,-0.6\n", "must be finite"),
    ("theta1,theta2,theta3,x,y,z\n0.1,abc,0.3,0,0,-0.6\n", "not a number"),
    ("theta1,theta2,theta3,x,y,z\n", "no data rows"),
    ("", "empty"),
    ("theta1,theta2,theta3,x,y,z,sigma_m\n" + "0.1,0.2,0.3,0,0,-0.6,0\n" * 8, "sigma_m must be > 0"),
    ("theta1,theta2,theta3,x,y,z\n" + "0.1,0.2,0.3,0,0,-0.6\n" * 8, "cannot separate"),
])
def test_bad_measurements_exit_2_in_one_line_and_write_nothing(tmp_path, capsys, content, fragment):
    bad = tmp_path / "m.csv"
    bad.write_text(content, encoding="utf-8")
    line = one_error_line(*run(["calibrate", bad, "-o", tmp_path / "c.toml", "--report", tmp_path / "rep"],
                               capsys)[::2])
    assert fragment in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv"]


@pytest.mark.parametrize("argv, fragment", [
    (["ik", "0", "0", "-3"], "out of reach"),
    (["ik", "0", "nan", "-0.6"], "finite"),
    (["ik", "0", "0"], "three numbers"),
    (["fk", "0", "0", "0", "--set", "L2=0.3"], "cannot close"),
    (["fk", "0.1", "0.2", "0.3", "-o", "x.csv"], "--input"),
    (["calibrate", "-o", "c.toml"], "--plan"),
    (["calibrate", "--plan", "2", "-o", "p.csv"], "pose count"),
    (["calibrate", "--plan", "10", "-o", "p.toml"], "extension"),
])
def test_bad_points_and_options_exit_2_in_one_line(tmp_path, capsys, monkeypatch, argv, fragment):
    monkeypatch.chdir(tmp_path)
    line = one_error_line(*run(argv, capsys)[::2])
    assert fragment in line, line
    assert list(tmp_path.iterdir()) == []
