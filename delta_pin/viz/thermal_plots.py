"""Figures of the sustained rate: the windings' temperature at the sustained and the peak-limited rate, and the
datasheet-style payload sweep (Agg)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .figure_style import MOTOR_COLOURS as _COLOURS
from .figure_style import pyplot as _pyplot

if TYPE_CHECKING:
    from ..cycle.sustained import PayloadRow, SustainedRate
    from ..cycle.thermal import ThermalState

#: Periods drawn of the periodic state.
PERIODS_SHOWN = 3
#: The warm-up is drawn to this many thermal time constants (99.3 % of the way at 5).
WARM_UP_TIME_CONSTANTS = 5.0


def _repeat(state: ThermalState, periods: int) -> tuple[np.ndarray, np.ndarray]:
    """The periodic state's curve over ``periods`` periods: times [s] and temperatures (…, 3) [°C]."""
    assert state.temp_c is not None
    t = np.concatenate([state.t[:-1] + k * state.period_s for k in range(periods)] + [[periods * state.period_s]])
    temp = np.concatenate([state.temp_c[:-1]] * periods + [state.temp_c[-1:]])
    return t, temp


def sustained_figure(rate: SustainedRate, path: str | Path) -> Path:
    """Winding model: the periodic temperature over a few periods (sustained solid, peak-limited dashed) with the
    limit, and the warm-up from the ambient over minutes to the periodic state. RMS rule: RMS/continuous per
    motor at both rates. Saved in the format of ``path``'s extension."""
    plt = _pyplot()
    th, peak = rate.thermal, rate.peak_thermal
    title = (f"sustained {rate.picks_per_min:.1f} picks/min ({rate.cycle_time_s:.4f} s) vs peak-limited "
             f"{rate.peak_picks_per_min:.1f} ({rate.peak_cycle_time_s:.4f} s); binding: {rate.binding_limit} of "
             f"motor {rate.binding_motor}")
    if th.model != "winding":
        fig, ax = plt.subplots(figsize=(7, 4.5))
        x = np.arange(3)
        ax.bar(x - 0.2, th.usage, 0.4, label="sustained", color="tab:blue")
        if peak is not None:
            ax.bar(x + 0.2, peak.usage, 0.4, label="peak-limited", color="tab:red", alpha=0.7)
        ax.axhline(1.0, color="k", linewidth=1.0, linestyle="--", label="continuous rating")
        ax.set_xticks(x, [f"motor {k + 1}" for k in range(3)])
        ax.set_ylabel("RMS torque / continuous torque")
        ax.legend(fontsize=8)
        ax.set_title(title, fontsize=9, loc="left")
    else:
        fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
        ax = axes[0]
        # the ripple is a fraction of a kelvin to a few kelvin over tens of kelvin of rise: drawn about each
        # motor's peak, so that the shape shows and the peak (the limit's figure) is the zero line
        t, temp = _repeat(th, PERIODS_SHOWN)
        assert th.peak_temp_c is not None
        for k in range(3):
            ax.plot(t, temp[:, k] - th.peak_temp_c[k], color=_COLOURS[k], linewidth=1.4,
                    label=f"motor {k + 1}: peak {th.peak_temp_c[k]:.2f} °C")
        ax.set_xlabel(f"time [s] ({PERIODS_SHOWN} periods of the periodic state at the sustained rate)")
        ax.set_ylabel("winding temperature − its peak [K]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, title=f"limit {th.max_temp_c:g} °C", title_fontsize=8)
        ax.set_title(title, fontsize=9, loc="left")
        ax = axes[1]
        assert rate.cycle.motor.thermal_time_constant is not None
        horizon = WARM_UP_TIME_CONSTANTS * rate.cycle.motor.thermal_time_constant
        for state, style, name in ((th, "-", "sustained"), (peak, "--", "peak-limited")):
            if state is None or state.monodromy is None:
                continue
            periods = int(np.ceil(horizon / state.period_s))
            warm = state.warm_up(periods)
            minutes = np.arange(periods + 1) * state.period_s / 60.0
            for k in range(3):
                ax.plot(minutes, warm[:, k], color=_COLOURS[k], linestyle=style, linewidth=1.2,
                        label=f"motor {k + 1}, {name}")
        if peak is None:
            ax.text(0.02, 0.95, "peak-limited rate: thermal runaway (no steady state)", transform=ax.transAxes,
                    fontsize=8, va="top", color="tab:red")
        ax.axhline(th.max_temp_c, color="k", linewidth=1.0, linestyle=":", label=f"limit {th.max_temp_c:g} °C")
        ax.set_xlabel("minutes from a cold start (temperature at each period's start)")
        ax.set_ylabel("winding temperature [°C]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def payload_sweep_figure(rows: list[PayloadRow], path: str | Path) -> Path:
    """Picks/min against the payload: the peak-limited and the sustained rate, each sustained point marked by what
    binds it. Saved in the format of ``path``'s extension."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    m = np.array([r.payload_kg for r in rows])
    ax.plot(m, [r.rate.peak_picks_per_min for r in rows], "o--", color="tab:red", label="peak-limited")
    ax.plot(m, [r.rate.picks_per_min for r in rows], "-", color="tab:blue", label="sustained")
    markers = {"torque envelope": "s", "winding temperature": "o", "rms torque": "^"}
    for limit, marker in markers.items():
        pick = [r for r in rows if r.rate.binding_limit == limit]
        if pick:
            ax.plot([r.payload_kg for r in pick], [r.rate.picks_per_min for r in pick], marker, color="tab:blue",
                    linestyle="none", label=f"sustained, bound by the {limit}")
    ax.set_xlabel("payload [kg]")
    ax.set_ylabel("picks per minute")
    dwell = rows[0].rate.dwell_s if rows else 0.0
    ax.set_title(f"{rows[0].rate.cycle.motor.name if rows else ''}: the rate against the payload"
                 + (f" (dwell {dwell:g} s)" if dwell else ""), fontsize=9, loc="left")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
