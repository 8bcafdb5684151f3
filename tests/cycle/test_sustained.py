"""The sustained pick rate under the motors' thermal limits (delta_pin/cycle/sustained.py).

| check | tolerance | reason |
|---|---|---|
| the hottest winding at the sustained rate | ≤ 0.5 K below the limit (the issue's) | the search stops within 0.05 K |
| 1 % shorter period | over the limit | the rise grows ~S⁻⁴ (losses ∝ S⁻³ over S): 1 % is ~4 % of the rise, ≫ 0.5 K |
| the envelope | margin ≥ −1e-9 | the planners keep the planning margin; rounding only |
| the RMS rule's usage | within 1e-4 of 1 | the search's tolerance on the rule's usage |
| the period's losses = the cycle's copper losses | 1e-12 relative | the same samples summed; rounding only |
| the holding torque = c(s) of the path coefficients | 1e-9 N·m | two inverse-dynamics codes at rest; rounding |
| a cool motor's sustained rate = its peak rate | exact | the same cycle object |

The grids are coarse (100 minimum-time, 60 energy points): the claims do not depend on the grid, and the
sustained rate moves by 0.1 % between these grids and the default ones.
"""

import dataclasses
import importlib.util
import itertools
import re

import numpy as np
import pytest
from helpers import HELD_OUT_ROBOTS, REPO_ROOT, doc_page, sized_motor

from delta_pin import DeltaParams, InfeasibleError, InvalidParametersError
from delta_pin.cycle import CycleTask, SolverOptions, path_dynamics, plan_cycle
from delta_pin.cycle.sustained import (
    holding_thermal,
    payload_sweep,
    period_energy,
    period_samples,
    period_thermal,
    sustained_rate,
)
from delta_pin.motor import THERMAL_FIELDS, MotorParams

TASK = CycleTask(pick=(-0.1525, 0.0, -0.6), place=(0.1525, 0.0, -0.6), height=0.025)
COARSE = SolverOptions(n_points=100, n_energy=60)
EXAMPLE = MotorParams.example()


def faster_breaks(params, motor, task, rate, factor=0.99):
    """Whether the period ``factor`` × the sustained one breaks a limit: a shorter moving time (its energy plan,
    the coolest timing there) or, when the robot waits, a shorter wait."""
    period = factor * rate.cycle_time_s
    if rate.wait_s > 0.0:
        state = period_thermal(rate.cycle, rate.dwell_s, rate.wait_s - (rate.cycle_time_s - period))
    else:
        moving = period - 2.0 * rate.dwell_s
        if moving < rate.peak.cycle_time:
            return True  # below the minimum moving time: no plan at all
        cycle = plan_cycle(params, motor, task, objective="energy", cycle_time=moving, options=COARSE)
        state = period_thermal(cycle, rate.dwell_s)
    return not state.within_limit


def check_sustained(params, motor, task, rate):
    """The sustained rate's promises: within every limit, at its limit, and 1 % faster breaks it."""
    th = rate.thermal
    assert th.within_limit
    assert min(rate.cycle.metrics.envelope_margin) >= -1e-9
    assert rate.cycle_time_s == pytest.approx(rate.cycle.cycle_time + 2 * rate.dwell_s + rate.wait_s, rel=1e-15)
    assert rate.picks_per_min <= rate.peak_picks_per_min
    if rate.binding_limit == "winding temperature":
        assert 0.0 <= float(min(th.margin_K)) <= 0.5
        assert faster_breaks(params, motor, task, rate)
    elif rate.binding_limit == "rms torque":
        assert float(max(th.usage)) == pytest.approx(1.0, abs=1e-4)
        assert faster_breaks(params, motor, task, rate)


