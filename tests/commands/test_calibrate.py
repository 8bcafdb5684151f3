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
from delta_pin.calibrate.kinematic_model import platform_positions
from delta_pin.calibrate.legs import parameter_vector
from delta_pin.calibrate.pose_plan import workspace_poses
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


@pytest.mark.slow
def test_calibrate_writes_a_parameter_file_every_command_accepts(synthetic, tmp_path, capsys):
    root, truth = synthetic
    cal = tmp_path / "CAL.toml"
    code, out, err = run(["calibrate", root / "meas.csv", "-o", cal, "--residual", "gp", "--report", tmp_path / "rep",
                          "--json"], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["fixed"] == ["leg1.RB", "leg2.RB", "leg3.RB"] and summary["identifiable"] == 15
    assert summary["rms_error_before_m"] > 1e-3 and summary["rms_error_in_sample_m"] < 2e-4
    # the deflection is no geometry: leave-one-out (which sees it) is above the expected model error (which cannot)
    assert summary["rms_error_leave_one_out_m"] > summary["rms_error_in_sample_m"] > summary["rms_error_expected_m"]
    assert summary["poses"] == summary["rows"] == 40 and summary["residual_dof"] == 105 and summary["warnings"] == []
    text = (tmp_path / "rep" / "summary.md").read_text(encoding="utf-8")
    assert "| calibrated, in-sample (the poses it was fitted to: not a test) |" in text
    assert "| calibrated, leave-one-out (each pose predicted without it, against its measurement) |" in text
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
    ("theta1,theta2,theta3,x,y,z,sigma_m\n" + "0.1,0.2,0.3,0,0,-0.6,0\n" * 8,
     "data row 1 (line 2), column sigma_m must lie in (0, "),
    ("theta1,theta2,theta3,x,y,z\n" + "0.1,0.2,0.3,0,0,-0.6\n" * 8, "1 distinct pose (8 rows) cannot calibrate"),
    ("theta1,theta2,theta3,x,y,z\n" + "".join(f"{0.1 * k},0.2,0.3,0,0,-0.6\n" for k in range(8)), "cannot separate"),
    ("theta1,theta2,theta3,x,y,z,x\n0.1,0.2,0.3,0,0,-0.6,0\n", "column x appears 2 times in the header (columns 4, 7)"),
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
    (["calibrate", "m.csv", "-o", "c.toml", "--max-change", "0", "5"], "--max-change PERCENT must lie in (0, 100]"),
    (["calibrate", "m.csv", "-o", "c.toml", "--max-change", "5", "200"], "--max-change DEGREES must lie in (0°, 180°]"),
])
def test_bad_points_and_options_exit_2_in_one_line(tmp_path, capsys, monkeypatch, argv, fragment):
    monkeypatch.chdir(tmp_path)
    line = one_error_line(*run(argv, capsys)[::2])
    assert fragment in line, line
    assert list(tmp_path.iterdir()) == []


def test_calibrate_labels_its_errors_and_warns_with_the_minimum_6_poses(tmp_path, capsys):
    """The issue's case, printed "6.66 mm → 6.66 µm" before: now the in-sample figure is labelled as such, beside
    leave-one-out and the expected model error, and the 3 residual degrees of freedom are a warning (stderr);
    --strict refuses and writes nothing."""
    from delta_pin.calibrate import plan_poses

    rng = np.random.default_rng(0)
    truth = perturbed_robot(NOMINAL, rng)
    data, _ = measure(truth, plan_poses(NOMINAL, 6).theta, rng, noise=2e-5)
    write_measurements(tmp_path / "m6.csv", data)
    code, out, err = run(["calibrate", tmp_path / "m6.csv", "-o", tmp_path / "c.toml"], capsys)
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("6 poses: 18 equations, 15 parameters identified") and "3 residual degrees" in lines[0]
    labels = [line.split(":")[0].strip() for line in lines[2:6]]
    assert labels == ["nominal, at the measured poses", "calibrated, in-sample", "calibrated, leave-one-out",
                      "calibrated, expected model error"]
    assert "not a test" in lines[3]
    warnings = err.strip().splitlines()
    assert len(warnings) == 1 and warnings[0].startswith("delta-pin calibrate: warning: only 3 residual degrees")
    code, out, err = run(["calibrate", tmp_path / "m6.csv", "-o", tmp_path / "d.toml", "--strict"], capsys)
    line = one_error_line(code, err)
    assert "calibration refused (strict): only 3 residual degrees of freedom" in line
    assert not (tmp_path / "d.toml").exists()


