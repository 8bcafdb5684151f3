"""``delta-pin identify``: the excitation, the identification, the file every command accepts, bad inputs."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from conftest import THESIS

from delta_pin import DeltaParams
from delta_pin.cli import main
from delta_pin.dynamics import torques
from delta_pin.identify import model_torques
from delta_pin.kinematics import joint_motion

PLATFORM = "t,x,y,z,vx,vy,vz,ax,ay,az,tau1,tau2,tau3"


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def read_csv(path):
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def excitation(tmp_path_factory):
    path = tmp_path_factory.mktemp("excite") / "excite.csv"
    assert main(["identify", "--excite", "--iterations", "0", "--dt", "0.004", "-o", str(path)]) == 0
    return path


def test_identify_an_excitation_and_use_the_file_in_torques_and_cycle(excitation, tmp_path, capsys):
    """The excitation's own CSV (the nominal model's torques) identifies the nominal masses back, and
    IDENTIFIED.toml drives ``torques`` (whose torques equal the identified model's) and ``cycle``."""
    out = tmp_path / "identified.toml"
    code, text, err = run(["identify", excitation, "-o", out, "--json"], capsys)
    assert code == 0, err
    summary = json.loads(text)
    values = {k: v["value"] for k, v in summary["parameters"].items()}
    assert values["m1"] == pytest.approx(THESIS.m1, rel=1e-9) and values["mp"] == pytest.approx(THESIS.mp, rel=1e-9)
    assert summary["condition_number"] > 1 and "arm 1's inertia about its shaft" in json.dumps(summary)
    identified = DeltaParams.from_toml(out)
    csv_out = tmp_path / "t1.csv"
    code, _, err = run(["torques", "--trajectory", "1", "--methods", "pinocchio", "--dt", "0.01", "--params", out,
                        "-o", csv_out], capsys)
    assert code == 0, err
    _, table = read_csv(csv_out)
    joints = joint_motion(identified, table[:, 1:4], *_line_rates(identified, table[:, 0]))
    expected = model_torques(identified, "lumped", joints)
    assert np.abs(table[:, 7:10] - expected).max() <= 1e-9 * np.abs(expected).max()
    code, _, err = run(["cycle", "--pick", "-0.1525", "0", "-0.6", "--place", "0.1525", "0", "-0.6", "--points", "40",
                        "--params", out, "-o", tmp_path / "c.csv"], capsys)
    assert code == 0, err


def _line_rates(params, t):
    from delta_pin.straight_line import builtin_trajectory

    traj = builtin_trajectory(1, params, dt=0.01)
    assert np.allclose(traj.t, t)
    return traj.v, traj.a


def test_the_motor_layout_differentiated_identifies_too(excitation, tmp_path, capsys):
    """The motor-angle columns alone (rates and accelerations differentiated, second-order central differences
    at a 4 ms step): the three base parameters within 1 % (the differences' error is ~(ω·dt)²/6 of the
    accelerations; the split of the platform-side mass between mp and the forearms is less certain)."""
    header, table = read_csv(excitation)
    keep = [header.index(c) for c in ("t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3")]
    data = tmp_path / "motors.csv"
    np.savetxt(data, table[:, keep], delimiter=",", header="t,theta1,theta2,theta3,tau1,tau2,tau3", comments="")
    out = tmp_path / "m.toml"
    code, text, err = run(["identify", data, "-o", out, "--json"], capsys)
    assert code == 0, err
    summary = json.loads(text)
    assert summary["layout"] == "motors" and summary["differentiated"] == "rates and accelerations"
    base = {b["name"]: b["value"] for b in summary["base_parameters"]}
    assert base["platform.m"] == pytest.approx(THESIS.lumped_platform_mass, rel=1e-2)
    assert base["arm1.Iyy"] == pytest.approx(THESIS.lumped_arm_inertia, rel=1e-2)
    assert base["arm2.mcx"] == pytest.approx(THESIS.lumped_arm_gravity_moment / THESIS.g, rel=1e-2)


def _write(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in rows) + "\n")


def _static_rows(n):
    joints = joint_motion(THESIS, np.tile([0.05, 0.02, -0.6], (n, 1)))
    tau = torques(THESIS, joints)
    return np.column_stack([np.arange(n) * 1e-3, joints.p, joints.v, joints.a, tau])


