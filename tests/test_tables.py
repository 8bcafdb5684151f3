"""Tables in CSV files (``delta_pin.tables``): a spreadsheet's file (byte-order mark, CRLF) reads as the plain one,
columns not read are ignored, every value read is finite and within its column's range (the ends inside, the next
float beyond not), and what is written reads back to the bit."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import asymmetric_geometries
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin.errors import InvalidParametersError
from delta_pin.kinematics import forward_kinematics_masked
from delta_pin.params import DeltaParams
from delta_pin.tables import (
    ANGLE_RANGE,
    ONE_TURN,
    ColumnRange,
    column_ranges,
    reach,
    read_header,
    read_table,
    write_table,
)


def test_a_column_that_is_not_read_may_repeat(tmp_path):
    """Other columns are ignored, as the docs say: a repeated note column is no ambiguity."""
    path = tmp_path / "t.csv"
    path.write_text("x,note,y,z,note\n1,a,2,3,b\n", encoding="utf-8")
    table = read_table(path, ("x", "y", "z"))
    assert [float(table[c][0]) for c in "xyz"] == [1.0, 2.0, 3.0]


def test_a_byte_order_mark_crlf_and_blank_lines_read_as_the_plain_file(tmp_path):
    """Data rows are numbered 1, 2, … below the header, blank lines skipped; ``lines`` keeps each row's line."""
    plain, excel = tmp_path / "plain.csv", tmp_path / "excel.csv"
    plain.write_text("x,y,z\n1,2,3\n4,5,6\n", encoding="utf-8")
    excel.write_bytes(b"\xef\xbb\xbfx,y,z\r\n1,2,3\r\n\r\n4,5,6\r\n")
    a, b = read_table(plain, ("x", "y", "z")), read_table(excel, ("x", "y", "z"))
    assert all(np.array_equal(a[c], b[c]) for c in "xyz") and set(b) == {"x", "y", "z"}
    assert a.lines.tolist() == [2, 3] and b.lines.tolist() == [2, 4]
    assert b.row(1) == "data row 2 (line 4)"


def test_without_a_range_a_value_must_still_be_finite(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("x,y,z\n1,2,3\n1,-inf,3\n", encoding="utf-8")
    message = r"t\.csv: data row 2 \(line 3\), column y must be finite, got -inf$"
    with pytest.raises(InvalidParametersError, match=message):
        read_table(path, ("x", "y", "z"))


def test_a_ranges_ends_are_inside_and_the_next_float_beyond_is_not(tmp_path):
    path = tmp_path / "a.csv"
    turn = 2 * np.pi
    one_turn = ColumnRange(-turn, turn, "rad", "one turn either way")
    columns, ranges = ("theta1", "theta2", "theta3"), {"theta2": one_turn}
    for value in (turn, -turn):
        path.write_text(f"theta1,theta2,theta3\n0,{value!r},0\n", encoding="utf-8")
        assert read_table(path, columns, ranges=ranges)["theta2"][0] == value
    for value in (np.nextafter(turn, 7.0), np.nextafter(-turn, -7.0)):
        path.write_text(f"theta1,theta2,theta3\n0,{float(value)!r},0\n", encoding="utf-8")
        with pytest.raises(InvalidParametersError, match=r"column theta2 must lie in \[-6\.28319, 6\.28319\] rad"):
            read_table(path, columns, ranges=ranges)


def test_the_header_is_the_first_non_empty_row_as_the_reader_sees_it(tmp_path):
    excel = tmp_path / "excel.csv"
    excel.write_bytes(b"\xef\xbb\xbf\r\n\r\n x , y\r\n1,2\r\n")  # a BOM, blank lines before the header, spaces
    assert read_header(excel) == ["x", "y"] == sorted(read_table(excel, ("x", "y")))
    assert read_header(tmp_path / "missing.csv") == []  # read_table names the problem
    latin = tmp_path / "latin.csv"
    latin.write_bytes(b"\xe9,y\n1,2\n")
    with pytest.raises(InvalidParametersError, match=r"^data .*latin\.csv: not a UTF-8 text file"):
        read_header(latin, "data")


def test_written_tables_read_back_to_the_bit_with_blank_cells_and_no_negative_zero(tmp_path):
    rng = np.random.default_rng(3)
    values = np.vstack([rng.normal(0.0, 1.0, (4, 3)), [[-0.0, np.nan, 1e-300]]])
    valid = np.array([True, True, True, True, False])  # the last row's y is no number: written blank
    path = tmp_path / "t.csv"
    write_table(path, ("x", "y", "z"), values, valid=valid, blank=("y",))
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0] == "x,y,z" and lines[-1] == f"0,,{1e-300:.17g}"  # -0 written as 0
    back = read_table(path, ("x", "z"))
    assert np.array_equal(back["x"], values[:, 0] + 0.0) and np.array_equal(back["z"], values[:, 2])
    with pytest.raises(InvalidParametersError, match="non-finite"):
        write_table(path, ("x",), np.array([[np.inf]]))


@settings(max_examples=20, deadline=None)
@given(asymmetric_geometries(), st.integers(0, 2**31))
def test_no_closed_configuration_lies_beyond_the_robots_reach(params, seed):
    """The position range is physical: forward kinematics of random motor angles (over a whole turn) on random
    asymmetric robots never puts the platform centre farther than :func:`reach` from the base centre (1e-12 m:
    rounding of the loop closure); a measured position beyond twice that is no position of the robot."""
    theta = np.random.default_rng(seed).uniform(-np.pi, np.pi, (2000, 3))
    p, closes = forward_kinematics_masked(params, theta)
    assert closes.any()
    assert np.linalg.norm(p[closes], axis=1).max() <= reach(params) + 1e-12
    position = column_ranges(params)["x"]
    assert position.high == 2 * reach(params) and position.low == -position.high


def test_one_turn_is_the_angle_column_and_the_commands_limit():
    """One definition of "one turn" for the files' angle columns and the commands' motor angles."""
    from delta_pin.commands._limits import check_turn
    from delta_pin.commands._usage import UsageError

    assert ANGLE_RANGE.low == -ONE_TURN and ANGLE_RANGE.high == ONE_TURN == 2 * np.pi
    for sign in (-1.0, 1.0):  # the commands' limit is the same turn: its ends are in, a step past them is out
        check_turn("theta1", sign * ONE_TURN)
        with pytest.raises(UsageError, match="one turn"):
            check_turn("theta1", sign * np.nextafter(ONE_TURN, np.inf))
    assert all(column_ranges(DeltaParams())[f"theta{k}"] is ANGLE_RANGE for k in (1, 2, 3))
