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


def replay_error_figure(replays: dict[int, dict], path: str | Path) -> Path:
    """Platform tracking error of forward-dynamics replays over normalized time, log scale.

    Args:
        replays: trajectory number → {mass model → :class:`~delta_pin.replay.Replay`}.
    """
    plt = _pyplot()
    models = list(next(iter(replays.values())))
    fig, axes = plt.subplots(1, len(models), figsize=(4.2 * len(models), 4), sharey=True, squeeze=False)
    floor = 1e-16  # the error starts at exactly 0; keep it visible on a log axis
    for ax, mm in zip(axes[0], models):
        for n, by_model in replays.items():
            rp = by_model[mm]
            ax.semilogy(rp.t / rp.t[-1], np.maximum(rp.error, floor), label=f"trajectory {n}", linewidth=1.2)
        ax.set_title(f"{mm} model", fontsize=10)
        ax.set_xlabel("normalized time t/T [1]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("platform tracking error |p − p_ref| [m]")
    axes[0][-1].legend(fontsize=8, loc="best")
    fig.suptitle("Forward-dynamics replay of the computed torques")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
