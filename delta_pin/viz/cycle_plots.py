"""Figures of a pick-and-place cycle: torque–speed plane, torques over time, path, Pareto front (Agg)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..motor import MotorParams
from .figure_style import MOTOR_COLOURS as _COLOURS
from .figure_style import pyplot as _pyplot

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..cycle.path import PlanarPath
    from ..cycle.planner import ParetoPoint
    from ..cycle.solution import Cycle



# motors 1 and 3 mirror each other on a cycle symmetric about the y–z plane: distinct styles keep both visible
_STYLES = ({"linewidth": 2.2}, {"linewidth": 1.1}, {"linewidth": 1.1, "linestyle": "--"})


def envelope_polygon(motor: MotorParams) -> tuple[np.ndarray, np.ndarray]:
    """The four-quadrant envelope at the arm as a closed polygon (θ̇ [rad/s], τ [N·m]): the line
    |τ| ≤ T(1 − |θ̇|/Ω), or the catalogue curve mirrored into the four quadrants."""
    if motor.torque_speed is None:
        t, w = motor.joint_peak_torque, motor.joint_no_load_speed
        return np.array([w, 0.0, -w, 0.0, w]), np.array([0.0, t, 0.0, -t, 0.0])
    return _mirrored(motor.joint_torque_speed)


def _mirrored(curve: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A (speed, torque) curve from speed 0 (M, 2) mirrored into a closed four-quadrant polygon."""
    w, t = curve[:, 0], curve[:, 1]
    end = np.array([w[-1]]), np.array([0.0])
    xs = np.concatenate([end[0], w[::-1], -w[1:], -end[0], -w[::-1], w[1:], end[0]])
    ys = np.concatenate([end[1], t[::-1], t[1:], end[1], -t[::-1], -t[1:], end[1]])
    return xs, ys


def draw_torque_speed(ax: Axes, motor: MotorParams, theta_dot: np.ndarray, tau: np.ndarray,
                      rms: np.ndarray | None = None) -> None:
    """The torque–speed plane: envelope, continuous rating, each motor's (θ̇, τ) path and RMS torque.

    Args:
        theta_dot: (N, 3) arm speeds [rad/s]; tau: (N, 3) arm torques [N·m]; rms: (3,) RMS torques [N·m].
    """
    w, t = envelope_polygon(motor)
    ax.fill(w, t, color="0.92", zorder=0)
    ax.plot(w, t, color="k", linewidth=1.2,
            label="envelope (peak → no-load)" if motor.torque_speed is None else
            ("pull-out curve" if motor.kind == "stepper" else "envelope (catalogue curve)"))
    if motor.continuous_torque_speed is None:
        cont = motor.joint_continuous_torque
        ax.axhline(cont, color="0.4", linestyle="--", linewidth=1.0, label=f"continuous rating ±{cont:.4g} N·m")
        ax.axhline(-cont, color="0.4", linestyle="--", linewidth=1.0)
    else:
        cw, ct = _mirrored(motor.joint_continuous_torque_speed)
        ax.plot(cw, ct, color="0.4", linestyle="--", linewidth=1.0, label="continuous rating (curve)")
    if motor.kind == "stepper":
        sw, st = _mirrored(motor.joint_torque_speed * np.array([1.0, motor.pull_out_safety]))
        ax.plot(sw, st, color="tab:red", linestyle="-.", linewidth=1.0,
                label=f"{motor.pull_out_safety:g} × pull-out: steps may be lost beyond")
    for k in range(3):
        ax.plot(theta_dot[:, k], tau[:, k], color=_COLOURS[k], label=f"motor {k + 1}", **_STYLES[k])
        if rms is not None:
            ax.plot([0.0], [rms[k]], marker="_", markersize=18, color=_COLOURS[k])
    ax.set_xlabel("arm speed θ̇ [rad/s]")
    ax.set_ylabel("arm torque τ [N·m]")
    ax.set_title("torque–speed plane (arm side)", fontsize=10, loc="left")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")


def draw_pareto(ax: Axes, points: Sequence[ParetoPoint], chosen: tuple[float, float] | None = None) -> None:
    """Cycle time vs copper losses of a κ sweep, the chosen cycle (cycle time [s], copper losses [J]) marked."""
    t = [p.cycle_time_s for p in points]
    e = [p.energy_J for p in points]
    ax.plot(t, e, "o-", color="tab:purple", markersize=4, label="J_κ-optimal cycles")
    for p in points:
        ax.annotate(f"κ={p.kappa:g}", (p.cycle_time_s, p.energy_J), fontsize=6, xytext=(3, 3),
                    textcoords="offset points")
    if chosen is not None:
        ax.plot([chosen[0]], [chosen[1]], "*", color="tab:red", markersize=14, label="this cycle")
    ax.set_xlabel("cycle time [s]")
    ax.set_ylabel("copper losses per cycle [J]")
    ax.set_title("time–energy Pareto front", fontsize=10, loc="left")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)


