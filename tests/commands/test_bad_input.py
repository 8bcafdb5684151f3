"""The issue "Bad input": each case it lists, as written, now keeps the command line's promise.

The promise: exit 2, one line on stderr naming the value and the limit, no traceback, and no file
left behind (not even a partial one); or, where the input is legitimate, the promised output (with
progress on a terminal). One test per numbered item of the issue; every command runs in-process in
a scratch working directory whose files are compared before and after.
"""

from __future__ import annotations

import io
import json
import re
import sys
import time

import numpy as np
import pytest
from helpers import ran, refused

from delta_pin.cli import main
from delta_pin.commands import _budget, _progress
from delta_pin.commands.parser import SUBCOMMANDS

PICK_PLACE = ["--pick", "-0.1525", "0", "-0.6", "--place", "0.1525", "0", "-0.6"]
AS_ROOT = hasattr(__import__("os"), "geteuid") and __import__("os").geteuid() == 0


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    """A scratch working directory with a directory ``DIR`` in it."""
    (tmp_path / "DIR").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


def files(directory) -> set[str]:
    return {str(p.relative_to(directory)) for p in directory.rglob("*")}


# ---------------------------------------------------------------------------- 1. paths
ROBOT_COMMANDS = {
    "urdf": ["urdf"], "mjcf": ["mjcf"], "torques": ["torques", "--trajectory", "1", "-o", "t.csv"],
    "workspace": ["workspace"], "view": ["view", "--html", "v.html"], "cycle": ["cycle", *PICK_PLACE, "-o", "c.csv"],
}


@pytest.mark.parametrize("command", sorted(ROBOT_COMMANDS))
@pytest.mark.parametrize("path, fragment", [("DIR", "--params DIR: is a directory, not a file"),
                                            ("missing.toml", "--params missing.toml: no such file")])
def test_1_a_directory_or_a_missing_file_where_a_file_is_expected(command, path, fragment, cwd, capsys):
    refused([*ROBOT_COMMANDS[command], "--params", path], cwd, capsys, fragment)


def test_1_the_motor_file_too(cwd, capsys):
    refused(["cycle", *PICK_PLACE, "--motor", "DIR"], cwd, capsys, "--motor DIR: is a directory, not a file")
    refused(["cycle", *PICK_PLACE, "--motor", "none.toml"], cwd, capsys, "--motor none.toml: no such file")


OUTPUTS = [  # (argv without the output, the option, a file name of the right kind)
    (["urdf"], "-o", "x.urdf"), (["mjcf"], "-o", "x.xml"), (["torques", "--trajectory", "1"], "-o", "t.csv"),
    (["torques", "--trajectory", "1", "-o", "t.csv"], "--plot", "p.png"), (["workspace"], "-o", "w.npz"),
    (["workspace"], "--plot", "w.png"), (["view"], "--html", "v.html"), (["cycle", *PICK_PLACE], "-o", "c.csv"),
    (["cycle", *PICK_PLACE], "--plot", "c.png"),
]


@pytest.mark.parametrize("argv, option, name", OUTPUTS)
def test_1_every_output_path_missing_directory_or_unwritable(argv, option, name, cwd, capsys):
    label = "-o/--output" if option == "-o" else option
    refused([*argv, option, f"nowhere/{name}"], cwd, capsys, f"{label} nowhere/{name}: no such directory nowhere")
    refused([*argv, option, "DIR"], cwd, capsys, f"{label} DIR: is a directory")
    if AS_ROOT:  # root ignores permission bits; sysfs refuses new files even to root
        refused([*argv, option, f"/sys/{name}"], cwd, capsys, f"{label} /sys/{name}: cannot write in /sys")
    else:
        (cwd / "read-only").mkdir(mode=0o500)
        refused([*argv, option, f"read-only/{name}"], cwd, capsys, f"{label} read-only/{name}: cannot write in")


