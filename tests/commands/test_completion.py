"""``delta-pin completion``: the bash and zsh scripts name every subcommand, load in their shell, and complete."""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import REPO_ROOT, machine_tool

from delta_pin.cli import main
from delta_pin.commands.completion import SHELLS, script
from delta_pin.commands.parser import build_parser

PAGE = REPO_ROOT / "docs" / "shell-completion.md"


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def named_subcommands(text: str, shell: str) -> set[str]:
    """The subcommands a script offers after ``delta-pin``: bash's list, zsh's ``_describe`` table."""
    if shell == "bash":
        found = re.search(r"^_shtab_delta_pin_subparsers=\((.*)\)$", text, flags=re.M)
        assert found is not None
        return set(found.group(1).split())
    table = re.search(r"^_shtab_delta_pin_commands\(\) \{\n  local _commands=\(\n(.*?)\n  \)", text, flags=re.M | re.S)
    assert table is not None
    return {re.match(r"\s*([\w-]+):", line).group(1) for line in table.group(1).splitlines()}


@pytest.mark.parametrize("shell", SHELLS)
def test_the_script_names_every_subcommand(shell):
    """Against the parser's own list: a subcommand added to it completes, and none that is gone is offered."""
    assert named_subcommands(script(build_parser(), shell), shell) == set(subcommands(build_parser()))


def test_the_script_comes_from_the_parser():
    # else the test above would pass on a fixed list: a parser with one more subcommand, one more name
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    action.add_parser("extra-command", help="added by the test")
    for shell in SHELLS:
        assert "extra-command" in named_subcommands(script(parser, shell), shell)


@pytest.mark.parametrize("shell", SHELLS)
def test_the_command_prints_the_script_and_exits_0(shell, capsys):
    with pytest.raises(SystemExit) as info:  # printed by the parser, as --help is
        main(["completion", shell])
    assert info.value.code == 0
    out, err = capsys.readouterr()
    assert out == script(build_parser(), shell) and err == ""


@pytest.mark.parametrize("argv, fragment", [(["completion"], "the following arguments are required: SHELL"),
                                            (["completion", "fish"], "invalid choice: 'fish'"),
                                            (["completion", "--shell", "bash"], "unrecognized arguments: --shell"),
                                            (["completion", "bash", "zsh"], "unrecognized arguments: zsh")])
def test_a_bad_shell_is_refused_in_one_line(argv, fragment, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err, err


def test_path_arguments_complete_files_and_directories():
    text = script(build_parser(), "bash")
    assert "_shtab_delta_pin_urdf___params_COMPGEN=_shtab_compgen_files" in text
    assert "_shtab_delta_pin_validate___out_COMPGEN=_shtab_compgen_dirs" in text
    assert "_shtab_delta_pin_ros_package_pos_0_COMPGEN=_shtab_compgen_dirs" in text  # OUTDIR, a positional


# ---------------------------------------------------------------------------- in the shells themselves
def shell_env(tmp_path: Path) -> dict[str, str]:
    """An environment whose ``delta-pin`` is this checkout's command line, and whose home is ``tmp_path``."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    shim = bin_dir / "delta-pin"
    shim.write_text(f"#!/bin/sh\nexec {shlex.quote(sys.executable)} -m delta_pin \"$@\"\n")
    shim.chmod(0o755)
    home = tmp_path / "home"
    home.mkdir(exist_ok=True)
    return {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}", "HOME": str(home),
            "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO_ROOT), os.environ.get("PYTHONPATH")]))}


def bash(command: str, tmp_path: Path, cwd: Path | None = None) -> str:
    return subprocess.run(["bash", "--norc", "--noprofile", "-c", command], capture_output=True, text=True,
                          check=True, env=shell_env(tmp_path), cwd=cwd or tmp_path).stdout


COMPLETE = 'comp() { COMP_WORDS=("$@"); COMP_CWORD=$(( $# - 1 )); _shtab_delta_pin; echo "${COMPREPLY[*]}"; }; '
"""A bash function that completes its arguments' last word as the shell would (an empty last word: a new one)."""


@pytest.mark.skipif(shutil.which("bash") is None, reason="no bash on this machine")
def test_the_bash_script_loads_and_completes(tmp_path):
    assert bash("source <(delta-pin completion bash) && complete -p delta-pin", tmp_path).split()[-1] == "delta-pin"
    work = tmp_path / "work"
    (work / "outdir").mkdir(parents=True)
    (work / "robot.toml").write_text("")
    lines = bash("source <(delta-pin completion bash); " + COMPLETE
                 + "comp delta-pin cy; comp delta-pin urdf --mass-model ''; comp delta-pin urdf --params ro; "
                   "comp delta-pin validate --out ''; comp delta-pin completion ''; comp delta-pin --ver",
                 tmp_path, cwd=work).splitlines()
    assert lines == ["cycle", "lumped distributed adams", "robot.toml", "outdir", "bash zsh", "--version"]


def page_lines(shell: str) -> list[str]:
    """The commands of the page's ``console`` blocks under the heading that names ``shell``."""
    text = PAGE.read_text(encoding="utf-8")
    section = re.search(rf"^## {shell.capitalize()}\b(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    assert section is not None, f"{PAGE.name} has no '## {shell.capitalize()}' section"
    blocks = re.findall(r"```console\n(.*?)```", section.group(1), flags=re.S)
    return [line[2:] for block in blocks for line in block.splitlines() if line.startswith("$ ")]


@pytest.mark.skipif(shutil.which("bash") is None, reason="no bash on this machine")
def test_the_pages_bash_lines_install_the_completion(tmp_path):
    """Each way the page gives, run as written in a scratch home: a new shell then completes ``delta-pin``."""
    lines = page_lines("bash")
    assert len(lines) >= 2
    for line in lines:
        bash(line, tmp_path)
    home = Path(shell_env(tmp_path)["HOME"])
    startup = home / ".bashrc"
    installed = home / ".local/share/bash-completion/completions/delta-pin"
    assert startup.is_file() and installed.is_file()
    for loader in (f"source {startup}", f"source {installed}"):  # what an interactive shell and bash-completion do
        assert bash(f"{loader} && complete -p delta-pin", tmp_path).split()[-1] == "delta-pin"


def test_the_pages_zsh_lines_install_the_completion(tmp_path):
    """The page's install lines, then its ~/.zshrc lines: zsh's completion system maps delta-pin to the script.
    The test command installs zsh, so on CI a missing zsh fails here instead of skipping."""
    machine_tool(("zsh",), "apt-get install -y zsh")
    for line in page_lines("zsh"):
        subprocess.run(["zsh", "-f", "-c", line], check=True, env=shell_env(tmp_path), cwd=tmp_path)
    section = PAGE.read_text(encoding="utf-8").split("## Zsh", 1)[1]
    zshrc = re.search(r"```zsh\n(.*?)```", section, flags=re.S).group(1)
    check = zshrc.replace("compinit\n", "compinit -u\n") + "print -r -- $_comps[delta-pin]"  # -u: a scratch home
    out = subprocess.run(["zsh", "-f", "-c", check], capture_output=True, text=True, check=True,
                         env=shell_env(tmp_path), cwd=tmp_path).stdout
    assert out.strip() == "_delta-pin"
