"""The resource budget (``delta_pin.commands._budget``): an estimate above it is refused, naming the estimate,
the budget and the option that raises it."""

from __future__ import annotations

import pytest

from delta_pin.commands._budget import Budget
from delta_pin.commands._usage import UsageError


def test_the_budget_names_the_estimate_and_the_option():
    budget = Budget(1000, 0.5)
    budget.check("x", samples=1000, memory_bytes=0.5e9)  # at the budget: allowed
    with pytest.raises(UsageError, match=r"^x needs about 1e\+15 samples, more than the budget of 1,000 "
                                         r"\(raise it with --max-samples N, or a larger --dt\)$"):
        budget.check("x", samples=1e15, advice="a larger --dt")
    with pytest.raises(UsageError, match=r"^x needs about 2 GB of memory, more than the budget of 0.5 GB "
                                         r"\(raise it with --max-memory-gb G\)$"):
        budget.check("x", samples=1, memory_bytes=2e9)
    for absurd in (float("inf"), float("nan")):
        with pytest.raises(UsageError):
            budget.check("x", samples=absurd)
