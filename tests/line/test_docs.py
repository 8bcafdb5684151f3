"""The line page's generated blocks (docs/guide/line.md): the schema table is the sections' declarations, the
study block the stored study (scripts/line_study.py), whose numbers hold the issue's claims."""

from __future__ import annotations

import importlib.util
import itertools
import json
from types import ModuleType

import pytest
from helpers import REPO_ROOT, doc_page

pytestmark = pytest.mark.readme


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("line_study", REPO_ROOT / "scripts" / "line_study.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_blocks_are_fresh() -> None:
    module = _script()
    page = doc_page("docs/guide/line.md")
    assert module.SCHEMA_BLOCK.current(page) == module.render_schema(), "run python scripts/line_study.py --docs"
    data = json.loads((REPO_ROOT / "docs" / "line" / "study.json").read_text(encoding="utf-8"))
    assert module.BLOCK.current(page) == module.render(data), "run python scripts/line_study.py --docs"


def test_the_stored_study_holds_its_claims() -> None:
    data = json.loads((REPO_ROOT / "docs" / "line" / "study.json").read_text(encoding="utf-8"))
    t = data["table"]
    assert t["max_cycle_rel"] < 0.01  # the default 5 × 9 table: within 1 % of direct plans
    la = data["look_ahead_at_500_per_min"]
    assert la["gain_min"] > 0  # the look-ahead beats both others on every stored seed at overload
    for row in data["at_300_per_min"].values():
        assert abs(sum(row["picks"]) - (1 - row["missed_fraction"]) * data["products"]) < 0.5
    w = data["windings"]
    # every leg at minimum time: the example motors' windings bind far below the missed-products capacity, and the
    # equilibrium grows with the rate (the hottest winding at each stored rate, share)
    for s in ("first-come", "share", "look-ahead"):
        assert w["highest_rate_within_limit"][s] < 0.5 * data["highest_rate_below_0.1pct"][s]
    hot = [v for v in w["hottest_steady_c"]["share"] if v is not None]
    assert all(b > a for a, b in itertools.pairwise(hot)) and hot[0] < w["limit_c"] < hot[-1]
    for name in ("sweep.png", "gantt.png", "tolerance.png", "line.png", "windings.png", "thermal.png"):
        assert (REPO_ROOT / "docs" / "line" / name).stat().st_size > 5000
