"""The configuration helper (``delta_pin._config``): unit suffixes, key checks and TOML files.

Exercised through both parameter classes that use it (:class:`DeltaParams`, :class:`MotorParams`)
and through a small calibration-style class defined here, with its own table, a new unit suffix
(mm), a text field, a pair of numbers and required fields — what a new parameter file needs.

| check | tolerance | reason |
|---|---|---|
| deg → rad, rpm → rad/s, mm → m | 1e-15 relative | one multiplication by the unit's SI value |
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from delta_pin import DeltaParams, InvalidParametersError
from delta_pin._config import DEG, RPM, Schema, Suffix, param, parse_toml, read_toml
from delta_pin.cli import main
from delta_pin.motor import MotorParams

MM = Suffix("mm", "mm", 1e-3, "a length")


@dataclasses.dataclass(frozen=True)
class Calibration:
    """A stand-in for a coming calibration file: offsets in m (or mm), an angle pair, a label."""

    offset: float = param("m", "elbow offset", suffix=MM)
    tilt: tuple[float, float] = param("rad", "base tilt about x and y", (0.0, 0.0), suffix=DEG)
    scale: float = param("1", "encoder scale", 1.0)
    label: str = param("", "who calibrated", "none")


CALIBRATION = Schema(Calibration, subject="calibration ", noun="calibration value", table="calibration",
                     file_label="calibration file", file_key="calibration")


def error(call, *args, **kwargs) -> InvalidParametersError:
    with pytest.raises(InvalidParametersError) as info:
        call(*args, **kwargs)
    return info.value


# ---------------------------------------------------------------------------- suffixes
def test_unit_suffixes_convert_to_si():
    p = DeltaParams().replace(theta1_step_deg=2.5, motor_azimuths_deg=(0, 120, 240))
    assert math.degrees(p.theta1_step) == pytest.approx(2.5, rel=1e-15)
    assert p.motor_azimuths[1] == pytest.approx(2.0 * math.pi / 3.0, rel=1e-15)
    m = MotorParams.example().replace(no_load_speed_rpm=3000)
    assert m.no_load_speed == pytest.approx(100.0 * math.pi, rel=1e-15)  # 3000 rev/min = 50 rev/s
    values = CALIBRATION.normalise({"offset_mm": 2.5, "tilt_deg": (90, -45)})
    assert values["offset"] == pytest.approx(2.5e-3, rel=1e-15)
    assert values["tilt"] == pytest.approx((math.pi / 2, -math.pi / 4), rel=1e-15)
    assert RPM.scale * 60.0 == pytest.approx(2.0 * math.pi, rel=1e-15) and DEG.scale * 180.0 == math.pi


def test_a_suffix_the_field_does_not_take_is_refused_by_kind():
    e = error(CALIBRATION.normalise, {"scale_mm": 1.0})
    assert str(e) == "calibration scale is not a length; it has no scale_mm form"
    assert (e.name, e.value) == ("scale_mm", 1.0)
    assert str(error(DeltaParams().replace, L1_deg=3.0)) == "L1 is not an angle; it has no L1_deg form"
    # A suffix none of the class's fields uses is no suffix there: the key is just unknown.
    assert "unknown parameter 'L1_rpm'" in str(error(DeltaParams().replace, L1_rpm=3.0))
    assert "unknown calibration value 'offset_rpm'" in str(error(CALIBRATION.normalise, {"offset_rpm": 1}))


# ---------------------------------------------------------------------------- names and values
def test_unknown_names_list_the_known_ones():
    e = error(DeltaParams().replace, wheels=4)
    head, _, known = str(e).partition("; known: ")
    assert head == "unknown parameter 'wheels'"
    assert tuple(known.split(", ")) == DeltaParams.field_names()  # every field once, nothing else
    assert (e.name, e.value) == ("wheels", 4)
    e = error(MotorParams.from_dict, {"colour": "red"})
    assert str(e).partition("; known: ")[2].split(", ") == [f.name for f in dataclasses.fields(MotorParams)]


@pytest.mark.parametrize("values", [{"offset": 0.1, "offset_mm": 100.0}, {"offset_mm": 100.0, "offset": 0.1}])
def test_a_name_given_twice_is_refused(values):
    e = error(CALIBRATION.normalise, values)
    assert str(e) == "calibration value offset given twice (as offset and offset_mm)"
    assert e.name == "offset"
    e = error(DeltaParams().replace, theta1_step=0.1, theta1_step_deg=2.0)
    assert str(e) == "parameter theta1_step given twice (as theta1_step and theta1_step_deg)"
    e = error(MotorParams.example().replace, no_load_speed_rpm=3000, no_load_speed=300.0)
    assert str(e) == "motor parameter no_load_speed given twice (as no_load_speed and no_load_speed_rpm)"


@pytest.mark.parametrize("values, message", [
    ({"scale": True}, "calibration scale must be a number, got True"),  # a bool is an int, not a number here
    ({"scale": None}, "calibration scale must be a number, got None"),
    ({"scale": "2"}, "calibration scale must be a number, got '2'"),
    ({"scale": [2.0]}, r"calibration scale must be a number, got \[2.0\]"),
    ({"tilt": (0.1, 0.2, 0.3)}, r"calibration tilt needs two values, got \(0.1, 0.2, 0.3\)"),
    ({"tilt": "ab"}, "calibration tilt needs two values, got 'ab'"),
    ({"tilt": 0.1}, "calibration tilt needs two values, got 0.1"),
    ({"tilt": (0.1, "x")}, "calibration tilt must be a number, got 'x'"),
    ({"label": 7}, "calibration label must be a string, got 7"),
])
def test_values_are_type_checked(values, message):
    e = error(CALIBRATION.normalise, values)
    assert e.name == next(iter(values))
    with pytest.raises(InvalidParametersError, match=message):
        CALIBRATION.normalise(values)


def test_values_come_back_as_si_floats_and_tuples():
    values = CALIBRATION.normalise({"offset": 1, "tilt": [1, 2], "label": "bench"})
    assert values == {"offset": 1.0, "tilt": (1.0, 2.0), "label": "bench"}
    assert type(values["offset"]) is float and type(values["tilt"]) is tuple


def test_required_fields():
    assert CALIBRATION.required == ("offset",)
    e = error(CALIBRATION.check_complete, {"scale": 1.0})
    assert (str(e), e.name) == ("calibration values missing: offset", "offset")
    CALIBRATION.check_complete({"offset": 0.0})  # complete: no error
    assert "motor parameters missing: peak_torque, motor_constant" in str(
        error(MotorParams.from_dict, {"continuous_torque": 1.0, "no_load_speed": 10.0}))


# ---------------------------------------------------------------------------- files
def test_the_optional_table(tmp_path):
    bare, table = tmp_path / "bare.toml", tmp_path / "table.toml"
    bare.write_text("offset_mm = 3\nlabel = 'x'\n")
    table.write_text("[calibration]\noffset_mm = 3\nlabel = 'x'\n")
    assert CALIBRATION.load(bare) == CALIBRATION.load(table) == {"offset_mm": 3, "label": "x"}
    # Only a document that is nothing but the table is unwrapped; anything else is read as keys.
    mixed = tmp_path / "mixed.toml"
    mixed.write_text("scale = 2\n[calibration]\noffset = 1\n")
    assert set(CALIBRATION.load(mixed)) == {"scale", "calibration"}
    other = tmp_path / "motor.toml"
    other.write_text("[motor]\npeak_torque = 1\n")
    assert "unknown parameter 'motor'" in str(error(DeltaParams.from_toml, other))


def test_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "none.toml"
    e = error(DeltaParams.from_toml, missing)
    assert (str(e), e.name, e.value) == (f"parameter file not found: {missing}", "params", str(missing))
    e = error(MotorParams.from_toml, tmp_path)
    assert (str(e), e.name, e.value) == (f"motor file {tmp_path} is a directory, not a file", "motor", str(tmp_path))
    bad = tmp_path / "bad.toml"
    bad.write_text("L1 = 0.5\nL2 = ]\nRA = 0.2\n")
    e = error(DeltaParams.from_toml, bad)
    assert str(e).startswith(f"malformed TOML in {bad}: ") and "line 2" in str(e)
    latin = tmp_path / "latin.toml"
    latin.write_bytes("name = 'Müller'\n".encode("latin-1"))
    e = error(MotorParams.from_toml, latin)
    assert str(e).startswith(f"motor file {latin} is not UTF-8 text (byte 9: ")


@pytest.mark.parametrize("load, text", [
    (DeltaParams.from_toml, "L1 = 0.55\nencoder_offsets_deg = [1.0, -2.0, 0.5]\n"),
    (MotorParams.from_toml, (Path(__file__).resolve().parent.parent / "delta_pin" / "data" / "motors" / "example.toml")
     .read_text(encoding="utf-8")),  # comments, a table, rpm
])
def test_a_byte_order_mark_and_crlf_line_ends_read_as_the_plain_file(tmp_path, load, text):
    """As a Windows editor saves UTF-8 (issue 26, item 5: accepted wherever a CSV or TOML is read)."""
    plain, bom = tmp_path / "plain.toml", tmp_path / "bom.toml"
    plain.write_text(text, encoding="utf-8")
    bom.write_bytes(b"\xef\xbb\xbf" + text.replace("\n", "\r\n").encode("utf-8"))
    assert load(bom) == load(plain)


def test_a_byte_order_mark_is_accepted_on_the_command_line(tmp_path, capsys):
    (tmp_path / "plain.toml").write_text("L1 = 0.55\n", encoding="utf-8")
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbfL1 = 0.55\r\n")
    urdfs = []
    for name in ("plain", "bom"):
        assert main(["urdf", "--params", str(tmp_path / f"{name}.toml")]) == 0
        urdfs.append(capsys.readouterr().out)
    assert urdfs[0] == urdfs[1] and "0.55" in urdfs[0]


def test_an_unreadable_file(tmp_path, monkeypatch):
    f = tmp_path / "locked.toml"
    f.write_text("L1 = 0.5\n")

    def refuse(self, *args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "read_text", refuse)  # as root a chmod would not stop the read
    e = error(read_toml, f, "calibration file", "calibration")
    assert (str(e), e.name) == (f"cannot read calibration file {f}: Permission denied", "calibration")


def test_text_sources_name_themselves():
    e = error(parse_toml, "x = \n", "the example", "motor")
    assert str(e).startswith("malformed TOML in the example: ") and e.value == "the example"
    assert CALIBRATION.loads("[calibration]\noffset = 1\n", "inline") == {"offset": 1}


def test_the_cli_reports_a_directory_in_one_line(tmp_path, capsys):
    code = main(["urdf", "--params", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.strip().splitlines() == [f"delta-pin: error: --params {tmp_path}: is a directory, not a file"]
