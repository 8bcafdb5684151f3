"""The summary ``delta-pin cycle`` prints: the JSON object of ``--json`` (:func:`cycle_summary`), or as a table,
one quantity a line (:func:`summary_table`)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from .._writers import fixed

if TYPE_CHECKING:
    from ...cycle.solution import Cycle


def cycle_summary(cycle: Cycle) -> dict[str, Any]:
    """The JSON summary of ``delta-pin cycle --json`` of ``cycle`` (SI; per-motor lists in motor order): the cycle
    time [s] and picks per minute, the motor figures (peak and RMS torque [N·m], peak speed [rad/s], envelope
    margin, copper losses [J], RMS / continuous), the path, objective and κ, each leg (name, duration [s], load
    [kg], length [m], grid points), the motor, a stepper's step-loss risk, the grip limits and peak grip force [N],
    and the rate keys of :func:`rate_summary`."""
    m = cycle.metrics
    return {
        "cycle_time_s": cycle.cycle_time,
        "picks_per_min": cycle.picks_per_min,
        "peak_torque_Nm": m.peak_torque_Nm.tolist(),
        "rms_torque_Nm": m.rms_torque_Nm.tolist(),
        "peak_speed_rad_s": m.peak_speed_rad_s.tolist(),
        "envelope_margin": m.envelope_margin.tolist(),
        "energy_J": m.energy_J,
        "rms_ratio": m.rms_ratio.tolist(),
        "continuous_torque_Nm": cycle.motor.joint_continuous_torque,
        "path": cycle.path_kind,
        "objective": cycle.objective,
        "kappa": cycle.kappa,
        "legs": [{"name": leg.name, "duration_s": leg.duration, "load_kg": leg.load_kg,
                  "length_m": leg.path.length, "grid_points": len(leg.law.s)} for leg in cycle.legs],
        "motor": cycle.motor.name,
        **({"step_loss": cycle.step_loss.as_dict()} if cycle.step_loss is not None else {}),
        "max_grip_force_N": cycle.max_grip_force,
        "max_payload_accel_m_s2": cycle.max_payload_accel,
        "peak_grip_force_N": float(cycle.grip_force.max()),
        **rate_summary(cycle),
    }


def rate_summary(cycle: Cycle) -> dict[str, Any]:
    """The rate keys of :func:`cycle_summary`: the achieved ``max_jerk_m_s3`` [m/s³] and ``max_torque_rate_Nm_s``
    (3) [N·m/s] with the jumps at the switches (:func:`~delta_pin.cycle.timing.rates.rate_report`), the limits asked for
    (``limit_max_jerk_m_s3``, ``limit_max_torque_rate_Nm_s``, None without one) and, with one, the bang-bang
    cycle time [s]."""
    from ...cycle.timing.rates import rate_report

    return {**rate_report(cycle.legs, cycle.mass_model), "limit_max_jerk_m_s3": cycle.max_jerk,
            "limit_max_torque_rate_Nm_s": cycle.max_torque_rate,
            "bang_bang_cycle_time_s": None if cycle.bang_bang is None else cycle.bang_bang.cycle_time}


def summary_table(s: dict[str, Any]) -> str:
    """The human-readable summary of :func:`cycle_summary` ``s``, one quantity a line."""

    def triple(values: Iterable[float], fmt: str) -> str:
        return "  ".join(fixed(v, fmt) for v in values)

    rows = [
        ("cycle time", f"{s['cycle_time_s']:.4f} s  ({s['picks_per_min']:.1f} picks/min)"),
        ("legs", ", ".join(f"{leg['name']} {leg['duration_s']:.4f} s" for leg in s["legs"])),
        ("peak torque", triple(s["peak_torque_Nm"], "8.2f") + "  N·m"),
        ("RMS torque", triple(s["rms_torque_Nm"], "8.2f") + f"  N·m  (continuous {s['continuous_torque_Nm']:.4g} N·m)"),
        ("RMS / continuous", triple(s["rms_ratio"], "8.3f")),
        ("peak speed", triple(s["peak_speed_rad_s"], "8.3f") + "  rad/s"),
        ("envelope margin", triple(s["envelope_margin"], "8.5f")),
        ("copper losses", f"{fixed(s['energy_J'], '.3f')} J per cycle"),
    ]
    if s.get("max_grip_force_N") is not None:
        rows.append(("grip force", f"peak {s['peak_grip_force_N']:.2f} N  (limit {s['max_grip_force_N']:.4g} N, "
                                   "loaded legs)"))
    if "step_loss" in s:
        loss = s["step_loss"]
        rows.append(("step-loss risk", triple((100.0 * f for f in loss["time_fraction"]), "7.1f")
                     + f"  % of the cycle above {loss['safety_factor']:g} × pull-out (worst "
                     + " / ".join(f"{r:.2f}" for r in loss["worst_ratio"]) + "×)"))
        for k, intervals in enumerate(loss["intervals_s"]):
            if intervals:
                shown = ", ".join(f"{a:.4f}–{b:.4f}" for a, b in intervals[:4])
                more = f" and {len(intervals) - 4} more" if len(intervals) > 4 else ""
                rows.append((f"  motor {k + 1}", f"{shown} s{more}"))
    return "\n".join(f"{label:<18}{value}" for label, value in rows) + "\n"

