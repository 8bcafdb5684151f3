"""A generated block of a documentation page between two marker comments, shared by the scripts that write one.

Each block lives in one Markdown file (``README.md`` or a page under ``docs/``) between ``<!-- NAME:begin -->``
and ``<!-- NAME:end -->``; the script that generates it rewrites only that stretch, and its ``--check`` compares
the stretch with a fresh rendering.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class DocsBlock:
    """The text from ``begin`` to ``end`` (both included) in the page ``path``."""

    path: Path
    begin: str
    end: str

    @property
    def name(self) -> str:
        """The page as the repository names it, for messages."""
        return str(self.path.relative_to(ROOT)) if self.path.is_relative_to(ROOT) else str(self.path)

    def read(self) -> str:
        """The page's whole text."""
        return self.path.read_text(encoding="utf-8")

    def current(self, text: str | None = None) -> str:
        """The block as it stands in ``text`` (default: the page), markers included."""
        text = self.read() if text is None else text
        if self.begin not in text or self.end not in text:
            raise SystemExit(f"{self.name} has no {self.begin} … {self.end} block")
        return self.begin + text.split(self.begin, 1)[1].split(self.end, 1)[0] + self.end

    def replace(self, text: str, block: str) -> str:
        """``text`` with its block replaced by ``block`` (markers included)."""
        if self.begin not in text or self.end not in text:
            raise SystemExit(f"{self.name} has no {self.begin} … {self.end} block")
        head, rest = text.split(self.begin, 1)
        return head + block + rest.split(self.end, 1)[1]

    def is_fresh(self, block: str) -> bool:
        """Whether the page holds exactly ``block``."""
        return self.current() == block

    def write(self, block: str) -> None:
        """Put ``block`` in the page in place of the stored one."""
        self.path.write_text(self.replace(self.read(), block), encoding="utf-8")

    def update(self, block: str, check: bool, script: str) -> int:
        """A script's last step, as its exit code: with ``check``, 0 if the page holds ``block`` and 1 (saying which
        script refreshes it) if not; without, write ``block`` into the page and return 0."""
        if check:
            if not self.is_fresh(block):
                print(f"{self.name}'s {self.begin} block is stale; run python scripts/{script}", file=sys.stderr)
                return 1
            return 0
        self.write(block)
        return 0


def block_main(block: DocsBlock, render: Callable[[], str], doc: str | None, script: str,
               argv: list[str] | None = None) -> int:
    """The command line of a script that renders one block and nothing else: ``[--check]``; without it the fresh
    block is written into the page and printed."""
    parser = argparse.ArgumentParser(description=(doc or "").splitlines()[0])
    parser.add_argument("--check", action="store_true", help=f"only compare; exit 1 if {block.name} is stale")
    args = parser.parse_args(argv)
    text = render()
    code = block.update(text, args.check, script)
    if not args.check:
        print(text)
    return code
