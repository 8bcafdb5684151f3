"""Shared fixtures (the shared helpers and strategies live in ``helpers.py``), and the run's header.

The header prints the machine's yardstick (``scripts/yardstick.py``: one Python ``pin.rnea`` call on the
delta, in µs): the suite's time targets are stated at 2 µs, so a slow day shows in the log beside the
durations.
"""

from __future__ import annotations

import importlib.util
import os

import pytest
from helpers import REPO_ROOT, THESIS

from delta_pin import DeltaModel, DeltaParams
from delta_pin.description import MASS_MODELS


@pytest.fixture(scope="session")
def thesis_params() -> DeltaParams:
    return THESIS


@pytest.fixture(scope="session", params=MASS_MODELS)
def any_model(request) -> DeltaModel:
    """The thesis robot's Pinocchio model, once per mass model."""
    return DeltaModel(THESIS, request.param)


@pytest.fixture(scope="session")
def lumped_model() -> DeltaModel:
    return DeltaModel(THESIS, "lumped")


def pytest_report_header(config) -> str | None:
    """The yardstick, measured once by the controlling process (xdist workers print no header)."""
    if os.environ.get("PYTEST_XDIST_WORKER") or config.getoption("collectonly"):
        return None
    spec = importlib.util.spec_from_file_location("yardstick", REPO_ROOT / "scripts" / "yardstick.py")
    yardstick = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(yardstick)
    return f"yardstick: rnea_us = {yardstick.rnea_us():.2f} µs (one pin.rnea call; the suite's targets are at 2 µs)"
