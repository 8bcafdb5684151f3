"""The delta-pin command line: outputs, --help, and one-line errors with exit code 2."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from helpers import REPO_ROOT

from delta_pin.cli import main
from delta_pin.commands.parser import build_parser


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def assert_usage_error(code, err, *fragments):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err  # one line, no traceback
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0]


def subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)


def test_help(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for name in subcommands():
        assert name in out


@pytest.mark.parametrize("command", subcommands())
def test_subcommand_help(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    assert "usage: delta-pin " + command in capsys.readouterr().out


def test_urdf_to_stdout(capsys):
    code, out, _ = run(["urdf"], capsys)
    assert code == 0 and out.lstrip().startswith("<?xml") and "leg3_loop_a" in out


def test_urdf_set_l1(tmp_path, capsys):
    target = tmp_path / "x.urdf"
    code, out, err = run(["urdf", "--set", "L1=0.5", "-o", str(target)], capsys)
    assert code == 0 and out == "" and err == ""
    model = pin.buildModelFromUrdf(str(target))
    for i in (1, 2, 3):
        assert model.jointPlacements[model.getJointId(f"leg{i}_elbow_a")].translation[0] == 0.5


def test_urdf_params_file(tmp_path, capsys):
    f = tmp_path / "robot.toml"
    f.write_text("L2 = 1.1\n")
    code, out, _ = run(["urdf", "--params", str(f), "--mass-model", "adams"], capsys)
    model = pin.buildModelFromXML(out)
    assert code == 0
    assert model.frames[model.getFrameId("leg1_loop_a")].placement.translation[0] == 1.1


@pytest.mark.parametrize(
    "argv, fragments",
    [
        (["urdf", "--set", "L1=-1"], ["L1 must lie in [0.0001, 100] m, got -1 m"]),
        (["urdf", "--set", "colour=3"], ["unknown parameter 'colour'"]),
        (["urdf", "--set", "L1"], ["NAME=VALUE"]),
        (["urdf", "--set", "L1=abc"], ["must be a number"]),
        (["urdf", "--mass-model", "foo"], ["invalid choice: 'foo'"]),
        (["urdf", "--params", "missing.toml"], ["--params missing.toml: no such file"]),
        (["nonsense"], ["invalid choice"]),
        ([], ["required"]),
    ],
)
def test_bad_input(argv, fragments, capsys):
    code, _, err = run(argv, capsys)
    assert_usage_error(code, err, *fragments)


def test_malformed_toml(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text("L1 = [\n")
    code, _, err = run(["urdf", "--params", str(f)], capsys)
    assert_usage_error(code, err, "malformed TOML")


def test_console_script_installed():
    """The installed entry point (or python -m) runs and fails cleanly."""
    exe = shutil.which("delta-pin")
    cmd = [exe] if exe else [sys.executable, "-m", "delta_pin"]
    done = subprocess.run([*cmd, "urdf", "--set", "L1=-1"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr


# ---------------------------------------------------------------------------- answering at once
HEAVY = ("numpy", "scipy", "pinocchio", "matplotlib", "mujoco", "casadi")
"""What the parser's own answers must not import (each costs a tenth of a second to seconds at start-up)."""

PROBE = """
import atexit, json, sys
report = sys.argv.pop()
atexit.register(lambda: open(report, "w").write(json.dumps(sorted({m.split(".")[0] for m in sys.modules}))))
sys.argv = ["delta-pin", *json.loads(sys.argv.pop())]
from delta_pin.cli import run
run()
"""
"""The process entry of the console script, run with the argument vector argv[1] (JSON); at exit it writes the
top-level names of every module loaded to the file argv[2] (after the run's own output, not into it)."""

ANSWERS = [["--help"], ["--version"], ["completion", "bash"], ["completion", "zsh"],
           *([name, "--help"] for name in subcommands())]
REFUSALS = [
    (["--no-such-option"], "the following arguments are required: COMMAND"),
    (["no-such-command"], "invalid choice: 'no-such-command'"),
    (["urdf", "--no-such-option"], "unrecognized arguments: --no-such-option"),
    (["urdf", "--mass-model", "heavy"], "invalid choice: 'heavy'"),
    (["torques", "--trajectory", "1", "--dt", "abc", "-o", "t.csv"], "argument --dt: invalid float value: 'abc'"),
    (["workspace", "--max-samples", "0"], "argument --max-samples: must be a whole number ≥ 1, got 0"),
    (["cycle", "--max-memory-gb", "-1"], "argument --max-memory-gb: must be a finite number of GB > 0, got '-1'"),
    (["steps", "--microsteps", "1.5"], "argument --microsteps: invalid int value: '1.5'"),
    (["completion", "fish"], "invalid choice: 'fish'"),
]


def fresh_run(argv: list[str], tmp_path) -> tuple[int, str, str, set[str]]:
    """``delta-pin argv`` in a fresh interpreter: exit code, stdout, stderr, the top-level modules it loaded."""
    report = tmp_path / "modules.json"
    done = subprocess.run([sys.executable, "-c", PROBE, json.dumps(argv), str(report)], capture_output=True,
                          text=True, timeout=60, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(REPO_ROOT)})
    return done.returncode, done.stdout, done.stderr, set(json.loads(report.read_text()))


