"""The README's default-cycle figures are the command's output, not typed in: re-run and compare."""

import importlib.util

import pytest
from helpers import REPO_ROOT

pytestmark = pytest.mark.readme

ROOT = REPO_ROOT


def load_script():
    spec = importlib.util.spec_from_file_location("readme_cycle", ROOT / "scripts" / "readme_cycle.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_readme_cycle_block_is_fresh():
    script = load_script()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert script.current_block(text) == script.render(), "run python scripts/readme_cycle.py"


@pytest.mark.slow
def test_readme_library_example_runs_and_matches_the_table(capsys):
    """The Python example of "Pick-and-place cycles" runs as printed, and what it prints is the
    table's ph / 1 kg cycle time (both come from the same plan)."""
    import re

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Pick-and-place cycles", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.+?)\n```", section, re.S).group(1)
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    printed = capsys.readouterr().out.strip()
    promised = re.search(r"print\(.*\)\s+# (\S+ s):", code).group(1)
    row = re.search(r"^\| ph \| 1 kg \| (\S+ s) \|", section, re.M).group(1)
    assert printed == promised == row
    # κ = 0.5 trades time for copper losses: slower and cheaper than the minimum-time cycle
    fast, balanced = scope["cycle"], scope["balanced"]
    assert balanced.cycle_time > fast.cycle_time and balanced.metrics.energy_J < fast.metrics.energy_J