def cycle_figure(cycle: Cycle, path: str | Path, pareto: Sequence[ParetoPoint] | None = None,
                 corner: PlanarPath | None = None) -> Path:
    """Four panels: the path in its plane, the torque–speed plane, torques over time, and the Pareto
    front (when ``pareto`` points are given) or the platform speed over time. Saved as PNG.

    Args:
        cycle: a :class:`~delta_pin.cycle.solution.Cycle`.
        pareto: optional list of :class:`~delta_pin.cycle.planner.ParetoPoint`.
        corner: optional corner :class:`~delta_pin.cycle.path.PlanarPath` drawn for comparison.
    """
    plt = _pyplot()
    rated = cycle.bang_bang is not None  # a rate-limited plan: a third row against its bang-bang plan
    fig, axes = plt.subplots(3 if rated else 2, 2, figsize=(12, 13.5 if rated else 9))
    if rated:
        from .rate_plots import draw_rates

        draw_rates(axes[2, 0], axes[2, 1], cycle)
    q = cycle.quadrature
    leg0 = cycle.legs[0].path
    e, o = np.asarray(leg0.direction), np.asarray(leg0.origin)

    ax = axes[0, 0]
    for leg in cycle.legs[: len(cycle.legs) // 2]:
        p = leg.path.sample(5e-4).p
        ax.plot(1e3 * ((p[:, :2] - o) @ e), 1e3 * p[:, 2], color="tab:blue", linewidth=1.6)
    if corner is not None:
        p = corner.sample(5e-4).p
        ax.plot(1e3 * ((p[:, :2] - o) @ e), 1e3 * p[:, 2], color="0.5", linestyle="--", linewidth=1.0,
                label="corner path")
        ax.legend(fontsize=8)
    ax.set_xlabel("horizontal distance from pick [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(f"{cycle.path_kind} path (vertical plane through pick and place)", fontsize=10, loc="left")
    ax.grid(True, alpha=0.3)

    m = cycle.metrics
    draw_torque_speed(axes[0, 1], cycle.motor, q.theta_dot, q.tau, m.rms_torque_Nm)

    ax = axes[1, 0]
    avail = cycle.motor.available_torque(q.theta_dot)
    for k in range(3):
        ax.plot(q.t, q.tau[:, k], color=_COLOURS[k], label=f"τ{k + 1}", **_STYLES[k])
        ax.plot(q.t, avail[:, k], color=_COLOURS[k], linewidth=0.6, linestyle=":")
        ax.plot(q.t, -avail[:, k], color=_COLOURS[k], linewidth=0.6, linestyle=":")
    for t0 in cycle.starts[1:]:
        ax.axvline(t0, color="0.6", linewidth=0.8)
    loss = cycle.step_loss
    if loss is not None:
        for k, intervals in enumerate(loss.intervals_s):
            for a, b in intervals:
                ax.axvspan(a, b, ymin=k / 3.0, ymax=(k + 1) / 3.0, color=_COLOURS[k], alpha=0.12, linewidth=0)
        ax.plot([], [], color="0.5", alpha=0.3, linewidth=6,
                label=f"above {loss.safety:g} × pull-out (band per motor)")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("arm torque τ [N·m] (dotted: ±envelope at the current speed)")
    ax.set_title(f"torques over the cycle ({cycle.cycle_time:.4g} s, {cycle.picks_per_min:.4g} picks/min)",
                 fontsize=10, loc="left")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")

    ax = axes[1, 1]
    if pareto:
        draw_pareto(ax, pareto, (cycle.cycle_time, m.energy_J))
    else:
        for leg, t0 in zip(cycle.legs, cycle.starts, strict=True):
            t = t0 + leg.law.t
            ax.plot(t, leg.law.sd, color="tab:blue", linewidth=1.2)
        ax.set_xlabel("time t [s]")
        ax.set_ylabel("platform speed ṡ [m/s]")
        ax.set_title("platform speed along the path", fontsize=10, loc="left")
        ax.grid(True, alpha=0.3)
        if cycle.max_grip_force is not None:
            grip = ax.twinx()  # the force holding the product on the loaded legs, against the gripper's limit
            grip.plot(q.t, cycle.grip_force, color="tab:red", linewidth=1.0, label="grip force m·|a − g|")
            grip.axhline(cycle.max_grip_force, color="tab:red", linestyle="--", linewidth=0.8,
                         label=f"limit {cycle.max_grip_force:.4g} N")
            grip.set_ylabel("grip force [N]", color="tab:red")
            grip.set_ylim(0.0, 1.15 * cycle.max_grip_force)
            grip.legend(fontsize=8, loc="upper right")
            ax.set_title("platform speed and grip force", fontsize=10, loc="left")
    fig.suptitle(f"Pick-and-place cycle — {cycle.objective} objective, motor: {cycle.motor.name}", fontsize=11)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
