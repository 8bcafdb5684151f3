"""Matplotlib figures shared by the commands (Agg backend, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def torque_figure(t: np.ndarray, series: dict[str, np.ndarray], path: str | Path, title: str = "",
                  styles: dict[str, dict] | None = None) -> Path:
    """Motor torques over time, one panel per motor, every series overlaid; saved as PNG.

    Args:
        t: (N,) times [s], or a dict of per-series times when the series have different grids.
        series: label → (N, 3) torques [N·m].
        styles: optional label → matplotlib line keyword arguments.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for label, tau in series.items():
        tt = t[label] if isinstance(t, dict) else t
        style = {"linewidth": 1.4} | (styles or {}).get(label, {})
        for k, ax in enumerate(axes):
            ax.plot(tt, tau[:, k], label=label, **style)
    for k, ax in enumerate(axes):
        ax.set_ylabel(f"τ{k + 1} [N·m]")
        ax.set_title(f"motor {k + 1}", fontsize=10, loc="left")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time t [s]")
    axes[0].legend(loc="best", fontsize=9)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
