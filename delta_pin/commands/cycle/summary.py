"""The summary ``delta-pin cycle`` prints: as a table, one quantity a line."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from .._writers import fixed


def summary_table(s: dict[str, Any]) -> str:
    """The human-readable summary of :meth:`Cycle.summary` ``s``, one quantity a line."""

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

