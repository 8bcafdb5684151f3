"""Figures of closed-loop control runs: the controllers' platform errors and torques overlaid (Agg)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Protocol

import numpy as np

from .figure_style import pyplot as _pyplot

ERROR_FLOOR = 1e-9
"""[m] The lowest error drawn on the log axis (an exact start is 0)."""


class Trace(Protocol):
    """What a figure needs of a run (a :class:`~delta_pin.sim.sampled_loop.ControlRun` has it), SI."""

    @property
    def t(self) -> np.ndarray:
        """(K + 1,) tick times [s]."""
        ...

    @property
    def error(self) -> np.ndarray:
        """(K + 1,) platform error [m]."""
        ...

    @property
    def tau(self) -> np.ndarray:
        """(K, 3) applied torques [N·m]."""
        ...

    @property
    def saturated(self) -> np.ndarray:
        """(K, 3) True where the envelope clipped the command."""
        ...

    @property
    def duration(self) -> float:
        """When the reference ends [s]."""
        ...


def control_figure(runs: Mapping[str, Trace], path: str | Path, title: str = "") -> Path:
    """Platform error |p − p_ref| (log scale) and the applied torque of each motor against time, every controller
    overlaid; the envelope-clipped ticks marked, the reference's end dashed. Saved as PNG.

    Args:
        runs: controller name → its run (one reference).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for name, r in runs.items():
        line, = axes[0].semilogy(r.t, np.maximum(r.error, ERROR_FLOOR), label=name, linewidth=1.3)
        ticks = r.t[:-1]
        for k, ax in enumerate(axes[1:]):
            ax.step(ticks, r.tau[:, k], where="post", color=line.get_color(), linewidth=1.1, label=name)
            sat = r.saturated[:, k]
            if np.any(sat):
                ax.plot(ticks[sat], r.tau[sat, k], "x", color=line.get_color(), markersize=4,
                        label=f"{name}: clipped" if k == 0 else None)
    first = next(iter(runs.values()))
    for ax in axes:
        ax.axvline(first.duration, color="0.4", linestyle="--", linewidth=0.8)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("platform error [m]")
    axes[0].legend(loc="lower right", fontsize=8)
    for k, ax in enumerate(axes[1:]):
        ax.set_ylabel(f"τ{k + 1} applied [N·m]")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time t [s] (dashed: the reference ends)")
    fig.suptitle(title or "Closed-loop control")
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.06, top=0.94, hspace=0.15)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def control_error_grid(cases: Sequence[tuple[str, Mapping[str, Trace]]], path: str | Path, columns: int = 2,
                       title: str = "Closed-loop control: platform error") -> Path:
    """Platform error (log scale) of every controller, one panel per case (title, runs), ``columns`` per row."""
    plt = _pyplot()
    rows = max(1, -(-len(cases) // columns))
    fig, axes = plt.subplots(rows, columns, figsize=(5.2 * columns, 3.3 * rows), sharey=True, squeeze=False)
    for ax, (label, runs) in zip(axes.flat, cases, strict=False):
        for name, r in runs.items():
            ax.semilogy(r.t, np.maximum(r.error, ERROR_FLOOR), label=name, linewidth=1.2)
        ax.axvline(next(iter(runs.values())).duration, color="0.4", linestyle="--", linewidth=0.8)
        ax.set_title(label, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes.flat[len(cases):]:
        ax.set_visible(False)
    for row in axes:
        row[0].set_ylabel("|p − p_ref| [m]")
    for ax in axes[-1]:
        ax.set_xlabel("time t [s] (dashed: the reference ends)")
    axes.flat[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(title)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.92, hspace=0.35, wspace=0.08)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
