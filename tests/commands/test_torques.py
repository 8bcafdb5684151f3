"""``delta-pin torques`` near a singularity: refused in one line, naming the time, κ and the limit, and no
file written, where it printed 1.4e11 N·m."""

from __future__ import annotations

from delta_pin.cli import main

ISSUE_ROBOT = ["--set", "L1=0.5", "--set", "L2=0.4", "--set", "RA=0.2", "--set", "RB=0.05"]


def test_a_line_into_the_forearms_horizontal_singularity_is_refused(tmp_path, capsys):
    """Straight up to z = −L1 sin 60° on L1 0.5, L2 0.4, RA 0.2, RB 0.05 m, where the forearms lie horizontal."""
    out = tmp_path / "t.csv"
    argv = ["torques", "--start", "0", "0", "-0.5", "--end", "0", "0", "-0.4330127019", "--vmax", "0.5",
            "--amax", "2", *ISSUE_ROBOT, "-o", str(out)]
    code = main(argv)
    _, err = capsys.readouterr()
    lines = [line for line in err.strip().splitlines() if line.startswith("delta-pin: error")]
    assert code == 2 and len(lines) == 1 and not out.exists()
    assert lines[0].startswith("delta-pin: error: platform position (0, 0, -0.433013) m at t = 0.366 s is at a "
                               "parallel singularity, where the two assembly branches meet")
    assert "≥ 1e+06, the limit" in lines[0]
    argv[8] = "-0.45"  # 17 mm short of it: solved
    assert main(argv) == 0 and out.exists()
