"""The command-line reference (``docs/cli.md``, rendered by ``docs/_ext/cli_reference.py``) covers the parser: every
subcommand has its section and every option of it its entry, with what the parser says of it. The text is what the
directive parses, produced here without a Sphinx build."""

from __future__ import annotations

import argparse
import importlib.util
import re
from types import ModuleType

import pytest
from helpers import REPO_ROOT

from delta_pin.commands.parser import build_parser


def extension() -> ModuleType:
    spec = importlib.util.spec_from_file_location("cli_reference", REPO_ROOT / "docs" / "_ext" / "cli_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def parser() -> argparse.ArgumentParser:
    return build_parser()


@pytest.fixture(scope="module")
def text(parser) -> str:
    return extension().reference_rst(parser)


def subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return {name: sub for a in actions for name, sub in a.choices.items()}


def blocks(text: str) -> dict[str, str]:
    """The text of each program's block, from its ``.. program::`` line to the next one."""
    parts = re.split(r"^\.\. program:: (.+)$", text, flags=re.M)
    return {parts[k]: parts[k + 1] for k in range(1, len(parts), 2) if parts[k] != "None"}


def missing_from(text: str, parser: argparse.ArgumentParser) -> list[str]:
    """What the parser has and the reference lacks: a subcommand's section or program, one of its options, its
    usage line."""
    missing, found = [], blocks(text)
    for name, sub in subparsers(parser).items():
        program = f"{parser.prog} {name}"
        title = re.search(rf"^{re.escape(program)}\n[-~^\"']{{{len(program)}}}$", text, flags=re.M)
        if title is None or program not in found:
            missing.append(program)
            continue
        entries = re.findall(r"^\.\. option:: (.+)$", found[program], flags=re.M)
        names = {n.split()[0] for entry in entries for n in entry.split(", ")}
        for action in sub._actions:
            if action.help is argparse.SUPPRESS:
                continue
            wanted = action.option_strings or [action.metavar if isinstance(action.metavar, str) else action.dest]
            missing += [f"{program} {s}" for s in wanted if s not in names]
        if sub.format_usage().strip().removeprefix("usage: ").splitlines()[0] not in found[program]:
            missing.append(f"{program}: usage")
    return missing


def test_every_subcommand_and_option_is_in_the_reference(parser, text):
    assert len(subparsers(parser)) >= 16
    assert not missing_from(text, parser)
    # and nothing the parser does not have
    assert set(blocks(text)) == {parser.prog} | {f"{parser.prog} {name}" for name in subparsers(parser)}


def test_the_check_finds_a_missing_subcommand_and_a_missing_option(parser, text):
    # else the test before would pass on anything
    without_cycle = re.sub(r"^delta-pin cycle\n-+\n", "", text, flags=re.M)
    assert missing_from(without_cycle, parser) == ["delta-pin cycle"]
    without_jerk = text.replace(".. option:: --max-jerk M/S3", ".. option:: --jerk M/S3")
    assert {"delta-pin cycle --max-jerk", "delta-pin steps --max-jerk"} <= set(missing_from(without_jerk, parser))


def test_every_flag_of_each_help_is_in_its_section(parser, text):
    """Independent of how the extension walks the parser: the flags ``delta-pin SUBCOMMAND --help`` prints."""
    found = blocks(text)
    for name, sub in subparsers(parser).items():
        flags = set(re.findall(r"(?<![\w-])(--?[A-Za-z][\w-]*)", sub.format_help()))
        assert flags, name
        block = found[f"{parser.prog} {name}"]
        absent = sorted(f for f in flags if f not in block)
        assert not absent, (name, absent)


def test_what_the_parser_says_of_an_option_is_there(text):
    cycle = blocks(text)["delta-pin cycle"]
    entry = cycle.split(".. option:: --path {ph,corner}", 1)[1].split(".. option::", 1)[0]
    assert "choices :literal:`ph`, :literal:`corner`" in entry and "default :literal:`ph`" in entry
    assert r"\[m\]" in cycle.split(".. option:: --pick X Y Z", 1)[1].split(".. option::", 1)[0]  # the unit, from help
    torques = blocks(text)["delta-pin torques"]
    dt = torques.split(".. option:: --dt S", 1)[1].split(".. option::", 1)[0]
    assert "not with \\ :option:`--thesis-grid`\\ " in dt  # the mutually exclusive group
    output = torques.split(".. option:: -o OUT.csv, --output OUT.csv", 1)[1].split(".. option::", 1)[0]
    assert "required" in output
    assert "repeatable" in torques.split(".. option:: --set NAME=VALUE", 1)[1].split(".. option::", 1)[0]


def test_help_text_is_escaped_and_its_flags_are_links(text):
    ext = extension()
    assert ext.escape("a *b* `c` |x| _d_") == r"a \*b\* \`c\` \|x\| \_d\_"
    assert ext.prose("needs --payload and --nope", {"--payload"}) == \
        r"needs \ :option:`--payload`\  and \ :literal:`--nope`\ "
    assert ":option:`--objective`" in blocks(text)["delta-pin cycle"]  # --cycle-time's help names it


def test_the_usage_does_not_depend_on_the_terminal(parser, monkeypatch):
    ext = extension()
    monkeypatch.setenv("COLUMNS", "40")
    narrow = ext.reference_rst(parser)
    monkeypatch.setenv("COLUMNS", "200")
    assert ext.reference_rst(parser) == narrow