def test_1_the_validation_directory(cwd, capsys):
    (cwd / "file").write_text("x")
    refused(["validate", "--out", "file", "--trajectories", "1"], cwd, capsys, "--out file: exists and is not a "
                                                                                "directory")
    if AS_ROOT:
        refused(["validate", "--out", "/sys/validation"], cwd, capsys, "--out /sys/validation: cannot write in /sys")


# ---------------------------------------------------------------------------- 2. all or nothing
def test_2_an_unknown_image_format_or_a_bad_plot_path_leaves_no_csv(cwd, capsys):
    refused(["torques", "--trajectory", "1", "-o", "t.csv", "--plot", "p.xyz"], cwd, capsys,
            "--plot p.xyz: writes a figure, so it needs the extension .png, .svg or .pdf (got '.xyz')")
    refused(["torques", "--trajectory", "1", "-o", "t.csv", "--plot", "/nonexistent/p.png"], cwd, capsys,
            "--plot /nonexistent/p.png: no such directory /nonexistent")
    refused(["workspace", "-o", "w.npz", "--plot", "/nonexistent/w.png"], cwd, capsys, "no such directory")
    refused(["cycle", *PICK_PLACE, "-o", "c.csv", "--plot", "/nonexistent/c.png"], cwd, capsys, "no such directory")


def test_2_an_extension_that_does_not_match_the_format_is_refused(cwd, capsys):
    refused(["workspace", "-o", "w.csv"], cwd, capsys, "-o/--output w.csv: writes an NPZ archive, so it needs the "
                                                       "extension .npz (got '.csv')")
    refused(["workspace", "--plot", "d"], cwd, capsys, "--plot d: writes a figure, so it needs the extension .png, "
                                                       ".svg or .pdf (got no extension)")


def test_2_a_failure_after_the_data_is_written_leaves_nothing(cwd, capsys, monkeypatch):
    """The figure fails after the CSV has been written: neither file, nor a temporary one, remains."""
    import delta_pin.viz.plots as plots

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(plots, "torque_figure", broken)
    refused(["torques", "--trajectory", "1", "-o", "t.csv", "--plot", "p.png"], cwd, capsys,
            "cannot write p.png: No space left on device")


@pytest.mark.parametrize("fmt, magic", [("png", b"\x89PNG"), ("svg", b"<?xml"), ("pdf", b"%PDF")])
@pytest.mark.slow
def test_2_a_figure_is_written_in_the_format_its_extension_names(fmt, magic, cwd, capsys):
    ran(["workspace", "--step-deg", "30", "--plot", f"w.{fmt}"], capsys)
    assert (cwd / f"w.{fmt}").read_bytes().startswith(magic)
    assert files(cwd) == {"DIR", f"w.{fmt}"}  # no temporary file left


# ---------------------------------------------------------------------------- 3. overflow, absurd values
@pytest.mark.parametrize("command", sorted(ROBOT_COMMANDS))
def test_3_a_huge_length_is_refused_before_any_maths(command, cwd, capsys):
    refused([*ROBOT_COMMANDS[command], "--set", "L1=1e300"], cwd, capsys,
            "L1 must lie in [0.0001, 100] m, got 1e+300 m")


@pytest.mark.parametrize("assignment, fragment", [
    ("mp=1e5", "mp must lie in [0, 10000] kg, got 100000 kg"),
    ("g=1e300", "g must lie in [0, 1000] m/s², got 1e+300 m/s²"),
    ("RB=-1e300", "RB must lie in [0, 100] m"),
    ("z_min=-1e300", "z_min must lie in [-1000, 1000] m"),
])
def test_3_every_parameter_has_a_stated_range(assignment, fragment, cwd, capsys):
    refused(["urdf", "--set", assignment], cwd, capsys, fragment)


# ---------------------------------------------------------------------------- 4. resource guards
LINE = ["--start", "-0.3", "0", "-0.45", "--end", "0.3", "0", "-0.45"]