@pytest.mark.slow
@pytest.mark.parametrize("payload", [0.0, 1.0, 3.0])
def test_the_thesis_robot_with_the_example_motor(payload):
    """The issue's case: the standard cycle's peak-limited rate overheats the example motor (the windings run
    away); the sustained rate is slower, bound by the winding temperature of motor 1 or 3 (the symmetric pair)."""
    task = dataclasses.replace(TASK, payload=payload)
    rate = sustained_rate(DeltaParams(), EXAMPLE, task, options=COARSE)
    assert rate.binding_limit == "winding temperature" and rate.binding_motor in (1, 3)
    assert rate.peak_thermal is None  # runaway at the peak-limited rate
    assert rate.picks_per_min < 0.8 * rate.peak_picks_per_min
    assert rate.cycle.objective == "energy" and rate.wait_s == 0.0
    check_sustained(DeltaParams(), EXAMPLE, task, rate)


def test_a_cool_motor_sustains_its_peak_rate():
    """A winding with a fifth of the example's thermal resistance keeps up the minimum-time cycle: the envelope
    binds, the sustained rate is the peak-limited one, and the minimum-time cycle touches the envelope."""
    motor = EXAMPLE.replace(thermal_resistance=0.3)
    rate = sustained_rate(DeltaParams(), motor, TASK, dwell=0.05, options=COARSE)
    assert rate.binding_limit == "torque envelope"
    assert rate.cycle is rate.peak and rate.cycle_time_s == rate.peak_cycle_time_s
    assert rate.peak_cycle_time_s == rate.peak.cycle_time + 0.1
    assert min(rate.peak.metrics.envelope_margin) < 0.01
    assert rate.thermal.within_limit


@pytest.mark.slow
def test_without_thermal_data_the_rms_rule_binds():
    motor = MotorParams.from_dict({k: v for k, v in dataclasses.asdict(EXAMPLE).items() if k not in THERMAL_FIELDS})
    assert not motor.has_thermal
    rate = sustained_rate(DeltaParams(), motor, TASK, options=COARSE)
    assert rate.thermal.model == "rms" and rate.binding_limit == "rms torque"
    check_sustained(DeltaParams(), motor, TASK, rate)


def test_a_robot_that_must_wait():
    """A winding 12.5 × the example's thermal resistance: even the least-loss timing (κ = 0) overheats, so the
    robot waits at the pick; holding alone is within the limit."""
    motor = EXAMPLE.replace(thermal_resistance=20.0)
    rate = sustained_rate(DeltaParams(), motor, TASK, options=COARSE)
    assert rate.wait_s > 0.0 and rate.cycle.objective == "kappa" and rate.cycle.kappa == 0.0
    assert holding_thermal(rate.cycle).within_limit
    check_sustained(DeltaParams(), motor, TASK, rate)


def test_holding_alone_overheating_is_refused():
    with pytest.raises(InfeasibleError, match="holding the platform at rest overheats motor"):
        sustained_rate(DeltaParams(), EXAMPLE.replace(thermal_resistance=40.0), TASK, options=COARSE)
    with pytest.raises(InfeasibleError, match="holding the platform at rest: thermal runaway"):
        sustained_rate(DeltaParams(), EXAMPLE.replace(thermal_resistance=80.0), TASK, options=COARSE)


