"""The resource budget: what a command may spend (samples evaluated, memory of its arrays), checked against an
estimate before anything large is allocated (``--max-samples N``, ``--max-memory-gb G``)."""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

from ._usage import UsageError

DEFAULT_MAX_SAMPLES = 10_000_000
"""Default ``--max-samples``: what a command may evaluate (trajectory samples, grid points, cells, …)."""

DEFAULT_MAX_MEMORY_GB = 4.0
"""Default ``--max-memory-gb``: the memory a command's arrays may take, by its estimate [GB = 1e9 bytes]."""


def _budget_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number ≥ 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number ≥ 1, got {value}")
    return value


def _budget_gb(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of GB > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite number of GB > 0, got {text!r}")
    return value


def add_budget_options(parser: argparse.ArgumentParser) -> None:
    """``--max-samples N`` and ``--max-memory-gb G``: the budget :meth:`Budget.from_args` reads."""
    group = parser.add_argument_group("resource budget (checked against an estimate before computing)")
    group.add_argument("--max-samples", type=_budget_count, default=DEFAULT_MAX_SAMPLES, metavar="N",
                       help=f"refuse to evaluate more samples than this (default {DEFAULT_MAX_SAMPLES:,})")
    group.add_argument("--max-memory-gb", type=_budget_gb, default=DEFAULT_MAX_MEMORY_GB, metavar="G",
                       help=f"refuse to need more memory than this, in GB (default {DEFAULT_MAX_MEMORY_GB:g})")


@dataclass(frozen=True)
class Budget:
    """What a command may spend: samples evaluated and memory [bytes] of its arrays."""

    max_samples: int = DEFAULT_MAX_SAMPLES
    max_memory_gb: float = DEFAULT_MAX_MEMORY_GB

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> Budget:
        return cls(args.max_samples, args.max_memory_gb)

    def check(self, what: str, *, samples: float = 0.0, memory_bytes: float = 0.0, advice: str = "") -> None:
        """Refuse unless the estimate fits the budget.

        Args:
            what: what is estimated, e.g. ``"the trajectory (dt = 1e-07 s)"``.
            samples, memory_bytes: the estimate (may be huge or infinite: it is never allocated).
            advice: what else would bring it down, e.g. ``"a larger --dt"``.

        Raises:
            UsageError: naming the estimate, the budget and the option that raises it.
        """
        other = f", or {advice}" if advice else ""
        if not samples <= self.max_samples:  # NaN and inf refuse too
            raise UsageError(f"{what} needs {_about(samples)} samples, more than the budget of "
                             f"{self.max_samples:,} (raise it with --max-samples N{other})")
        gb = memory_bytes / 1e9
        if not gb <= self.max_memory_gb:
            raise UsageError(f"{what} needs {_about(gb)} GB of memory, more than the budget of "
                             f"{self.max_memory_gb:g} GB (raise it with --max-memory-gb G{other})")


def _about(value: float) -> str:
    """``about 1.2e+09``, or ``more than 1e+308`` for an estimate too large for a float."""
    return f"about {value:.3g}" if math.isfinite(value) else "more than 1e+308"
