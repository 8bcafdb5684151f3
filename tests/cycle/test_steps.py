"""STEP/DIR pulse schedules (``delta_pin.cycle.steps``, ``delta-pin steps``).

Every check of the pulses is made against the motion itself, evaluated independently of the root
finder: the commanded count c(t) = G·(θ(t) − θ(0))·counts/rad on a dense uniform grid and at the
midpoints between consecutive pulses, where the schedule's running count must equal round(c).

Tolerances and why:

* running count = round(c): exact, except where c lies within 1e-6 counts of a half count, where the
  two roundings are a coin toss (c's rounding error is ~1e-12 counts; the pulse times are found to
  1e-9 counts);
* c at a pulse time on its boundary: 1e-6 counts, the root finder's 1e-9 counts plus the time's
  rounding times the rate;
* peak pulse rate against max |θ̇|·G·counts/rad: below it by at most |c̈|max·Δt (2e-3 relative here),
  as 1/Δt is the mean rate over one pulse interval Δt (33 µs on motors 1 and 3, 176 µs on motor 2);
* pulse count against Σ|Δc| on the dense grid: 2 counts per reversal + 2, as a reversal can turn just
  past a boundary (two pulses) or just short of one (none).
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from helpers import REPO_ROOT, THESIS, plan_each_cycle_once
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin import (
    CycleTask,
    InfeasibleError,
    InvalidParametersError,
    MotorParams,
    SolverOptions,
    line_trajectory,
    plan_cycle,
    pulse_schedule,
)
from delta_pin.cli import main
from delta_pin.commands.steps import CSV_COLUMNS
from delta_pin.cycle import steps as steps_module
from delta_pin.cycle.steps import PulseSchedule, counts_per_rad, estimate_pulses

PICK, PLACE = (-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6)
AMBIGUOUS = 1e-6  # counts: within this of a half count, round(c) may go either way (table above)


@pytest.fixture(scope="module")
def cycle():
    """The default cycle with the packaged stepper, on a coarse (200-point) grid: a real plan, quicker."""
    return plan_cycle(THESIS, MotorParams.packaged("stepper"), CycleTask(PICK, PLACE),
                      options=SolverOptions(n_points=200))


@pytest.fixture(scope="module")
def schedule(cycle):
    return pulse_schedule(cycle)


def commanded(motion, schedule: PulseSchedule, t: np.ndarray) -> np.ndarray:
    """c(t) (M, 3) [counts] from the motion's own evaluation."""
    return schedule.counts_per_arm_rad * (motion.evaluate(t).theta - schedule.theta0)


def assert_counts_match(motion, schedule: PulseSchedule, t: np.ndarray) -> None:
    """The schedule's running count equals round(c(t)) at times t, wherever that rounding is unambiguous."""
    c = commanded(motion, schedule, t)
    n = schedule.count(t)
    clear = np.abs(np.abs(c - np.floor(c)) - 0.5) > AMBIGUOUS
    wrong = clear & (n != np.round(c))
    assert not wrong.any(), f"{wrong.sum()} samples off, e.g. t = {t[np.argwhere(wrong)[0, 0]]} s"
    assert np.all(np.abs(n - c) <= 0.5 + AMBIGUOUS)  # within one microstep everywhere


def assert_exact(motion, schedule: PulseSchedule, dense: int) -> None:
    # a dense grid independent of the schedule: no pulse missing, none extra, the count constant between pulses
    assert_counts_match(motion, schedule, np.linspace(0.0, motion.duration, dense))
    for k in range(3):
        mine = schedule.motor == k
        t, d = schedule.t[mine], schedule.direction[mine]
        if t.size == 0:
            continue
        # each pulse sits on the half-count boundary between the counts before and after it
        after = np.cumsum(d)
        c = commanded(motion, schedule, t)[:, k]
        np.testing.assert_allclose(c, after - 0.5 * d, atol=1e-6)
        # between consecutive pulses (and just after each) the count is the rounded angle
        mid = 0.5 * (t[1:] + t[:-1])
        assert_counts_match(motion, schedule, mid[mid > 0.0])


