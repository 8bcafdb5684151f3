"""DeltaParams: defaults, TOML, overrides and validation."""

import dataclasses
import math

import pytest
from helpers import THESIS

from delta_pin import DeltaParams, InvalidParametersError
from delta_pin.derived_limits import DEXTERITY_MIN, ROBOT_LIMITS, THESIS_LIMITS


def test_defaults_are_the_thesis_robot():
    p = DeltaParams()
    assert (p.L1, p.L2, p.RA, p.RB) == (0.620, 0.880, 0.210, 0.050)
    assert (p.m1, p.m2, p.mp, p.payload, p.m_elbow, p.I_motor, p.r_mass, p.g) == (
        2.213, 0.6575, 0.510, 0.0, 0.0, 0.0, 0.5, 9.81)
    assert [round(math.degrees(a), 12) for a in p.motor_azimuths] == [150.0, 270.0, 30.0]
    # Reference README: lumped platform mass and arm inertia about the shaft.
    assert p.lumped_platform_mass == pytest.approx(2.4825, abs=1e-12)
    assert (p.m1 / 3 + p.m2) * p.L1**2 == pytest.approx(0.53630, abs=5e-6)
    assert p.g * p.L1 * (p.m1 / 2 + p.m2) == pytest.approx(10.729, abs=5e-4)


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        DeltaParams().L1 = 1.0


def test_replace_and_degrees():
    p = DeltaParams().replace(L1=0.5, theta1_step_deg=1.0, motor_azimuths_deg=(90, 210, 330))
    assert p.L1 == 0.5
    assert p.theta1_step == pytest.approx(math.radians(1.0), rel=1e-15)
    assert p.motor_azimuths[0] == pytest.approx(math.pi / 2, rel=1e-15)


def test_from_toml(tmp_path):
    f = tmp_path / "robot.toml"
    f.write_text("L1 = 0.5\npayload = 1\ntheta2_min_deg = 10\n")
    p = DeltaParams.from_toml(f)
    assert (p.L1, p.payload, p.L2) == (0.5, 1.0, 0.88)
    assert p.theta2_min == pytest.approx(math.radians(10), rel=1e-15)
    (tmp_path / "t.toml").write_text("[robot]\nL2 = 1.0\n")
    assert DeltaParams.from_toml(tmp_path / "t.toml").L2 == 1.0


def test_assignments():
    p = DeltaParams().with_assignments(["L1=0.5", "motor_azimuths_deg=0,120,240"])
    assert p.L1 == 0.5 and p.motor_azimuths[1] == pytest.approx(2 * math.pi / 3, rel=1e-15)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"L1": -1.0}, r"L1 must lie in \[0.0001, 100\] m, got -1 m"),
        ({"L2": 0.0}, r"L2 must lie in \[0.0001, 100\] m, got 0 m"),
        ({"RA": -0.1}, r"RA must lie in \[0, 100\] m"),
        ({"m1": -2.0}, r"m1 must lie in \[0, 10000\] kg, got -2 kg"),
        ({"payload": -0.1}, r"payload must lie in \[0, 10000\] kg"),
        ({"r_mass": 1.5}, r"r_mass must lie in \[0, 1\], got 1.5"),
        ({"L1": float("nan")}, "L1 must be finite"),
        ({"g": float("inf")}, "g must be finite"),
        ({"RA": 3.0, "RB": 0.0}, "the loops cannot close: .* exceeds L1 \\+ L2 = 1.5 m"),
        ({"motor_azimuths": (0.0, 0.0, 2.0)}, "motor azimuths 1 and 2 coincide"),
        ({"theta2_min": 2.0, "theta2_max": 1.0}, "theta2_min .* must be smaller than theta2_max"),
        ({"theta1_step": 0.0}, r"theta1_step must lie in \(0, 6.28319\] rad, got 0 rad"),
        ({"wheels": 4}, "unknown parameter 'wheels'"),
        ({"L1": "long"}, "L1 must be a number, got 'long'"),
        ({"L1_deg": 3.0}, "L1 is not an angle"),
        ({"motor_azimuths": (1.0, 2.0)}, "motor_azimuths needs three values"),
        ({"I_motor": 0.1, "dI_motor": (0.0, -0.15, 0.0)},
         r"motor 2's rotor inertia \(I_motor 0.1 kg·m² \+ dI_motor\[1\] -0.15 kg·m² = -0.05 kg·m²\) must lie in "
         r"\[0, 10000\] kg·m²"),
        ({"dI_motor": (0.0, 0.0, float("nan"))}, "dI_motor must be finite"),
    ],
)
def test_invalid(overrides, message):
    with pytest.raises(InvalidParametersError, match=message):
        DeltaParams().replace(**overrides)


