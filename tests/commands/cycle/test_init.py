"""``delta-pin cycle``: JSON keys, the CSV, the figure and one-line errors with exit code 2."""

import json

import numpy as np
import pytest

from delta_pin.cli import main
from delta_pin.commands.cycle.csv_table import CSV_COLUMNS

BENCH = ["cycle", "--pick", "-0.1525", "0", "-0.6", "--place", "0.1525", "0", "-0.6"]
KEYS = ("cycle_time_s", "picks_per_min", "peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "envelope_margin",
        "energy_J")


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_json_and_csv(tmp_path, capsys):
    out = tmp_path / "cycle.csv"
    code, stdout, err = run([*BENCH, "--payload", "1", "--points", "400", "-o", str(out), "--json"], capsys)
    assert code == 0, err
    summary = json.loads(stdout)
    for key in KEYS:
        assert key in summary
    for key in KEYS[2:6]:
        assert len(summary[key]) == 3 and all(isinstance(v, float) for v in summary[key])
    assert summary["picks_per_min"] == pytest.approx(60.0 / summary["cycle_time_s"], rel=1e-12)
    assert summary["energy_J"] > 0.0 and min(summary["envelope_margin"]) >= -1e-6
    assert [leg["load_kg"] for leg in summary["legs"]] == [1.0, 0.0]
    header = out.read_text().splitlines()[0].split(",")
    assert tuple(header) == CSV_COLUMNS
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table[0, 0] == 0.0 and table[-1, 0] == pytest.approx(summary["cycle_time_s"], rel=1e-12)
    assert np.all(np.diff(table[:, 0]) > 0.0)
    np.testing.assert_allclose(table[0, 1:4], [-0.1525, 0.0, -0.6], atol=1e-12)
    np.testing.assert_allclose(table[[0, -1], 4:7], 0.0, atol=1e-12)  # at rest at both ends
    assert np.abs(table[:, 19:22]).max() == pytest.approx(max(summary["peak_torque_Nm"]), rel=2e-2)


@pytest.mark.slow
def test_table_plot_and_options(tmp_path, capsys):
    motor = tmp_path / "motor.toml"
    motor.write_text("peak_torque = 8\ncontinuous_torque = 3\nno_load_speed_rpm = 4000\nmotor_constant = 0.4\n"
                     "gear_ratio = 30\nrotor_inertia = 1e-4\n")
    plot = tmp_path / "cycle.png"
    # 50 energy points: the κ plan and the figure's Pareto sweep on a small real grid (2.5 s of the 6.5 s otherwise)
    code, stdout, err = run([*BENCH, "--motor", str(motor), "--objective", "kappa=0.5", "--points", "200",
                             "--energy-points", "50", "--max-speed", "3", "-o", str(tmp_path / "c.csv"),
                             "--plot", str(plot)], capsys)
    assert code == 0, err
    assert "picks/min" in stdout and "envelope margin" in stdout
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 20_000
    code, stdout, err = run([*BENCH, "--path", "corner", "--points", "200", "--json", "-o", str(tmp_path / "k.csv")],
                            capsys)
    assert code == 0, err
    assert len(json.loads(stdout)["legs"]) == 6


@pytest.mark.parametrize("extra, fragment", [
    (["--place", "-0.1525", "0", "-0.6"], "pick and place coincide"),
    (["--place", "-0.1525", "0", "-0.5"], "apart horizontally"),
    (["--height", "0"], "lift height must be > 0 m, got 0.0"),
    (["--height", "-0.01"], "lift height must be > 0 m"),
    (["--place", "0.5", "0", "-0.6"], "leaves the effective workspace at (0.400"),
    (["--pick", "0", "0", "-1.5"], "leaves the effective workspace"),
    (["--payload", "60"], "motor 1 is too weak to hold the platform with a 60 kg payload"),
    (["--objective", "kappa=1.5"], "kappa must lie in [0, 1], got 1.5"),
    (["--objective", "kappa=-0.2"], "kappa must lie in [0, 1]"),
    (["--objective", "kappa=fast"], "needs a number K in [0, 1]"),
    (["--objective", "slow"], "--objective must be time, energy or kappa=K"),
    (["--objective", "energy", "--cycle-time", "0.1"], "shorter than the minimum"),
    (["--cycle-time", "1"], "--cycle-time applies only to --objective energy"),
    (["--objective", "energy", "--cycle-time", "-1"], "--cycle-time must lie in (0, 10000] s, got -1 s"),
    (["--motor", "missing.toml"], "--motor missing.toml: no such file"),
    (["--set", "L1=-1"], "L1 must lie in [0.0001, 100] m"),
    (["--payload", "-1"], "--payload must lie in [0, 10000] kg, got -1 kg"),
])
def test_bad_input(tmp_path, capsys, extra, fragment):
    argv = list(BENCH)
    for flag in ("--pick", "--place"):  # later values of --pick/--place replace the benchmark's
        if flag in extra:
            k = argv.index(flag)
            del argv[k:k + 4]
    out = tmp_path / "x.csv"
    code, _, err = run(argv + extra + ["--points", "200", "-o", str(out)], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert fragment in lines[0]
    assert not out.exists()


def test_unwritable_outputs_are_one_line(tmp_path, capsys):
    missing = tmp_path / "no" / "cycle.csv"
    code, _, err = run([*BENCH, "--points", "100", "-o", str(missing)], capsys)
    assert code == 2
    assert err.strip().splitlines() == [f"delta-pin: error: -o/--output {missing}: no such directory {missing.parent}"]