@pytest.mark.slow
@pytest.mark.xdist_group("steps-stepper-cycle")  # one worker plans the stepper cycle they share
def test_pulses_follow_the_angle(cycle, schedule):
    assert_exact(cycle, schedule, 200_001)
    assert np.all(np.diff(schedule.t) >= 0.0)
    assert set(np.unique(schedule.direction)) == {-1, 1}
    # motor 2 reverses inside each leg, away from the rests (the reversal search is used), and at the place
    mine = schedule.motor == 1
    flips = schedule.t[mine][1:][np.diff(schedule.direction[mine]) != 0]
    rests = np.append(cycle.starts, cycle.duration)
    inside = np.abs(flips[:, None] - rests[None, :]).min(axis=1) > 0.01
    assert flips.size == 3 and np.count_nonzero(inside) == 2


@pytest.mark.xdist_group("steps-stepper-cycle")  # one worker plans the stepper cycle they share
def test_net_count_returns_to_zero(cycle, schedule):
    """The cycle ends at the pick: every motor is back at count 0, with as many pulses each way."""
    np.testing.assert_array_equal(schedule.net_counts, 0)
    end = cycle.evaluate([cycle.duration]).theta[0]
    np.testing.assert_allclose(end, schedule.theta0, atol=1e-12)
    assert np.all(schedule.pulse_counts % 2 == 0) and np.all(schedule.pulse_counts > 1000)


@pytest.mark.xdist_group("steps-stepper-cycle")  # one worker plans the stepper cycle they share
def test_counts_and_rates_agree_with_the_motion(cycle, schedule):
    t = np.linspace(0.0, cycle.duration, 200_001)
    m = cycle.evaluate(t)
    scale = schedule.counts_per_arm_rad
    assert scale == pytest.approx(10.0 * 200 * 16 / (2 * math.pi), rel=1e-15)  # the stepper's 10:1 gearbox
    variation = np.abs(np.diff(m.theta, axis=0)).sum(axis=0) * scale
    reversals = np.count_nonzero(np.diff(np.sign(m.theta_dot[1:-1]), axis=0), axis=0)
    assert np.all(np.abs(schedule.pulse_counts - variation) <= 2 * reversals + 2)
    speed_rate = np.abs(m.theta_dot).max(axis=0) * scale
    # 1/Δt is the mean rate over one pulse interval: at most the peak, and below it by at most |ċ|max·Δt
    # (plus the same over one step of the grid, which may miss the peak itself)
    slew = np.abs(m.theta_ddot).max(axis=0) * scale  # [counts/s²]
    rate = schedule.peak_pulse_rate_hz
    assert np.all(rate <= speed_rate + slew * (t[1] - t[0]))
    assert np.all(rate >= speed_rate - slew / rate)
    np.testing.assert_allclose(rate, speed_rate, rtol=2e-3)  # so, here: 2e-3 on motor 2 (5.7 kHz), 1e-4 on 1 and 3
    estimate = estimate_pulses(cycle)
    np.testing.assert_allclose(estimate.peak_rate_hz, speed_rate, rtol=1e-3)
    np.testing.assert_allclose(estimate.pulses, variation, rtol=1e-3)


@pytest.mark.xdist_group("steps-stepper-cycle")  # one worker plans the stepper cycle they share
def test_too_fast_is_refused(cycle):
    speed_rate = np.abs(cycle.evaluate(np.linspace(0.0, cycle.duration, 20_001)).theta_dot).max(axis=0)
    peak = speed_rate.max() * 10.0 * 200 * 256 / (2 * math.pi)  # 256 microsteps: ~485 kHz
    with pytest.raises(InfeasibleError, match=r"motor [13] .* kHz .* 200 kHz") as info:
        pulse_schedule(cycle, microsteps=256, max_pulse_rate_hz=200e3)
    assert info.value.required == pytest.approx(peak, rel=1e-3) and info.value.available == 200e3
    stated = float(re.search(r"rate of ([0-9.]+) kHz", str(info.value)).group(1))  # the rate, in the message
    assert stated == pytest.approx(peak / 1e3, rel=1e-3)
    with pytest.raises(InfeasibleError, match="limit of 10 kHz"):
        pulse_schedule(cycle, max_pulse_rate_hz=10e3)
    assert pulse_schedule(cycle, max_pulse_rate_hz=40e3).peak_pulse_rate_hz.max() < 40e3  # 30.3 kHz passes


_REVERSALS: dict = {}
_SEARCH = steps_module._reversals


def _reversals_once(motion, nodes, theta_dot):
    """The library's reversal search (``delta_pin.cycle.steps._reversals``) once per motion: its inputs, the motion's
    nodes and rates, do not depend on the drive, so every drive drawn below gets the same times it would compute
    (most of a schedule's time on this cycle); test_pulses_follow_the_angle runs the search itself."""
    key = (id(motion), nodes.tobytes(), theta_dot.tobytes())
    if key not in _REVERSALS:
        _REVERSALS[key] = (motion, _SEARCH(motion, nodes, theta_dot))  # the motion kept: its id stays
    return [times.copy() for times in _REVERSALS[key][1]]