def test_calibrate_warns_of_5_cm_noise_and_counts_copied_rows_once(tmp_path, capsys):
    from delta_pin.calibrate import plan_poses

    theta = plan_poses(NOMINAL, 40).theta
    rng = np.random.default_rng(0)
    truth = perturbed_robot(NOMINAL, rng)
    noisy, _ = measure(truth, theta, rng, noise=5e-2)
    write_measurements(tmp_path / "noisy.csv", noisy)
    code, out, err = run(["calibrate", tmp_path / "noisy.csv", "-o", tmp_path / "n.toml", "--json"], capsys)
    summary = json.loads(out)
    assert code == 0 and summary["warnings"] and len(err.strip().splitlines()) == len(summary["warnings"])
    assert summary["warnings"][0].startswith("implausible change from nominal: leg1.L2")
    assert "the data do not determine" in err and "no better than the nominal model" in err
    code, _, err = run(["calibrate", tmp_path / "noisy.csv", "-o", tmp_path / "s.toml", "--strict"], capsys)
    assert "calibration refused (strict): implausible change from nominal" in one_error_line(code, err)
    assert not (tmp_path / "s.toml").exists()
    clean, _ = measure(truth, theta, rng, noise=2e-5)
    write_measurements(tmp_path / "twice.csv", Measurements(np.vstack([clean.theta] * 2),
                                                             np.vstack([clean.position] * 2)))
    write_measurements(tmp_path / "once.csv", clean)
    summaries = {}
    for name in ("once", "twice"):
        code, out, err = run(["calibrate", tmp_path / f"{name}.csv", "-o", tmp_path / f"{name}.toml", "--json"],
                             capsys)
        assert code == 0
        summaries[name] = json.loads(out)
    assert summaries["twice"]["copies_dropped"] == 40 and summaries["twice"]["poses"] == 40
    assert summaries["twice"]["warnings"] == ["40 of the 80 rows are exact copies of earlier rows (the first: data "
                                              "row 41 repeats row 1) and count once: a copied row is not another "
                                              "measurement"]
    for key in ("rms_error_in_sample_m", "rms_error_leave_one_out_m", "rms_error_expected_m", "sigma_m"):
        assert summaries["twice"][key] == pytest.approx(summaries["once"][key], rel=1e-12), key
    assert (tmp_path / "once.toml").read_text() == (tmp_path / "twice.toml").read_text()


def test_the_sample_budget_names_the_measurements_argument(tmp_path, capsys):
    """``calibrate`` reads its measurements from a positional MEASUREMENTS.csv, not from ``--input`` (the option of
    ik and fk that share the row budget): the refusal names the argument the user gave."""
    table = tmp_path / "poses.csv"
    table.write_text("theta1,theta2,theta3,x,y,z\n")
    assert main(["calibrate", str(table), "--max-samples", "1", "-o", str(tmp_path / "o.toml")]) == 2
    err = capsys.readouterr().err
    assert f"MEASUREMENTS {table} (up to" in err and "--input" not in err and err.count("\n") == 1


# ---------------------------------------------------------------------------- data files (#26, item 5)
def excel(text: str) -> bytes:
    """``text`` as a spreadsheet program saves "CSV UTF-8": a byte-order mark, CRLF line ends."""
    return ("\ufeff" + text.replace("\n", "\r\n")).encode("utf-8")


def files(directory) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir()) if p.is_file()}


def refused_file(argv, directory, capsys) -> str:
    """Run ``argv``; exit 2, one line, every file of ``directory`` as it was and none added."""
    before = files(directory)
    line = one_error_line(*run(argv, capsys)[::2])
    assert files(directory) == before
    return line


@pytest.mark.parametrize("argv, text", [
    (["ik", "--input", "FILE", "-o", "out.csv"], "x,y,z\n0.1,0,-0.6\n\n-0.2,0.1,-0.5\n"),
    (["fk", "--input", "FILE", "-o", "out.csv"], "theta1,theta2,theta3\n0.1,0.2,0.3\n\n0.3,0.2,0.1\n"),
])
def test_a_spreadsheets_utf8_csv_reads_as_the_plain_one(tmp_path, capsys, argv, text):
    """The issue's case: the byte-order mark was read into the first column's name ("missing column x"); with CRLF
    line ends and a blank line too, the output is byte for byte the plain file's."""
    outputs = {}
    for name, content in (("plain.csv", text.encode("utf-8")), ("excel.csv", excel(text))):
        (tmp_path / name).write_bytes(content)
        out = tmp_path / f"out-{name}"
        code, _, err = run([str(tmp_path / name) if a == "FILE" else out if a == "out.csv" else a for a in argv],
                           capsys)
        assert code == 0, err
        outputs[name] = out.read_bytes()
    assert outputs["excel.csv"] == outputs["plain.csv"]


def test_calibrate_reads_a_spreadsheets_utf8_csv_as_the_plain_one(synthetic, tmp_path, capsys):
    root, _ = synthetic
    (tmp_path / "excel.csv").write_bytes(excel((root / "meas.csv").read_text(encoding="utf-8")))
    for source, out in ((root / "meas.csv", tmp_path / "plain.toml"), (tmp_path / "excel.csv", tmp_path / "x.toml")):
        code, _, err = run(["calibrate", source, "-o", out], capsys)
        assert code == 0, err
    assert (tmp_path / "x.toml").read_text() == (tmp_path / "plain.toml").read_text()


