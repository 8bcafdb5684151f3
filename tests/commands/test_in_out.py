"""No output may be one of the inputs (``delta_pin.commands._in_out``; issue "Bad input, round 2", item 4).

``ik --input F.csv -o F.csv`` exited 0 and replaced its input. Every command that reads and writes files is run
here with an output that is one of its inputs, under every name a file has: the same path, another spelling, a
symbolic link, a hard link, and an input given through a link to the output; and with an output directory that
would overwrite an input. Each run must exit 2 with one line naming both options, and leave every file (content,
inode, links) as it was.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from helpers import refused as promise_refused

from delta_pin.cli import main
from delta_pin.commands._in_out import (
    SameFileError,
    claim_dir,
    claim_input,
    claim_output,
    claim_read_write,
    invocation,
    same_file,
)

PICK_PLACE = ["--pick", "-0.1525", "0", "-0.6", "--place", "0.1525", "0", "-0.6"]
ROBOT = "L1 = 0.62\n"  # a valid parameter file: the refusal must not depend on the input being unreadable
MOTOR = (Path(__file__).resolve().parents[2] / "delta_pin" / "data" / "motors" / "example.toml").read_text("utf-8")
POINTS = "x,y,z\n0,0,-0.6\n"
ANGLES = "theta1,theta2,theta3\n0.1,0.2,0.3\n"
POSES = "theta1,theta2,theta3,x,y,z\n0.1,0.2,0.3,0,0,-0.6\n"

# name → (argv with IN for the input and OUT for the output, the input's file name and content, the input's
# option, the output's option as messages name it); the other files an invocation needs are made by `scene`
FILE_CASES = {
    "urdf -o / --params": (["urdf", "--params", "IN", "-o", "OUT"], "F.xml", ROBOT, "--params", "-o/--output"),
    "mjcf -o / --params": (["mjcf", "--params", "IN", "-o", "OUT"], "F.xml", ROBOT, "--params", "-o/--output"),
    "torques -o / --params": (["torques", "--trajectory", "1", "--params", "IN", "-o", "OUT"], "F.csv", ROBOT,
                              "--params", "-o/--output"),
    "torques --plot / --params": (["torques", "--trajectory", "1", "--params", "IN", "-o", "t.csv", "--plot", "OUT"],
                                  "F.png", ROBOT, "--params", "--plot"),
    "workspace -o / --params": (["workspace", "--params", "IN", "-o", "OUT"], "F.npz", ROBOT, "--params",
                                "-o/--output"),
    "view --html / --params": (["view", "--params", "IN", "--html", "OUT"], "F.html", ROBOT, "--params", "--html"),
    "cycle -o / --motor": (["cycle", *PICK_PLACE, "--motor", "IN", "-o", "OUT"], "F.csv", MOTOR, "--motor",
                           "-o/--output"),
    "cycle --plot / --params": (["cycle", *PICK_PLACE, "--params", "IN", "--plot", "OUT"], "F.png", ROBOT,
                                "--params", "--plot"),
    "steps -o / --motor": (["steps", *PICK_PLACE, "--motor", "IN", "-o", "OUT"], "F.csv", MOTOR, "--motor",
                           "-o/--output"),
    "control -o / --motor": (["control", "--trajectory", "1", "--controller", "pd", "--motor", "IN", "-o", "OUT"],
                             "F.csv", MOTOR, "--motor", "-o/--output"),
    "control --plot / --params": (["control", "--trajectory", "1", "--controller", "pd", "--params", "IN", "--plot",
                                   "OUT"], "F.png", ROBOT, "--params", "--plot"),
    "design -o / --params": (["design", "--params", "IN", "-o", "OUT"], "F.csv", ROBOT, "--params", "-o/--output"),
    "design --best / --params": (["design", "--params", "IN", "--best", "OUT"], "F.toml", ROBOT, "--params",
                                 "--best"),
    "design --best's motor / --motor": (["design", "--motor", "IN", "--best", "B.toml"], "B_motor.toml", MOTOR,
                                        "--motor", "--best (its motor)"),
    "design -o / --storage": (["design", "--storage", "sqlite:///IN", "-o", "OUT"], "F.csv", "", "--storage",
                              "-o/--output"),
    "design --storage / --params": (["design", "--params", "IN", "--storage", "sqlite:///OUT"], "F.toml", "",
                                    "--params", "--storage"),
    "record -o / --params": (["record", "--trajectory", "1", "--params", "IN", "-o", "OUT"], "F.mcap", ROBOT,
                             "--params", "-o/--output"),
    "ik -o / --input": (["ik", "--input", "IN", "-o", "OUT"], "F.csv", POINTS, "--input", "-o/--output"),
    "ik -o / --params": (["ik", "--input", "p.csv", "--params", "IN", "-o", "OUT"], "F.csv", ROBOT, "--params",
                         "-o/--output"),
    "fk -o / --input": (["fk", "--input", "IN", "-o", "OUT"], "F.csv", ANGLES, "--input", "-o/--output"),
    "fk -o / --residual": (["fk", "--input", "a.csv", "--residual", "IN", "-o", "OUT"], "F.csv", "", "--residual",
                           "-o/--output"),
    "calibrate -o / MEASUREMENTS": (["calibrate", "IN", "-o", "OUT"], "F.toml", POSES, "MEASUREMENTS.csv",
                                    "-o/--output"),
    "calibrate -o / --params": (["calibrate", "m.csv", "--params", "IN", "-o", "OUT"], "F.toml", ROBOT, "--params",
                                "-o/--output"),
    "calibrate --residual / --params": (["calibrate", "m.csv", "--params", "IN", "-o", "C.toml", "--residual",
                                         "mlp"], "C.residual.npz", ROBOT, "--params", "--residual"),
    "calibrate --plan -o / --params": (["calibrate", "--plan", "10", "--params", "IN", "-o", "OUT"], "F.csv", ROBOT,
                                       "--params", "-o/--output"),
    "identify -o / DATA": (["identify", "IN", "-o", "OUT"], "F.toml", POINTS, "DATA", "-o/--output"),
    "identify -o / --motor": (["identify", "d.csv", "--motor", "IN", "-o", "OUT"], "F.toml", MOTOR, "--motor",
                              "-o/--output"),
    "identify --excite -o / --motor": (["identify", "--excite", "--motor", "IN", "-o", "OUT"], "F.csv", MOTOR,
                                       "--motor", "-o/--output"),
}

# how the output names the input F (the link made in the scene), and the input as given
SPELLINGS = {
    "the same path": ("F", "F"),
    "another spelling": ("sub/../F", "F"),
    "a symbolic link to the input": ("L", "F"),
    "a hard link to the input": ("H", "F"),
    "the input given through a link": ("F", "L"),
}


def scene(directory: Path, name: str, content: str) -> None:
    """The input ``name`` and its links (``L``: symbolic, ``H``: hard, same extension), and every other input."""
    (directory / "sub").mkdir()
    for other, text in (("p.csv", POINTS), ("a.csv", ANGLES), ("m.csv", POSES), ("d.csv", POINTS)):
        (directory / other).write_text(text, encoding="utf-8")
    (directory / name).write_text(content, encoding="utf-8")
    suffix = "".join(Path(name).suffixes)
    os.symlink(name, directory / f"L{suffix}")
    os.link(directory / name, directory / f"H{suffix}")


def snapshot(directory: Path) -> dict[str, tuple]:
    """Every entry: its kind, inode and bytes (a link's target), so that a replaced or rewritten file shows."""
    out = {}
    for path in sorted(directory.rglob("*")):
        info = path.lstat()
        if path.is_symlink():
            out[str(path.relative_to(directory))] = ("link", os.readlink(path))
        elif path.is_dir():
            out[str(path.relative_to(directory))] = ("dir",)
        else:
            out[str(path.relative_to(directory))] = ("file", info.st_ino, info.st_nlink, path.read_bytes())
    return out


def refused(argv, directory, capsys) -> str:
    return promise_refused(argv, directory, capsys, state=snapshot)  # inodes and link counts too


@pytest.mark.parametrize("spelling", sorted(SPELLINGS))
@pytest.mark.parametrize("case", sorted(FILE_CASES))
def test_an_output_that_is_an_input_is_refused_under_any_name(case, spelling, tmp_path, monkeypatch, capsys):
    argv, name, content, in_option, out_option = FILE_CASES[case]
    monkeypatch.chdir(tmp_path)
    scene(tmp_path, name, content)
    suffix = "".join(Path(name).suffixes)
    out_stem, in_stem = SPELLINGS[spelling]
    if any("OUT" in word for word in argv):
        output, given = out_stem + suffix, in_stem + suffix
    else:  # an output named after another (--best's motor, --residual's archive): the input takes the names
        output = name
        given = {"the same path": name, "another spelling": f"sub/../{name}", "a symbolic link to the input": "L",
                 "a hard link to the input": "H", "the input given through a link": "L"}[spelling]
        given += suffix if len(given) == 1 else ""
    argv = [word.replace("IN", given).replace("OUT", output) for word in argv]
    line = refused(argv, tmp_path, capsys)
    assert f"error: {out_option} {Path(output)} is the {in_option} file" in line, line
    assert line.endswith("; write elsewhere"), line


DIR_CASES = {  # (argv with DIR, the file the run writes in DIR, the input's option)
    "validate --out": (["validate", "--trajectories", "1", "--out", "DIR", "--force", "--params", "IN"], "summary.json",
                       "--params", "--out"),
    "ros-package OUTDIR": (["ros-package", "DIR", "--force", "--params", "IN"], "urdf/delta_description.urdf",
                           "--params", "OUTDIR"),
    "calibrate --report": (["calibrate", "m.csv", "-o", "c.toml", "--report", "DIR", "--force", "--params", "IN"],
                           "summary.md", "--params", "--report"),
    "identify --report": (["identify", "d.csv", "-o", "i.toml", "--report", "DIR", "--force", "--params", "IN"],
                          "parameters.png", "--params", "--report"),
}


@pytest.mark.parametrize("how", ["in it", "a symbolic link in it", "a hard link in it"])
@pytest.mark.parametrize("case", sorted(DIR_CASES))
def test_an_output_directory_that_would_overwrite_an_input_is_refused(case, how, tmp_path, monkeypatch, capsys):
    argv, written, in_option, dir_option = DIR_CASES[case]
    monkeypatch.chdir(tmp_path)
    scene(tmp_path, "robot.toml", ROBOT)
    target = tmp_path / "DIR" / written
    target.parent.mkdir(parents=True)
    if how == "in it":
        target.write_text(ROBOT, encoding="utf-8")
        given = f"DIR/{written}"
    elif how == "a symbolic link in it":
        os.symlink(tmp_path / "robot.toml", target)
        given = "robot.toml"
    else:
        os.link(tmp_path / "robot.toml", target)
        given = "robot.toml"
    argv = [given if word == "IN" else "DIR" if word == "DIR" else word for word in argv]
    line = refused(argv, tmp_path, capsys)
    assert f"error: {dir_option} DIR would overwrite the {in_option} file {given}" in line, line


@pytest.mark.parametrize("argv", [
    ["calibrate", "m.csv", "-o", "R.toml", "--report", "R.toml"],
    ["identify", "d.csv", "-o", "R.toml", "--report", "./R.toml"],
])
def test_an_output_file_that_is_the_report_directory_is_refused(argv, tmp_path, monkeypatch, capsys):
    """Found by the fuzz test: the report was moved into R.toml/, then the parameter file's rename onto that
    directory failed, leaving the report behind."""
    monkeypatch.chdir(tmp_path)
    scene(tmp_path, "robot.toml", ROBOT)
    line = refused(argv, tmp_path, capsys)
    assert line.endswith("-o/--output R.toml is the --report directory; give them different names"), line


def test_an_output_beside_its_input_is_written(tmp_path, monkeypatch, capsys):
    # the control: the same command with another output name runs, so the refusals above are the check's
    monkeypatch.chdir(tmp_path)
    scene(tmp_path, "F.csv", POINTS)
    assert main(["ik", "--input", "F.csv", "-o", "G.csv"]) == 0, capsys.readouterr().err
    assert (tmp_path / "F.csv").read_text(encoding="utf-8") == POINTS and (tmp_path / "G.csv").exists()


# ---------------------------------------------------------------------------- the claims themselves
def test_same_file_by_inode_when_both_exist_else_by_resolved_path(tmp_path):
    (tmp_path / "a").write_text("x")
    os.link(tmp_path / "a", tmp_path / "b")
    (tmp_path / "c").write_text("x")  # equal content is not the same file
    assert same_file(tmp_path / "a", tmp_path / "b") and not same_file(tmp_path / "a", tmp_path / "c")
    assert same_file(tmp_path / "new.db", tmp_path / "sub" / ".." / "new.db")  # neither exists yet
    assert not same_file(tmp_path / "new.db", tmp_path / "other.db")


def test_claims_are_compared_in_either_order_and_only_inside_an_invocation(tmp_path):
    f = tmp_path / "F.csv"
    f.write_text("x")
    with invocation():
        claim_input(f, "--input")
        with pytest.raises(SameFileError, match=r"^-o F\.csv is the --input file"):
            claim_output(f, Path("F.csv"), "-o")
    with invocation():
        claim_output(f, Path("F.csv"), "-o")
        expected = f"^-o F\\.csv is the --input file {re.escape(str(f))}; write elsewhere$"
        with pytest.raises(SameFileError, match=expected):
            claim_input(f, "--input")
    with invocation():  # a new invocation remembers nothing of the last
        claim_output(f, f, "-o")
    claim_input(f, "--input")  # outside an invocation: nothing is claimed, nothing refused
    claim_output(f, f, "-o")


def test_a_directory_clashes_only_through_the_files_it_writes(tmp_path):
    out = tmp_path / "report"
    out.mkdir()
    (out / "robot.toml").write_text("x")
    (out / "old.png").write_text("x")
    with invocation():
        claim_input(out / "robot.toml", "--params")
        claim_dir(out, "--report", ("*.png", "summary.md"))  # robot.toml is not written: no clash
        claim_input(tmp_path / "elsewhere.toml", "--motor")
        with pytest.raises(SameFileError, match=r"^--report .* would overwrite the --motor file .*old\.png"):
            claim_input(out / "old.png", "--motor")
    with invocation():  # the default: the run may write any file in it
        claim_input(out / "robot.toml", "--params")
        with pytest.raises(SameFileError, match="would overwrite the --params file"):
            claim_dir(out, "--out")


def test_a_file_read_and_written_clashes_with_inputs_and_outputs_not_with_itself(tmp_path):
    db = tmp_path / "study.db"  # not made yet: compared by its resolved path
    with invocation():
        claim_input(tmp_path / "robot.toml", "--params")
        claim_output(tmp_path / "designs.csv", tmp_path / "designs.csv", "-o")
        claim_read_write(db, "--storage")  # neither clashes, nor does it with itself
        with pytest.raises(SameFileError, match="is the --storage file"):
            claim_output(db, db, "--best")
        with pytest.raises(SameFileError, match=r"--storage .* is the --motor file"):
            claim_input(tmp_path / "sub" / ".." / "study.db", "--motor")
    with invocation():
        claim_input(db, "--params")
        with pytest.raises(SameFileError, match=r"--storage .* is the --params file"):
            claim_read_write(db, "--storage")


def test_an_output_file_inside_an_output_directory_clashes_only_with_the_files_it_writes(tmp_path):
    with invocation():
        claim_dir(tmp_path / "rep", "--report", ("*.png", "summary.md"))
        claim_output(tmp_path / "rep" / "notes.csv", Path("rep/notes.csv"), "-o")  # not written by the report
        with pytest.raises(SameFileError, match=r"^--plot rep/a\.png is a file --report .* writes; write elsewhere$"):
            claim_output(tmp_path / "rep" / "a.png", Path("rep/a.png"), "--plot")
    with invocation():
        claim_output(tmp_path / "out", Path("out"), "-o")
        with pytest.raises(SameFileError, match=r"^-o out is the --out directory; give them different names$"):
            claim_dir(tmp_path / "sub" / ".." / "out", "--out")
