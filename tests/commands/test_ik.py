"""``delta-pin ik``: the points it accepts are those ``fk`` gives back; the upper branch and the parallel
singularity are refused in one line (one point) or marked unreachable, with their rows listed (a file).

Tolerance: fk of ik's printed angles 1e-9 m (12 decimals printed: 5e-13 rad, times |∂p/∂θ| ≤ 2 m/rad).
"""

from __future__ import annotations

import json

import numpy as np

from delta_pin.cli import main

ISSUE_ROBOT = ["--set", "L1=0.5", "--set", "L2=0.4", "--set", "RA=0.2", "--set", "RB=0.05"]


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_a_point_above_the_base_on_the_upper_branch_is_refused(capsys):
    """The issue's case: ``ik 0 0 0.3`` printed 12.53°, whose fk is z = −0.569 m; now exit 2 and one line
    naming the branch, the height above the plane of the sphere centres (the limit: below it) and the mirror."""
    code, out, err = run(["ik", "0", "0", "0.3"], capsys)
    assert code == 2 and out == ""
    (line,) = err.strip().splitlines()
    assert line.startswith(
        "delta-pin: error: platform position (0, 0, 0.3) m is on the upper assembly branch: 0.434547 m above the "
        "plane of the sphere centres of its motor angles (the working, lower branch is below it, height < 0), so "
        "forward kinematics returns its mirror (")
    assert line.endswith(", -0.569093) m")


def test_a_point_at_the_parallel_singularity_is_refused(capsys):
    """Forearms horizontal (all arms at 60° on L1 0.5, L2 0.4, RA 0.2, RB 0.05 m): exit 2, κ(J_x) and the limit."""
    code, _, err = run(["ik", "0", "0", str(-0.5 * np.sin(np.pi / 3)), *ISSUE_ROBOT], capsys)
    line = err.strip()
    assert code == 2 and "\n" not in line
    assert "is at a parallel singularity, where the two assembly branches meet" in line and "≥ 1e+06, the limit" in line


def test_a_file_marks_every_refused_row_and_lists_why(tmp_path, capsys):
    """Reachable = 1 exactly for the rows the one-point form answers, and those rows come back through fk."""
    points = tmp_path / "p.csv"
    points.write_text("x,y,z\n0.1,0,-0.6\n0,0,0.3\n0,0,-3\n-0.2,0.1,-0.5\n", encoding="utf-8")
    code, out, _ = run(["ik", "--input", points, "-o", tmp_path / "a.csv", "--json"], capsys)
    assert code == 0 and json.loads(out) == {"points": 4, "reachable": 2, "unreachable_rows": [3],
                                             "upper_branch_rows": [2], "singular_rows": [],
                                             "output": str(tmp_path / "a.csv")}
    rows = (tmp_path / "a.csv").read_text().splitlines()
    assert [r.split(",")[-1] for r in rows[1:]] == ["1", "0", "0", "1"]
    assert rows[2].split(",")[3:] == ["", "", "", "0"]
    code, out, _ = run(["ik", "--input", points, "-o", tmp_path / "a.csv"], capsys)
    assert out.strip() == f"4 points, 2 reachable, 1 on the upper assembly branch; wrote {tmp_path / 'a.csv'}"
    kept = tmp_path / "k.csv"
    kept.write_text("\n".join(r for r in rows if not r.endswith(",0")) + "\n", encoding="utf-8")
    assert run(["fk", "--input", kept, "-o", tmp_path / "b.csv"], capsys)[0] == 0
    back = np.loadtxt(tmp_path / "b.csv", delimiter=",", skiprows=1)[:, 3:6]
    assert np.abs(back - [[0.1, 0, -0.6], [-0.2, 0.1, -0.5]]).max() <= 1e-9