def test_the_period_s_pieces():
    """The period is the moving cycle's quadrature plus the dwells and the wait at rest; its losses are the
    cycle's plus the holding losses; the holding torque is the path coefficients' gravity term c(s)."""
    task = dataclasses.replace(TASK, payload=1.0)
    cycle = plan_cycle(DeltaParams(), EXAMPLE, task, options=COARSE)
    weights, speed, tau = period_samples(cycle, 0.0)
    assert weights.sum() == pytest.approx(cycle.cycle_time, rel=1e-14)
    assert period_energy(cycle, 0.0) == pytest.approx(cycle.metrics.energy_J, rel=1e-12)
    weights, speed, tau = period_samples(cycle, 0.2, 0.3)
    assert weights.sum() == pytest.approx(cycle.cycle_time + 0.7, rel=1e-14)
    assert np.all(speed[[0, 1]] == 0.0)
    loaded, empty = cycle.legs[0], cycle.legs[-1]
    for leg, s, row in ((loaded, 0.0, 1), (loaded, loaded.path.length, 2 + int(np.sum(cycle.quadrature.leg == 0))),
                        (empty, empty.path.length, 0)):
        c = path_dynamics(leg.params, leg.path, np.linspace(0.0, leg.path.length, 3)).c
        np.testing.assert_allclose(tau[row], c[0 if s == 0.0 else -1], atol=1e-9)
    held = period_energy(cycle, 0.2, 0.3) - cycle.metrics.energy_J
    power = EXAMPLE.copper_power(tau[[0, 1, 2 + int(np.sum(cycle.quadrature.leg == 0))]]).sum(axis=1)
    assert held == pytest.approx(0.3 * power[0] + 0.2 * (power[1] + power[2]), rel=1e-12)


@pytest.mark.slow
def test_a_dwell_lets_the_legs_move_faster():
    """A 0.1 s dwell at the pick and the place lengthens the period, but resting (holding costs far less than
    moving) cools the windings, so the legs may move faster than without dwells; the period is the moving time and
    both dwells."""
    bare = sustained_rate(DeltaParams(), EXAMPLE, TASK, options=COARSE)
    dwell = sustained_rate(DeltaParams(), EXAMPLE, TASK, dwell=0.1, options=COARSE)
    assert dwell.cycle_time_s > bare.cycle_time_s
    assert dwell.cycle.cycle_time < 0.9 * bare.cycle.cycle_time
    assert dwell.cycle_time_s == pytest.approx(dwell.cycle.cycle_time + 0.2, rel=1e-15)
    check_sustained(DeltaParams(), EXAMPLE, TASK, dwell)


@pytest.mark.slow
@pytest.mark.parametrize("robot", [r for r in HELD_OUT_ROBOTS if r.name == "irb360"], ids=lambda r: r.name)
def test_a_robot_that_is_not_the_thesis(robot):
    """An IRB 360-sized robot with a sized motor given thermal data (its peak rate overheats it)."""
    base = sized_motor(robot)
    k_t = 1.0
    motor = base.replace(torque_constant=k_t, winding_resistance=(k_t / base.motor_constant) ** 2,
                         thermal_resistance=2.0, thermal_time_constant=900.0, max_winding_temp_c=130.0,
                         ambient_temp_c=30.0)
    task = robot.task()
    rate = sustained_rate(robot.params, motor, task, options=COARSE)
    assert rate.binding_limit == "winding temperature"
    check_sustained(robot.params, motor, task, rate)


def test_payload_sweep_and_refusals():
    motor = EXAMPLE.replace(thermal_resistance=0.3)
    rows = payload_sweep(DeltaParams(), motor, TASK, [0.0, 2.0], options=COARSE)
    assert [r.payload_kg for r in rows] == [0.0, 2.0]
    assert rows[0].rate.peak_cycle_time_s < rows[1].rate.peak_cycle_time_s  # heavier: slower
    assert rows[1].rate.cycle.legs[0].load_kg == 2.0
    for bad in (-0.1, float("nan"), "x", True):
        with pytest.raises(InvalidParametersError, match="dwell"):
            sustained_rate(DeltaParams(), EXAMPLE, TASK, dwell=bad)
    with pytest.raises(InvalidParametersError, match="max_jerk"):
        sustained_rate(DeltaParams(), EXAMPLE, dataclasses.replace(TASK, max_jerk=100.0))



