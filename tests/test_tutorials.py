"""The tutorials, ``examples/plot_*.py``, read rather than run.

The documentation build runs every tutorial (sphinx-gallery; a tutorial that raises fails the build, and the
numbers and figures on its page are that run's). What a run does not catch is checked here, in the fast loop:

* the form sphinx-gallery and the site rely on: a module docstring that opens with the title and its ``=``
  underline, and a last cell "Where next" whose ``:doc:`` links name pages of the site;
* the library as users see it: a tutorial imports only public modules and names, and every ``delta_pin``
  name it uses through ``dp.`` is in ``delta_pin.__all__``;
* its words: every cross-reference to a ``delta_pin`` object names one that exists, and every
  ``delta-pin ...`` command quoted in its text is one the command line accepts (parsed, not run);
* the project's rules for examples: no machine's paths, and at least one robot read from a parameter file
  (the thesis robot must never be the only robot a journey shows).
"""

from __future__ import annotations

import ast
import contextlib
import importlib
import io
import re
import shlex
from pathlib import Path

import pytest
from helpers import REPO_ROOT

import delta_pin

TUTORIALS = sorted((REPO_ROOT / "examples").glob("plot_*.py"))
GUIDE = ("robot-model", "inverse-dynamics", "mujoco", "workspace", "cycles", "conveyor", "design", "control",
         "calibration", "identification", "viewer", "ros2")
PAGES = {"getting-started", "validation", "performance", "development", "reference-data", "cli", "api/index",
         "shell-completion", "guide/index", *(f"guide/{topic}" for topic in GUIDE),
         *(f"concepts/{c}" for c in ("conventions", "parameters", "mass-models", "motions", "errors"))}
"""The site's pages (the toctree of ``docs/index.md``), as a tutorial in ``docs/tutorials/`` links them."""
ROLE = re.compile(r":(func|class|meth|attr|data|mod):`(?:[^`<]*<)?~?([\w.]+)(?:\(\))?>?`")
COMMAND = re.compile(r"``(delta-pin [^`]+)``")


def text_of(path: Path) -> str:
    """The RST a reader sees: the module docstring and every comment line of the text cells, unwrapped."""
    source = path.read_text(encoding="utf-8")
    comments = [line.strip()[2:] for line in source.splitlines() if line.strip().startswith("# ")]
    return (ast.get_docstring(ast.parse(source), clean=True) or "") + "\n" + "\n".join(comments)


def cells(path: Path) -> list[str]:
    """The text cells (``# %%`` blocks), each its comment lines without the ``# ``."""
    blocks = path.read_text(encoding="utf-8").split("\n# %%\n")[1:]
    return ["\n".join(line[2:] for line in b.splitlines() if line.startswith("# ")) for b in blocks]


def test_there_are_the_four_journeys_of_this_part():
    names = [p.name for p in TUTORIALS]
    for number in ("01", "02", "03", "04"):
        assert sum(name.startswith(f"plot_{number}_") for name in names) == 1, names


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.name)
def test_a_tutorial_opens_with_its_title_and_ends_with_where_next(path):
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")), clean=True)
    assert doc, f"{path.name}: no module docstring"
    title, underline, *rest = doc.splitlines()
    assert title.strip() and underline == "=" * len(title), f"{path.name}: the title's underline: {underline!r}"
    assert any(line.strip() for line in rest), f"{path.name}: no introduction under the title"
    last = cells(path)[-1].splitlines()
    assert last[:2] == ["Where next", "----------"], f"{path.name}: the last cell is not 'Where next': {last[:2]}"
    links = re.findall(r":doc:`(?:[^`<]*<)?\.\./([\w/-]+)>?`", "\n".join(last))
    assert links, f"{path.name}: 'Where next' links nowhere"
    for target in re.findall(r":doc:`(?:[^`<]*<)?([^`>]+)>?`", text_of(path)):
        assert target.startswith("../") and target[3:] in PAGES, f"{path.name}: :doc:`{target}` is no page of the site"


def delta_pin_aliases(tree: ast.Module) -> set[str]:
    return {a.asname or a.name for node in ast.walk(tree) if isinstance(node, ast.Import)
            for a in node.names if a.name == "delta_pin"}


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.name)
def test_a_tutorial_uses_the_public_library_only(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "delta_pin":
            private = [part for part in node.module.split(".") if part.startswith("_")]
            private += [a.name for a in node.names if a.name.startswith("_")]
            assert not private, f"{path.name}:{node.lineno}: imports private {private}"
    aliases = delta_pin_aliases(tree)
    assert aliases, f"{path.name}: does not import delta_pin"
    used = {node.attr for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases}
    unknown = sorted(used - set(delta_pin.__all__))
    assert not unknown, f"{path.name}: not in delta_pin.__all__: {unknown}"


def resolve(dotted: str) -> object:
    """The object a cross-reference ``delta_pin.a.b.c`` names: the longest importable module, then attributes."""
    parts = dotted.split(".")
    for split in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:split]))
        except ImportError:
            continue
        for attr in parts[split:]:
            obj = getattr(obj, attr)  # AttributeError: the reference names nothing
        return obj
    raise ImportError(dotted)


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.name)
def test_a_tutorials_cross_references_name_what_exists(path):
    references = [target for _, target in ROLE.findall(text_of(path))]
    assert references, f"{path.name}: links no API object"
    for target in references:
        assert target.startswith("delta_pin."), f"{path.name}: {target} is not a delta_pin object"
        try:
            resolve(target)
        except (ImportError, AttributeError) as exc:
            raise AssertionError(f"{path.name}: the reference {target} names nothing ({exc})") from None


def accepted(argv: list[str]) -> bool:
    """Whether the command line's parser takes ``argv`` (parsed only; nothing runs)."""
    from delta_pin.commands.parser import build_parser

    try:
        with contextlib.redirect_stdout(io.StringIO()):
            build_parser().parse_args(argv)
    except SystemExit as exc:  # --help exits 0; argparse's refusal exits 2
        return exc.code == 0
    except Exception:  # the command line's own usage error: refused
        return False
    return True


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.name)
def test_the_commands_a_tutorial_quotes_are_accepted(path):
    commands = COMMAND.findall(re.sub(r"\s+", " ", text_of(path)))
    assert commands, f"{path.name}: quotes no shell equivalent"
    for command in commands:
        argv = shlex.split(command)[1:]
        # a bare ``delta-pin NAME`` names a subcommand; a command with options must parse as written
        assert accepted([*argv, "--help"] if len(argv) == 1 else argv), f"{path.name}: refused: {command!r}"


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.name)
def test_a_tutorial_names_no_machine_and_models_a_robot_from_a_file(path):
    source = path.read_text(encoding="utf-8")
    paths = re.findall(r"""["'](/(?:tmp|work|home|Users)/[^"']*)""", source)
    assert not paths, f"{path.name}: machine-specific paths {paths}; write under tempfile.TemporaryDirectory()"
    assert "DeltaParams.from_toml(" in source, f"{path.name}: no robot read from a parameter file"
