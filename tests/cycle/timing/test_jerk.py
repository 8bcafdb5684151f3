"""Jerk- and torque-rate-limited minimum time (:mod:`delta_pin.cycle.timing.jerk`) on the default cycle's first leg.

Everything is checked on an independent resampling: ten instants per solver interval (the solver itself
checks thirteen with Method A and second-order differences), the platform jerk and the torque rates as
fourth-order central differences in time of the platform acceleration and of the structured Pinocchio
solver's torques, the envelope from :meth:`MotorParams.available_torque`.

| check | tolerance | reason |
|---|---|---|
| jerk norm, torque rate, torque envelope, resampled 10× | ≤ limit·(1 + 1e-3) | the issue's bound |
| the jerk and torque-rate limits bind, resampled 10× | ≥ limit·(1 − 1e-3) | room to spare costs time; observed 1e-4 |
| difference quotients | ≈ 1e-7 relative | step 1e-4·Δt: rounding 1e-16·|f|/(1e-4·Δt), truncation far below |
| loose limit against the bang-bang time | ≤ 1 % | the issue's bound |
| monotonicity | 1e-6 relative slack | IPOPT's tolerance (1e-9 on the scaled cost) and the margin rounds |
| knot consistency of the law | 1e-8 relative | IPOPT's constraint tolerance 1e-10 on the scaled equations |
"""

from __future__ import annotations

import itertools
import json
import re
import sys

import numpy as np
import pytest
from helpers import REPO_ROOT, resampled_law

from delta_pin import (
    ConvergenceError,
    CycleTask,
    DeltaParams,
    InfeasibleError,
    InvalidParametersError,
    MissingDependencyError,
    MotorParams,
    jerk_limited_time,
)
from delta_pin.cli import main
from delta_pin.cycle.timing.constraints import Limits
from delta_pin.cycle.timing.phase_plane import time_optimal
from delta_pin.cycle.timing.rates import rate_report

pytest.importorskip("casadi")

MOTOR = MotorParams.example()
ROBOT = MOTOR.apply_to(DeltaParams())
PICK, PLACE = (-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6)
POINTS = 90  # a small but real grid: the fillets resolved, the six solves ~8 s of CPU (~12 on 120 points)
JERKS = (3000.0, 8000.0, 30000.0)  # m/s³: the bang-bang leg's smooth pieces reach ~1e5, its switches are unbounded
LOOSE = 1e8  # m/s³: above any jump the 90-point grid can express (Δa/Δt ≈ 3e5 on 120 points, less on fewer)
RATES = (3000.0, 10000.0)  # N·m/s
TOL = 1e-3


@pytest.fixture(scope="module")
def leg():
    _name, path, _ = CycleTask(PICK, PLACE).legs[0]
    return path, time_optimal(ROBOT, path, Limits.from_motor(MOTOR), POINTS)


@pytest.fixture(scope="module")
def solved(leg):
    _, bang = leg
    out = {("jerk", j): jerk_limited_time(bang.dyn, bang.limits, bang_bang=bang, max_jerk=j) for j in (*JERKS, LOOSE)}
    out.update({("rate", r): jerk_limited_time(bang.dyn, bang.limits, bang_bang=bang, max_torque_rate=r)
                for r in RATES})
    return out


@pytest.mark.parametrize("j", JERKS)
@pytest.mark.slow
@pytest.mark.xdist_group("jerk-solves")
def test_jerk_limit_and_envelope_hold_when_resampled_10x(leg, solved, j):
    path, _ = leg
    jerk, _, tau, avail = resampled_law(ROBOT, MOTOR, path, solved["jerk", j].law)
    assert jerk.max() <= j * (1 + TOL)
    assert jerk.max() >= j * (1 - TOL)  # the limit binds, to the margin rounds' accuracy (observed 1e-4 below)
    assert np.all(np.abs(tau) <= avail * (1 + TOL))


@pytest.mark.parametrize("r", RATES)
@pytest.mark.slow
@pytest.mark.xdist_group("jerk-solves")
def test_torque_rate_limit_and_envelope_hold_when_resampled_10x(leg, solved, r):
    path, _ = leg
    _, rate, tau, avail = resampled_law(ROBOT, MOTOR, path, solved["rate", r].law)
    assert np.abs(rate).max() <= r * (1 + TOL)
    assert np.abs(rate).max() >= r * (1 - TOL)
    assert np.all(np.abs(tau) <= avail * (1 + TOL))


