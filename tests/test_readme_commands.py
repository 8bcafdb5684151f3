"""The command blocks of the README and of every docs page run as written.

Every fenced ``bash`` block and every ``python`` block of ``README.md`` and of the pages ``docs/**/*.md`` runs
here, in a scratch working directory (and a scratch home, for ``~``): each ``delta-pin`` line in-process
through :func:`delta_pin.cli.main` (exit 0 asserted), each Python block with ``exec``. A ``console`` block
shows what its commands print: each ``$ delta-pin …`` line runs the same way and its stdout must equal the
lines under it, up to the next ``$`` line (trailing spaces ignored). A block whose text occurs on several pages
(the README's tour is also Getting started's) runs once, under its first page. Test ids name the page and the
block's first line (``docs/guide/cycles.md:120``). Skipped, and why:

* the two set-up commands (the section "Set-up: two commands" of the README and of Getting started): they
  install the package; CI runs them itself, and ``tests/test_readme.py`` checks that CI's test command is the
  README's;
* lines of other tools (``cd``, ``colcon``, ``ros2``, ``pip``, ``python -m sphinx``), except ``mkdir -p DIR``,
  which makes the directory a later command writes in (every output's directory must exist): ROS 2 is not
  installable from PyPI, so the ROS tests read the package and the recordings with independent readers instead
  (``tests/export/test_ros2.py``, ``tests/export/test_recording.py``);
* the live viewer's lines in a Python block (``MeshcatServer``): it serves a browser until stopped;
  ``tests/viz/test_meshcat_server.py`` runs it on the loopback, ``tests/viz/test_scene.py`` with a fake clock.

Inline commands of the prose are covered where a page states a result: the cycle table
(``tests/cycle/test_docs.py``), the design study (``tests/design/test_docs.py``); the inline cycle command
that once failed without ``-o`` runs here too.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from helpers import REPO_ROOT, doc_pages

from delta_pin.cli import main

pytestmark = pytest.mark.readme

SETUP = "## Set-up: two commands"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", flags=re.S | re.M)
LIVE_VIEWER = re.compile(r"^with MeshcatServer\(\).*?(?=^\S|\Z)", flags=re.S | re.M)


def setup_span(text: str) -> tuple[int, int]:
    """Where a page's set-up section (its two install commands) lies, or an empty span."""
    if SETUP not in text:
        return (0, 0)
    start = text.index(SETUP)
    end = text.find("\n## ", start + len(SETUP))
    return (start, len(text) if end < 0 else end)


def page_blocks() -> list[tuple[str, str, str]]:
    """(id, language, body) of every fenced block of the README and the docs pages outside a set-up section,
    each distinct (language, body) once, under the first page that shows it."""
    blocks, seen = [], set()
    for path in doc_pages():
        text = path.read_text(encoding="utf-8")
        name = str(path.relative_to(REPO_ROOT))
        lo, hi = setup_span(text)
        for m in FENCE.finditer(text):
            if lo <= m.start() < hi or (m.group(1), m.group(2)) in seen:
                continue
            seen.add((m.group(1), m.group(2)))
            blocks.append((f"{name}:{text[:m.start()].count(chr(10)) + 1}", m.group(1), m.group(2)))
    return blocks


BLOCKS = page_blocks()
BASH = [(where, body) for where, lang, body in BLOCKS if lang in ("bash", "sh", "shell")]
CONSOLE = [(where, body) for where, lang, body in BLOCKS if lang == "console"]
PYTHON = [(where, body) for where, lang, body in BLOCKS if lang == "python"]


def words_of(line: str) -> list[str] | None:
    """A shell line as the test runs it: a ``delta-pin`` invocation (its arguments), a ``mkdir -p`` line
    (whole), or None for another tool's line. Comments are stripped; ``~`` is the scratch home."""
    words = shlex.split(line, comments=True)
    if words[:1] == ["delta-pin"]:
        return [str(Path(w).expanduser()) if w.startswith("~") else w for w in words[1:]]
    if words[:2] == ["mkdir", "-p"]:
        return [str(Path(w).expanduser()) if w.startswith("~") else w for w in words]
    return None


def commands(body: str) -> list[list[str]]:
    """The ``delta-pin`` invocations and ``mkdir -p`` lines of a bash block, continuation lines joined."""
    return [words for line in body.replace("\\\n", " ").splitlines() if (words := words_of(line)) is not None]


