"""The README's "Design" block is the stored default study's best design and the baseline, re-evaluated."""

import importlib.util

import pytest
from helpers import REPO_ROOT

pytestmark = pytest.mark.readme

ROOT = REPO_ROOT


@pytest.mark.slow
def test_readme_design_block_is_fresh():
    spec = importlib.util.spec_from_file_location("readme_design", ROOT / "scripts" / "readme_design.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert module.current_block(text) == module.render(), "run python scripts/readme_design.py"
    assert (ROOT / "docs" / "design" / "default_study.png").stat().st_size > 10_000
