"""The README's default-cycle figures are the command's output, not typed in: re-run and compare."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def load_script():
    spec = importlib.util.spec_from_file_location("readme_cycle", ROOT / "scripts" / "readme_cycle.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_cycle_block_is_fresh():
    script = load_script()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert script.current_block(text) == script.render(), "run python scripts/readme_cycle.py"