def console_steps(body: str) -> list[tuple[list[str] | None, str]]:
    """(words or None, the output shown) of each ``$`` line of a console block."""
    steps: list[tuple[list[str] | None, list[str]]] = []
    for line in body.splitlines():
        if line.startswith("$ "):
            steps.append((words_of(line[2:]), []))
        else:
            assert steps, f"output before the first $ line: {line!r}"
            steps[-1][1].append(line.rstrip())
    return [(words, "\n".join(shown).rstrip()) for words, shown in steps]


def run(argv: list[str], where: str, capsys) -> str:
    """Run one line in the scratch directory; return what it printed on stdout."""
    if argv[:2] == ["mkdir", "-p"]:
        for directory in argv[2:]:
            Path(directory).mkdir(parents=True, exist_ok=True)
        return ""
    target = None
    if ">" in argv:  # ``delta-pin … > FILE``: what it prints goes to FILE, as the shell would put it
        argv, target = argv[:argv.index(">")], argv[argv.index(">") + 1:]
        assert len(target) == 1, f"{where}: one file after '>', got {target}"
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:  # what the parser answers itself (--help, completion SHELL) exits as argparse does
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 0, (f"{where}: delta-pin {' '.join(argv)}", err)
    if target is not None:
        Path(target[0]).write_text(out, encoding="utf-8")
        assert out, f"{where}: delta-pin {' '.join(argv)} printed nothing into {target[0]}"
        return ""
    return out


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_pages_have_command_blocks():
    """The tests below run something: the README's tour, the docs' example blocks and console blocks are found."""
    readme = [body for where, body in BASH if where.startswith("README.md:")]
    assert sum(len(commands(body)) for body in readme) >= 8
    assert sum(len(commands(body)) for _, body in BASH) >= 20 and len(PYTHON) >= 6 and len(CONSOLE) >= 3
    # most console blocks run delta-pin; one may hold only another tool's lines (an install line of a shell's rc)
    assert sum(any(words for words, _ in console_steps(body)) for _, body in CONSOLE) >= 3


def test_a_console_block_is_read_as_commands_and_their_output():
    steps = console_steps("$ delta-pin ik 0 0 -0.6\nencoder angles  \n$ cd x\n$ mkdir -p ~/a\n")
    assert steps[0] == (["ik", "0", "0", "-0.6"], "encoder angles")
    assert steps[1] == (None, "") and steps[2][0][:2] == ["mkdir", "-p"] and not steps[2][0][2].startswith("~")


@pytest.mark.parametrize("where, body", BASH, ids=[where for where, _ in BASH])
@pytest.mark.slow
def test_every_bash_block_runs_as_written(where, body, scratch, capsys):
    for argv in commands(body):
        run(argv, where, capsys)


@pytest.mark.parametrize("where, body", CONSOLE, ids=[where for where, _ in CONSOLE])
@pytest.mark.slow
def test_every_console_block_prints_what_it_shows(where, body, scratch, capsys):
    for argv, shown in console_steps(body):
        if argv is not None:
            printed = "\n".join(line.rstrip() for line in run(argv, where, capsys).splitlines()).rstrip()
            assert printed == shown, f"{where}: delta-pin {' '.join(argv)} printed\n{printed}"


@pytest.mark.parametrize("where, body", PYTHON, ids=[where for where, _ in PYTHON])
@pytest.mark.slow
def test_every_python_block_runs_as_written(where, body, scratch):
    code = LIVE_VIEWER.sub("", body)
    exec(compile(code, where, "exec"), {"__name__": "__docs__"})


def test_the_inline_cycle_command_runs_without_an_output_file(scratch, capsys):
    """``delta-pin cycle --pick … --place … --path P --payload M --json`` (the cycle table's command)."""
    text = "\n".join(path.read_text(encoding="utf-8") for path in doc_pages())
    template = re.search(r"`delta-pin (cycle --pick [^`]*--json)`", text)
    assert template is not None
    argv = shlex.split(template.group(1).replace("--path P", "--path ph").replace("--payload M", "--payload 0"))
    assert main(argv) == 0
    assert '"cycle_time_s"' in capsys.readouterr().out
    assert not list(scratch.glob("*.csv"))
