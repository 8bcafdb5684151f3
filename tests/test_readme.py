"""The README's promises: its test command is what CI runs."""

import re
from pathlib import Path

import pytest

pytestmark = pytest.mark.readme

ROOT = Path(__file__).resolve().parent.parent


def readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Set-up: two commands", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.+?)\n```", section)


def test_two_setup_commands():
    commands = readme_commands()
    assert len(commands) == 2
    assert "pip install" in commands[0] and "delta-pin validate" in commands[0]
    assert "pytest" in commands[1]
    # the static checks run before the tests: the import layering, ruff and mypy
    for check in ("lint-imports", "ruff check .", "mypy"):
        assert f"&& {check} &&" in commands[1]
    # then the documentation build, warnings as errors, into the directory the site's browser tests open, and only
    # then pytest (those tests need the built site)
    assert "&& mypy && python -m sphinx -W --keep-going -b html docs docs/_build/html && python -m pytest " \
        in commands[1]


def test_ci_runs_exactly_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert readme_commands()[1] in ci


def test_every_readme_figure_is_committed_and_small():
    """Each image the README shows exists under docs/ as a real PNG of at most 300 kB (the size a reader's page
    and the repository carry well), and the figures of the sections that promise them are there."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    images = re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", text)
    for required in ("docs/identify/adams.png", "docs/identify/adams_rms.png", "docs/calibration/heldout.png",
                     "docs/calibration/parameters.png", "docs/calibration/deflection.png", "docs/cycle/jerk.png"):
        assert required in images, required
    for image in images:
        path = ROOT / image
        assert path.is_file(), image
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", image
        assert 5_000 < path.stat().st_size <= 300_000, (image, path.stat().st_size)
