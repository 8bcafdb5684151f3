"""The README's promises: its test command is what CI runs, it fits a screen, its links lead into the docs, and
it says nothing the docs do not (its numbers and figures are the pages')."""

import re
from pathlib import Path

import pytest
from helpers import doc_pages, setup_commands

pytestmark = pytest.mark.readme

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)")
LABEL = re.compile(r"^\(([\w-]+)\)=$", flags=re.M)
NUMBER = re.compile(r"(?<![\w.])[−-]?\d+(?:[.,]\d+)*(?:e[−+-]?\d+)?(?![\w.])")


def test_two_setup_commands():
    commands = setup_commands()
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
    assert setup_commands()[1] in ci


def test_every_figure_is_committed_and_small():
    """Each image the README or a docs page shows exists under docs/ as a real PNG of at most 300 kB (the size a
    reader's page and the repository carry well), and the figures of the sections that promise them are there."""
    images = {(page.parent / image).resolve().relative_to(ROOT).as_posix()
              for page in doc_pages() for image in IMAGE.findall(page.read_text(encoding="utf-8"))}
    for required in ("docs/delta.png", "docs/identify/adams.png", "docs/identify/adams_rms.png",
                     "docs/calibration/heldout.png", "docs/calibration/parameters.png",
                     "docs/calibration/deflection.png", "docs/cycle/jerk.png"):
        assert required in images, required
    for image in images:
        path = ROOT / image
        assert path.is_file(), image
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", image
        assert 5_000 < path.stat().st_size <= 300_000, (image, path.stat().st_size)


def test_the_readme_fits_a_screen():
    """The front page stays short: at most 200 lines, the rest lives in the docs."""
    assert len(README.read_text(encoding="utf-8").splitlines()) <= 200


def test_the_readme_links_lead_to_docs_pages_that_exist():
    """Every relative link of the README names an existing file, and a ``page.md#label`` link a label
    ``(label)=`` of that page: a page moved or a section renamed breaks no front-page link."""
    links = [link for link in LINK.findall(README.read_text(encoding="utf-8")) if "://" not in link]
    assert sum(link.startswith("docs/") for link in links) >= 20
    for link in links:
        path, _, label = link.partition("#")
        target = ROOT / path
        assert target.is_file(), link
        if label:
            assert label in LABEL.findall(target.read_text(encoding="utf-8")), link


def test_the_readme_says_nothing_the_docs_do_not():
    """Every number of the README (a figure of the tour, a validated result, a time) is also on a docs page,
    where the tests that check it read it: the front page repeats the docs, it never is the only place."""
    readme = README.read_text(encoding="utf-8")
    # a generated table prints "-78.3 %", the prose "−78.3 %": the same number
    docs = " ".join(" ".join(page.read_text(encoding="utf-8").split()) for page in doc_pages()[1:]).replace("−", "-")
    numbers = set(NUMBER.findall(readme.replace("−", "-")))
    assert {"0.2905", "1e-12", "4.72e-6"} <= numbers  # the headline numbers are found
    missing = sorted(n for n in numbers if n not in docs)
    assert not missing, f"numbers of README.md that no docs page states: {missing}"
    pages = "\n".join(page.read_text(encoding="utf-8") for page in doc_pages()[1:])
    for block in re.findall(r"```(?:bash|text)\n(.*?)```", readme, flags=re.S):
        assert block in pages, block[:80]
    # the opening, what the package is (its description, feature list and the picture's caption), word for word
    flat = " ".join(pages.split())
    opening = readme.split("## Set-up: two commands", 1)[0]
    paragraphs = [" ".join(p.split()) for p in re.split(r"\n\s*\n", opening) if p.strip() and p[0] not in "#!"]
    assert len(paragraphs) >= 3
    for paragraph in paragraphs:
        assert paragraph in flat, paragraph[:80]