@pytest.mark.parametrize("argv, fragments", [
    (["torques", *LINE, "--vmax", "1e-12", "--amax", "10", "-o", "t.csv"], ["needs about 6e+14 samples",
                                                                             "--max-samples N"]),
    (["torques", *LINE, "--vmax", "1", "--amax", "1e-12", "-o", "t.csv"], ["needs about 1.55e+09 samples"]),
    (["cycle", *PICK_PLACE, "--max-speed", "1e-6", "-o", "c.csv"], ["the cycle's CSV", "needs about 6.68e+08 samples"]),
    (["cycle", *PICK_PLACE, "--points", "5000000", "-o", "c.csv"], ["planning the cycle", "fewer --points"]),
    (["cycle", *PICK_PLACE, "--dt", "1e-8", "-o", "c.csv"], ["needs about 2.91e+07 samples", "a larger --dt"]),
    (["view", "--fps", "1e6", "--trajectory", "1", "--html", "v.html"],
     ["--fps must lie in (0, 1000] frames/s, got 1e+06 frames/s"]),
    (["view", *LINE, "--vmax", "1", "--amax", "1e-9", "--html", "v.html"],
     ["GB of memory, more than the budget of 4 GB", "--max-memory-gb G"]),
    (["workspace", "--cell-m", "1e-4"], ["2.88e+11 cells", "needs about 2.92e+11 samples"]),
    (["workspace", "--step-deg", "0.3"], ["2.17e+08 grid points", "a larger --step-deg"]),
    # found by the long fuzz run: estimates that overflowed, and one that allocated what it estimated
    (["workspace", "--step-deg", "30", "--cell-m", "3e-201"], ["more than 1e+308 cells", "needs more than 1e+308"]),
    (["workspace", "--step-deg", "3e-201"], ["more than 1e+308 grid points"]),
    (["design", "--trials", "1", "--cylinder", "30", "30"], ["one design evaluation (a Ø 30 × 30 m cylinder)",
                                                               "needs about 1.89e+09 samples"]),
])
def test_4_what_ran_away_is_refused_naming_the_estimate_and_the_option(argv, fragments, cwd, capsys):
    started = time.perf_counter()
    refused(argv, cwd, capsys, *fragments)
    assert time.perf_counter() - started < 60.0  # a refusal, not a run (the cycle's plan takes a second or two)


def test_4_a_fine_step_within_the_budget_is_legitimate(cwd, capsys):
    """``torques --dt 1e-7`` on trajectory 1 is 3.94 million samples: within the default budget (about 100 s
    with a bar on a terminal); a smaller budget refuses it, naming its size."""
    refused(["torques", "--trajectory", "1", "--dt", "1e-7", "-o", "t.csv", "--max-samples", "1000000"], cwd,
            capsys, "needs about 3.94e+06 samples, more than the budget of 1,000,000")
    from delta_pin.commands.torques import memory_estimate
    from delta_pin.straight_line import builtin_profile, grid_size

    samples = grid_size(builtin_profile(1)[2], 1e-7)
    assert samples == pytest.approx(3.94e6, rel=1e-3) and samples <= _budget.DEFAULT_MAX_SAMPLES
    assert memory_estimate(samples, plot=False) <= _budget.DEFAULT_MAX_MEMORY_GB * 1e9


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("argv, label", [
    (["torques", "--trajectory", "1", "--dt", "2e-5", "-o", "t.csv"], "torques"),
    (["workspace", "--step-deg", "10"], "workspace"),
    # the figure's Pareto sweep reports into the same bar; on 50 energy points (not the default) it is 2.5 s, not 5.6
    (["cycle", *PICK_PLACE, "--points", "100", "--energy-points", "50", "--objective", "energy", "--plot", "c.png"],
     "planning"),
    (["view", "--trajectory", "1", "--fps", "200", "--html", "v.html"], "recording"),
])
@pytest.mark.slow
def test_4_long_runs_show_progress_on_a_terminal(argv, label, cwd, capsys, monkeypatch):
    monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", 0.0)  # as if each step took longer than the delay
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    assert main(argv) == 0
    assert label in terminal.getvalue()