@pytest.mark.parametrize("overrides, message", [
    # the overflow: every parameter has a physical range, checked before any maths
    ({"L1": 1e300}, r"L1 must lie in \[0.0001, 100\] m, got 1e\+300 m"),
    ({"L2": 1e-300}, r"L2 must lie in \[0.0001, 100\] m, got 1e-300 m"),
    ({"mp": 1e5}, r"mp must lie in \[0, 10000\] kg, got 100000 kg"),
    ({"I_motor": 1e300}, r"I_motor must lie in \[0, 10000\] kg·m², got 1e\+300 kg·m²"),
    ({"g": 1e4}, r"g must lie in \[0, 1000\] m/s², got 10000 m/s²"),
    ({"x_max": 1e9}, r"x_max must lie in \[-1000, 1000\] m"),
    ({"det_jtheta_min": 1e7}, r"det_jtheta_min must lie in \[0, 1e\+06\] m³"),
    # a dimensionless limit has no unit after it (not "≥ 0 1")
    ({"det_jx_min": -1.0}, r"^det_jx_min must lie in \[0, 1\], got -1$"),
    # in the unit the user wrote, with six significant digits (not 0.17453292519943295 rad)
    ({"theta1_min_deg": 10, "theta1_max_deg": 5},
     r"^theta1_min_deg \(10°\) must be smaller than theta1_max_deg \(5°\)$"),
    ({"theta1_min_deg": 100}, r"^theta1_min_deg \(100°\) must be smaller than theta1_max \(90°\)$"),
    ({"theta1_max": 0.1, "theta1_min": 0.2}, r"^theta1_min \(0.2 rad\) must be smaller than theta1_max \(0.1 rad\)$"),
    ({"theta1_max_deg": 200}, r"^theta1_max_deg must lie in \[-180°, 180°\], got 200°$"),
    ({"motor_azimuths_deg": (0, 120, 1000)}, r"^motor_azimuths_deg must lie in \[-360°, 360°\], got 1000°$"),
    ({"theta1_step_deg": -1}, r"^theta1_step_deg must lie in \(0°, 360°\], got -1°$"),
])
def test_physical_ranges_in_the_unit_written(overrides, message):
    with pytest.raises(InvalidParametersError, match=message):
        DeltaParams().replace(**overrides)


def test_every_numeric_field_has_a_physical_range_containing_its_default():
    from delta_pin.params import SCHEMA

    defaults = DeltaParams()
    for name, spec in SCHEMA.specs.items():
        assert spec.low is not None and spec.high is not None, name
        values = getattr(defaults, name)
        for v in values if isinstance(values, tuple) else (values,):
            assert spec.contains(v), name
        # the ends are what the message says: just outside each is refused, just inside accepted
        for end, step in ((spec.low, -1.0), (spec.high, 1.0)):
            outside = end + step * max(1e-9, 1e-9 * abs(end))
            inside = end - step * max(1e-9, 1e-9 * abs(end))
            assert not spec.contains(outside), name
            assert spec.contains(inside), name


def test_error_carries_the_value():
    with pytest.raises(InvalidParametersError) as info:
        DeltaParams(L1=-1.0)
    assert info.value.name == "L1" and info.value.value == -1.0