def load_docs_sustained():
    spec = importlib.util.spec_from_file_location("docs_sustained", REPO_ROOT / "scripts" / "docs_sustained.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return script, doc_page(script.PAGE.relative_to(REPO_ROOT).as_posix())


def page_payload_rows(text: str) -> dict[float, dict]:
    """The sustained table's rows as the sweep's JSON rows the script formats, by payload [kg]."""
    block = text[text.index("<!-- sustained:begin -->"):text.index("<!-- sustained:end -->")]
    rows = {}
    for line in re.findall(r"^\| \d+ kg \| .+$", block, re.M):
        cells = [c.strip() for c in line.strip("|").split("|")]
        limit, motor = re.fullmatch(r"(.+), motor (\d)", cells[6]).groups()
        rows[float(cells[0].removesuffix(" kg"))] = {
            "payload_kg": float(cells[0].removesuffix(" kg")), "cycle_time_s": float(cells[1].removesuffix(" s")),
            "picks_per_min": float(cells[2]),
            "peak_thermal": None if cells[3] == "runaway" else {"peak_temp_C": [float(cells[3].removesuffix(" °C"))]},
            "sustained_cycle_time_s": float(cells[4].removesuffix(" s")), "sustained_picks_per_min": float(cells[5]),
            "binding_limit": limit, "binding_motor": int(motor),
            "thermal": {"peak_temp_C": [float(cells[7].removesuffix(" °C"))]},
            "energy_per_pick_J": float(cells[8].removesuffix(" J"))}
    return rows


#: The payloads the freshness test re-runs (``--payload-sweep 0:3:2``): the sweep's ends, each row its own
#: sustained search (no warm start between rows); the rows between are checked for consistency below.
RERUN_PAYLOADS = (0.0, 3.0)


@pytest.mark.slow
@pytest.mark.readme
def test_the_docs_table_is_fresh(monkeypatch):
    """The block is the script's output with the rows of :data:`RERUN_PAYLOADS` from a fresh run of the command
    (the others read back from the page, so the header and the sentence are compared too)."""
    script, text = load_docs_sustained()
    page = page_payload_rows(text)
    assert sorted(page) == [0.0, 1.0, 2.0, 3.0]
    run = script.run_sweep

    def the_ends():
        with monkeypatch.context() as patch:
            patch.setattr(script, "ARGS", tuple("0:3:2" if a == "0:3:4" else a for a in script.ARGS))
            table = run()
        fresh = {r["payload_kg"]: r for r in table["payload_sweep"]}
        assert sorted(fresh) == list(RERUN_PAYLOADS)
        table["payload_sweep"] = [fresh.get(m, page[m]) for m in sorted(page)]
        return table

    monkeypatch.setattr(script, "run_sweep", the_ends)
    assert script.BLOCK.current(text) == script.render(), "run python scripts/docs_sustained.py"


def test_the_docs_table_rows_are_consistent():
    """Every row (those not re-run too): the rates are 60 / the cycle times (both printed rounded), the sustained
    cycle is slower than the peak-limited one, the hottest winding is within the search's 0.5 K of the 155 °C limit
    on motor 1 or 3 (the symmetric pair), and a heavier payload is slower on both and costs more per pick."""
    _, text = load_docs_sustained()
    rows = [row for _, row in sorted(page_payload_rows(text).items())]
    for r in rows:
        for time, rate in ((r["cycle_time_s"], r["picks_per_min"]),
                           (r["sustained_cycle_time_s"], r["sustained_picks_per_min"])):
            # printed to 0.1 /min and 1e-4 s: 0.05 plus 60·5e-5/T² /min apart at most
            assert rate == pytest.approx(60.0 / time, abs=0.05 + 60.0 * 5e-5 / time**2)
        assert r["sustained_cycle_time_s"] > r["cycle_time_s"] and r["peak_thermal"] is None
        assert r["binding_limit"] == "winding temperature" and r["binding_motor"] in (1, 3)
        assert 155.0 - 0.5 <= r["thermal"]["peak_temp_C"][0] <= 155.0
    for lighter, heavier in itertools.pairwise(rows):
        for key in ("cycle_time_s", "sustained_cycle_time_s", "energy_per_pick_J"):
            assert heavier[key] > lighter[key], key