# ---------------------------------------------------------------------------- 5. warnings
def test_5_a_degenerate_path_is_refused_and_no_warning_leaks(cwd, capsys):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning would fail here, not print
        refused(["cycle", *PICK_PLACE, "--height", "1e-9", "-o", "c.csv"], cwd, capsys,
                "lift height must lie in [0.001, 100] m (below a millimetre the path degenerates), got 1e-09 m")


def test_5_the_command_line_turns_numpy_warnings_into_one_line(cwd, capsys, monkeypatch):
    """The safety net: a floating-point error in the library's numerics is one line, exit 2."""
    from delta_pin.commands import urdf

    def overflow(args):
        return int(np.float64(1e300) * np.float64(1e300) > 0)

    monkeypatch.setattr(urdf, "run", overflow)  # registered by name each time the parser is built
    refused(["urdf"], cwd, capsys, "numerical failure (overflow encountered in scalar multiply)")


# ---------------------------------------------------------------------------- 6. messages
def test_6_messages_in_the_unit_written_with_sensible_digits(cwd, capsys):
    line = refused(["urdf", "--set", "det_jx_min=-1"], cwd, capsys, "det_jx_min must lie in [0, 1], got -1")
    assert not re.search(r"\d 1\b", line)  # no bare "1" for a dimensionless unit
    line = refused(["urdf", "--set", "theta1_min_deg=10", "--set", "theta1_max_deg=5"], cwd, capsys,
                   "theta1_min_deg (10°) must be smaller than theta1_max_deg (5°)")
    assert "0.1745" not in line


@pytest.mark.slow
def test_6_an_unsettled_check_names_the_binding_cap(cwd, capsys):
    # on 400 points (2.7 s; the default 1000 took 6.2) the check still does not settle; on 300 it does
    line = refused(["cycle", *PICK_PLACE, "--max-accel", "1e-6", "--points", "400", "-o", "c.csv"], cwd, capsys,
                   "the platform acceleration cap max_accel is what binds")
    assert "raise the cap" in line


# ---------------------------------------------------------------------------- 7. the README's commands
def test_7_json_without_an_output_file(cwd, capsys):
    out, _ = ran(["cycle", *PICK_PLACE, "--path", "ph", "--payload", "0", "--json", "--points", "300"], capsys)
    assert json.loads(out)["cycle_time_s"] > 0.0 and files(cwd) == {"DIR"}


# ---------------------------------------------------------------------------- 8. outputs that agree
def test_8_a_grid_too_coarse_for_the_volume_says_why(cwd, capsys):
    out, _ = ran(["workspace", "--step-deg", "180", "--json"], capsys)
    summary = json.loads(out)
    assert summary["effective"] == 0 and summary["volume_m3"] > 0.28
    assert len(summary["notes"]) == 1 and "too coarse" in summary["notes"][0]
    out, _ = ran(["workspace", "--step-deg", "180"], capsys)
    assert "note: no grid point is effective, yet the Cartesian estimate finds 0.288 m³" in out
    assert "each constraint counted over all reachable points: they overlap" in out