def test_malformed_toml(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("L1 = [\n")
    with pytest.raises(InvalidParametersError, match="malformed TOML"):
        DeltaParams.from_toml(f)
    with pytest.raises(InvalidParametersError, match="not found"):
        DeltaParams.from_toml(tmp_path / "missing.toml")


# ---------------------------------------------------------------------------- field groups
def test_the_groups_partition_the_fields():
    groups = DeltaParams.groups()
    assert tuple(groups) == ("geometry", "inertia", "environment", "workspace_limits")
    names = [name for members in groups.values() for name in members]
    assert len(names) == len(set(names))  # no field in two groups
    assert set(names) == set(DeltaParams.field_names())  # and none left out
    p = DeltaParams().replace(L1=0.5, m2=0.7, g=9.80665, z_min=-0.7, motor_azimuths_deg=(90, 210, 330))
    views = {"geometry": p.geometry(), "inertia": p.inertia(), "environment": p.environment(),
             "workspace_limits": p.workspace_limits()}
    for group, values in views.items():
        assert tuple(values) == groups[group]
        assert all(values[name] == getattr(p, name) for name in values)
    # The views use the flat names, so together they rebuild the parameters exactly.
    assert DeltaParams(**views["geometry"], **views["inertia"], **views["environment"],
                       **views["workspace_limits"]) == p
    assert DeltaParams().replace(**p.geometry()).L1 == 0.5


def _table_rows() -> list[list[str]]:
    """The parameter table of docs/concepts/parameters.md, as lists of cells (``\\|`` unescaped)."""
    import re

    from helpers import doc_page

    text = doc_page("docs/concepts/parameters.md")
    table = text.split("\n| field | unit |", 1)[1].split("<!-- params:end -->", 1)[0]
    rows = [line for line in ("| field | unit |" + table).splitlines() if line.startswith("| ")]
    return [[cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", row)[1:-1]] for row in rows]


@pytest.mark.readme
def test_the_docs_table_is_the_field_metadata():
    from delta_pin.params import SCHEMA

    rows = _table_rows()
    assert rows[0] == ["field", "unit", "default", "range", "meaning"]
    defaults = DeltaParams()
    listed: dict[str, list[str]] = {}
    group = None
    for field, unit, default, limits, meaning in rows[1:]:
        if field.startswith("**"):  # a group's heading row names its method
            group = field.split("`params.", 1)[1].split("()", 1)[0]
            listed[group] = []
            continue
        name = field.strip("`")
        listed[group].append(name)
        spec = SCHEMA.specs[name]
        assert (unit, meaning) == (spec.unit, spec.doc), name
        assert limits.replace("−", "-") == spec.range_text(spec.suffix), name
        value = getattr(defaults, name)
        values = value if isinstance(value, tuple) else (value,)
        if name in ROBOT_LIMITS:  # the thesis robot's value, then what another geometry derives
            default, _, derived = default.partition(" thesis; else ")
            assert derived, name
        si, _, degrees = default.partition(" (")
        shown = [float(v.replace("−", "-")) for v in si.split(", ")]
        assert shown == pytest.approx(values, rel=5e-6, abs=1e-12), name  # printed to 6 significant digits
        if degrees:  # angles also in degrees, as the NAME_deg form takes them
            assert spec.suffix is not None
            shown_deg = [float(v.rstrip("°)").replace("−", "-")) for v in degrees.split(", ")]
            assert shown_deg == pytest.approx([math.degrees(v) for v in values], rel=5e-6), name
        else:
            assert spec.suffix is None, f"{name} takes {name}_{spec.suffix.text}: show it in the table"
    assert {g: tuple(names) for g, names in listed.items()} == DeltaParams.groups()


# ---------------------------------------------------------------------------- the generated documentation
def _params_doc():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scripts" / "params_doc.py"
    spec = importlib.util.spec_from_file_location("params_doc", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.readme
def test_the_docs_table_and_the_example_robot_file_are_fresh():
    """Both come from one generator over the field metadata: rerun it and compare."""
    doc = _params_doc()
    assert doc.BLOCK.current() == doc.render_table(), "run python scripts/params_doc.py"
    assert doc.TOML.read_text(encoding="utf-8") == doc.render_toml(), "run python scripts/params_doc.py"


def test_the_example_robot_file_is_the_thesis_robot_exactly():
    """Every field is in it, once, and it loads back to DeltaParams() bit for bit (angles in degrees)."""
    from importlib import resources

    from delta_pin._config import parse_toml

    path = resources.files("delta_pin").joinpath("data/robots/thesis.toml")
    text = path.read_text(encoding="utf-8")
    keys = parse_toml(text, "thesis.toml", "params")["robot"]
    # the limits that belong to the robot are there, commented out: a copy with other lengths derives its own
    assert {k.removesuffix("_deg") for k in keys} == set(DeltaParams.field_names()) - set(ROBOT_LIMITS)
    commented = {line[2:].split(" = ", 1)[0] for line in text.splitlines() if line.startswith("# ") and " = " in line}
    assert commented == set(ROBOT_LIMITS)
    assert DeltaParams.from_toml(str(path)) == DeltaParams()
    uncommented = "\n".join(line[2:] if line[2:].split(" = ", 1)[0] in ROBOT_LIMITS else line
                             for line in text.splitlines())
    assert DeltaParams.from_toml_text(uncommented) == DeltaParams()  # the values shown are the thesis's
    for line in uncommented.splitlines():  # every parameter line documents its unit and range
        if "=" in line and not line.startswith("#"):
            assert "  # [" in line and "; range " in line, line


# ---------------------------------------------------------------------------- the limits that belong to the robot
IRB360 = {"L1": 0.524, "L2": 1.244, "RA": 0.1637, "RB": 0.0439}  # the IRB 360-1/1600-sized geometry


def test_the_thesis_robot_has_the_thesis_s_limits_exactly():
    """Its own values, also when calibrated (per-leg deviations, encoder offsets) or turned (azimuths)."""
    assert {name: getattr(THESIS, name) for name in ROBOT_LIMITS} == THESIS_LIMITS
    assert THESIS_LIMITS["det_jx_min"] == 0.6 and THESIS_LIMITS["det_jtheta_min"] == 4e-3  # the thesis's numbers
    assert set(THESIS.limit_sources().values()) == {"thesis"} and THESIS.is_thesis_geometry
    for same_robot in (THESIS.replace(dL1=(0.002, -0.001, 0.0), encoder_offsets_deg=(0.5, -0.2, 0.1)),
                       THESIS.replace(motor_azimuths_deg=(160, 280, 40)), THESIS.replace(m1=3.0, payload=1.0)):
        assert same_robot.is_thesis_geometry
        assert same_robot.workspace_limits() == THESIS.workspace_limits()


def test_a_robot_given_by_its_geometry_derives_its_limits(tmp_path):
    """Other lengths on the command line or in a file of lengths and masses: the same derived limits."""
    by_set = THESIS.with_assignments([f"{k}={v}" for k, v in IRB360.items()])
    robot = tmp_path / "irb.toml"
    robot.write_text("".join(f"{k} = {v}\n" for k, v in IRB360.items()) + "m1 = 1.2\nmp = 0.8\n")
    by_file = DeltaParams.from_toml(robot)
    for p in (by_set, by_file):
        assert not p.is_thesis_geometry and set(p.limit_sources().values()) == {"derived"}
        assert (p.det_jx_min, p.det_jtheta_min, p.dexterity_min) == (0.0, 0.0, DEXTERITY_MIN)
        assert p.workspace_limits() == by_set.workspace_limits()
        # z: from the lowest reach to the base plane; x: |p·w| < L2 cos 45° for the motor at 270° (w = +x);
        # each widened by BOX_MARGIN = 1e-6 of the horizontal reach (1.89 m here)
        assert p.z_max == 0.0 and p.z_min == pytest.approx(-(0.524 + 1.244), abs=2e-6)
        assert p.x_max == pytest.approx(1.244 * math.cos(math.radians(45)), abs=2e-6)
        assert p.x_min == pytest.approx(-p.x_max, abs=1e-12)
    assert DeltaParams(**IRB360) == by_set  # the constructor resolves the same way


def test_given_limits_win_and_the_others_follow_the_geometry():
    p = THESIS.replace(**IRB360, det_jx_min=0.6, x_max=0.5)
    assert (p.det_jx_min, p.x_max) == (0.6, 0.5)
    assert {n for n, kind in p.limit_sources().items() if kind == "given"} == {"det_jx_min", "x_max"}
    q = p.replace(L2=1.3)  # a given value stays; a value at the robot's own follows the new geometry
    assert (q.det_jx_min, q.x_max) == (0.6, 0.5) and q.z_min == pytest.approx(-(0.524 + 1.3), rel=2e-6)
    assert q.replace(x_max=None).x_max == q.default_limits()["x_max"]  # None: back to the robot's own
    # back to the thesis's lengths, the limits that followed are the thesis's again
    back = THESIS.replace(L1=0.5).replace(L1=THESIS.L1)
    assert back == THESIS and back.workspace_limits() == THESIS.workspace_limits()
    assert THESIS.replace(x_min=-0.4, L1=0.5).x_min == -0.4  # given with the geometry in one call: given


def test_a_written_robot_reads_back_with_its_limits():
    p = THESIS.replace(**IRB360, z_max=-0.2)
    assert DeltaParams.from_toml_text(p.to_toml()) == p
    assert DeltaParams.from_toml_text(p.to_toml()).limit_sources() == p.limit_sources()
