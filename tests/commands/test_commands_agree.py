"""Commands that agree (#26 item 7): one rule per concern across the commands, each rule over the commands it
applies to, and each case of the issue as written.

The rules are the docs' (docs/guide/command-line.md, "One rule per concern"): defaults, overwriting, formats from the
extension, limit warnings. Every command runs in-process in a scratch working directory whose files are compared
before and after a refusal.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from helpers import ran, refused

from delta_pin.cli import main
from delta_pin.commands._cycle_inputs import DEFAULT_HEIGHT, DEFAULT_PICK, DEFAULT_PLACE, DEFAULT_RATE_FRACTION
from delta_pin.commands.parser import build_parser

PICK_PLACE = ["--pick", *map(str, DEFAULT_PICK), "--place", *map(str, DEFAULT_PLACE)]
LINE_OUT = ["--start", "-0.8", "0", "-0.6", "--end", "0.8", "0", "-0.6", "--vmax", "1", "--amax", "10"]
"""A line far beyond the box (x_max 0.4 m) and the motor-angle range (motor 3 reaches 96.4°, theta1_max 90°)."""
LINE_IN = ["--start", "-0.1", "0", "-0.6", "--end", "0.1", "0", "-0.6", "--vmax", "1", "--amax", "10"]


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


# ---------------------------------------------------------------------------- (a) defaults
def _task_of(argv, monkeypatch):
    """The pick, place and height a command plans its cycle with, without planning it."""
    args = build_parser().parse_args(argv)
    if args.command == "control":  # control --cycle plans at once: catch the task it hands the planner
        import delta_pin.cycle.planner as plan

        seen = {}

        class Planned(Exception):
            pass

        def catch(params, motor, task, **kwargs):
            seen["task"] = task
            raise Planned

        monkeypatch.setattr(plan, "plan_cycle", catch)
        with pytest.raises(Planned):
            args.func(args)
        task = seen["task"]
    else:
        from delta_pin.commands._cycle_inputs import cycle_inputs

        task = cycle_inputs(args).task
    return tuple(task.pick), tuple(task.place), task.height


CYCLE_COMMANDS = {
    "cycle": ["cycle"], "steps": ["steps"], "record --cycle": ["record", "--cycle", "-o", "r.mcap"],
    "control --cycle": ["control", "--cycle", "--controller", "pd"],
}


@pytest.mark.parametrize("command", sorted(CYCLE_COMMANDS))
def test_a_every_command_that_plans_a_cycle_has_the_same_default_pick_place_and_height(command, cwd, monkeypatch):
    pick, place, height = _task_of(CYCLE_COMMANDS[command], monkeypatch)
    assert (pick, place, height) == (DEFAULT_PICK, DEFAULT_PLACE, DEFAULT_HEIGHT)
    given = _task_of([*CYCLE_COMMANDS[command], "--pick", "0", "0.05", "-0.65", "--place", "0.1", "0", "-0.55"],
                     monkeypatch)
    assert given[:2] == ((0.0, 0.05, -0.65), (0.1, 0.0, -0.55))  # given, it is used


@pytest.mark.parametrize("command", sorted(CYCLE_COMMANDS))
def test_a_the_help_states_the_same_defaults(command, capsys):
    with pytest.raises(SystemExit):
        main([CYCLE_COMMANDS[command][0], "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "pick point [m] (default -0.1525 0 -0.6" in text and "place point [m] (default 0.1525 0 -0.6" in text
    assert f"(default {DEFAULT_HEIGHT:g})" in text


@pytest.mark.parametrize("command", ["control", "record"])
def test_a_the_rate_fraction_has_one_default(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert re.search(rf"--rate-fraction F .*?\(default {DEFAULT_RATE_FRACTION:g}\b", text), text


@pytest.mark.slow
def test_a_the_issue_cycle_without_pick_and_place_plans_the_default_cycle(cwd, capsys):
    """As written: "`cycle` requires `--pick`/`--place` while `control --cycle` has defaults"."""
    out, err = ran(["cycle", "--points", "100", "--json"], capsys)
    explicit, _ = ran(["cycle", *PICK_PLACE, "--points", "100", "--json"], capsys)
    assert err == "" and json.loads(out) == json.loads(explicit)


# ---------------------------------------------------------------------------- (b) overwriting
FILE_OUTPUTS = {  # a command and its file output, replaced when it exists
    "urdf": (["urdf", "-o", "out.urdf"], "out.urdf"),
    "torques": (["torques", "--trajectory", "3", "--dt", "0.01", "-o", "out.csv"], "out.csv"),
    "record .mcap": (["record", "--trajectory", "3", "--dt", "0.01", "-o", "out.mcap"], "out.mcap"),
    "record .db3": (["record", "--trajectory", "3", "--dt", "0.01", "-o", "out.db3"], "out.db3"),
    "ik --input": (["ik", "--input", "points.csv", "-o", "out.csv"], "out.csv"),
}


@pytest.mark.parametrize("command", sorted(FILE_OUTPUTS))
def test_b_an_existing_output_file_is_replaced_whole(command, cwd, capsys):
    if command.startswith("record"):
        pytest.importorskip("rosbags")
    (cwd / "points.csv").write_text("x,y,z\n0,0,-0.6\n0.1,0,-0.6\n", encoding="utf-8")
    argv, name = FILE_OUTPUTS[command]
    ran(argv, capsys)
    fresh = (cwd / name).read_bytes()
    (cwd / name).write_bytes(b"an older file, longer than nothing " * 1000)
    ran(argv, capsys)
    assert (cwd / name).read_bytes() == fresh  # replaced, not appended to or merged
    assert sorted(p.name for p in cwd.iterdir()) == sorted({"points.csv", name})  # no temporary file left


DIRECTORY_OUTPUTS = {  # a command writing a directory DIR, with the files it writes there
    "ros-package": ["ros-package", "DIR"],
    "record BAGDIR": ["record", "--trajectory", "3", "--dt", "0.01", "-o", "DIR"],
    "validate --out": ["validate", "--out", "DIR", "--trajectories", "1"],
    "calibrate --report": ["calibrate", "data.csv", "-o", "c.toml", "--report", "DIR"],
    "identify --report": ["identify", "data.csv", "-o", "i.toml", "--report", "DIR"],
}


@pytest.mark.parametrize("command", sorted(DIRECTORY_OUTPUTS))
def test_b_a_directory_output_that_holds_other_files_needs_force(command, cwd, capsys):
    (cwd / "data.csv").write_text("not read: the directory is refused first\n", encoding="utf-8")
    (cwd / "DIR").mkdir()
    (cwd / "DIR" / "mine.txt").write_text("mine", encoding="utf-8")
    refused(DIRECTORY_OUTPUTS[command], cwd, capsys,
            "DIR: exists and is not empty (1 entry: mine.txt); pass --force to write into it")


@pytest.mark.parametrize("command", sorted(DIRECTORY_OUTPUTS))
def test_b_a_directory_output_in_a_missing_directory_is_refused(command, cwd, capsys):
    """As every output file: the parent must exist (as written: "`ros-package nofolder/pkg` creates missing
    parents, exit 0")."""
    (cwd / "data.csv").write_text("not read\n", encoding="utf-8")
    argv = [("nofolder/pkg" if word == "DIR" else word) for word in DIRECTORY_OUTPUTS[command]]
    refused(argv, cwd, capsys, "nofolder/pkg: no such directory nofolder")
    assert not (cwd / "nofolder").exists()


def _stand_in_validation(monkeypatch):
    from delta_pin.viz import validation

    def stand_in(out, numbers, progress=True, workers=None, **kwargs):
        (out / "report.md").write_text("stand-in\n", encoding="utf-8")

    monkeypatch.setattr(validation, "validate", stand_in)


@pytest.mark.parametrize("command, written", [("ros-package", "package.xml"), ("record BAGDIR", "metadata.yaml"),
                                               ("validate --out", "report.md")])
def test_b_force_writes_the_command_s_files_and_leaves_the_others(command, written, cwd, capsys, monkeypatch):
    if command.startswith("record"):
        pytest.importorskip("rosbags")
    _stand_in_validation(monkeypatch)
    (cwd / "DIR").mkdir()
    (cwd / "DIR" / "mine.txt").write_text("mine", encoding="utf-8")
    (cwd / "DIR" / written).write_text("an earlier run's", encoding="utf-8")
    ran([*DIRECTORY_OUTPUTS[command], "--force"], capsys)
    assert (cwd / "DIR" / "mine.txt").read_text(encoding="utf-8") == "mine"
    assert (cwd / "DIR" / written).read_text(encoding="utf-8") != "an earlier run's"
    assert sorted(p.name for p in cwd.iterdir()) == ["DIR"]  # no scratch directory left beside it
    if command.startswith("record"):  # the bag is whole: its metadata lists the storage file written
        storage = [p.name for p in (cwd / "DIR").iterdir() if p.suffix == ".mcap"]
        assert storage and storage[0] in (cwd / "DIR" / "metadata.yaml").read_text(encoding="utf-8")


@pytest.mark.parametrize("argv", [["record", "--trajectory", "3", "-o", "r.mcap", "--force"],
                                  ["calibrate", "data.csv", "-o", "c.toml", "--force"],
                                  ["identify", "data.csv", "-o", "i.toml", "--force"]])
def test_b_force_on_a_file_output_is_refused(argv, cwd, capsys):
    (cwd / "data.csv").write_text("not read\n", encoding="utf-8")
    refused(argv, cwd, capsys, "--force applies to")


def test_b_the_issue_record_and_ros_package_follow_one_rule(cwd, capsys):
    """As written: "`record` silently overwrites an existing `.mcap` while `ros-package` needs `--force`": a file
    is replaced (as every -o), a directory with other files needs --force, for both commands."""
    pytest.importorskip("rosbags")
    (cwd / "pkg").mkdir()
    (cwd / "pkg" / "notes.txt").write_text("mine", encoding="utf-8")
    (cwd / "bag").mkdir()
    (cwd / "bag" / "notes.txt").write_text("mine", encoding="utf-8")
    first = refused(["ros-package", "pkg"], cwd, capsys, "pass --force")
    second = refused(["record", "--trajectory", "3", "--dt", "0.01", "-o", "bag"], cwd, capsys, "pass --force")
    assert first.split(": ", 3)[-1] == second.split(": ", 3)[-1]  # the same words after the path


# ---------------------------------------------------------------------------- (c) formats
@pytest.mark.parametrize("name", ["r13.txt", "r.csv", "r.bag", "r.MCAP.gz"])
def test_c_the_issue_record_refuses_an_extension_that_names_no_recording(name, cwd, capsys):
    """As written: "`record -o r13.txt` makes a bag folder named `r13.txt`"."""
    refused(["record", "--trajectory", "3", "-o", name], cwd, capsys,
            f"-o/--output {name}: writes a rosbag2 recording, so it needs the extension .mcap or .db3, or none for a "
            "bag directory")


FORMAT_OUTPUTS = [  # (argv, option, a name of another format, the accepted extensions as the message names them)
    (["urdf"], "-o", "x.txt", ".urdf or .xml"), (["mjcf"], "-o", "x.urdf", ".xml or .mjcf"),
    (["torques", "--trajectory", "1"], "-o", "t.txt", ".csv"), (["workspace"], "-o", "w.csv", ".npz"),
    (["cycle"], "--plot", "c.jpg", ".png, .svg or .pdf"), (["view"], "--html", "v.txt", ".html or .htm"),
    (["ik", "--input", "p.csv"], "-o", "o.json", ".csv"), (["fk", "--input", "p.csv"], "-o", "o.npz", ".csv"),
    (["steps"], "-o", "s.tsv", ".csv"), (["control", "--trajectory", "1", "--controller", "pd"], "-o", "c.txt", ".csv"),
    (["design"], "--best", "b.json", ".toml"), (["calibrate", "p.csv"], "-o", "c.csv", ".toml"),
    (["identify", "p.csv"], "-o", "i.csv", ".toml"), (["record", "--trajectory", "3"], "-o", "r.txt", ".mcap or .db3"),
]


@pytest.mark.parametrize("argv, option, name, accepted", FORMAT_OUTPUTS, ids=[a[0][0] + a[1] for a in FORMAT_OUTPUTS])
def test_c_every_output_s_format_follows_its_extension(argv, option, name, accepted, cwd, capsys):
    (cwd / "p.csv").write_text("x,y,z\n0,0,-0.6\n", encoding="utf-8")
    line = refused([*argv, option, name], cwd, capsys, f"{name}: writes ")
    assert f"needs the extension {accepted}" in line


# ---------------------------------------------------------------------------- (d) limit warnings
def _report(err: str) -> str:
    """The limits named in a warning line: after "leaves the workspace limits: ", before "(--strict"."""
    (line,) = err.strip().splitlines()
    return line.split("leaves the workspace limits: ", 1)[1].rsplit(" (--strict refuses", 1)[0]


LIMIT_COMMANDS = {  # a command given a line, a pose, angles or points that leave the limits, and its file
    "torques": (["torques", *LINE_OUT, "-o", "o.csv"], "o.csv"),
    "record": (["record", *LINE_OUT, "--dt", "0.01", "-o", "o.mcap"], "o.mcap"),
    "view": (["view", *LINE_OUT, "--html", "o.html"], "o.html"),
    "view --position": (["view", "--position", "0", "0", "-0.25", "--html", "o.html"], "o.html"),
    "ik": (["ik", "0", "0", "-0.25"], None),
    "fk": (["fk", "1.7", "0", "0"], None),
    "ik --input": (["ik", "--input", "in.csv", "-o", "o.csv"], "o.csv"),
    "fk --input": (["fk", "--input", "in.csv", "-o", "o.csv"], "o.csv"),
}


def _inputs(cwd, command):
    text = ("theta1,theta2,theta3\n0,0,0\n1.7,0,0\n" if command.startswith("fk") else "x,y,z\n0,0,-0.6\n0,0,-0.25\n")
    (cwd / "in.csv").write_text(text, encoding="utf-8")


@pytest.mark.parametrize("command", sorted(LIMIT_COMMANDS))
def test_d_leaving_the_limits_warns_in_one_line_and_strict_refuses(command, cwd, capsys):
    if command == "record":
        pytest.importorskip("rosbags")
    _inputs(cwd, command)
    argv, output = LIMIT_COMMANDS[command]
    out, err = ran(argv, capsys)
    assert err.count("\n") == 1 and err.startswith(f"delta-pin {argv[0]}: warning: ")
    assert "leaves the workspace limits: " in err or "leave the workspace limits: " in err
    assert "(--strict refuses such" in err
    if output is not None:
        assert (cwd / output).is_file()
        (cwd / output).unlink()
    else:
        assert out.startswith(("platform position [m]: ", "encoder angles [rad]: "))
    line = refused([*argv, "--strict"], cwd, capsys, "the workspace limits: ")
    assert "--strict" not in line and _report(err.replace("leave the", "leaves the")) in line


@pytest.mark.parametrize("command, argv", [
    ("torques", ["torques", *LINE_IN, "-o", "o.csv"]), ("view", ["view", *LINE_IN, "--html", "o.html"]),
    ("view --position", ["view", "--position", "0", "0", "-0.6", "--html", "o.html"]),
    ("ik", ["ik", "0.1", "0", "-0.6"]), ("fk", ["fk", "0.2", "0.3", "0.4"]),
    ("record", ["record", *LINE_IN, "--dt", "0.01", "-o", "o.mcap"]),
])
def test_d_inside_the_limits_nothing_is_said(command, argv, cwd, capsys):
    if command == "record":
        pytest.importorskip("rosbags")
    _, err = ran(argv, capsys)
    assert "warning" not in err


def test_d_the_same_line_gets_the_same_words_from_every_command(cwd, capsys):
    """One wording, from one piece of code: the limits torques names for a line, view and record name too."""
    _, torques = ran(["torques", *LINE_OUT, "-o", "o.csv"], capsys)
    _, view = ran(["view", *LINE_OUT, "--html", "o.html"], capsys)
    assert "motor 3 reaches 96.4° (theta1_max 90°) from t = 0 s" in _report(torques)
    assert _report(view).split("; ")[0] == _report(torques).split("; ")[0]  # view samples only the frames
    pytest.importorskip("rosbags")
    _, record = ran(["record", *LINE_OUT, "-o", "o.mcap"], capsys)  # the same 1 ms grid as torques
    assert _report(record) == _report(torques)


def test_d_fk_and_ik_name_the_same_limits_for_one_pose(cwd, capsys):
    """ik of a point and fk of its angles answer for one configuration: the same limits, the same values."""
    out, ik_err = ran(["ik", "0", "0", "-0.25"], capsys)
    angles = re.match(r"encoder angles \[rad\]: (\S+)\s+(\S+)\s+(\S+)", out).groups()
    _, fk_err = ran(["fk", *angles], capsys)
    assert _report(ik_err) == _report(fk_err)
    assert "the platform reaches z = -0.25 m (z_max -0.3 m)" in _report(ik_err)


@pytest.mark.parametrize("angles", [["100", "100", "100"], ["1e300", "0", "0"], ["0", "-7", "0"]])
def test_d_the_issue_angles_beyond_one_turn_are_refused(angles, cwd, capsys):
    """As written: "`fk 100 100 100` and `fk 1e300 0 0` return positions without the joint-limit warning"."""
    name = ("T1", "T2", "T3")[next(k for k, a in enumerate(angles) if a != "0")]
    refused(["fk", *angles], cwd, capsys, f"{name} must lie in [-6.28319, 6.28319] rad (one turn",
            f"got {float(next(a for a in angles if a != '0')):.6g} rad")


def test_d_a_file_with_an_angle_beyond_one_turn_is_refused_naming_row_and_column(cwd, capsys):
    (cwd / "in.csv").write_text("theta1,theta2,theta3\n0,0,0\n0,100,0\n", encoding="utf-8")
    refused(["fk", "--input", "in.csv", "-o", "o.csv"], cwd, capsys,
            "--input in.csv: data row 2 (line 3), column theta2 must lie in [-6.28319, 6.28319] rad (one turn either "
            "way; are they in rad?), got 100 rad")


def test_d_a_file_s_warning_counts_its_rows_and_names_the_first(cwd, capsys):
    rows = np.zeros((5, 3))
    rows[[1, 3], 0] = 1.7
    (cwd / "in.csv").write_text("theta1,theta2,theta3\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n",
                                encoding="utf-8")
    _, err = ran(["fk", "--input", "in.csv", "-o", "o.csv"], capsys)
    assert err.startswith("delta-pin fk: warning: 2 of 5 rows of --input in.csv leave the workspace limits: motor 1 "
                          "reaches 97.4° (theta1_max 90°) first at row 2;")
