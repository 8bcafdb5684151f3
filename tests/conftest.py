"""Shared fixtures (the shared helpers and strategies live in ``helpers.py``), and the run's header.

A test or module skipped for a missing optional extra fails on CI (:func:`_fail_a_missing_extra_on_ci`).

The header prints the machine's yardstick (``scripts/yardstick.py``: one Python ``pin.rnea`` call on the
delta, in µs): the suite's time targets are stated at 2 µs, so a slow day shows in the log beside the
durations.
"""

from __future__ import annotations

import compileall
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


def pytest_configure(config) -> None:
    # Where writing bytecode is off (PYTHONDONTWRITEBYTECODE), every interpreter the suite starts from the checkout
    # (python -m delta_pin, scripts, Dask workers) would compile the package again: compile it once, in the
    # controller before the workers start, as pip does for an installed package (reading bytecode stays allowed).
    if not hasattr(config, "workerinput"):
        compileall.compile_dir(REPO_ROOT / "delta_pin", quiet=1)


def pytest_report_header(config) -> str | None:
    """The yardstick, measured once by the controlling process (xdist workers print no header)."""
    if os.environ.get("PYTEST_XDIST_WORKER") or config.getoption("collectonly"):
        return None
    spec = importlib.util.spec_from_file_location("yardstick", REPO_ROOT / "scripts" / "yardstick.py")
    yardstick = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(yardstick)
    return f"yardstick: rnea_us = {yardstick.rnea_us():.2f} µs (one pin.rnea call; the suite's targets are at 2 µs)"


MISSING_EXTRA = "could not import"
"""The start of the reason ``pytest.importorskip`` skips with: an optional extra is not installed."""


def _fail_a_missing_extra_on_ci(report) -> None:
    """On CI (the ``CI`` environment variable set) a test or module skipped for a missing optional extra fails
    instead: the ``test`` extra installs every one, so such a skip is a broken install, and a skipped check is
    no passed one. Elsewhere (a user who installed only some extras) it stays a skip, with its reason."""
    if report.skipped and os.environ.get("CI") and isinstance(report.longrepr, tuple) \
            and MISSING_EXTRA in str(report.longrepr[2]):
        report.outcome = "failed"
        report.longrepr = f"on CI every optional extra is installed: {report.longrepr[2]}"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    _fail_a_missing_extra_on_ci((yield).get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    _fail_a_missing_extra_on_ci((yield).get_result())  # a module-level importorskip