@pytest.mark.parametrize("argv", ANSWERS, ids=" ".join)
def test_the_parsers_answers_import_nothing_heavy(argv, tmp_path):
    """--help, every subcommand's --help, --version and the completion scripts come from the parser alone."""
    code, out, err, loaded = fresh_run(argv, tmp_path)
    assert code == 0 and out and err == "", err
    assert sorted(loaded & set(HEAVY)) == []
    assert "delta_pin" in loaded  # else the probe measured nothing


@pytest.mark.parametrize("argv, fragment", REFUSALS, ids=[" ".join(argv) for argv, _ in REFUSALS])
def test_a_bad_option_is_refused_without_importing_anything_heavy(argv, fragment, tmp_path):
    code, out, err, loaded = fresh_run(argv, tmp_path)
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("delta-pin") and fragment in err, err
    assert sorted(loaded & set(HEAVY)) == []


def test_the_probe_sees_a_command_import_the_library(tmp_path):
    # else the tests above would pass on a probe that reports nothing: a run computes, with NumPy
    code, out, _, loaded = fresh_run(["ik", "0", "0", "-0.6"], tmp_path)
    assert code == 0 and out.startswith("encoder angles")
    assert "numpy" in loaded


# ---------------------------------------------------------------------------- torques
def read_csv(path):
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def test_torques_builtin_trajectory(tmp_path, capsys):
    out, plot = tmp_path / "t3.csv", tmp_path / "t3.png"
    code, _, err = run(["torques", "--trajectory", "3", "-o", str(out), "--plot", str(plot)], capsys)
    assert code == 0, err
    header, table = read_csv(out)
    assert header[:7] == ["t_s", "x_m", "y_m", "z_m", "motor1_rad", "motor2_rad", "motor3_rad"]
    assert header[7:] == [f"{m}_tau{k}_Nm" for m in ("pinocchio", "lagrange", "virtual_work") for k in (1, 2, 3)]
    assert np.all(np.isfinite(table))
    assert table[0, 0] == 0.0 and table[-1, 0] == pytest.approx(0.41742346141747666, rel=1e-15)
    np.testing.assert_allclose(table[:, 10:13], table[:, 7:10], atol=1e-9 * np.abs(table[:, 7:10]).max())
    assert plot.stat().st_size > 10_000 and plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_torques_line_and_options(tmp_path, capsys):
    out = tmp_path / "line.csv"
    code, _, err = run(["torques", "--start", "0", "0", "-0.5", "--end", "0.1", "0.1", "-0.6", "--vmax", "1",
                        "--amax", "20", "--methods", "pinocchio", "--mass-model", "adams", "--set", "payload=1",
                        "--thesis-grid", "-o", str(out)], capsys)
    assert code == 0, err
    header, table = read_csv(out)
    assert header[7:] == ["pinocchio_tau1_Nm", "pinocchio_tau2_Nm", "pinocchio_tau3_Nm"] and table.shape == (251, 10)


@pytest.mark.parametrize(
    "extra, fragments",
    [
        (["--start", "0", "0", "-0.6", "--end", "0", "0", "-2", "--vmax", "1", "--amax", "10"],
         ["out of reach", "at t ="]),
        (["--start", "0", "0", "-0.6", "--end", "0.1", "0", "-0.6", "--vmax", "-1", "--amax", "10"],
         ["vmax must be > 0 m/s, got -1.0"]),
        (["--trajectory", "3", "--methods", "pinocchio,euler"], ["unknown method 'euler'"]),
        (["--trajectory", "9"], ["trajectory 9"]),
        (["--trajectory", "3", "--vmax", "1"], ["not both"]),
        (["--start", "0", "0", "-0.6", "--vmax", "1"], ["also needs --end --amax"]),
        ([], ["give --trajectory N"]),
        (["--trajectory", "3", "--dt", "0"], ["dt must be > 0"]),
    ],
)
def test_torques_bad_input(tmp_path, extra, fragments, capsys):
    code, _, err = run(["torques", *extra, "-o", str(tmp_path / "x.csv")], capsys)
    assert_usage_error(code, err, *fragments)
    assert not (tmp_path / "x.csv").exists()


def test_torques_and_view_read_one_line_from_the_shared_options(tmp_path, capsys):
    """One option group for both commands: the same --start/--end/--vmax/--amax give the same line, so
    the viewer's animation starts and ends where the torques' CSV does, after the same duration."""
    import base64
    import re

    import umsgpack

    line = ["--start", "0.1", "-0.05", "-0.55", "--end", "-0.15", "0.1", "-0.7", "--vmax", "1.5", "--amax", "12"]
    csv, html = tmp_path / "line.csv", tmp_path / "line.html"
    assert run(["torques", *line, "--methods", "lagrange", "-o", str(csv)], capsys)[0] == 0
    assert run(["view", *line, "--fps", "25", "--html", str(html)], capsys)[0] == 0
    _, table = read_csv(csv)
    block = html.read_text(encoding="utf-8").split("var commands = [", 1)[1].split("];", 1)[0]
    commands = [umsgpack.unpackb(base64.b64decode(t)) for t in re.findall(r'"([A-Za-z0-9+/=]+)"', block)]
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    track = next(tr for e in anim["animations"] if e["path"].endswith("/platform_0")
                 for tr in e["clip"]["tracks"] if tr["name"] == ".position")
    keys = np.array([k["value"] for k in track["keys"]])
    np.testing.assert_allclose(keys[[0, -1]], table[[0, -1], 1:4], rtol=0, atol=1e-12)
    assert track["keys"][-1]["time"] / 25.0 == pytest.approx(table[-1, 0], rel=1e-12)
