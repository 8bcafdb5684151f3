"""The delta-pin command line: outputs, --help, and one-line errors with exit code 2."""

import shutil
import subprocess
import sys

import pinocchio as pin
import pytest

from delta_pin.cli import build_parser, main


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
        (["urdf", "--set", "L1=-1"], ["L1 must be > 0 m, got -1.0"]),
        (["urdf", "--set", "colour=3"], ["unknown parameter 'colour'"]),
        (["urdf", "--set", "L1"], ["NAME=VALUE"]),
        (["urdf", "--set", "L1=abc"], ["must be a number"]),
        (["urdf", "--mass-model", "foo"], ["invalid choice: 'foo'"]),
        (["urdf", "--params", "missing.toml"], ["not found"]),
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
