"""``delta-pin fk``: motor angles at the parallel singularity are refused in one line (one point) or marked
unreachable and listed (a file), rather than printed a few nanometres off."""

from __future__ import annotations

import json

import numpy as np

from delta_pin.cli import main

ISSUE_ROBOT = ["--set", "L1=0.5", "--set", "L2=0.4", "--set", "RA=0.2", "--set", "RB=0.05"]
SINGULAR = repr(float(np.nextafter(np.pi / 3, 2.0)))  # 60° + 1 ulp: the forearms horizontal, κ(J_x) = 5.6e7


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_the_forearms_horizontal_angles_are_refused(capsys):
    code, out, err = run(["fk", SINGULAR, SINGULAR, SINGULAR, *ISSUE_ROBOT], capsys)
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [
        "delta-pin: error: motor angles (1.0472, 1.0472, 1.0472) rad are at a parallel singularity: the forearm "
        "directions are nearly coplanar (condition number κ(J_x) = 5.6e+07 ≥ 1e+06, the limit), so the platform "
        "position is not determined to working precision"]
    code, out, _ = run(["fk", "1.1", "1.1", "1.1", *ISSUE_ROBOT], capsys)  # 3° from it: κ(J_x) = 3.7
    assert code == 0 and out.startswith("platform position [m]: ")


def test_a_file_marks_singular_rows(tmp_path, capsys):
    angles = tmp_path / "t.csv"
    angles.write_text(f"theta1,theta2,theta3\n1.1,1.1,1.1\n{SINGULAR},{SINGULAR},{SINGULAR}\n0,0,0\n", encoding="utf-8")
    code, out, _ = run(["fk", "--input", angles, "-o", tmp_path / "p.csv", "--json", *ISSUE_ROBOT], capsys)
    assert code == 0 and json.loads(out) == {"points": 3, "reachable": 1, "unreachable_rows": [3],
                                             "singular_rows": [2], "output": str(tmp_path / "p.csv"),
                                             "residual": None}
    rows = (tmp_path / "p.csv").read_text().splitlines()
    assert rows[2].split(",")[3:] == ["", "", "", "0"]
    code, out, _ = run(["fk", "--input", angles, "-o", tmp_path / "p.csv", *ISSUE_ROBOT], capsys)
    assert out.strip() == f"3 points, 1 reachable, 1 at a parallel singularity; wrote {tmp_path / 'p.csv'}"


def test_a_residual_file_that_is_no_archive_is_refused_without_unsafe_advice(tmp_path, capsys):
    """numpy's own message for a file it takes for pickled data advises loading it unsafely; the one line says what
    the file is not, and that pickled data are never loaded (the reader uses ``allow_pickle=False``)."""
    bad = tmp_path / "model.npz"
    bad.write_text("not an archive\n")
    code, out, err = run(["fk", "0.1", "0.1", "0.1", "--residual", bad], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "not a residual model file (.npz): not an archive of arrays (pickled data are never loaded)" in err
    assert "allow_pickle" not in err and "unsafe" not in err and "pickle.load" not in err
