"""``delta-pin cycle --sustained`` and ``--payload-sweep``: the table, JSON, the CSV and figures, and refusals.

The grids are coarse (100 / 60 points): what is checked is the command's plumbing and that its numbers are the
library's (exactly), not the rate's value (tests/cycle/test_sustained.py).
"""

import dataclasses
import json
import re
from importlib.resources import files

import pytest

from delta_pin import DeltaParams
from delta_pin.cli import main
from delta_pin.commands.cycle.sustained import sustained_table
from delta_pin.cycle import CycleTask, SolverOptions
from delta_pin.cycle.sustained import sustained_rate
from delta_pin.motor import EXAMPLE_FILE, MotorParams

COARSE = ["--points", "100", "--energy-points", "60"]
TASK = CycleTask(pick=(-0.1525, 0.0, -0.6), place=(0.1525, 0.0, -0.6), height=0.025)


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def cool_motor(tmp_path):
    """The example motor file with a fifth of its thermal resistance (its peak rate is sustainable: fast)."""
    text = files("delta_pin").joinpath(EXAMPLE_FILE).read_text(encoding="utf-8")
    path = tmp_path / "cool.toml"
    path.write_text(re.sub(r"^thermal_resistance = .*$", "thermal_resistance = 0.3", text, flags=re.M))
    assert MotorParams.from_toml(path).thermal_resistance == 0.3
    return path


@pytest.mark.slow
def test_table_json_csv_and_figure(cool_motor, tmp_path, capsys):
    csv, png = tmp_path / "s.csv", tmp_path / "s.png"
    code, out, err = run(["cycle", "--sustained", *COARSE, "--json", "-o", str(csv), "--plot", str(png)], capsys)
    assert code == 0, err
    s = json.loads(out)
    rate = sustained_rate(DeltaParams(), MotorParams.example(), TASK, options=SolverOptions(100, 60))
    assert s["sustained_cycle_time_s"] == rate.cycle_time_s and s["cycle_time_s"] == rate.peak_cycle_time_s
    assert s["sustained_picks_per_min"] == pytest.approx(60.0 / s["sustained_cycle_time_s"], rel=1e-15)
    assert s["binding_limit"] == "winding temperature" and s["binding_motor"] in (1, 3)
    assert max(s["thermal"]["peak_temp_C"]) <= s["thermal"]["max_temp_C"]
    assert s["peak_thermal"] is None  # the example motor runs away at the peak-limited rate
    assert s["sustained_cycle"]["cycle_time_s"] == s["moving_time_s"] == s["sustained_cycle_time_s"]
    rows = csv.read_text().splitlines()
    assert float(rows[-1].split(",")[0]) == pytest.approx(s["moving_time_s"], rel=1e-12)
    assert png.stat().st_size > 10_000
    table = sustained_table(rate)
    assert f"({s['sustained_picks_per_min']:.1f} picks/min)" in table
    assert "runaway: no steady state" in table and "winding temperature of motor" in table
    code, table, err = run(["cycle", "--sustained", "--motor", str(cool_motor), *COARSE], capsys)
    assert code == 0, err
    assert "binding           torque envelope of motor 1" in table


@pytest.mark.slow
def test_payload_sweep(cool_motor, tmp_path, capsys):
    png = tmp_path / "sweep.png"
    argv = ["cycle", "--payload-sweep", "0:2:2", "--dwell", "0.05", "--motor", str(cool_motor), *COARSE]
    code, out, err = run([*argv, "--json", "--plot", str(png)], capsys)
    assert code == 0, err
    table = json.loads(out)
    rows = table["payload_sweep"]
    assert [r["payload_kg"] for r in rows] == [0.0, 2.0] and table["dwell_s"] == 0.05
    motor = MotorParams.from_toml(cool_motor)
    heavy = sustained_rate(DeltaParams(), motor, dataclasses.replace(TASK, payload=2.0), dwell=0.05,
                           options=SolverOptions(100, 60))
    assert rows[1]["sustained_cycle_time_s"] == heavy.cycle_time_s
    assert all(r["binding_limit"] == "torque envelope" for r in rows)  # the cool winding sustains the peak
    assert rows[0]["picks_per_min"] > rows[1]["picks_per_min"]
    assert png.stat().st_size > 10_000
    code, text, err = run(argv, capsys)
    assert code == 0, err
    lines = text.splitlines()
    assert len(lines) == 3 and lines[0].split()[:3] == ["payload", "peak-limited", "sustained"]
    assert f"{rows[1]['sustained_picks_per_min']:7.1f}/min" in lines[2]


@pytest.mark.parametrize(("extra", "message"), [
    (["--dwell", "0.1"], "--dwell applies only to --sustained or --payload-sweep"),
    (["--sustained", "--objective", "energy"], "leave out --objective and --cycle-time"),
    (["--sustained", "--dwell", "-1"], "--dwell"),
    (["--sustained", "--belt-speed", "0.2"], "not to a belt"),
    (["--payload-sweep", "0:3:3", "--payload", "1"], "--payload-sweep replaces --payload"),
    (["--payload-sweep", "0:3"], "--payload-sweep must be LO:HI:N"),
    (["--payload-sweep", "3:0:3"], "needs LO < HI"),
    (["--payload-sweep", "0:3:1"], "--payload-sweep N"),
    (["--payload-sweep", "0:3:3", "-o", "x.csv"], "with --payload-sweep use --json"),
])
def test_refusals(extra, message, capsys):
    code, out, err = run(["cycle", *extra], capsys)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1