@pytest.mark.parametrize("case, rows, extra, fragment", [
    ("static pose", _static_rows(30), ["--min-speed", "0"], "cannot see"),
    ("static pose at rest", _static_rows(30), [], "at least 11"),
    ("too few samples", _static_rows(5), [], "at least 11"),
    ("too few samples, the rotor kept", _static_rows(5), ["--no-rotor"], "at least 9"),
    ("too few samples, the rotor and the friction kept", _static_rows(2), ["--no-rotor", "--no-friction"],
     "at least 3"),
])
def test_unexciting_or_short_data_exit_2_in_one_line(tmp_path, capsys, case, rows, extra, fragment):
    data = tmp_path / "data.csv"
    _write(data, PLATFORM, rows)
    out = tmp_path / "id.toml"
    code, _, err = run(["identify", data, "-o", out, *extra], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and fragment in err, err
    assert not out.exists()


def test_non_finite_missing_columns_and_bad_files_exit_2(tmp_path, capsys):
    rows = _static_rows(12)
    cases = {
        "nan.csv": (PLATFORM, [*rows[:3], [*rows[3][:5], float("nan"), *rows[3][6:]], *rows[4:]],
                    "data row 4 (line 5), column vy must be finite and lie in [-1000, 1000] m/s"),
        "cols.csv": ("t,x,y,z,tau1,tau2,tau3", rows[:, [0, 1, 2, 3, 10, 11, 12]], "lacks columns"),
    }
    for name, (header, body, fragment) in cases.items():
        data = tmp_path / name
        _write(data, header, body)
        code, _, err = run(["identify", data, "-o", tmp_path / "x.toml"], capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1 and fragment in err, err
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00garbage")
    code, _, err = run(["identify", tmp_path / "bin.csv", "-o", tmp_path / "x.toml"], capsys)
    assert code == 2 and "UTF-8" in err
    code, _, err = run(["identify", "-o", tmp_path / "x.toml"], capsys)
    assert code == 2 and "--excite" in err
    code, _, err = run(["identify", tmp_path / "nan.csv", "-o", tmp_path / "x.csv"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.toml").exists() and not (tmp_path / "x.csv").exists()


NOISE_NM = 0.2
"""Torque noise added to the excitation's model torques [N·m]: residuals a report can show."""


@pytest.fixture(scope="module")
def noisy(excitation, tmp_path_factory):
    header, table = read_csv(excitation)
    table[:, -3:] += np.random.default_rng(0).normal(0.0, NOISE_NM, (len(table), 3))
    path = tmp_path_factory.mktemp("noisy") / "noisy.csv"
    np.savetxt(path, table, delimiter=",", header=",".join(header), comments="")
    return path


@pytest.mark.slow
def test_report_writes_figures_and_the_json_summary(noisy, tmp_path, capsys):
    """``--report DIR``: every file, PNGs that decode to a real image, ``summary.json`` equal to ``--json``'s
    object, and the figures' residuals (measured − the identified model over the samples the fit used) of the RMS
    the fit reports (to 1e-9: the same numbers by another route, the model's prediction of the data)."""
    import matplotlib.image

    from delta_pin.identify import identify, load_data, moving_mask
    from delta_pin.viz.identify_plots import REPORT_FILES, fitted_torques

    rep = tmp_path / "rep"  # new, in an existing directory (a missing parent is refused, as for every output)
    code, out, err = run(["identify", noisy, "-o", tmp_path / "id.toml", "--report", rep, "--json"], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert sorted(p.name for p in rep.iterdir()) == sorted(REPORT_FILES)
    assert json.loads((rep / "summary.json").read_text(encoding="utf-8")) == summary
    assert summary["report"] == str(rep)
    for name in REPORT_FILES:
        if name.endswith(".png"):
            image = matplotlib.image.imread(rep / name)
            assert image.shape[0] > 300 and image.shape[1] > 600 and np.ptp(image[..., :3]) > 0.5, name
    md = (rep / "summary.md").read_text(encoding="utf-8")
    assert f"{summary['parameters']['m1']['value']:.6g}" in md and f"{summary['condition_number']:.4g}" in md
    data = load_data(noisy, THESIS)
    result = identify(THESIS, data.joints, data.tau)
    measured, predicted = fitted_torques(result, data.joints, data.tau, moving_mask(data.joints))
    rms = np.sqrt(np.nanmean((measured - predicted) ** 2, axis=0))
    assert np.count_nonzero(np.isfinite(measured[:, 0])) == summary["samples"]
    assert rms == pytest.approx(summary["residual_rms_Nm"], rel=1e-9)
    assert rms == pytest.approx([NOISE_NM] * 3, rel=0.15)  # 400-odd samples of σ = 0.2: RMS within ±15 %


def test_report_bad_directories_exit_2_and_write_nothing(noisy, tmp_path, capsys):
    """An existing file as DIR, a DIR below a file, ``--report`` with ``--excite``, and bad DATA with a good DIR:
    exit 2 in one line, neither the parameter file nor the report written, the file left as it was."""
    afile = tmp_path / "afile"
    afile.write_text("keep", encoding="utf-8")
    bad = tmp_path / "bad.csv"
    _write(bad, PLATFORM, _static_rows(5))
    out = tmp_path / "id.toml"
    cases = [([noisy, "--report", afile], "not a directory"),
             ([noisy, "--report", afile / "rep"], "not a directory"),
             ([noisy, "--report", tmp_path / "missing" / "rep"], f"no such directory {tmp_path / 'missing'}"),
             (["--excite", "--iterations", "0", "--report", tmp_path / "rep"], "--report"),
             ([bad, "--report", tmp_path / "rep"], "at least 11")]
    for extra, fragment in cases:
        code, _, err = run(["identify", *extra, "-o", out if extra[0] != "--excite" else tmp_path / "e.csv"], capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1 and fragment in err, (extra, err)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "bad.csv"], extra
    assert afile.read_text(encoding="utf-8") == "keep"


def test_columns_outside_the_layouts_are_ignored_even_when_not_numbers(excitation, tmp_path, capsys):
    """A log with a text column beside the layout's (an operator's note): only the layout's columns are read, so
    the identification equals the one on the file without it (bit for bit: the same numbers reach the fit)."""
    header, table = read_csv(excitation)
    noted = tmp_path / "noted.csv"
    with open(noted, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([*header, "note"])
        writer.writerows([*map(repr, row), "ok" if k % 2 else "check"] for k, row in enumerate(table.tolist()))
    plain = tmp_path / "plain.csv"
    with open(plain, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows([*map(repr, row)] for row in table.tolist())
    results = []
    for data in (plain, noted):
        code, text, err = run(["identify", data, "-o", tmp_path / f"{data.stem}.toml", "--json"], capsys)
        assert code == 0, err
        results.append({k: v["value"] for k, v in json.loads(text)["parameters"].items()})
    assert results[0] == results[1]


@pytest.mark.slow
def test_a_control_all_log_identifies_the_plant_rotor_and_no_friction(tmp_path, capsys):
    """``delta-pin control --controller all -o LOG`` on the frictionless lumped plant with the example motor (rotor
    0.117 kg·m² at each arm), identified as written: the four controllers' runs pooled, each rotor within 1 % of
    the motor's and m1, mp within 0.5 % of the plant's (its soft closures leave 0.004–0.006 N·m of systematic
    residual), the friction below 0.05 N·m (it was 1.7–2.0 N·m with the rotor fixed at 0). With 0.2 N·m of noise
    on the torques (a drive's current-based estimate) the friction is 0 within 3 standard errors and so are the
    masses and the rotors. ``--controller`` picks one run, an unknown one is refused naming the file's, and
    ``--motor`` writes the rotor beyond the motor's (≈ 0 here)."""
    pytest.importorskip("mujoco")
    from delta_pin import MotorParams

    log = tmp_path / "log.csv"
    code, _, err = run(["control", "--trajectory", "1", "--controller", "all", "-o", log], capsys)
    assert code == 0, err
    rotor = MotorParams.example().reflected_inertia

    def identify_json(data, *extra):
        code, text, err = run(["identify", data, "-o", tmp_path / "id.toml", "--json", *extra], capsys)
        assert code == 0, err
        return json.loads(text)

    summary = identify_json(log)
    assert summary["runs"] == ["pd", "pd-gravity", "pd-feedforward", "computed-torque"]
    value = {k: v["value"] for k, v in summary["parameters"].items()}
    assert [value[f"rotor{i}"] for i in (1, 2, 3)] == pytest.approx([rotor] * 3, rel=0.01)
    assert value["m1"] == pytest.approx(THESIS.m1, rel=5e-3) and value["mp"] == pytest.approx(THESIS.mp, rel=5e-3)
    assert max(value[f"coulomb{i}"] for i in (1, 2, 3)) <= 0.05
    assert max(value[f"viscous{i}"] for i in (1, 2, 3)) <= 0.01
    assert DeltaParams.from_toml(tmp_path / "id.toml").motor_inertias == pytest.approx([rotor] * 3, rel=0.01)

    header, table = read_csv(log)
    torque = [k for k, name in enumerate(header) if name.endswith(("tau1_Nm", "tau2_Nm", "tau3_Nm"))]
    assert len(torque) == 12
    table[:, torque] += np.random.default_rng(3).normal(0.0, NOISE_NM, (len(table), len(torque)))
    noisy = tmp_path / "noisy.csv"
    np.savetxt(noisy, table, delimiter=",", header=",".join(header), comments="")
    params = identify_json(noisy)["parameters"]
    truth = {"m1": THESIS.m1, "mp": THESIS.mp, **{f"rotor{i}": rotor for i in (1, 2, 3)},
             **{f"{kind}{i}": 0.0 for kind in ("viscous", "coulomb") for i in (1, 2, 3)}}
    for name, expected in truth.items():
        assert abs(params[name]["value"] - expected) <= 3 * params[name]["se"], (name, params[name])

    one = identify_json(log, "--controller", "pd-gravity")
    assert one["runs"] == ["pd-gravity"] and one["samples"] < summary["samples"]
    code, _, err = run(["identify", log, "-o", tmp_path / "x.toml", "--controller", "pid"], capsys)
    assert code == 2 and "'pid'" in err and "pd-feedforward" in err and len(err.strip().splitlines()) == 1
    beyond = identify_json(log, "--motor", _example_motor())
    assert beyond["motor_reflected_inertia_kgm2"] == pytest.approx(rotor, rel=1e-15)
    assert np.all(np.abs(beyond["written_motor_inertias_kgm2"]) <= 0.01 * rotor)


def _example_motor():
    from importlib import resources

    return str(resources.files("delta_pin").joinpath("data/motors/example.toml"))


@pytest.mark.slow
def test_a_motor_file_s_rotor_is_counted_once(tmp_path, capsys):
    """An excitation of the robot with the example motor's rotor (``--set I_motor=0.117``, its exact torques):
    identified without ``--motor`` the file holds the whole rotor; with ``--motor`` the example motor only what
    exceeds the motor's (0), so ``cycle``/``control`` adding the motor count it once; with ``--no-rotor --motor``
    the fit uses the motor's rotor (the masses come back exactly) and the file keeps the given robot's 0."""
    from delta_pin import MotorParams

    motor = _example_motor()
    rotor = MotorParams.example().reflected_inertia
    excite = tmp_path / "excite.csv"
    code, _, err = run(["identify", "--excite", "--iterations", "0", "--dt", "0.004", "--set", f"I_motor={rotor!r}",
                        "-o", excite], capsys)
    assert code == 0, err
    cases = {"whole": ([], [rotor] * 3), "beyond": (["--motor", motor], [0.0] * 3),
             "kept": (["--no-rotor", "--motor", motor], [0.0] * 3)}
    for name, (extra, written) in cases.items():
        out = tmp_path / f"{name}.toml"
        code, text, err = run(["identify", excite, "-o", out, "--json", *extra], capsys)
        assert code == 0, err
        values = {k: v["value"] for k, v in json.loads(text)["parameters"].items()}
        assert values["m1"] == pytest.approx(THESIS.m1, rel=1e-9) and values["mp"] == pytest.approx(THESIS.mp,
                                                                                                    rel=1e-9)
        assert DeltaParams.from_toml(out).motor_inertias == pytest.approx(written, rel=1e-9, abs=1e-12), name
    assert values["m2"] == pytest.approx(THESIS.m2, rel=1e-9)


def test_an_empty_data_file_is_refused_in_a_whole_sentence(tmp_path, capsys):
    """Both layouts are told apart by their header, so an empty file cannot be told which columns it misses: the
    line says what it needs, not "a header row with" and nothing after it."""
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    assert main(["identify", str(empty), "-o", str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr().err
    assert err.strip().endswith("empty; it needs a header row naming its columns and rows of numbers"), err
    assert not (tmp_path / "x.toml").exists()


# ---------------------------------------------------------------------------- data files (#26, item 5)
def _cells(excitation):
    """The excitation's header and rows as text cells, to edit one."""
    with open(excitation, newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    return rows[0], rows[1:]


def _save(path, header, rows, *, bom=False, crlf=False):
    text = "\r\n" if crlf else "\n"
    path.write_bytes(("\ufeff" if bom else "").encode() + (text.join(",".join(r) for r in [header, *rows]) + text)
                     .encode("utf-8"))


def _refused(argv, directory, capsys):
    before = {p.name: p.read_bytes() for p in directory.iterdir() if p.is_file()}
    code, _, err = run(argv, capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert {p.name: p.read_bytes() for p in directory.iterdir() if p.is_file()} == before
    return lines[0]


def test_a_spreadsheets_utf8_csv_identifies_as_the_plain_one(excitation, tmp_path, capsys):
    """The issue's case (the byte-order mark read into the first column's name, "t" missing): with CRLF line ends
    too, the file written is the plain file's, byte for byte."""
    header, rows = _cells(excitation)
    for folder, bom in (("plain", False), ("excel", True)):
        (tmp_path / folder).mkdir()
        _save(tmp_path / folder / "data.csv", header, rows, bom=bom, crlf=bom)
        code, _, err = run(["identify", tmp_path / folder / "data.csv", "-o", tmp_path / folder / "id.toml"], capsys)
        assert code == 0, err
    assert (tmp_path / "excel" / "id.toml").read_bytes() == (tmp_path / "plain" / "id.toml").read_bytes()


LIMITS = {  # a column of each kind → its range as the message states it
    "t": "[-1e+10, 1e+10] s", "x": "[-3.32, 3.32] m (twice the robot's reach of 1.66 m",
    "vy": "[-1000, 1000] m/s", "az": "[-100000, 100000] m/s²", "theta1": "[-6.28319, 6.28319] rad",
    "dtheta2": "[-10000, 10000] rad/s", "ddtheta3": "[-1e+07, 1e+07] rad/s²", "tau1": "[-1e+06, 1e+06] N·m"}


@pytest.mark.parametrize("value, shown", [("1e300", "1e+300"), ("-1e300", "-1e+300"), ("nan", "nan"), ("inf", "inf")])
@pytest.mark.parametrize("column", sorted(LIMITS))
def test_a_value_outside_its_columns_physical_range_names_the_row_column_value_and_limit(
        excitation, tmp_path, capsys, column, value, shown):
    """The issue's case: 1e300 gave "numerical failure (overflow encountered in dot)"; now data row 3 (the header
    not counted: line 4) is named with its column, the value and the range; nothing is written."""
    header, rows = _cells(excitation)
    rows[2][header.index(column)] = value
    _save(tmp_path / "data.csv", header, rows)
    line = _refused(["identify", tmp_path / "data.csv", "-o", tmp_path / "id.toml"], tmp_path, capsys)
    finite = "" if "e300" in value else "be finite and "
    assert f"data.csv: data row 3 (line 4), column {column} must {finite}lie in {LIMITS[column]}" in line, line
    assert f"got {shown} {LIMITS[column].split('] ')[1].split(' ')[0]}" in line, line


def test_a_control_logs_spellings_have_the_same_ranges(excitation, tmp_path, capsys):
    header, rows = _cells(excitation)
    spelled = {"t": "t_s", "x": "x_m", "vx": "vx_m_s", "tau1": "tau1_Nm"}
    rows[0][header.index("vx")] = "2e3"
    _save(tmp_path / "log.csv", [spelled.get(name, name) for name in header], rows)
    line = _refused(["identify", tmp_path / "log.csv", "-o", tmp_path / "id.toml"], tmp_path, capsys)
    assert "data row 1 (line 2), column vx_m_s must lie in [-1000, 1000] m/s" in line and "got 2000 m/s" in line


def test_a_column_named_twice_is_refused_naming_it(excitation, tmp_path, capsys):
    header, rows = _cells(excitation)
    k = header.index("tau2")
    _save(tmp_path / "data.csv", [*header, "tau2"], [[*row, row[k]] for row in rows], bom=True)
    line = _refused(["identify", tmp_path / "data.csv", "-o", tmp_path / "id.toml"], tmp_path, capsys)
    assert f"column tau2 appears 2 times in the header (columns {k + 1}, {len(header) + 1})" in line, line


def test_times_must_increase_and_rates_differentiated_from_them_lie_in_range(excitation, tmp_path, capsys):
    """A time that repeats is named by its data row; times in ns read as s (the motor layout, differentiated) give
    rates beyond any motor's, refused before they overflow the regressor."""
    header, rows = _cells(excitation)
    rows[4][0] = rows[3][0]
    _save(tmp_path / "data.csv", header, rows)
    line = _refused(["identify", tmp_path / "data.csv", "-o", tmp_path / "id.toml"], tmp_path, capsys)
    assert f"the times must increase strictly, but data row 5 (line 6) has t = {float(rows[3][0]):g} s after" in line
    header, rows = _cells(excitation)
    keep = [header.index(c) for c in ("t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3")]
    motors = [[repr(float(row[0]) * 1e-9), *(row[k] for k in keep[1:])] for row in rows]
    _save(tmp_path / "ns.csv", [header[k] for k in keep], motors)
    line = _refused(["identify", tmp_path / "ns.csv", "-o", tmp_path / "id.toml"], tmp_path, capsys)
    assert "the motor rates differentiated in time reach" in line and "outside [-10000, 10000] rad/s" in line, line
    assert line.endswith("are the times in s?"), line
