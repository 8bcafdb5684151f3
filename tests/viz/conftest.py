"""Fixtures of the viewer's tests: the thesis robot's model, thesis trajectory 3 and its page (made once)."""

from __future__ import annotations

import pytest
from viewer_helpers import FPS

from delta_pin import DeltaModel
from delta_pin.straight_line import builtin_trajectory
from delta_pin.viz.html_export import write_html


@pytest.fixture(scope="session")
def model() -> DeltaModel:
    return DeltaModel()


@pytest.fixture(scope="session")
def t3(model):
    return builtin_trajectory(3, model.params)


@pytest.fixture(scope="session")
def t3_page(model, t3, tmp_path_factory):
    """Thesis trajectory 3 written as HTML (not playing on load: the first frame is shown)."""
    path = tmp_path_factory.mktemp("html") / "t3.html"
    recording = write_html(path, model, trajectory=t3, fps=FPS, play=False)
    return path, recording
