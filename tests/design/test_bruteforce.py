"""Optimizer vs brute force: the stored run of ``scripts/design_bruteforce.py``, checked and re-evaluated.

The comparison itself (a 30 × 30 grid and a 200-trial study, 900 + 200 evaluations of about a second
each) is a study for ``scripts/``, not for CI. What CI checks: the stored result meets the issue's bounds
(a grid of at least 900 designs, at most 200 trials, the study's best within 1 % of the grid's best), and
both bests re-evaluate today to the stored metrics, so the stored run still describes the code. The
evaluation is deterministic (the same floating-point operations in the same order), so the re-evaluated
energies would match to 1e-12 relative, a margin for nothing but a change of BLAS threading; the stored run
predates the fixed-rate plan's joint solve (:mod:`delta_pin.cycle.timing.fixed_time`), which reaches the old
search's optimum to ~1e-8 (observed 8e-9 here): 1e-7 until the run is stored anew.
"""

from __future__ import annotations

import json

import pytest
from helpers import REPO_ROOT

from delta_pin.design import DesignProblem, DesignSpace, evaluate_design

ROOT = REPO_ROOT
STORED = json.loads((ROOT / "docs" / "design" / "bruteforce.json").read_text(encoding="utf-8"))


def test_the_stored_run_meets_the_bounds():
    assert STORED["grid"] >= 900 and STORED["study_trials"] <= 200
    assert STORED["relative_difference"] <= 0.01
    assert STORED["study_best"]["energy_J"] / STORED["grid_best"]["energy_J"] - 1.0 == pytest.approx(
        STORED["relative_difference"], rel=1e-12)
    assert (ROOT / "docs" / "design" / "bruteforce.png").stat().st_size > 20_000


@pytest.mark.parametrize("which", ["grid_best", "study_best"])
def test_both_bests_re_evaluate_to_the_stored_metrics(which):
    """The script's problem (L1, L2 varied; RA 0.21 m, gear 30 fixed; the default cylinder, payload, rate)."""
    row = STORED[which]
    problem = DesignProblem(space=DesignSpace.create(["L1", "L2"]))
    result = evaluate_design(problem, {"L1": row["L1"], "L2": row["L2"]})
    assert result.feasible
    assert result.energy_J == pytest.approx(row["energy_J"], rel=1e-7)
    assert result.cycle_time_s == pytest.approx(row["cycle_time_s"], rel=1e-12)
