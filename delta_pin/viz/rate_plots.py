"""Panels of a rate-limited cycle against its bang-bang plan: torques and platform jerk over time (Agg)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..cycle.timing.rates import resampled_rates
from .figure_style import MOTOR_COLOURS as _COLOURS

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..cycle.solution import Cycle


#: Instants per grid interval drawn (both ends: an interval's end and the next one's start show a jump).
_FRACTIONS = np.linspace(0.0, 1.0, 5)


def _series(cycle: Cycle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (M,) [s], torques (M, 3) [N·m] and jerk norms (M,) [m/s³] of every leg, each grid interval's
    samples followed by a NaN row so that a line breaks between intervals (a bang-bang plan's jumps)."""
    ts, taus, jerks = [], [], []
    for leg, t0 in zip(cycle.legs, cycle.starts, strict=True):
        r = resampled_rates(leg.params, leg.path, leg.law, cycle.mass_model, _FRACTIONS)
        t = t0 + leg.law.t[r["interval"]] + r["t_local"]
        k = _FRACTIONS.size
        gap = np.full((len(t) // k, 1), np.nan)
        ts.append(np.hstack([t.reshape(-1, k), gap]).ravel())
        jerks.append(np.hstack([r["jerk"].reshape(-1, k), gap]).ravel())
        taus.append(np.stack([np.hstack([r["tau"][:, j].reshape(-1, k), gap]).ravel() for j in range(3)], axis=1))
    return np.concatenate(ts), np.concatenate(taus), np.concatenate(jerks)


def draw_rates(ax_tau: Axes, ax_jerk: Axes, cycle: Cycle) -> None:
    """Torques and |d³p/dt³| over time of ``cycle`` (rate-limited, with ``cycle.bang_bang``) and its bang-bang
    plan. The bang-bang jerk is drawn between its switches only: at each it is unbounded."""
    bang = cycle.bang_bang
    if bang is None:
        return
    runs: tuple[tuple[Cycle, dict[str, Any], str], ...] = ((bang, {"linewidth": 0.7, "alpha": 0.5}, "bang-bang"),
                                                              (cycle, {"linewidth": 1.4}, "rate-limited"))
    for c, style, label in runs:
        t, tau, jerk = _series(c)
        for k in range(3):
            ax_tau.plot(t, tau[:, k], color=_COLOURS[k], label=f"τ{k + 1} {label}", **style)
        ax_jerk.plot(t, jerk, color="tab:red" if c is cycle else "0.4",
                     label=f"{label} ({c.cycle_time:.4g} s)" + (", unbounded at its switches" if c is bang else ""),
                     **style)
    if cycle.max_jerk is not None:
        ax_jerk.axhline(cycle.max_jerk, color="tab:red", linestyle="--", linewidth=0.8,
                        label=f"limit {cycle.max_jerk:.4g} m/s³")
    ax_jerk.set_yscale("log")
    top = max(float(np.nanmax(_series(cycle)[2])), cycle.max_jerk or 0.0)
    ax_jerk.set_ylim(top * 1e-3, None)  # at rest the jerk falls to 0: three decades below the top show the shape
    ax_jerk.set_xlabel("time t [s]")
    ax_jerk.set_ylabel("platform jerk |d³p/dt³| [m/s³]")
    ax_jerk.set_title("platform jerk: bang-bang vs rate-limited", fontsize=10, loc="left")
    ax_jerk.grid(True, alpha=0.3)
    ax_jerk.legend(fontsize=7, loc="lower right")
    ax_tau.set_xlabel("time t [s]")
    ax_tau.set_ylabel("arm torque τ [N·m]")
    rate = "" if cycle.max_torque_rate is None else f" (|dτ/dt| ≤ {cycle.max_torque_rate:.4g} N·m/s)"
    ax_tau.set_title(f"torques: bang-bang vs rate-limited{rate}", fontsize=10, loc="left")
    ax_tau.grid(True, alpha=0.3)
    ax_tau.legend(fontsize=6, loc="upper right", ncol=2)
