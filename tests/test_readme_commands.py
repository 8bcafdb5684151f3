"""The README's command blocks run as written.

Every fenced ``bash`` block after the set-up section and every ``python`` block of the README runs
here, in a scratch working directory (and a scratch home, for ``~``): each ``delta-pin`` line
in-process through :func:`delta_pin.cli.main` (exit 0 asserted), each Python block with ``exec``.
Skipped, and why:

* the two set-up commands at the top (they install the package): CI runs them itself, and
  ``tests/test_readme.py`` checks that CI's test command is the README's;
* lines of other tools (``cd``, ``colcon``, ``ros2``), except ``mkdir -p DIR``, which makes the directory a
  later command writes in (every output's directory must exist): ROS 2 is not installable from PyPI, so the
  ROS tests read the package and the recordings with independent readers instead
  (``tests/export/test_ros2.py``, ``tests/export/test_recording.py``);
* the live viewer's lines in a Python block (``MeshcatServer``): it serves a browser until stopped;
  ``tests/viz/test_meshcat_server.py`` runs it on the loopback, ``tests/viz/test_scene.py`` with a fake clock.

Inline commands of the prose are covered where the README states a result: the cycle table
(``tests/cycle/test_readme.py``), the design study (``tests/design/test_readme.py``); the inline
cycle command that once failed without ``-o`` runs here too.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from delta_pin.cli import main

pytestmark = pytest.mark.readme

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
SETUP_SECTION_END = README.index("\n## ", README.index("python -m pytest"))
"""Where the set-up section (its two commands) ends: the blocks after it are examples."""

BLOCKS = [(README[:m.start()].count("\n") + 1, m.group(1), m.group(2))
          for m in re.finditer(r"```(\w*)\n(.*?)```", README, flags=re.S) if m.start() > SETUP_SECTION_END]
BASH = [(line, body) for line, lang, body in BLOCKS if lang in ("bash", "sh", "shell")]
PYTHON = [(line, body) for line, lang, body in BLOCKS if lang == "python"]
LIVE_VIEWER = re.compile(r"^with MeshcatServer\(\).*?(?=^\S|\Z)", flags=re.S | re.M)


def commands(body: str) -> list[list[str]]:
    """The ``delta-pin`` invocations of a bash block, comments stripped, continuation lines joined, and its
    ``mkdir -p`` lines (whole, ``["mkdir", "-p", DIR, ...]``)."""
    out = []
    for line in body.replace("\\\n", " ").splitlines():
        words = shlex.split(line, comments=True)
        if words[:1] == ["delta-pin"]:
            out.append(words[1:])
        elif words[:2] == ["mkdir", "-p"]:
            out.append(words)
    return out


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_readme_has_command_blocks():
    """The test below runs something: the README's example blocks are found."""
    assert sum(len(commands(body)) for _, body in BASH) >= 3 and len(PYTHON) >= 6


@pytest.mark.parametrize("line, body", BASH, ids=[f"README:{line}" for line, _ in BASH])
@pytest.mark.slow
def test_every_bash_block_runs_as_written(line, body, scratch, capsys):
    for argv in commands(body):
        argv = [str(Path(word).expanduser()) if word.startswith("~") else word for word in argv]
        if argv[:2] == ["mkdir", "-p"]:
            for directory in argv[2:]:
                Path(directory).mkdir(parents=True, exist_ok=True)
            continue
        code = main(argv)
        assert code == 0, (f"README line {line}: delta-pin {' '.join(argv)}", capsys.readouterr().err)


@pytest.mark.parametrize("line, body", PYTHON, ids=[f"README:{line}" for line, _ in PYTHON])
@pytest.mark.slow
def test_every_python_block_runs_as_written(line, body, scratch):
    code = LIVE_VIEWER.sub("", body)
    exec(compile(code, f"README.md:{line}", "exec"), {"__name__": "__readme__"})


def test_the_inline_cycle_command_runs_without_an_output_file(scratch, capsys):
    """``delta-pin cycle --pick … --place … --path P --payload M --json`` (the cycle table's command)."""
    template = re.search(r"`delta-pin (cycle --pick [^`]*--json)`", README)
    assert template is not None
    argv = shlex.split(template.group(1).replace("--path P", "--path ph").replace("--payload M", "--payload 0"))
    assert main(argv) == 0
    assert '"cycle_time_s"' in capsys.readouterr().out
    assert not list(scratch.glob("*.csv"))
