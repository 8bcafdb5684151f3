"""The sizing metrics of one trajectory (RMS, peak, envelope margin, copper energy).

| check | tolerance | reason |
|---|---|---|
| metrics of a sinusoidal torque | 1e-12 relative | Simpson on a smooth integrand with 2001 samples (error ~1e-14) |
"""

import math

import numpy as np
import pytest

from delta_pin.cycle.sizing import motor_metrics
from delta_pin.motor import MotorParams

BASE = dict(peak_torque=6.0, continuous_torque=2.0, no_load_speed=300.0, motor_constant=0.4)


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