# 0.4–3 s each (up to ~100 000 pulses checked at every midpoint): six drives a run, new ones on every run
@settings(max_examples=6, deadline=None)
@given(steps=st.integers(1, 400), micro_log2=st.integers(0, 5), gear=st.floats(0.5, 20.0))
@pytest.mark.slow
@pytest.mark.xdist_group("steps-stepper-cycle")  # one worker plans the stepper cycle they share
def test_any_drive(cycle, steps, micro_log2, gear):
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(steps_module, "_reversals", _reversals_once)
        schedule = pulse_schedule(cycle, steps, 2**micro_log2, gear_ratio=gear)
    assert schedule.counts_per_rad == pytest.approx(steps * 2**micro_log2 / (2 * math.pi), rel=1e-15)
    assert_exact(cycle, schedule, 50_001)
    np.testing.assert_array_equal(schedule.net_counts, 0)


def test_a_line_is_a_motion_too():
    """Any Motion: a straight line (no motor of its own, so the gear ratio is given) ends at round(c(T))."""
    line = line_trajectory(THESIS, [-0.1, 0.05, -0.55], [0.15, -0.1, -0.65], vmax=1.5, amax=20.0)
    schedule = pulse_schedule(line, 400, 8, gear_ratio=5.0)
    assert_exact(line, schedule, 100_001)
    end = commanded(line, schedule, np.array([line.duration]))[0]
    np.testing.assert_array_equal(schedule.net_counts, np.round(end))
    assert np.all(np.abs(schedule.net_counts) > 100)
    with pytest.raises(InvalidParametersError, match="gear_ratio"):
        pulse_schedule(line)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"steps_per_rev": 0}, "steps_per_rev"), ({"steps_per_rev": 2.5}, "steps_per_rev"),
    ({"steps_per_rev": True}, "steps_per_rev"), ({"steps_per_rev": 10**6}, "steps_per_rev"),
    ({"microsteps": 3}, "power of two"), ({"microsteps": 512}, "power of two"), ({"microsteps": 0}, "microsteps"),
    ({"gear_ratio": 0.0}, "gear_ratio"), ({"gear_ratio": math.nan}, "gear_ratio"), ({"gear_ratio": "x"}, "gear_ratio"),
    ({"max_pulse_rate_hz": math.inf}, "max_pulse_rate_hz"), ({"max_pulse_rate_hz": -1.0}, "max_pulse_rate_hz"),
])
@pytest.mark.xdist_group("steps-stepper-cycle")  # one worker plans the stepper cycle they share
def test_bad_drive_inputs(cycle, kwargs, fragment):
    with pytest.raises(InvalidParametersError, match=fragment):
        pulse_schedule(cycle, **kwargs)
    if "steps_per_rev" in kwargs or "microsteps" in kwargs:
        with pytest.raises(InvalidParametersError, match=fragment):
            counts_per_rad(kwargs.get("steps_per_rev", 200), kwargs.get("microsteps", 16))