@pytest.mark.slow
def test_8_the_plot_gives_the_table_s_counts(cwd, capsys, monkeypatch):
    """The panels count removals among the points within the angle limits (sequential), the table over all
    reachable points (independent): each legend says both, and the table's numbers are those of the JSON."""
    import matplotlib
    from matplotlib.collections import PathCollection
    from matplotlib.figure import Figure

    monkeypatch.setitem(matplotlib.rcParams, "svg.fonttype", "none")  # text stays text in the SVG
    save = Figure.savefig

    def without_the_points(fig, *args, **kwargs):
        # the ~64 000 scatter markers took 16 of the 19 s as SVG elements and no check reads them (test_2 checks
        # that an .svg is SVG): the file is written with them hidden, legends and their text as drawn
        for artist in fig.findobj(PathCollection):
            if all(artist not in ax.get_legend().findobj() for ax in fig.axes if ax.get_legend()):
                artist.set_visible(False)
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", without_the_points)
    # another L1 derives its own limits (docs/guide/workspace.md): the thesis's thresholds given, for the counts
    out, _ = ran(["workspace", "--set", "L1=0.5", "--set", "det_jx_min=0.6", "--set", "det_jtheta_min=0.004", "--json",
                  "--plot", "w.svg"], capsys)
    removed = json.loads(out)["removed"]
    svg = (cwd / "w.svg").read_text(encoding="utf-8")
    for name in ("det_jx", "det_jtheta"):
        assert f"({removed[name]} of all reachable points, the table" in svg
    assert (removed["det_jx"], removed["det_jtheta"]) == (10222, 10494)  # the numbers


def test_8_one_rule_for_a_step_longer_than_the_motion(cwd, capsys):
    refused(["cycle", *PICK_PLACE, "--dt", "10", "-o", "c.csv"], cwd, capsys,
            "time step dt = 10 s exceeds the cycle duration 0.290525 s")
    refused(["torques", "--trajectory", "1", "--dt", "10", "-o", "t.csv"], cwd, capsys,
            "time step dt = 10 s exceeds the trajectory duration 0.393693 s")


