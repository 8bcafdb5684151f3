"""``delta-pin line``: a whole run's outputs, a sweep, and the refusals (one line on stderr, exit 2, nothing made)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from helpers import ran, refused

SMALL = ("[stream]\ncount = 120\nrate_per_min = 400.0\n"
         "[simulation]\nlateral_points = 2\nbelt_points = 3\nplanner_points = 60\n")


@pytest.fixture
def cwd(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "small.toml").write_text(SMALL, encoding="utf-8")
    (tmp_path / "DIR").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize(("argv", "fragment"), [
    (["line", "missing.toml"], "LINE missing.toml: no such file"),
    (["line", "DIR"], "LINE DIR: is a directory, not a file"),
    (["line", "small.toml", "--sweep", "arrival=1:2"], "--sweep arrival=1:2: expected arrival=LO:HI:N or robots=LO:HI"),
    (["line", "small.toml", "--sweep", "arrival=300:100:3"], "HI 100 is below LO 300"),
    (["line", "small.toml", "--sweep", "robots=1:4"], "--sweep robots HI"),
    (["line", "small.toml", "--sweep", "robots=1:2", "--events", "e.csv"], "--events and --html show one run"),
    (["line", "small.toml", "--strategy", "all", "--html", "l.html"], "--events and --html show one run"),
    (["line", "small.toml", "--products", "0"], "--products"),
    (["line", "small.toml", "--rate", "-5"], "--rate"),
    (["line", "small.toml", "--workers", "1000"], "--workers 1000: at most"),
    (["line", "small.toml", "--events", "e.txt"], "--events"),
    (["line", "small.toml", "--products", "1000000", "--max-samples", "1000"], "needs about 6e+07 samples"),
    (["line", "--max-samples", "20000"], "the duration tables (45 plans)"),
    # about an hour of simulation (3 million product-runs at ~1 ms each): refused by the default budget
    (["line", "--products", "1000000", "--strategy", "all"], "needs about 1.81e+08 samples, more than the budget of "
                                                              "10,000,000"),
    (["line", "small.toml", "--thermal", "--sweep", "arrival=200:400:2"], "--thermal and --thermal-plot follow the "
                                                                          "runs of one line: not with --sweep"),
    (["line", "small.toml", "--strategy", "all", "--thermal-plot", "w.png"], "--thermal-plot shows one run"),
    (["line", "small.toml", "--thermal", "warm"], "--thermal: invalid choice: 'warm'"),
    (["line", "small.toml", "--workers", "2"], "--workers and --scheduler run a sweep's points on Dask: give --sweep"),
    (["line", "small.toml", "--sweep", "arrival=0.0001:1:2"], "stream rate_per_min 0.0001 with 120 products spans "
                                                              "7.2e+07 s"),
    (["line", "small.toml", "--thermal-plot", "w.txt"], "--thermal-plot"),
])
def test_refusals(argv: list[str], fragment: str, cwd: Path, capsys: pytest.CaptureFixture[str]) -> None:
    refused(argv, cwd, capsys, fragment)


def test_a_bad_line_file_is_one_line(cwd: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (cwd / "bad.toml").write_text("[belt]\nspeed = 9\n", encoding="utf-8")
    refused(["line", "bad.toml"], cwd, capsys, "belt speed must lie in (0, 5] m/s, got 9 m/s")
    (cwd / "robot.toml").write_text("[[robot]]\nposition = 1\nparams = \"nothere.toml\"\n", encoding="utf-8")
    refused(["line", "robot.toml"], cwd, capsys, "robot 1 params", "no such file")


@pytest.mark.slow
def test_a_run_writes_its_outputs(cwd: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, _ = ran(["line", "small.toml", "--json", "--events", "e.csv", "-o", "runs.csv", "--plot", "g.png"], capsys)
    data = json.loads(out)
    run = data["runs"][0]
    assert run["products"] == 120 and run["picked"] + run["missed"] == 120 and run["strategy"] == "first-come"
    assert len(run["robots"]) == 3 and 1 <= run["binding_robot"] <= 3
    with open(cwd / "e.csv", encoding="utf-8") as file:
        rows = list(csv.DictReader(file))
    assert list(rows[0]) == ["time_s", "product", "robot", "event", "position_m"]
    assert sum(r["event"] == "pick" for r in rows) == run["picked"]
    assert sum(r["event"] == "miss" for r in rows) == run["missed"]
    assert [float(r["time_s"]) for r in rows] == sorted(float(r["time_s"]) for r in rows)
    assert (cwd / "g.png").stat().st_size > 5000
    with open(cwd / "runs.csv", encoding="utf-8") as file:
        table = list(csv.DictReader(file))
    assert float(table[0]["missed_fraction"]) == run["missed_fraction"]
    # a sweep: one row per (rate, robots, strategy), the table printed
    out, _ = ran(["line", "small.toml", "--sweep", "arrival=200:400:2", "--sweep", "robots=2:3", "--strategy",
                  "share"], capsys)
    assert out.count("share") == 4
    # a slow stream's rates keep their figures (one decimal printed 0.02/min as 0.0)
    out, _ = ran(["line", "small.toml", "--products", "5", "--sweep", "arrival=0.02:0.04:2", "--strategy", "share"],
                 capsys)
    rows = out.split("throughput [1/min]\n", 1)[1].splitlines()
    assert [row.split()[0] for row in rows] == ["0.02", "0.04"]
    assert all(0.0 < float(row.split()[-1]) <= 0.04 for row in rows)


@pytest.mark.slow
def test_a_run_with_its_windings(cwd: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--thermal: each robot's windings in the JSON and the table, the overheating robots named; the figure."""
    out, _ = ran(["line", "small.toml", "--json", "--thermal", "steady", "--thermal-plot", "w.png"], capsys)
    run = json.loads(out)["runs"][0]
    assert [w["robot"] for w in run["windings"]] == [1, 2, 3] and run["windings"][0]["start"] == "steady"
    assert run["overheating_robots"] == [w["robot"] for w in run["windings"] if w["overheats"]]
    busy = run["windings"][0]  # 400 products/min on three example motors, every leg at minimum time
    assert busy["overheats"] and min(busy["steady_temp_c"]) > busy["max_temp_c"]
    assert (cwd / "w.png").stat().st_size > 5000
    text, _ = ran(["line", "small.toml", "--products", "30", "--thermal"], capsys)
    assert "robot 1 windings (from ambient): peak" in text and "(limit 155 °C)" in text
