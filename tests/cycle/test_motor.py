"""Motor parameters (TOML, validation), the torque–speed envelope and the sizing metrics.

| check | tolerance | reason |
|---|---|---|
| rpm → rad/s, joint-side ratings | 1e-15 relative | exact arithmetic |
| metrics of a sinusoidal torque | 1e-12 relative | Simpson on a smooth integrand with 2001 samples (error ~1e-14) |
"""

import math

import numpy as np
import pytest

from delta_pin import DeltaParams, InvalidParametersError
from delta_pin.cycle.motor import MotorParams, envelope_usage, motor_metrics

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


def test_metrics_of_a_sinusoidal_torque():
    """τ = A sin(2πt/T) at θ̇ = Ω_j/2 over one period: RMS A/√2, energy 3·(A/(G k_m))²·T/2."""
    m = MotorParams.from_dict({**BASE, "gear_ratio": 10.0})
    period, amp = 0.5, 20.0
    t = np.linspace(0.0, period, 2001)
    w = np.full(t.size, 1.0)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    w *= (t[1] - t[0]) / 3.0
    tau = amp * np.sin(2 * np.pi * t / period)[:, None] * np.array([1.0, 0.5, -1.0])
    speed = np.full_like(tau, 0.5 * m.joint_no_load_speed)
    metrics = motor_metrics(m, w, speed, tau)
    np.testing.assert_allclose(metrics.rms_torque_Nm, amp / math.sqrt(2) * np.array([1.0, 0.5, 1.0]), rtol=1e-12)
    np.testing.assert_allclose(metrics.rms_ratio, metrics.rms_torque_Nm / 20.0, rtol=1e-15)
    np.testing.assert_allclose(metrics.peak_torque_Nm, amp * np.array([1.0, 0.5, 1.0]), rtol=1e-9)
    np.testing.assert_allclose(metrics.envelope_margin, 1.0 - np.array([20, 10, 20]) / 30.0, rtol=1e-9)
    energy = (amp / (10 * 0.4)) ** 2 * period / 2 * (1 + 0.25 + 1)
    assert metrics.energy_J == pytest.approx(energy, rel=1e-12)
    assert metrics.duration_s == pytest.approx(period, rel=1e-15)
