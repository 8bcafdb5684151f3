"""The default-cycle figures of docs/guide/cycles.md are the command's output, not typed in: re-run and compare."""

import importlib.util
import re

import pytest
from helpers import REPO_ROOT, doc_page, share_plans

from delta_pin.motor import MotorParams

pytestmark = pytest.mark.readme

ROOT = REPO_ROOT
PAGE = "docs/guide/cycles.md"


def load_script():
    spec = importlib.util.spec_from_file_location("docs_cycle", ROOT / "scripts" / "docs_cycle.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: The rows re-run by the freshness test: each path and each payload, the three whose plans the planner's tests
#: make too (shared within the process: :func:`helpers.plan_cycle_once`, one xdist group); with the LSPB sentence
#: they re-run every code path of the block. The row left out is checked for consistency (picks/min,
#: RMS / continuous, the symmetric motors 1 and 3, the payload slower and costlier).
RERUN = {("ph", "0"), ("ph", "1"), ("corner", "0")}
COLUMNS = ("cycle_time_s", "picks_per_min", "peak_torque_Nm", "rms_torque_Nm", "rms_ratio", "peak_speed_rad_s",
           "envelope_margin", "energy_J")


def page_rows(text: str) -> dict[tuple[str, str], dict]:
    """The block's rows as the summaries the script formats: (path, payload) → {column: value or three values}."""
    rows = {}
    for line in re.findall(r"^\| (?:ph|corner) \| .+$", text, re.M):
        path, payload, *cells = [c.strip() for c in line.strip("|").split("|")]
        values = [[float(v) for v in c.removesuffix(" s").removesuffix(" J").split(" / ")] for c in cells]
        rows[(path, payload.removesuffix(" kg"))] = {k: v[0] if len(v) == 1 else v
                                                     for k, v in zip(COLUMNS, values, strict=True)}
    return rows


@pytest.mark.slow
@pytest.mark.xdist_group("planner-default-cycle")  # shares the LSPB timing and three plans with the planner's tests
def test_the_cycle_block_is_fresh(monkeypatch):
    """The block is the script's output with the rows of :data:`RERUN` and the LSPB sentence run afresh (the
    others read back from the page, so every other line is compared too)."""
    script = load_script()
    text = doc_page(PAGE)
    rows = page_rows(text)
    assert len(rows) == 4 and rows.keys() >= RERUN
    run = script.run_cycle

    def some_rows(*extra):
        key = (extra[extra.index("--path") + 1], extra[extra.index("--payload") + 1])
        # the rating printed is the last row's: the example motor's, at the arm (the summary's)
        return run(*extra) if key in RERUN else \
            rows[key] | {"continuous_torque_Nm": MotorParams.example().joint_continuous_torque}

    monkeypatch.setattr(script, "run_cycle", some_rows)
    share_plans(monkeypatch)  # its plans and the LSPB sentence's timing, once per process
    assert script.BLOCK.current(text) == script.render(), "run python scripts/docs_cycle.py"


def test_the_rows_not_rerun_are_consistent():
    rows = page_rows(doc_page(PAGE))
    continuous = float(re.search(r"continuous rating is (\S+) N·m", doc_page(PAGE)).group(1))
    for key, row in rows.items():
        assert row["picks_per_min"] == round(60.0 / row["cycle_time_s"], 1), key  # both rounded: ±0.05 covers it
        for rms, ratio in zip(row["rms_torque_Nm"], row["rms_ratio"], strict=True):
            assert abs(rms / continuous - ratio) <= 0.005 + 0.05 / continuous, key  # the printed digits' rounding
        for column in COLUMNS[2:-1]:  # pick and place mirror each other through the plane of motor 2
            assert row[column][0] == row[column][2], (key, column)
    for path in ("ph", "corner"):  # the payload rides one leg: slower, more copper losses
        assert rows[(path, "1")]["cycle_time_s"] > rows[(path, "0")]["cycle_time_s"]
        assert rows[(path, "1")]["energy_J"] > rows[(path, "0")]["energy_J"]


@pytest.mark.slow
@pytest.mark.xdist_group("planner-default-cycle")  # its ph / 1 kg plan is the planner test's and the table's
def test_the_library_example_runs_and_matches_the_table(capsys, monkeypatch):
    """The page's first Python example runs as printed, and what it prints is the table's ph / 1 kg cycle time
    (both come from the same plan)."""
    text = doc_page(PAGE)
    code = re.search(r"```python\n(.+?)\n```", text, re.S).group(1)
    scope: dict = {}
    share_plans(monkeypatch)  # the example's first plan is the table's ph / 1 kg row's
    exec(compile(code, PAGE, "exec"), scope)
    printed = capsys.readouterr().out.strip()
    promised = re.search(r"print\(.*\)\s+# (\S+ s):", code).group(1)
    row = re.search(r"^\| ph \| 1 kg \| (\S+ s) \|", text, re.M).group(1)
    assert printed == promised == row
    # κ = 0.5 trades time for copper losses: slower and cheaper than the minimum-time cycle
    fast, balanced = scope["cycle"], scope["balanced"]
    assert balanced.cycle_time > fast.cycle_time and balanced.metrics.energy_J < fast.metrics.energy_J
