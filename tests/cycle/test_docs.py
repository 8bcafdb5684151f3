"""The default-cycle figures of docs/guide/cycles.md are the command's output, not typed in: re-run and compare."""

import importlib.util
import re

import pytest
from helpers import REPO_ROOT, doc_page

pytestmark = pytest.mark.readme

ROOT = REPO_ROOT
PAGE = "docs/guide/cycles.md"


def load_script():
    spec = importlib.util.spec_from_file_location("docs_cycle", ROOT / "scripts" / "docs_cycle.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_the_cycle_block_is_fresh():
    script = load_script()
    assert script.BLOCK.current(doc_page(PAGE)) == script.render(), "run python scripts/docs_cycle.py"


@pytest.mark.slow
def test_the_library_example_runs_and_matches_the_table(capsys):
    """The page's first Python example runs as printed, and what it prints is the table's ph / 1 kg cycle time
    (both come from the same plan)."""
    text = doc_page(PAGE)
    code = re.search(r"```python\n(.+?)\n```", text, re.S).group(1)
    scope: dict = {}
    exec(compile(code, PAGE, "exec"), scope)
    printed = capsys.readouterr().out.strip()
    promised = re.search(r"print\(.*\)\s+# (\S+ s):", code).group(1)
    row = re.search(r"^\| ph \| 1 kg \| (\S+ s) \|", text, re.M).group(1)
    assert printed == promised == row
    # κ = 0.5 trades time for copper losses: slower and cheaper than the minimum-time cycle
    fast, balanced = scope["cycle"], scope["balanced"]
    assert balanced.cycle_time > fast.cycle_time and balanced.metrics.energy_J < fast.metrics.energy_J
