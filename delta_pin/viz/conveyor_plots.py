"""Figures of conveyor tracking: one planned conveyor cycle, and a belt-speed sweep (Agg)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .figure_style import MOTOR_COLOURS as _COLOURS
from .figure_style import pyplot as _pyplot

if TYPE_CHECKING:
    from ..cycle.conveyor.plan import ConveyorPlan
    from ..cycle.conveyor.sweep import BeltSweep




def conveyor_figure(plan: ConveyorPlan, path: str | Path) -> Path:
    """Four panels: the path from above with the belt, its reachable part and the pick window; the path from
    the side along the belt; the torques over the cycle; the platform's y velocity against the belt's, the grip
    stretch shaded. Saved in the format of ``path``'s extension."""
    plt = _pyplot()
    cycle, task = plan.cycle, plan.task
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    t = np.linspace(0.0, cycle.cycle_time, 2001)
    motion = cycle.evaluate(np.unique(np.concatenate([t, cycle.starts])))
    p = motion.p
    x_belt, z_belt = task.task.pick[0], task.task.pick[2]
    ax = axes[0, 0]
    ax.plot(1e3 * p[:, 0], 1e3 * p[:, 1], color="tab:blue", linewidth=1.4, label="platform path")
    ax.plot([1e3 * x_belt] * 2, 1e3 * np.array(plan.reach), color="0.3", linewidth=5, alpha=0.3,
            label="belt line, reachable part")
    ax.plot([1e3 * x_belt] * 2, 1e3 * np.array(plan.window), color="tab:green", linewidth=2.5, label="pick window")
    ax.plot(1e3 * x_belt, 1e3 * task.y0, "o", color="0.3", label=f"product at y₀ = {task.y0:g} m")
    ax.plot(1e3 * x_belt, 1e3 * plan.pick_y, "*", color="tab:red", markersize=12,
            label=f"pick at y = {plan.pick_y:.4f} m")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm] (belt along +y)")
    ax.set_title("from above", fontsize=10, loc="left")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)

    ax = axes[0, 1]
    ax.plot(1e3 * p[:, 1], 1e3 * p[:, 2], color="tab:blue", linewidth=1.4)
    ax.axhline(1e3 * z_belt, color="0.3", linewidth=1.0, alpha=0.5)
    ax.set_xlabel("y [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title("from the side (y–z)", fontsize=10, loc="left")
    ax.grid(True, alpha=0.3)

    q = cycle.quadrature
    ax = axes[1, 0]
    for k in range(3):
        ax.plot(q.t, q.tau[:, k], color=_COLOURS[k], label=f"τ{k + 1}")
    for t0 in cycle.starts[1:]:
        ax.axvline(t0, color="0.6", linewidth=0.8)
    ax.set_xlabel("time t [s] (0: the pick)")
    ax.set_ylabel("arm torque τ [N·m]")
    ax.set_title(f"torques ({cycle.cycle_time:.4g} s, {cycle.picks_per_min:.4g} picks/min)", fontsize=10, loc="left")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)

    ax = axes[1, 1]
    times = np.unique(np.concatenate([t, cycle.starts]))
    ax.plot(times, motion.v[:, 1], color="tab:blue", label="platform v_y")
    ax.axhline(task.belt_speed, color="tab:green", linestyle="--", label=f"pick belt {task.belt_speed:g} m/s")
    if task.place_belt_speed > 0.0:
        ax.axhline(task.place_belt_speed, color="tab:purple", linestyle=":",
                   label=f"place belt {task.place_belt_speed:g} m/s")
    for leg, t0 in zip(cycle.legs, cycle.starts, strict=True):
        if leg.name in ("grip", "release"):
            ax.axvspan(t0, t0 + leg.duration, color="tab:green", alpha=0.15)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("v_y [m/s]")
    ax.set_title("platform velocity along the belt (shaded: moving with a belt)", fontsize=10, loc="left")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f"Conveyor tracking — belt {task.belt_speed:g} m/s, grip {task.grip_time:g} s, "
                 f"motor: {cycle.motor.name}", fontsize=11)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def sweep_figure(sweep: BeltSweep, path: str | Path) -> Path:
    """Two panels against the belt speed: picks/min, and the pick window with the intercept's pick y, the highest
    belt speed marked (beyond it the belt carries the product out of the window before the robot reaches it)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    u = np.array([r.belt_speed for r in sweep.rows])
    ok = np.array([r.cycle_time is not None for r in sweep.rows])
    ppm = np.array([r.picks_per_min if r.picks_per_min is not None else np.nan for r in sweep.rows])
    ax = axes[0]
    ax.plot(u[ok], ppm[ok], "o-", color="tab:blue", label="picks/min = 60 / cycle time")
    if np.any(~ok):
        ax.plot(u[~ok], np.zeros(int((~ok).sum())), "x", color="tab:red", label="no intercept")
    ax.axvline(sweep.max_belt_speed, color="tab:red", linestyle="--",
               label=f"highest belt speed {sweep.max_belt_speed:.3f} m/s ({sweep.bound})")
    ax.set_xlabel("belt speed U [m/s]")
    ax.set_ylabel("picks/min")
    ax.set_title("throughput", fontsize=10, loc="left")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)

    ax = axes[1]
    lo = np.array([r.window[0] for r in sweep.rows])
    hi = np.array([r.window[1] for r in sweep.rows])
    ax.fill_between(u, lo, hi, color="tab:green", alpha=0.2, label="pick window")
    ax.plot(u, hi, color="tab:green", linewidth=1.0)
    pick = np.array([r.pick_y if r.pick_y is not None else np.nan for r in sweep.rows])
    ax.plot(u[ok], pick[ok], "o-", color="tab:blue", label="intercept: pick y")
    ax.axhline(sweep.reach[1], color="0.4", linestyle=":", label="end of the reachable belt line")
    missed = ("window missed beyond" if sweep.bound == "window"
              else "beyond: the motors cannot match the belt")
    ax.axvline(sweep.max_belt_speed, color="tab:red", linestyle="--", label=missed)
    ax.set_xlabel("belt speed U [m/s]")
    ax.set_ylabel("y along the belt [m]")
    ax.set_title("pick window and pick point", fontsize=10, loc="left")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle("Conveyor tracking against the belt speed", fontsize=11)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
