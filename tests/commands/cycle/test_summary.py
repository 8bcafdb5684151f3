"""The summary of ``delta-pin cycle`` (``delta_pin.commands.cycle.summary``): the JSON object of ``--json`` agrees
with the planned cycle it summarizes, and the table shows it one quantity a line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from delta_pin import DeltaParams
from delta_pin.commands.cycle.summary import cycle_summary, rate_summary, summary_table
from delta_pin.cycle.planner import CycleTask, SolverOptions, plan_cycle
from delta_pin.motor import MotorParams

PICK, PLACE = (-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6)
KEYS = ["cycle_time_s", "picks_per_min", "peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "envelope_margin",
        "energy_J", "rms_ratio", "continuous_torque_Nm", "path", "objective", "kappa", "legs", "motor",
        "max_grip_force_N", "max_payload_accel_m_s2", "peak_grip_force_N"]
"""The keys in the order ``--json`` prints them (a servo: no ``step_loss``), before the rate keys."""


@pytest.fixture(scope="module")
def loaded():
    """A coarse 1 kg minimum-time cycle with a grip limit (coarse: the summary is checked, not the timing)."""
    task = CycleTask(PICK, PLACE, payload=1.0, max_grip_force=30.0)
    return plan_cycle(DeltaParams(), MotorParams.example(), task, options=SolverOptions(n_points=150))


def test_the_summary_is_the_cycles(loaded):
    s = cycle_summary(loaded)
    assert list(s)[:len(KEYS)] == KEYS and list(s)[len(KEYS):] == list(rate_summary(loaded))
    assert s["picks_per_min"] == 60.0 / s["cycle_time_s"]
    # the legs tile the cycle (a sum of two floats: rounding only)
    assert sum(leg["duration_s"] for leg in s["legs"]) == pytest.approx(s["cycle_time_s"], rel=1e-12)
    assert [leg["load_kg"] for leg in s["legs"]] == [1.0, 0.0]  # the product rides from pick to place only
    assert all(leg["grid_points"] == 150 and leg["length_m"] > 0.305 for leg in s["legs"])  # longer than the chord
    peak, rms = np.array(s["peak_torque_Nm"]), np.array(s["rms_torque_Nm"])
    assert np.all(rms <= peak)  # an RMS never exceeds the peak
    np.testing.assert_allclose(s["rms_ratio"], rms / s["continuous_torque_Nm"], rtol=1e-12)  # its definition
    assert min(s["envelope_margin"]) >= -1e-6  # within the envelope, up to the timing's tolerance
    assert s["peak_grip_force_N"] <= s["max_grip_force_N"] * (1.0 + 1e-6)  # the grip limit holds
    assert (s["path"], s["objective"], s["kappa"], s["motor"]) == ("ph", "time", loaded.kappa, loaded.motor.name)
    json.dumps(s, allow_nan=False)  # plain JSON: floats, lists, None


def test_without_a_rate_limit_the_limits_are_none(loaded):
    r = rate_summary(loaded)
    assert r["limit_max_jerk_m_s3"] is None and r["limit_max_torque_rate_Nm_s"] is None
    assert r["bang_bang_cycle_time_s"] is None
    assert len(r["max_torque_rate_Nm_s"]) == 3 and r["max_jerk_m_s3"] > 0.0


def test_the_table_shows_the_summary_one_quantity_a_line(loaded):
    s = cycle_summary(loaded)
    lines = summary_table(s).splitlines()
    assert lines[0] == f"cycle time        {s['cycle_time_s']:.4f} s  ({s['picks_per_min']:.1f} picks/min)"
    assert [line[:18].strip() for line in lines] == ["cycle time", "legs", "peak torque", "RMS torque",
                                                     "RMS / continuous", "peak speed", "envelope margin",
                                                     "copper losses", "grip force"]
    assert lines[-1].startswith(f"grip force        peak {s['peak_grip_force_N']:.2f} N  (limit 30 N")