THESIS_POSITION = "[-3.32, 3.32] m (twice the robot's reach of 1.66 m"  # reach |0.21 − 0.05| + 0.62 + 0.88 m
ANGLE = "[-6.28319, 6.28319] rad (one turn either way"
SIGMA = "(0, 1.66] m (above 0 and within the robot's reach of 1.66 m"
POSES_TEXT = "theta1,theta2,theta3,x,y,z,sigma_m\n" + "".join(
    f"{0.1 * k},{0.2 - 0.05 * k},{0.05 * k},{0.01 * k},{-0.02 * k},-0.6,1e-5\n" for k in range(8))


@pytest.mark.parametrize("value, shown", [("1e300", "1e+300"), ("nan", "nan"), ("inf", "inf"), ("-inf", "-inf")])
@pytest.mark.parametrize("argv, header, column, limit", [
    (["ik", "--input", "FILE", "-o", "out.csv"], "x,y,z", "z", THESIS_POSITION),
    (["fk", "--input", "FILE", "-o", "out.csv"], "theta1,theta2,theta3", "theta2", ANGLE),
    (["calibrate", "FILE", "-o", "out.toml"], None, "theta3", ANGLE),
    (["calibrate", "FILE", "-o", "out.toml"], None, "x", THESIS_POSITION),
    (["calibrate", "FILE", "-o", "out.toml"], None, "sigma_m", SIGMA),
])
def test_a_value_outside_its_columns_physical_range_names_the_row_column_value_and_limit(
        tmp_path, capsys, monkeypatch, argv, header, column, limit, value, shown):
    """The issue's case: 1e300 gave "numerical failure (overflow encountered in dot)"; now data row 3 (the header
    not counted; line 4 of the file) is named with its column, the value and the range, and nothing is written."""
    monkeypatch.chdir(tmp_path)
    if header is None:
        lines = POSES_TEXT.splitlines()
    else:
        lines = [header, *(",".join(["0.1", "0.05", "-0.6"] if header == "x,y,z" else ["0.1", "0.2", "0.3"])
                           for _ in range(4))]
    names = lines[0].split(",")
    cells = lines[3].split(",")
    cells[names.index(column)] = value
    lines[3] = ",".join(cells)
    (tmp_path / "data.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    line = refused_file(["data.csv" if a == "FILE" else a for a in argv], tmp_path, capsys)
    finite = "" if value == "1e300" else "be finite and "
    assert f"data.csv: data row 3 (line 4), column {column} must {finite}lie in {limit}" in line, line
    assert line.endswith(f"got {shown} {'rad' if 'rad' in limit else 'm'}"), line


def test_the_position_range_follows_the_robot(tmp_path, capsys, monkeypatch):
    """A smaller robot (L1 0.3, L2 0.5, RA 0.1, RB 0.04 m: reach 0.86 m) admits positions within 1.72 m, the
    thesis robot within 3.32 m: 2 m is refused on the one and an unreachable row of the other."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.csv").write_text("x,y,z\n0.05,0,-0.5\n2,0,-0.5\n", encoding="utf-8")
    small = ["--set", "L1=0.3", "--set", "L2=0.5", "--set", "RA=0.1", "--set", "RB=0.04"]
    line = refused_file(["ik", "--input", "p.csv", "-o", "o.csv", *small], tmp_path, capsys)
    assert "data row 2 (line 3), column x must lie in [-1.72, 1.72] m (twice the robot's reach of 0.86 m" in line
    code, out, err = run(["ik", "--input", "p.csv", "-o", "o.csv", "--json"], capsys)
    assert code == 0 and json.loads(out)["unreachable_rows"] == [2], err


@pytest.mark.parametrize("argv, header", [
    (["ik", "--input", "FILE", "-o", "out.csv"], "x,y,z,x"),
    (["fk", "--input", "FILE", "-o", "out.csv"], "theta1,theta2,theta3,theta2"),
    (["calibrate", "FILE", "-o", "out.toml"], "theta1,theta2,theta3,x,y,z,y"),
])
def test_a_column_named_twice_is_refused_naming_it_with_a_byte_order_mark_too(tmp_path, capsys, monkeypatch, argv,
                                                                              header):
    monkeypatch.chdir(tmp_path)
    twice = header.rsplit(",", 1)[1]
    columns = [k + 1 for k, name in enumerate(header.split(",")) if name == twice]
    text = header + "\n" + ",".join(["0.1"] * (header.count(",") + 1)) + "\n"
    for data in (text.encode("utf-8"), excel(text)):
        (tmp_path / "data.csv").write_bytes(data)
        line = refused_file(["data.csv" if a == "FILE" else a for a in argv], tmp_path, capsys)
        assert (f"column {twice} appears 2 times in the header (columns {columns[0]}, {columns[1]}); each column "
                "must be named once") in line, line
