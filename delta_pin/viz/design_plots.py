"""Figures of a design study: the trials in the design variables, the objective's history, the Pareto front."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..design.search import StudyOutcome

LABELS = {"L1": "L1 [m]", "L2": "L2 [m]", "RA": "RA [m]", "gear_ratio": "gear ratio G [1]",
          "energy": "energy per cycle [J]", "time": "minimum cycle time [s]",
          "sustained": "sustained cycle time [s]"}


def design_figure(result: StudyOutcome, path: str | Path, *, grid: Sequence[dict[str, Any]] | None = None,
                  baseline: dict[str, Any] | None = None, title: str | None = None) -> None:
    """Write the study's figure to ``path`` (PNG, Agg).

    Panels: every pair of design variables (up to three pairs) with the trials coloured by energy
    (feasible) or drawn as grey crosses (infeasible), the best marked; the objective of each feasible
    trial against its number with the running best; for ``pareto`` (or whenever both metrics exist)
    energy against the minimum cycle time (the sustained one, when the study has it) with the front.

    Args:
        grid: rows (:meth:`DesignResult.row`) of a brute-force grid over the first two variables: its
            feasible region and energy are drawn under the trials of the first pair.
        baseline: a :meth:`DesignResult.summary`-like dict of the baseline robot, marked where it fits.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(result.variables)
    pairs = list(itertools.combinations(names, 2))[:3] or [(names[0], names[0])]
    n = len(pairs) + 2
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.2), squeeze=False)
    rows = [t.row for t in result.trials]
    feasible = [r for r in rows if r["feasible"]]
    best = result.best
    energy = np.array([r["energy_J"] for r in feasible], dtype=float)
    vmin, vmax = (float(energy.min()), float(energy.max())) if energy.size else (0.0, 1.0)
    scatter = None
    for k, (a, b) in enumerate(pairs):
        ax = axes[0, k]
        if k == 0 and grid:
            _grid_background(ax, grid, a, b, vmin, vmax)
        bad = [r for r in rows if not r["feasible"]]
        ax.scatter([r[a] for r in bad], [r[b] for r in bad], marker="x", s=14, c="0.6", lw=0.8, label="infeasible")
        scatter = ax.scatter([r[a] for r in feasible], [r[b] for r in feasible], c=energy, cmap="viridis", s=18,
                             vmin=vmin, vmax=vmax, edgecolors="k", linewidths=0.3, label="feasible")
        if best is not None:
            ax.scatter([best.row[a]], [best.row[b]], marker="*", s=220, c="red", edgecolors="k", zorder=5,
                       label="best")
        if baseline is not None and a in baseline and b in baseline:
            ax.scatter([baseline[a]], [baseline[b]], marker="s", s=60, facecolors="none", edgecolors="m", lw=1.5,
                       zorder=5, label="baseline")
        bounds = result.settings.get("bounds", {})
        if a in bounds and b in bounds:
            ax.set_xlim(*bounds[a])
            ax.set_ylim(*bounds[b])
        ax.set_xlabel(LABELS.get(a, a))
        ax.set_ylabel(LABELS.get(b, b))
        ax.set_title("trials" + (" over the brute-force grid" if k == 0 and grid else ""))
        if k == 0:
            ax.legend(fontsize=7, loc="best")
    if scatter is not None and feasible:
        fig.colorbar(scatter, ax=axes[0, len(pairs) - 1], label=LABELS["energy"])
    _history(axes[0, len(pairs)], result)
    _front(axes[0, len(pairs) + 1], result, baseline)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _grid_background(ax: Any, grid: Sequence[dict[str, Any]], a: str, b: str, vmin: float, vmax: float) -> None:
    """The grid's feasible cells coloured by energy, infeasible ones hatched grey."""
    xs = np.unique([float(r[a]) for r in grid])
    ys = np.unique([float(r[b]) for r in grid])
    z = np.full((len(ys), len(xs)), np.nan)
    bad = np.zeros_like(z, dtype=bool)
    for r in grid:
        i, j = np.searchsorted(ys, float(r[b])), np.searchsorted(xs, float(r[a]))
        if r["feasible"]:
            z[i, j] = float(r["energy_J"])
        else:
            bad[i, j] = True
    ax.pcolormesh(xs, ys, z, cmap="viridis", vmin=vmin, vmax=vmax, shading="nearest", alpha=0.55)
    ax.pcolormesh(xs, ys, np.where(bad, 1.0, np.nan), cmap="Greys", vmin=0.0, vmax=3.0, shading="nearest",
                  alpha=0.5)
    feasible = ~np.isnan(z)
    if feasible.any() and (~feasible).any():
        ax.contour(xs, ys, feasible.astype(float), levels=[0.5], colors="k", linewidths=1.0)


def _history(ax: Any, result: StudyOutcome) -> None:
    key = "energy" if result.objective == "pareto" else result.objective
    pts = [(t.number, t.value(key)) for t in result.trials if t.feasible]
    if pts:
        num, val = np.array(pts).T
        ax.plot(num, val, ".", ms=5, label="feasible trial")
        ax.step(num, np.minimum.accumulate(val), where="post", color="red", label="best so far")
    bad = [t.number for t in result.trials if not t.feasible]
    if bad and pts:
        ax.plot(bad, np.full(len(bad), np.nanmax([v for _, v in pts])), "x", color="0.6", ms=4, label="infeasible")
    ax.set_xlabel("trial")
    ax.set_ylabel(LABELS[key])
    ax.set_title(f"history ({len(result.trials)} trials, {len(result.feasible)} feasible)")
    ax.legend(fontsize=7)


def _front(ax: Any, result: StudyOutcome, baseline: dict[str, Any] | None) -> None:
    key = result.time_key  # the sustained cycle time when the study has it, else the minimum cycle time
    column = "sustained_cycle_time_s" if key == "sustained" else "cycle_time_s"
    feasible = result.feasible
    if feasible:
        ax.plot([t.value(key) for t in feasible], [t.value("energy") for t in feasible], ".", color="0.5", ms=5,
                label="feasible trial")
        front = result.front()
        ax.plot([t.value(key) for t in front], [t.value("energy") for t in front], "o-", color="C3", ms=4,
                label="Pareto front")
    if baseline is not None and baseline.get("feasible") and baseline.get(column) is not None:
        ax.plot([baseline[column]], [baseline["energy_J"]], "s", mfc="none", mec="m", ms=8, label="baseline")
    rate = result.settings.get("picks_per_min")
    if rate:
        ax.axvline(60.0 / float(rate), color="k", ls=":", lw=1.0, label=f"rate ({float(rate):g} picks/min)")
    ax.set_xlabel(LABELS[key])
    ax.set_ylabel(LABELS["energy"])
    ax.set_title("energy at the rate vs " + ("sustained" if key == "sustained" else "minimum") + " cycle time")
    if not math.isnan(ax.get_xlim()[0]):
        ax.legend(fontsize=7)