@pytest.mark.slow
@pytest.mark.xdist_group("jerk-solves")
def test_a_tighter_limit_never_gives_a_shorter_time_and_a_loose_one_is_bang_bang(leg, solved):
    _, bang = leg
    times = [solved["jerk", j].duration for j in (*JERKS, LOOSE)]
    assert all(a >= b * (1 - 1e-6) for a, b in itertools.pairwise(times)), times
    assert times[0] > 1.1 * bang.duration  # 3000 m/s³ costs time: the limit acts
    assert abs(times[-1] - bang.duration) <= 0.01 * bang.duration
    rated = [solved["rate", r].duration for r in RATES]
    assert rated[0] >= rated[1] * (1 - 1e-6) and rated[1] >= bang.duration * (1 - 0.01)


@pytest.mark.slow
@pytest.mark.xdist_group("jerk-solves")
def test_the_law_is_continuous_and_starts_and_ends_at_rest(solved):
    law = solved["jerk", JERKS[0]].law
    assert law.residual() <= 1e-8
    assert law.v[0] == law.v[-1] == law.acc[0] == law.acc[-1] == 0.0
    i = np.arange(1, len(law.s) - 1)
    left, right = law.local(i - 1, law.dt[i - 1]), law.local(i, np.zeros(i.size))
    for a, b in zip(left, right, strict=True):  # s, ṡ and s̈ agree across every grid point
        assert np.allclose(a, b, rtol=1e-8, atol=1e-8 * np.abs(b).max())


@pytest.mark.slow
@pytest.mark.xdist_group("jerk-solves")
def test_rate_report_tells_bang_bang_jumps_from_bounded_rates(leg, solved):
    path, bang = leg

    class Leg:  # what rate_report reads of a leg
        def __init__(self, law):
            self.path, self.params, self.law = path, ROBOT, law

    rough = rate_report([Leg(bang.law)])
    smooth = rate_report([Leg(solved["jerk", JERKS[0]].law)])
    assert not rough["rates_bounded"] and "unbounded" in rough["rates_note"]
    assert rough["accel_jump_m_s2"] > 10.0 and max(rough["torque_jump_Nm"]) > 10.0
    assert smooth["rates_bounded"] and "rates_note" not in smooth
    assert smooth["max_jerk_m_s3"] <= JERKS[0] * (1 + TOL)


def test_bad_limits_are_package_errors(leg, monkeypatch):
    _, bang = leg
    for bad in (-1.0, 0.0, float("nan"), float("inf")):
        with pytest.raises(InvalidParametersError, match="max_jerk"):
            jerk_limited_time(bang.dyn, bang.limits, bang_bang=bang, max_jerk=bad)
        with pytest.raises(InvalidParametersError, match="max_torque_rate"):
            CycleTask(PICK, PLACE, max_torque_rate=bad)
    with pytest.raises(InvalidParametersError, match="needs max_jerk or max_torque_rate"):
        jerk_limited_time(bang.dyn, bang.limits, bang_bang=bang)
    with pytest.raises(InfeasibleError, match="max_jerk 1e-06 m/s³ is too tight to finish"):
        jerk_limited_time(bang.dyn, bang.limits, bang_bang=bang, max_jerk=1e-6)
    with pytest.raises(ConvergenceError, match="Maximum_Iterations_Exceeded"):
        jerk_limited_time(bang.dyn, bang.limits, bang_bang=bang, max_jerk=JERKS[0], ipopt={"max_iter": 2})
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(MissingDependencyError, match=r'pip install "delta_pin\[timing\]"'):
        jerk_limited_time(bang.dyn, bang.limits, bang_bang=bang, max_jerk=JERKS[0])


