"""The formats written for people and programs: numbers without ``-0``, JSON text, CSV tables at full precision."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._usage import UsageError

if TYPE_CHECKING:  # NumPy and the library are imported when a command runs, so that --help stays fast
    import numpy as np


def no_negative_zero(values: np.ndarray) -> np.ndarray:
    """``values`` with every −0.0 turned into 0.0 (x + 0.0 does exactly that, and nothing else)."""
    import numpy as np

    return np.asarray(values, dtype=float) + 0.0


def fixed(value: float, spec: str) -> str:
    """``format(value, spec)`` without a minus sign on a result that shows only zeros (``-0.000``)."""
    text = format(value, spec)
    if text.lstrip().startswith("-") and not any(c in "123456789" for c in text.split("e")[0]):
        text = text.replace("-", " " if text.startswith(" ") else "", 1)
    return text


def _clean(obj: Any) -> Any:
    if isinstance(obj, float):
        if not math.isfinite(obj):
            raise UsageError(f"internal error: a non-finite value {obj} in the output")  # never written silently
        return obj + 0.0
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def json_text(data: Any, *, indent: int | None = None) -> str:
    """``data`` as JSON text ending in a newline: no −0, no NaN or infinity (JSON has none)."""
    return json.dumps(_clean(data), indent=indent) + "\n"


def write_csv(path: Path, columns: Sequence[str], table: np.ndarray, *,
              progress: Callable[[int], None] | None = None, chunk: int = 20_000) -> None:
    """A CSV with a header row and ``table`` (N, len(columns)) at full precision (``%.17g``), no −0.

    Raises:
        UsageError: a non-finite value (never written silently).
    """
    import numpy as np

    table = np.asarray(table, dtype=float)
    if table.ndim != 2 or table.shape[1] != len(columns):
        raise ValueError(f"table of shape {table.shape} for {len(columns)} columns")  # a programming error
    if not np.all(np.isfinite(table)):
        raise UsageError("internal error: non-finite values in the result")
    with open(path, "w", encoding="utf-8", newline="\n") as file:
        file.write(",".join(columns) + "\n")
        for start in range(0, len(table), chunk):
            np.savetxt(file, no_negative_zero(table[start:start + chunk]), delimiter=",", fmt="%.17g")
            if progress is not None:
                progress(min(start + chunk, len(table)))

