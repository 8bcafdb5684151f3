"""A generated block of README.md between two marker comments, shared by the scripts that write one."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ReadmeBlock:
    """The text from ``begin`` to ``end`` (both included) in a README."""

    begin: str
    end: str

    def current(self, text: str) -> str:
        """The block as it stands in ``text``, markers included."""
        return self.begin + text.split(self.begin, 1)[1].split(self.end, 1)[0] + self.end

    def replace(self, text: str, block: str) -> str:
        """``text`` with its block replaced by ``block`` (markers included)."""
        if self.begin not in text or self.end not in text:
            raise SystemExit(f"README.md has no {self.begin} … {self.end} block")
        head, rest = text.split(self.begin, 1)
        return head + block + rest.split(self.end, 1)[1]