def test_8_the_cycle_csv_step_is_exact(cwd, capsys):
    """Every step is the 1 ms asked for, except at the leg boundaries (samples too) and the last, shorter."""
    out, _ = ran(["cycle", *PICK_PLACE, "--points", "300", "-o", "c.csv", "--json"], capsys)
    summary = json.loads(out)
    t = np.loadtxt(cwd / "c.csv", delimiter=",", skiprows=1)[:, 0]
    boundary = summary["legs"][0]["duration_s"]
    assert t[0] == 0.0 and t[-1] == summary["cycle_time_s"] and np.any(np.abs(t - boundary) < 1e-15)
    on_grid = np.abs(t / 1e-3 - np.round(t / 1e-3)) < 1e-9  # multiples of the step (to rounding)
    assert np.count_nonzero(~on_grid) == 2  # the leg boundary and the end
    np.testing.assert_allclose(np.diff(t[on_grid]), 1e-3, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------- 9. names and units
def test_9_csv_columns_carry_their_units_and_no_negative_zero(cwd, capsys):
    ran(["torques", "--trajectory", "1", "-o", "t.csv"], capsys)
    ran(["cycle", *PICK_PLACE, "--points", "300", "-o", "c.csv"], capsys)
    for name in ("t.csv", "c.csv"):
        text = (cwd / name).read_text()
        header = text.splitlines()[0].split(",")
        assert all(re.search(r"_(s|m|m_s|m_s2|rad|rad_s|rad_s2|Nm)$", column) for column in header), header
        assert not any("theta" in column for column in header)  # θ1..3 are one leg's angles in the docs
        assert not re.search(r"(^|,)-0(,|$)", text, re.M)


def test_9_torques_warns_on_a_line_outside_the_limits_and_strict_refuses(cwd, capsys):
    line = ["torques", "--start", "-0.8", "0", "-0.6", "--end", "0.8", "0", "-0.6", "--vmax", "1", "--amax", "10",
            "-o", "t.csv"]
    out, err = ran(line, capsys)
    assert "motor 3 reaches 96.4° (theta1_max 90°)" in err and "--strict refuses" in err
    assert out.startswith("1701 samples, t = 0 … 1.7 s; peak |τ| per motor ") and out.strip().endswith("wrote t.csv")
    (cwd / "t.csv").unlink()
    refused([*line, "--strict"], cwd, capsys, "leaves the workspace limits: motor 3 reaches 96.4°")


def test_9_a_thesis_trajectory_prints_its_summary_and_no_warning(cwd, capsys):
    out, err = ran(["torques", "--trajectory", "3", "-o", "t.csv"], capsys)
    assert err == "" and re.fullmatch(r"\d+ samples, t = 0 … 0\.417423 s; peak \|τ\| per motor "
                                      r"[\d.]+ / [\d.]+ / [\d.]+ N·m \(pinocchio\); wrote t\.csv\n", out)


# ---------------------------------------------------------------------------- 10. discoverability
def test_10_version(capsys):
    from delta_pin import __version__

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out == f"delta-pin {__version__}\n"


def test_10_the_torques_docstring_names_what_changes_torques():
    from delta_pin import torques

    for name in ("payload", "m_elbow", "I_motor", "r_mass", "g", "mass_model", "f_ext"):
        assert name in (torques.__doc__ or ""), name


def test_10_legends_say_when_curves_coincide(cwd, capsys, monkeypatch):
    import matplotlib

    monkeypatch.setitem(matplotlib.rcParams, "svg.fonttype", "none")
    ran(["torques", "--trajectory", "1", "-o", "t.csv", "--plot", "t.svg"], capsys)
    svg = (cwd / "t.svg").read_text(encoding="utf-8")
    assert "Method A (Lagrange) (= Pinocchio (lumped): max |Δτ|" in svg
    assert "Method B (virtual work) (= Pinocchio (lumped): max |Δτ|" in svg


def test_10_validate_reports_its_wall_time_and_draws_no_bar_off_a_terminal(cwd, capsys, monkeypatch):
    """The printed time is the command's wall time (set-up included), and without a terminal no bar is drawn
    even without --quiet (the validation is replaced by a 0.3 s stand-in that honours ``progress``, and the
    set-up's trajectory look-up made 0.2 s slower)."""
    from delta_pin.viz import validation

    seen = {}

    def stand_in(out, numbers, progress=True, workers=None):
        from tqdm import tqdm

        seen["progress"] = progress
        with tqdm(total=1, file=sys.stderr, disable=not (progress and sys.stderr.isatty())) as bar:
            time.sleep(0.3)
            bar.update()
        (out / "report.md").write_text("stand-in\n", encoding="utf-8")

    monkeypatch.setattr(validation, "validate", stand_in)
    import delta_pin.reference

    slow = delta_pin.reference.thesis_trajectory
    monkeypatch.setattr(delta_pin.reference, "thesis_trajectory", lambda n: time.sleep(0.2) or slow(n))  # set-up
    started = time.perf_counter()
    assert main(["validate", "--out", "v", "--trajectories", "1"]) == 0
    wall = time.perf_counter() - started
    out, err = capsys.readouterr()
    reported = float(re.search(r"\(([0-9.]+) s\)", out).group(1))
    assert seen["progress"] and err == ""  # progress asked for, but stderr is no terminal here
    assert 0.5 <= reported <= wall + 0.05  # the wall time: the 0.2 s of set-up and the 0.3 s run


@pytest.mark.parametrize("argv", [["mjcf", "--timestep=--"],
                                  ["torques", "--trajectory", "1", "--dt=--", "-o", "t.csv"]])
def test_an_attached_double_dash_is_not_a_value(argv, cwd, capsys):
    """argparse hands ``--opt=--`` to the option as an empty list, past its type (found by the long fuzz run)."""
    refused(argv, cwd, capsys, "'--' is not a value")


def test_every_subcommand_has_a_test_here():
    """A new subcommand joins the promise's fuzz test automatically; the issue's cases name these seven."""
    assert {m.__name__.rsplit(".", 1)[-1] for m in SUBCOMMANDS} >= {"urdf", "mjcf", "torques", "workspace", "view",
                                                                      "validate", "cycle"}
