"""The API reference (``docs/api/``, its directives in ``docs/_ext/api_reference.py``) documents every public name
once: each name of ``delta_pin.__all__`` on one topic page, as ``delta_pin.<name>``; each subpackage's further
public names (its ``__all__``) on the subpackage's page, under its path. Read from the pages' sources and the
extension's functions, without a Sphinx build (which CI runs with warnings as errors)."""

from __future__ import annotations

import importlib
import importlib.util
import re
from types import ModuleType

import pytest
from helpers import REPO_ROOT

import delta_pin

API = REPO_ROOT / "docs" / "api"


def extension() -> ModuleType:
    spec = importlib.util.spec_from_file_location("api_reference", REPO_ROOT / "docs" / "_ext" / "api_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def listed_names() -> list[str]:
    """Every name the topic pages' ``api-names`` directives list, with repetitions."""
    names = []
    for page in sorted(API.glob("*.md")):
        for block in re.findall(r"^\.\. api-names::\n\n(.*?)^```", page.read_text(encoding="utf-8"), re.M | re.S):
            names += block.split()
    return names


def subpackage_pages() -> dict[str, str]:
    """``{subpackage: page}`` of the ``api-subpackage`` directives."""
    pages = {}
    for page in sorted((API / "subpackages").glob("*.md")):
        for name in re.findall(r"^\.\. api-subpackage:: (\S+)$", page.read_text(encoding="utf-8"), re.M):
            pages[name] = page.relative_to(API).with_suffix("").as_posix()
    return pages


def subpackages() -> list[str]:
    """Every subpackage of delta_pin but the command line's (its reference is the command-line page)."""
    found = []
    for init in sorted((REPO_ROOT / "delta_pin").rglob("__init__.py")):
        name = ".".join(init.parent.relative_to(REPO_ROOT).parts)
        if name != "delta_pin" and not name.startswith("delta_pin.commands"):
            found.append(name)
    return found


def test_every_public_name_is_on_one_topic_page():
    names = listed_names()
    twice = sorted({n for n in names if names.count(n) > 1})
    assert not twice, f"documented on two pages: {twice}"
    public = set(delta_pin.__all__)
    assert set(names) == public, f"missing: {sorted(public - set(names))}, not public: {sorted(set(names) - public)}"


def test_the_check_finds_a_missing_name(monkeypatch):
    # else the test before would pass on anything
    monkeypatch.setattr(delta_pin, "__all__", [*delta_pin.__all__, "not_documented"])
    with pytest.raises(AssertionError, match="not_documented"):
        test_every_public_name_is_on_one_topic_page()


def test_every_subpackage_has_its_page_in_the_api_index():
    pages = subpackage_pages()
    assert sorted(pages) == subpackages()
    index = (API / "index.md").read_text(encoding="utf-8")
    for page in pages.values():
        assert re.search(rf"^{re.escape(page)}$", index, re.M), f"{page} is in no toctree of docs/api/index.md"


def test_each_subpackage_name_is_documented_once():
    """A subpackage's public name is either delta_pin's own (the same object, documented as ``delta_pin.<name>``)
    or gets its entry on the subpackage's page: every name of its ``__all__`` in exactly one of the two."""
    ext = extension()
    for subpackage in subpackage_pages():
        shared, own = ext.split_subpackage(subpackage)
        names = list(getattr(importlib.import_module(subpackage), "__all__", ()))
        assert sorted(shared + own) == sorted(names), subpackage
        assert set(shared) <= set(delta_pin.__all__)
        body = ext.subpackage_rst(subpackage)
        for name in own:
            assert re.search(rf"^\.\. auto\w+:: {re.escape(subpackage)}\.{name}$", body, re.M), (subpackage, name)
        for name in shared:
            assert f":py:obj:`delta_pin.{name}`" in body
            assert f":: {subpackage}.{name}\n" not in body
    assert "PHQuintic" in extension().split_subpackage("delta_pin.cycle")[1]  # not exported by delta_pin itself


def test_entries_use_the_directive_of_what_they_document():
    ext = extension()
    body = ext.names_rst(["DeltaParams", "plan_cycle", "METHODS", "UnreachableError"])
    for line in (".. autoclass:: delta_pin.DeltaParams", ".. autofunction:: delta_pin.plan_cycle",
                 ".. autodata:: delta_pin.METHODS", ".. autoexception:: delta_pin.UnreachableError"):
        assert line in body
    with pytest.raises(ValueError, match=r"not in delta_pin\.__all__"):
        ext.names_rst(["kinematics"])


def test_docstring_notation_survives_restructuredtext():
    ext = extension()
    lines = ["the grip |a − g| ≤ F, ``|x|`` and :math:`|y|` stay"]
    ext.protect_bars(None, "function", "f", None, {}, lines)
    assert lines == [r"the grip \|a − g\| ≤ F, ``|x|`` and :math:`|y|` stay"]
    lines = ["Summary.", "", "Raises (naming the first sample):", "    UnreachableError: out of reach,",
             "        continued.", "    SingularConfigurationError: at a singularity.", "", "After."]
    ext.qualified_sections(None, "function", "f", None, {}, lines)
    assert lines == ["Summary.", "", ".. rubric:: Raises (naming the first sample)", "",
                     ":UnreachableError: out of reach,", "    continued.",
                     ":SingularConfigurationError: at a singularity.", "", "After."]
    assert ext.described_attributes(["Doc.", "", "Attributes:", "    p, v, a: (N, 3) states.",
                                     "    data: the thread's data.", "        more", "", "Text."]) == {"p", "v", "a",
                                                                                                   "data"}


def test_a_reference_by_the_defining_path_finds_the_public_object():
    ext = extension()
    assert ext.lookup("delta_pin.params.DeltaParams") is delta_pin.DeltaParams
    assert ext.lookup("delta_pin.cycle.timing.phase_plane.time_optimal") is delta_pin.time_optimal
    with pytest.raises(LookupError):
        ext.lookup("delta_pin.cycle.plan.plan_cycle")
    importlib.import_module("delta_pin.cycle")
    # a short name a docstring uses for a sibling module's object: the one object of that name below the package
    assert ext.defined_below("delta_pin.cycle", "PHQuintic") == "delta_pin.cycle.PHQuintic"
    assert ext.defined_below("delta_pin.cycle", "__doc__") is None  # a different one in every module: ambiguous