# ---------------------------------------------------------------------------- the command line
BASE = ["steps", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--points", "200"]


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
@pytest.mark.xdist_group("steps-stepper-cycle")  # one worker plans the stepper cycle they share
def test_cli_csv_and_json(tmp_path, capsys, schedule):
    out = tmp_path / "pulses.csv"
    code, stdout, err = run([*BASE, "-o", str(out), "--json"], capsys)
    assert code == 0, err
    summary = json.loads(stdout)
    assert len(summary["peak_pulse_rate_hz"]) == 3 and summary["max_pulse_rate_hz"] == 200e3
    assert summary["net_counts"] == [0, 0, 0] and summary["kind"] == "stepper"
    assert summary["step_loss"]["safety_factor"] == 0.5 and max(summary["step_loss"]["worst_ratio"]) > 1.0
    header = out.read_text().splitlines()[0].split(",")
    assert tuple(header) == CSV_COLUMNS == ("t_s", "motor", "direction")
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert len(table) == sum(summary["pulse_counts"])
    assert np.all(np.diff(table[:, 0]) >= 0.0) and set(np.unique(table[:, 1])) == {1.0, 2.0, 3.0}
    assert set(np.unique(table[:, 2])) == {-1.0, 1.0}
    # the file is the library's schedule of the same plan (the module's), to the last digit written
    np.testing.assert_array_equal(table, schedule.table())
    np.testing.assert_allclose(summary["peak_pulse_rate_hz"], schedule.peak_pulse_rate_hz, rtol=1e-15)


@pytest.mark.slow
def test_cli_table_safety_and_strict(tmp_path, capsys, monkeypatch):
    plan_each_cycle_once(monkeypatch)  # the first two runs plan the same cycle: once
    monkeypatch.setattr(steps_module, "_reversals", _reversals_once)  # and search its reversals once
    code, stdout, err = run([*BASE, "--pull-out-safety", "0.4"], capsys)
    assert code == 0, err
    assert "peak pulse rate" in stdout and "above 0.4 × pull-out" in stdout
    out = tmp_path / "p.csv"
    code, _, err = run([*BASE, "--strict", "-o", str(out)], capsys)
    assert code == 2 and "would lose steps" in err and len(err.strip().splitlines()) == 1 and not out.exists()
    # slower (least losses in 0.8 s) the derated curve holds: --strict lets it through
    code, stdout, err = run([*BASE, "--strict", "--objective", "energy", "--cycle-time", "0.8", "--energy-points",
                             "100", "--json", "-o", str(out)], capsys)
    assert code == 0, err
    assert max(json.loads(stdout)["step_loss"]["worst_ratio"]) < 1.0 and out.exists()


@pytest.mark.parametrize("extra, fragment", [
    (["--microsteps", "256"], "kHz"),
    (["--max-pulse-rate", "1000"], "limit of 1 kHz"),
    (["--steps-per-rev", "0"], "--steps-per-rev"),
    (["--steps-per-rev", "-200"], "--steps-per-rev"),
    (["--steps-per-rev", "2.5"], "--steps-per-rev"),
    (["--microsteps", "12"], "power of two"),
    (["--microsteps", "512"], "--microsteps"),
    (["--max-pulse-rate", "nan"], "--max-pulse-rate"),
    (["--max-pulse-rate", "inf"], "--max-pulse-rate"),
    (["--max-pulse-rate", "0"], "--max-pulse-rate"),
    (["--pull-out-safety", "1.5"], "--pull-out-safety"),
    (["--max-samples", "1000"], "planning the cycle"),
    (["--microsteps", "64", "--max-samples", "30000"], "the pulse schedule"),  # ~50 000 pulses, 121 kHz
])
def test_cli_bad_input(tmp_path, capsys, extra, fragment):
    out = tmp_path / "p.csv"
    code, _, err = run([*BASE, *extra, "-o", str(out)], capsys)
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists() and not list(tmp_path.iterdir())


@pytest.mark.readme
@pytest.mark.slow
def test_the_docs_numbers(capsys, monkeypatch):
    """The "Stepper drives" figures of docs/guide/cycles.md are those of the default cycle (1000 points) with the
    stepper."""
    planned = plan_each_cycle_once(monkeypatch)  # the four runs of the default cycle plan it once
    monkeypatch.setattr(steps_module, "_reversals", _reversals_once)  # and search its reversals once (same motion)
    readme = " ".join((REPO_ROOT / "docs" / "guide" / "cycles.md").read_text(encoding="utf-8").split())
    default = ["steps", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--json"]
    code, stdout, err = run(default, capsys)
    assert code == 0, err
    s = json.loads(stdout)
    counts = " / ".join(str(n) for n in s["pulse_counts"])
    rates = " / ".join(f"{r / 1e3:.2f}" for r in s["peak_pulse_rate_hz"])
    assert f"({s['cycle_time_s']:.4f} s) the three motors get {counts} pulses" in readme
    assert f"at up to {rates} kHz" in readme
    for micro, shown in (("256", "485 kHz"), ("128", "242.5 kHz")):
        code, _, err = run([*default, "--microsteps", micro], capsys)
        assert code == 2 and f"rate of {shown}" in err and shown in readme
    code, stdout, err = run([*default, "--microsteps", "64"], capsys)
    assert code == 0 and f"64: {max(json.loads(stdout)['peak_pulse_rate_hz']) / 1e3:.0f} kHz)" in readme
    code, stdout, err = run([*default, "--objective", "energy", "--cycle-time", "0.8", "--strict"], capsys)
    assert code == 0, err
    assert f"worst motor uses {max(json.loads(stdout)['step_loss']['worst_ratio']):.2f} of it" in readme
    assert len(planned) == 2  # the default cycle and the energy-optimal one
