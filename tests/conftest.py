"""Shared fixtures (the shared helpers and strategies live in ``helpers.py``)."""

from __future__ import annotations

import pytest
from helpers import THESIS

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