@pytest.mark.slow
def test_cli_json_keys_plot_and_refusals(capsys, tmp_path):
    base = ["cycle", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--points", "60", "--json"]
    assert main(base) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["rates_bounded"] is False and "unbounded" in plain["rates_note"]
    assert isinstance(plain["max_jerk_m_s3"], float) and len(plain["max_torque_rate_Nm_s"]) == 3
    assert plain["limit_max_jerk_m_s3"] is None and plain["bang_bang_cycle_time_s"] is None
    figure = tmp_path / "jerk.png"
    assert main([*base, "--max-jerk", "20000", "--max-torque-rate", "50000", "--plot", str(figure)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["rates_bounded"] is True and out["max_jerk_m_s3"] <= 20000 * (1 + TOL)
    assert max(out["max_torque_rate_Nm_s"]) <= 50000 * (1 + TOL)
    assert out["cycle_time_s"] > out["bang_bang_cycle_time_s"] == pytest.approx(plain["cycle_time_s"], rel=1e-12)
    assert figure.stat().st_size > 10_000
    for flag, value, message in (("--max-jerk", "-5", "--max-jerk must lie in"), ("--max-jerk", "0", "must lie in"),
                                 ("--max-jerk", "nan", "must lie in"), ("--max-torque-rate", "inf", "must lie in"),
                                 ("--max-jerk", "1e-6", "too tight to finish")):
        target = tmp_path / "refused.csv"
        assert main([*base, flag, value, "-o", str(target)]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1 and not target.exists()
    assert main([*base, "--objective", "energy", "--max-jerk", "1000"]) == 2
    assert "applies only to --objective time" in capsys.readouterr().err


def load_docs_jerk():
    """``scripts/docs_jerk.py`` as a module, and the stored jerk table of docs/guide/cycles.md."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_jerk", REPO_ROOT / "scripts" / "docs_jerk.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    block = script.BLOCK.current((REPO_ROOT / "docs" / "guide" / "cycles.md").read_text(encoding="utf-8"))
    return script, block


def stored_jerk_rows() -> dict[str, list[str]]:
    _, block = load_docs_jerk()
    rows = [line for line in block.splitlines() if line.startswith("| ") and "---" not in line][1:]
    return {cells[0]: cells[1:] for cells in ([c.strip() for c in line.strip("|").split("|")] for line in rows)}


@pytest.mark.readme
def test_the_docs_jerk_table_rows_keep_their_limits():
    """The stored table (``python scripts/docs_jerk.py``, a study of minutes) meets what each row claims: a jerk
    limit J holds (≤ J, display rounded to 1 m/s³) and binds (≥ 0.95 J: the limit is what times the cycle), the
    torque-rate limit R holds on every motor (≤ R + 1, rounded) and binds on one, tighter is slower, the
    percentages are the times' ratio (to the display's 0.1 %), and only the bang-bang row jumps."""
    rows = stored_jerk_rows()
    seconds = {label: float(cells[0].removesuffix(" s")) for label, cells in rows.items()}
    bang = seconds["bang-bang (no rate limit)"]
    for label, cells in rows.items():
        assert float(cells[1].removesuffix(" %")) == pytest.approx(100.0 * (seconds[label] / bang - 1.0), abs=0.051)
        bounded = label != "bang-bang (no rate limit)"
        assert (cells[4] == "< 1e-6") == bounded, label
        if match := re.fullmatch(r"`--max-jerk (\d+)`", label):
            limit = float(match.group(1))
            assert 0.95 * limit <= float(cells[2]) <= limit + 1.0, (label, cells[2])
        if match := re.fullmatch(r"`--max-torque-rate (\d+)`", label):
            limit, rates = float(match.group(1)), [float(v) for v in cells[3].split(" / ")]
            assert max(rates) <= limit + 1.0 and max(rates) >= 0.95 * limit, (label, rates)
    jerks = sorted((float(re.search(r"\d+", label).group()), seconds[label]) for label in rows if "max-jerk" in label)
    assert len(jerks) >= 3 and all(t0 > t1 for (_, t0), (_, t1) in itertools.pairwise(jerks))
    assert all(t > bang for label, t in seconds.items() if label != "bang-bang (no rate limit)")


@pytest.mark.readme
@pytest.mark.slow
def test_the_docs_jerk_table_bang_bang_row_is_current():
    """The stored table's bang-bang row is today's command output (one plan; the rate-limited rows are re-run by
    ``python scripts/docs_jerk.py --check``)."""
    script, block = load_docs_jerk()
    runs = tuple(run for run in script.RUNS if run[0] == "bang-bang (no rate limit)")
    fresh = [line for line in script.render(runs).splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert len(fresh) == 1 and fresh[0] in block.splitlines(), "run python scripts/docs_jerk.py"
