"""Matplotlib figures shared by the commands (Agg backend, no display needed)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..sim.replay import Tracking
from .figure_style import pyplot as _pyplot

if TYPE_CHECKING:
    from ..analysis.validate import TrajectoryResult


COINCIDE_RTOL = 1e-6
"""Two curves closer than this fraction of the panel's peak |τ| are drawn on top of each other: the
legend says so, so that a curve hidden under another is not taken for missing."""


def coincidences(t: np.ndarray | dict[str, np.ndarray], series: dict[str, np.ndarray],
                 rtol: float = COINCIDE_RTOL) -> dict[str, tuple[str, float]]:
    """Label → (the earlier label it coincides with, max |Δτ| [N·m]) for series on the same times
    that an earlier one covers to ``rtol`` of the peak |τ| of both."""
    out: dict[str, tuple[str, float]] = {}
    labels = list(series)
    for j, label in enumerate(labels):
        for earlier in labels[:j]:
            a, b = np.asarray(series[earlier]), np.asarray(series[label])
            ta = t[earlier] if isinstance(t, dict) else t
            tb = t[label] if isinstance(t, dict) else t
            if a.shape != b.shape or np.shape(ta) != np.shape(tb) or not np.array_equal(ta, tb):
                continue
            gap = float(np.max(np.abs(a - b), initial=0.0))
            if gap <= rtol * max(float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b), initial=0.0))):
                out[label] = (earlier, gap)
                break
    return out


def torque_figure(t: np.ndarray | dict[str, np.ndarray], series: dict[str, np.ndarray], path: str | Path,
                  title: str = "", styles: dict[str, dict[str, Any]] | None = None) -> Path:
    """Motor torques over time, one panel per motor, every series overlaid; saved in the format the
    path's extension names (PNG, SVG, PDF).

    A series that coincides with an earlier one (:func:`coincidences`) is labelled so in the legend
    ("Method A (= Pinocchio: max |Δτ| 3e-14 N·m)"): it is drawn, but under the other.

    Args:
        t: (N,) times [s], or a dict of per-series times when the series have different grids.
        series: label → (N, 3) torques [N·m].
        styles: optional label → matplotlib line keyword arguments.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    same = coincidences(t, series)
    for label, tau in series.items():
        tt = t[label] if isinstance(t, dict) else t
        style = {"linewidth": 1.4} | (styles or {}).get(label, {})
        shown = label if label not in same else f"{label} (= {same[label][0]}: max |Δτ| {same[label][1]:.1g} N·m)"
        for k, ax in enumerate(axes):
            ax.plot(tt, tau[:, k], label=shown, **style)
    for k, ax in enumerate(axes):
        ax.set_ylabel(f"τ{k + 1} [N·m]")
        ax.set_title(f"motor {k + 1}", fontsize=10, loc="left")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time t [s]")
    # A fixed legend place and fixed margins: "best" and tight_layout search the drawing and cost
    # more than the plot itself (the validation draws two dozen of these).
    axes[0].legend(loc="upper right", fontsize=9)
    if title:
        fig.suptitle(title)
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.07, top=0.92 if title else 0.96, hspace=0.28)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def replay_error_figure(replays: Mapping[int, Mapping[str, Tracking]], path: str | Path,
                        title: str = "Forward-dynamics replay of the computed torques") -> Path:
    """Platform tracking error of forward-dynamics replays over normalized time, log scale.

    Args:
        replays: trajectory number → {mass model → a :class:`~delta_pin.sim.replay.Tracking`}.
        title: the figure's title (say which engine replayed).
    """
    plt = _pyplot()
    models = list(next(iter(replays.values())))
    fig, axes = plt.subplots(1, len(models), figsize=(4.2 * len(models), 4), sharey=True, squeeze=False)
    floor = 1e-16  # the error starts at exactly 0; keep it visible on a log axis
    for ax, mm in zip(axes[0], models, strict=True):
        for n, by_model in replays.items():
            rp = by_model[mm]
            ax.semilogy(rp.t / rp.t[-1], np.maximum(rp.error, floor), label=f"trajectory {n}", linewidth=1.2)
        ax.set_title(f"{mm} model", fontsize=10)
        ax.set_xlabel("normalized time t/T [1]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("platform tracking error |p − p_ref| [m]")
    axes[0][-1].legend(fontsize=8, loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def growth_figure(results: Mapping[int, TrajectoryResult], path: str | Path) -> Path:
    """Open-loop replay errors of exponentially growing runs against exp(λt) of the linearized plant.

    Args:
        results: trajectory number → :class:`~delta_pin.analysis.validate.TrajectoryResult` (with stability,
            and MuJoCo replays when it ran).
    """
    plt = _pyplot()
    first = next(iter(results.values()))
    models = list(first.stability)
    fig, axes = plt.subplots(len(results), len(models), figsize=(4.2 * len(models), 3.6 * len(results)),
                             sharey=True, squeeze=False)
    floor = 1e-16
    for row, (n, r) in zip(axes, results.items(), strict=True):
        for ax, mm in zip(row, models, strict=True):
            runs: dict[str, Tracking] = {"Pinocchio": r.replays[mm]}
            if r.mujoco_replays:
                runs["MuJoCo"] = r.mujoco_replays[mm]
            for label, rp in runs.items():
                ax.semilogy(rp.t, np.maximum(rp.error, floor), label=f"{label} open loop", linewidth=1.2)
                # the linearized growth, anchored at the run's end error
                lam = r.stability[mm].linearized_rate
                window = rp.t >= rp.t[-1] - 1.0
                ax.semilogy(rp.t[window], rp.error[-1] * np.exp(lam * (rp.t[window] - rp.t[-1])), "k--",
                            linewidth=0.9, label="exp(λt), linearized" if label == "Pinocchio" else None)
            ax.set_title(f"trajectory {n}, {mm} (λ = {r.stability[mm].linearized_rate:.2f} 1/s)", fontsize=9)
            ax.set_xlabel("time t [s]")
            ax.grid(True, which="both", alpha=0.3)
        row[0].set_ylabel("|p − p_ref| [m]")
    axes[0][-1].legend(fontsize=8, loc="lower right")
    fig.suptitle("Open-loop growth of the replay error: fitted vs the linearized plant at the end state")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
