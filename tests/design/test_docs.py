"""The "Design" block of docs/guide/design.md is the stored default study's best design and the baseline,
re-evaluated."""

import importlib.util

import pytest
from helpers import REPO_ROOT, doc_page

pytestmark = pytest.mark.readme

ROOT = REPO_ROOT


@pytest.mark.slow
def test_the_design_block_is_fresh():
    spec = importlib.util.spec_from_file_location("docs_design", ROOT / "scripts" / "docs_design.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.BLOCK.current(doc_page("docs/guide/design.md")) == module.render(), \
        "run python scripts/docs_design.py"
    assert (ROOT / "docs" / "design" / "default_study.png").stat().st_size > 10_000


@pytest.mark.slow
def test_the_sustained_design_block_is_fresh():
    """The default study for the sustained rate: its best design and the baseline re-evaluated (sustained rate
    included) give the block; the best sustains more than the baseline."""
    spec = importlib.util.spec_from_file_location("docs_design", ROOT / "scripts" / "docs_design.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = module.render("sustained")
    assert module.SUSTAINED_BLOCK.current(doc_page("docs/guide/design.md")) == text, \
        "run python scripts/docs_design.py"
    assert (ROOT / "docs" / "design" / "sustained_study.png").stat().st_size > 10_000
