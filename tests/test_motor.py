"""Motor parameters (TOML, validation) and the torque–speed envelope.

| check | tolerance | reason |
|---|---|---|
| rpm → rad/s, joint-side ratings | 1e-15 relative | exact arithmetic |
| packaged files' k_t/√R20 vs motor_constant | 2e-3 relative | their figures rounded to 2–3 digits (1 % refused) |
"""

import math

import numpy as np
import pytest

from delta_pin import DeltaParams, InvalidParametersError
from delta_pin.cycle.sizing import envelope_usage
from delta_pin.motor import MotorParams

BASE = dict(peak_torque=6.0, continuous_torque=2.0, no_load_speed=300.0, motor_constant=0.4)


def test_example_motor_is_the_packaged_file():
    m = MotorParams.example()
    assert (m.peak_torque, m.continuous_torque, m.gear_ratio, m.rotor_inertia, m.motor_constant) == (
        7.16, 2.39, 30.0, 1.3e-4, 0.35)
    assert m.no_load_speed == pytest.approx(5000.0 * 2.0 * math.pi / 60.0, rel=1e-15)
    assert "illustrative" in m.name
    assert m.joint_peak_torque == pytest.approx(214.8, rel=1e-15)
    assert m.joint_continuous_torque == pytest.approx(71.7, rel=1e-15)
    assert m.joint_no_load_speed == pytest.approx(m.no_load_speed / 30.0, rel=1e-15)
    assert m.reflected_inertia == pytest.approx(900 * 1.3e-4, rel=1e-15)


