"""What every figure of the package shares: pyplot on the Agg backend, and one colour per motor."""

from __future__ import annotations

from types import ModuleType

#: The colour of motor 1, 2, 3 in every figure (matplotlib's first three).
MOTOR_COLOURS = ("tab:blue", "tab:orange", "tab:green")


def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the Agg backend (selected before pyplot is first imported: no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
