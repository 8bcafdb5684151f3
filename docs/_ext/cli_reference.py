"""The command-line reference, rendered from the argparse parser itself.

``.. cli-reference:: delta_pin.commands.parser:build_parser`` (inside an ``{eval-rst}`` block of a MyST page)
writes, for the program and then for every subcommand (a section each, labelled ``cli-<name>``): the summary,
the usage line, the description, and every option group with each option's invocation (flags and metavar),
help text (where the units and limits are stated), default, choices, and whether it is required, repeatable or
mutually exclusive with another. Options are Sphinx ``std:option`` objects of the program ``delta-pin <name>``, so
a page links one with ``{option}`delta-pin cycle --max-jerk``` and the search finds them.

Nothing is written by hand: what ``--help`` says is what the page says. The text is produced by
:func:`reference_rst` (reStructuredText, also what the tests read), and the directive parses it.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
from collections.abc import Iterator

HELP_WIDTH = 88
"""Columns of the usage lines: fixed, so the page does not depend on the terminal of whoever builds it."""

_FLAG = re.compile(r"(?<![\w-])(--?[A-Za-z][\w-]*)")
_PUNCTUATION = re.compile(r"([!-/:-@\[-`{-~])")  # every ASCII punctuation character


def load_parser(spec: str) -> argparse.ArgumentParser:
    """The parser ``module:function`` builds (``delta_pin.commands.parser:build_parser``)."""
    module, _, function = spec.partition(":")
    if not function:
        raise ValueError(f"cli-reference: expected 'module:function', got {spec!r}")
    parser = getattr(importlib.import_module(module), function)()
    if not isinstance(parser, argparse.ArgumentParser):
        raise TypeError(f"cli-reference: {spec} returned {type(parser).__name__}, not an ArgumentParser")
    return parser


def escape(text: str) -> str:
    """``text`` as reStructuredText that reads literally: every ASCII punctuation character escaped (no markup,
    no list or section syntax can start), whitespace kept."""
    return _PUNCTUATION.sub(r"\\\1", text)


def subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str | None, argparse.ArgumentParser]]:
    """``(name, summary, parser)`` of each subcommand of ``parser``, in ``--help`` order (none: empty)."""
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            summaries = {choice.dest: choice.help for choice in action._choices_actions}
            found += [(name, summaries.get(name), sub) for name, sub in action.choices.items()]
    return found


@contextlib.contextmanager
def _fixed_width() -> Iterator[None]:
    # argparse wraps to the terminal's width (COLUMNS): the reference must read the same on every machine
    saved = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(HELP_WIDTH + 2)
    try:
        yield
    finally:
        if saved is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = saved


def invocation(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    """``-o OUT.csv, --output OUT.csv`` or ``X``: how ``--help`` lists the action (argparse's own formatter)."""
    return parser._get_formatter()._format_action_invocation(action)


def help_text(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    """The action's help with argparse's ``%(default)s``-style fields filled in, on one line."""
    if not action.help:
        return ""
    return " ".join(parser._get_formatter()._expand_help(action).split())


def _value(value: object) -> str:
    if isinstance(value, (tuple, list)):
        return " ".join(str(v) for v in value)
    return str(value)


def _literal(text: str) -> str:
    # an inline literal that cannot be closed early by its content (a value holding ``)
    inner = text.replace("\\", "\\\\").replace("`", "\\`")
    return f":literal:`{inner}`"


def prose(text: str, options: set[str]) -> str:
    """``text`` as reStructuredText: literal, except that the flags it names become links to the options of the
    same program (``options``) or inline literals (so no flag's ``--`` is typeset as a dash)."""
    out = []
    for k, part in enumerate(_FLAG.split(text)):
        if k % 2 == 0:
            out.append(escape(part))
        else:
            link = f":option:`{part}`" if part in options else _literal(part)
            out.append(f"\\ {link}\\ ")  # escaped spaces: markup may touch any neighbour
    return "".join(out)


def _facts(action: argparse.Action, parser: argparse.ArgumentParser, options: set[str]) -> list[str]:
    """What the parser itself says of ``action`` besides its help: default, choices, required, repeatable, the
    options it excludes."""
    facts = []
    flag_like = isinstance(action, (argparse._StoreConstAction, argparse._CountAction, argparse._HelpAction,
                                    argparse._VersionAction))
    if not flag_like and action.default is not None and action.default is not argparse.SUPPRESS \
            and action.default != []:
        facts.append(f"default {_literal(_value(action.default))}")
    if action.choices is not None and not isinstance(action, argparse._SubParsersAction):
        facts.append("choices " + ", ".join(_literal(str(c)) for c in action.choices))
    if action.option_strings and action.required:
        facts.append("required")
    if isinstance(action, (argparse._AppendAction, argparse._AppendConstAction, argparse._CountAction)):
        facts.append("repeatable")
    for group in parser._mutually_exclusive_groups:
        if action in group._group_actions:
            others = [a for a in group._group_actions if a is not action]
            names = ", ".join(prose(a.option_strings[-1] if a.option_strings else invocation(parser, a), options)
                              for a in others)
            facts.append(f"not with {names}" + (" (one of them is required)" if group.required else ""))
    return facts


def _indent(text: str, by: str = "   ") -> str:
    return "\n".join(by + line if line else line for line in text.splitlines())


def _usage(parser: argparse.ArgumentParser) -> str:
    return parser.format_usage().strip().removeprefix("usage: ")


def _paragraphs(text: str | None, options: set[str]) -> list[str]:
    if not text:
        return []
    return [prose(" ".join(p.split()), options) for p in re.split(r"\n\s*\n", text.strip()) if p.strip()]


def program_rst(parser: argparse.ArgumentParser, program: str) -> str:
    """The usage, description and option groups of one (sub)command, ``program`` naming it (``delta-pin cycle``)."""
    options = {s for a in parser._actions for s in a.option_strings}
    lines = [f".. program:: {program}", "", ".. code-block:: text", "", _indent(f"usage: {_usage(parser)}"), ""]
    for paragraph in _paragraphs(parser.description, options):
        lines += [paragraph, ""]
    for group in parser._action_groups:
        actions = [a for a in group._group_actions
                   if a.help is not argparse.SUPPRESS and not isinstance(a, argparse._SubParsersAction)]
        if not actions:
            continue
        lines += [f".. rubric:: {escape(group.title or 'arguments')}", ""]
        for paragraph in _paragraphs(group.description, options):
            lines += [paragraph, ""]
        for action in actions:
            lines += [f".. option:: {invocation(parser, action)}", ""]
            if text := help_text(parser, action):
                lines += [_indent(prose(text, options)), ""]
            if facts := _facts(action, parser, options):
                lines += [_indent(".. container:: cli-facts"), "", _indent("; ".join(facts), "      "), ""]
    for paragraph in _paragraphs(parser.epilog, options):
        lines += [paragraph, ""]
    return "\n".join(lines)


_UNDERLINES = "-~^\"'"


def reference_rst(parser: argparse.ArgumentParser, level: int = 0) -> str:
    """The whole reference of ``parser`` as reStructuredText: the program, a table of its subcommands, then a
    section per subcommand (and per sub-subcommand, one level down), each labelled ``cli-<names joined by ->``."""
    with _fixed_width():
        return _reference(parser, parser.prog, level) + "\n.. program:: None\n"  # the page's later text: no program


def _label(prog: str) -> str:
    return "cli-" + "-".join(prog.split()[1:])


def _reference(parser: argparse.ArgumentParser, prog: str, level: int) -> str:
    parts = [program_rst(parser, prog)]
    subs = subcommands(parser)
    if subs:
        rows = [".. list-table::", "   :header-rows: 1", "   :widths: 20 80", "",
                "   * - command", "     - what it does"]
        for name, summary, _ in subs:
            rows += [f"   * - :ref:`{name} <{_label(f'{prog} {name}')}>`", f"     - {escape(summary or '')}"]
        parts.append("\n".join(rows) + "\n")
    for name, summary, sub in subs:
        title = f"{prog} {name}"
        section = [title, _UNDERLINES[level] * len(title), ""]
        if summary:
            section += [f"**{escape(summary)}**", ""]
        parts.append("\n".join(section) + "\n" + _reference(sub, title, level + 1))
    return "\n".join(parts)


def label(title: str) -> str:
    """The label of a subcommand's section: ``delta-pin cycle`` → ``cli-cycle`` (link with ``{ref}`cli-cycle```)."""
    return _label(title)


def setup(app):  # type: ignore[no-untyped-def]  # Sphinx's entry point
    from docutils import nodes
    from sphinx.util.docutils import SphinxDirective
    from sphinx.util.parsing import nested_parse_to_nodes

    class CliReference(SphinxDirective):
        """``.. cli-reference:: module:function``: the reference of the parser the function returns."""

        required_arguments = 1
        has_content = False

        def run(self) -> list[nodes.Node]:
            text = reference_rst(load_parser(self.arguments[0]))
            result = nested_parse_to_nodes(self.state, text, source=f"<cli-reference {self.arguments[0]}>")
            # each section's label, registered here: a target inside a section of an {eval-rst} block does not
            # reach the page's labels
            std = self.env.domains["std"]
            for node in result:
                for section in node.findall(nodes.section) if isinstance(node, nodes.Element) else ():
                    title = section[0].astext()
                    name = label(title)
                    if name not in section["ids"]:
                        section["ids"].insert(0, name)
                    std.anonlabels[name] = (self.env.docname, name)
                    std.labels[name] = (self.env.docname, name, title)
            return result

    app.add_directive("cli-reference", CliReference)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