def test_from_toml_table_and_rpm(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text('[motor]\nname = "mine"\npeak_torque = 3\ncontinuous_torque = 1\nno_load_speed_rpm = 3000\n'
                 'motor_constant = 0.2\ngear_ratio = 10\n')
    m = MotorParams.from_toml(f)
    assert m.name == "mine" and m.gear_ratio == 10.0 and m.rotor_inertia == 0.0
    assert m.no_load_speed == pytest.approx(100.0 * math.pi, rel=1e-15)
    assert m.replace(gear_ratio=20).joint_peak_torque == 60.0


@pytest.mark.parametrize("values, message", [
    ({**BASE, "peak_torque": -1.0}, r"motor peak_torque must lie in \(0, 1e\+06\] N·m, got -1 N·m"),
    ({**BASE, "continuous_torque": 7.0}, r"continuous_torque \(7 N·m\) must not exceed peak_torque \(6 N·m\)"),
    ({**BASE, "gear_ratio": 0.0}, r"motor gear_ratio must lie in \[0.001, 10000\], got 0"),
    ({**BASE, "rotor_inertia": -1e-4}, r"rotor_inertia must lie in \[0, 10\] kg·m²"),
    ({**BASE, "no_load_speed": float("inf")}, "motor no_load_speed must be finite, got inf"),
    ({**BASE, "colour": 1}, "unknown motor parameter 'colour'"),
    ({**BASE, "peak_torque_rpm": 1.0}, "peak_torque is not a speed"),
    ({**BASE, "peak_torque": "strong"}, "must be a number"),
    ({k: v for k, v in BASE.items() if k != "motor_constant"}, "motor parameters missing: motor_constant"),
])
def test_invalid(values, message):
    with pytest.raises(InvalidParametersError, match=message):
        MotorParams.from_dict(values)


THERMAL = dict(torque_constant=0.8, winding_resistance=4.0, thermal_resistance=1.2, thermal_time_constant=900.0,
               max_winding_temp_c=130.0, ambient_temp_c=30.0)  # k_t/√R = 0.4 = BASE's motor_constant


def test_packaged_motors_carry_consistent_thermal_data():
    for which in ("example", "servo", "stepper"):
        m = MotorParams.packaged(which)
        assert m.has_thermal
        # the files' own 1 % promise, and more: their rounded figures agree to 0.2 %
        assert m.torque_constant / math.sqrt(m.winding_resistance) == pytest.approx(m.motor_constant, rel=2e-3)
    m = MotorParams.from_dict({**BASE, **THERMAL})
    assert m.winding_resistance_at(20.0) == 4.0
    assert m.winding_resistance_at(120.0) == pytest.approx(4.0 * (1 + 0.00393 * 100), rel=1e-15)
    assert MotorParams.from_dict(m.as_dict()) == m
    assert not MotorParams.from_dict(BASE).has_thermal


def test_thermal_data_from_toml(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text("\n".join(f"{k} = {v}" for k, v in {**BASE, **THERMAL}.items()))
    m = MotorParams.from_toml(f)
    assert (m.max_winding_temp_c, m.ambient_temp_c, m.thermal_time_constant) == (130.0, 30.0, 900.0)


@pytest.mark.parametrize("values, message", [
    ({**BASE, "torque_constant": 0.8, "winding_resistance": 4.0},
     "motor thermal data incomplete: given torque_constant, winding_resistance; missing thermal_resistance, "
     "thermal_time_constant, max_winding_temp_c, ambient_temp_c"),
    ({**BASE, **THERMAL, "winding_resistance": 4.2},
     r"motor motor_constant \(0.4 N·m/√W\) must equal torque_constant/√winding_resistance \(0.8/√4.2 = 0.39036 "
     r"N·m/√W\) within 1%"),
    ({**BASE, **THERMAL, "ambient_temp_c": 130.0}, "ambient_temp_c must lie in"),
    ({**BASE, **THERMAL, "ambient_temp_c": 60.0, "max_winding_temp_c": 60.0},
     r"motor max_winding_temp_c \(60 °C\) must exceed ambient_temp_c \(60 °C\)"),
    ({**BASE, **THERMAL, "thermal_resistance": 0.0},
     r"motor thermal_resistance must lie in \(0, 1000\] K/W, got 0 K/W"),
    ({**BASE, **THERMAL, "max_winding_temp_c": 400.0}, r"max_winding_temp_c must lie in \[-50, 300\] °C, got 400 °C"),
])
def test_thermal_refusals(values, message):
    with pytest.raises(InvalidParametersError, match=message):
        MotorParams.from_dict(values)


def test_thermal_data_in_python_and_on_a_base():
    with pytest.raises(InvalidParametersError, match="thermal data incomplete"):
        MotorParams(**BASE, torque_constant=0.8)
    with pytest.raises(InvalidParametersError, match="must equal torque_constant"):
        MotorParams.example().replace(torque_constant=0.6)
    assert MotorParams.example().replace(torque_constant=0.6, winding_resistance=0.6**2 / 0.35**2).has_thermal
    with pytest.raises(InvalidParametersError, match="has no thermal data"):
        MotorParams(**BASE).winding_resistance_at(20.0)


def test_toml_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("peak_torque = [\n")
    with pytest.raises(InvalidParametersError, match="malformed TOML"):
        MotorParams.from_toml(bad)
    with pytest.raises(InvalidParametersError, match="motor file not found"):
        MotorParams.from_toml(tmp_path / "none.toml")


def test_envelope_is_linear_and_four_quadrant():
    m = MotorParams.from_dict({**BASE, "gear_ratio": 10.0})
    w = m.joint_no_load_speed
    speeds = np.array([0.0, 0.25 * w, -0.5 * w, w, -1.5 * w])
    np.testing.assert_allclose(m.available_torque(speeds), [60.0, 45.0, 30.0, 0.0, 0.0], rtol=1e-15)
    usage = envelope_usage(m, speeds, [30.0, -45.0, 30.0, 0.0, 1.0])
    np.testing.assert_allclose(usage, [0.5, 1.0, 1.0, 0.0, np.inf])


def test_apply_to_adds_the_reflected_inertia():
    m = MotorParams.from_dict({**BASE, "gear_ratio": 20.0, "rotor_inertia": 1e-4})
    params = m.apply_to(DeltaParams(I_motor=0.01))
    assert params.I_motor == pytest.approx(0.01 + 400 * 1e-4, rel=1e-15)
