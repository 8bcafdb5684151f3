"""What a subcommand module is: ``register(subparsers)`` adds its parser to :data:`Subparsers` and sets its
handler as ``func`` (``run(args) -> exit code``); :mod:`delta_pin.commands.parser` calls it for each. A subcommand
whose result is the parser's own output, as ``--help``'s is, sets ``parser_output(args) -> str`` instead
(``completion``: the parser prints it and exits 0, and no command runs)."""

from __future__ import annotations

import argparse
from typing import TypeAlias

Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"
"""What ``register(subparsers)`` of each subcommand module adds its parser to."""
