"""The docs pages hold together: each is one titled page with its own labels, their links lead to pages, labels and
files that exist, the guide's index lists every guide page, and what a page states about the package's structure
(the exception tree) is the package's.

The Sphinx build (warnings as errors) checks links too; these run in a fraction of a second with the rest of the
suite, on every page of the repository, and name the page and the link.
"""

from __future__ import annotations

import itertools
import re

import pytest
from helpers import DOCS, REPO_ROOT, doc_pages

pytestmark = pytest.mark.readme

PAGES = doc_pages()[1:]  # the docs pages (the README's links: tests/test_readme.py)
LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)")
LABEL = re.compile(r"^\(([\w-]+)\)=$", flags=re.M)
FENCE = re.compile(r"^```.*?^```", flags=re.S | re.M)
HEADING = re.compile(r"^(#+) ", flags=re.M)


def prose(text: str) -> str:
    """A page without its fenced blocks (a ``#`` comment in a code block is no heading)."""
    return FENCE.sub("", text)


def name(path) -> str:
    return str(path.relative_to(REPO_ROOT))


def test_the_pages_are_found():
    names = {name(p) for p in PAGES}
    assert {"docs/getting-started.md", "docs/guide/index.md", "docs/concepts/errors.md", "docs/validation.md"} <= names


@pytest.mark.parametrize("page", PAGES, ids=name)
def test_a_page_has_one_title_and_no_skipped_heading_level(page):
    """One ``#`` title first, then no heading deeper than one level below the one before (MyST warns, and the
    -W build fails, otherwise)."""
    levels = [len(m.group(1)) for m in HEADING.finditer(prose(page.read_text(encoding="utf-8")))]
    assert levels[:1] == [1] and levels.count(1) == 1, (name(page), levels)
    assert all(b <= a + 1 for a, b in itertools.pairwise(levels)), (name(page), levels)


def test_every_label_is_defined_once():
    """Labels are global to the site: a label defined on two pages would make a link ambiguous."""
    seen: dict[str, str] = {}
    for page in PAGES:
        for label in LABEL.findall(page.read_text(encoding="utf-8")):
            assert label not in seen, f"({label})= on {seen[label]} and {name(page)}"
            seen[label] = name(page)


@pytest.mark.parametrize("page", PAGES, ids=name)
def test_every_link_leads_somewhere(page):
    """A relative link names an existing file (a page, a figure, a data file of the package); ``page.md#label``
    a label of that page, ``#label`` one of this page."""
    text = page.read_text(encoding="utf-8")
    for link in LINK.findall(prose(text)):
        if "://" in link or link.startswith("mailto:"):
            continue
        path, _, label = link.partition("#")
        target = (page.parent / path).resolve() if path else page
        if target.is_relative_to(DOCS / "tutorials"):  # the gallery the build makes of examples/: its sources
            stem = target.relative_to(DOCS / "tutorials").with_suffix("").as_posix()
            target = REPO_ROOT / "examples" / ("GALLERY_HEADER.rst" if stem == "index" else f"{stem}.py")
        assert target.is_file(), f"{name(page)}: {link}"
        if label:
            assert label in LABEL.findall(target.read_text(encoding="utf-8")), f"{name(page)}: {link}"


def test_the_guide_index_lists_every_guide_page():
    """Its toctree and its table name every page of docs/guide/, so a new page is not left out of the site."""
    index = (DOCS / "guide" / "index.md").read_text(encoding="utf-8")
    pages = sorted(p.stem for p in (DOCS / "guide").glob("*.md") if p.stem != "index")
    toctree = index.split("```{toctree}", 1)[1].split("```", 1)[0]
    assert sorted(line for line in toctree.splitlines() if line and not line.startswith(":")) == pages
    assert sorted(re.findall(r"^\| \[[^\]]+\]\(([\w-]+)\.md\)", index, flags=re.M)) == pages


def test_the_exception_tree_is_the_package_s():
    """The tree of docs/concepts/errors.md is the subclass tree of DeltaPinError, every public error class in
    it once."""
    import delta_pin.errors as errors

    text = (DOCS / "concepts" / "errors.md").read_text(encoding="utf-8")
    block = text.split("```text\nDeltaPinError\n", 1)[1].split("```", 1)[0]
    shown = {}
    for line in block.splitlines():  # "├── Name" is a child of the root, "│   └── Name" a grandchild
        shown[line.lstrip("│ ├└─").split()[0]] = (len(line) - len(line.lstrip("│ ├└─"))) // 4

    def tree(cls, depth):
        for sub in cls.__subclasses__():
            if sub.__module__ == errors.__name__ and not sub.__name__.startswith("_"):
                yield sub.__name__, depth
                yield from tree(sub, depth + 1)

    assert shown == dict(tree(errors.DeltaPinError, 1))


def test_the_performance_page_shows_the_stored_bench_run():
    """docs/performance.md's bench table is the rendering of the stored run (docs/performance/bench.json), not a
    table typed in: a figure edited on the page, or a stored run without its page, fails here."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_bench", REPO_ROOT / "scripts" / "docs_bench.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    block = script.render()
    assert "bare pin.rnea call (floor)" in block and "design: one evaluation" in block
    assert script.BLOCK.is_fresh(block), "run python scripts/docs_bench.py"
