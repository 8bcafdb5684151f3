"""``delta-pin cycle``: a timed pick-and-place cycle, motor sizing figures, CSV, plot and JSON."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import Subparsers, UsageError, add_robot_options, robot_params, write_output

if TYPE_CHECKING:  # the library is imported inside the handler, so that --help stays fast
    from ..cycle.motor import MotorParams
    from ..cycle.plan import Cycle, CycleTask, SolverOptions
    from ..params import DeltaParams

CSV_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "theta1", "theta2", "theta3",
               "theta1_dot", "theta2_dot", "theta3_dot", "theta1_ddot", "theta2_ddot", "theta3_ddot",
               "tau1", "tau2", "tau3")
"""Columns of the CSV (SI: s, m, m/s, m/s², rad, rad/s, rad/s², N·m at the arms)."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "cycle", help="time a pick-and-place cycle and size its motors",
        description="Pick → place → pick along a smooth PH-quintic path (or the corner path: up, across, "
                    "down), timed for minimum time, minimum copper losses (optionally in a fixed cycle time) or "
                    "the seed's cost J = ∫(κ + (1 − κ)u²) dt, within the motors' torque–speed envelope. "
                    "SI units: m, s, kg. The payload rides from pick to place; the platform returns empty.")
    add_cycle_options(p)
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="time step of the CSV [s] (default 0.001)")
    add_robot_options(p)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.csv", help="CSV of the timed cycle")
    p.add_argument("--plot", type=Path, metavar="OUT.png",
                   help="figure: path, torque–speed plane, torques, and the Pareto front (energy/kappa objectives)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of a table")
    p.set_defaults(func=run)


def add_cycle_options(p: argparse.ArgumentParser | argparse._ArgumentGroup, required: bool = True) -> None:
    """The options of a cycle (``--pick`` … ``--points``), shared with ``delta-pin record --cycle``."""
    p.add_argument("--pick", type=float, nargs=3, metavar=("X", "Y", "Z"), required=required, help="pick point [m]")
    p.add_argument("--place", type=float, nargs=3, metavar=("X", "Y", "Z"), required=required, help="place point [m]")
    p.add_argument("--height", type=float, default=0.025, metavar="H",
                   help="lift above the higher of the two points [m] (default 0.025)")
    p.add_argument("--path", choices=("ph", "corner"), default="ph",
                   help="ph: G2 path of PH quintics (default); corner: straight up, across, down, stopping at corners")
    p.add_argument("--objective", default="time", metavar="time|energy|kappa=K",
                   help="minimum time (default), minimum copper losses, or the seed's cost with κ = K ∈ [0, 1]")
    p.add_argument("--cycle-time", type=float, metavar="S",
                   help="with --objective energy: the fixed cycle time [s] to minimize the copper losses in")
    p.add_argument("--motor", type=Path, metavar="FILE.toml",
                   help="motor parameters in TOML (default: the illustrative example motor)")
    p.add_argument("--payload", type=float, default=0.0, metavar="KG",
                   help="mass of the picked object [kg], carried from pick to place (default 0)")
    p.add_argument("--max-speed", type=float, metavar="M/S", help="optional platform speed cap [m/s]")
    p.add_argument("--max-accel", type=float, metavar="M/S2", help="optional platform acceleration cap [m/s²]")
    p.add_argument("--points", type=int, default=1000, metavar="N",
                   help="grid points per leg of the minimum-time timing (default 1000)")


def parse_objective(text: str) -> tuple[str, float | None]:
    """``time`` | ``energy`` | ``kappa=K`` → (objective, κ)."""
    from ..cycle.energy import check_kappa

    text = text.strip()
    if text in ("time", "energy"):
        return text, None
    name, sep, value = text.partition("=")
    if name.strip() == "kappa" and sep:
        try:
            kappa = float(value)
        except ValueError:
            raise UsageError(f"--objective kappa=K needs a number K in [0, 1], got {value!r}") from None
        return "kappa", check_kappa(kappa)
    raise UsageError(f"--objective must be time, energy or kappa=K, got {text!r}")


def _check(name: str, value: float | None, positive: bool = True) -> None:
    """Raise :class:`UsageError` if an option was given (not None) but is not finite and > 0 (≥ 0 if not
    ``positive``)."""
    if value is not None and not (math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)):
        raise UsageError(f"{name} must be a finite number {'> 0' if positive else '≥ 0'}, got {value}")


def run(args: argparse.Namespace) -> int:
    from ..cycle.plan import pareto_front

    cycle, (params, motor, task, options, objective) = plan_from_args(args)
    _write_csv(cycle, args.output, args.dt)
    if args.plot is not None:
        from ..cycle.path import corner_path
        from ..viz.cycle_plots import cycle_figure

        front = pareto_front(params, motor, task, options=options) if objective != "time" else None
        corner = corner_path(task.pick, task.place, task.height) if task.path_kind == "ph" else None
        write_output(args.plot, lambda path: cycle_figure(cycle, path, pareto=front, corner=corner))
    summary = cycle.summary()
    summary["payload_kg"] = args.payload
    sys.stdout.write(json.dumps(summary) + "\n" if args.json else _table(summary))
    return 0


def plan_from_args(args: argparse.Namespace) -> tuple[Cycle, tuple[DeltaParams, MotorParams, CycleTask,
                                                                    SolverOptions, str]]:
    """The cycle the options of :func:`add_cycle_options` (and ``--dt``, the robot options) ask for, and what
    it was planned from: (params, motor, task, options, objective)."""
    from ..cycle.motor import MotorParams
    from ..cycle.plan import CycleTask, SolverOptions, plan_cycle

    objective, kappa = parse_objective(args.objective)
    if args.cycle_time is not None and objective != "energy":
        raise UsageError("--cycle-time applies only to --objective energy")
    for name, value in (("--cycle-time", args.cycle_time), ("--max-speed", args.max_speed),
                        ("--max-accel", args.max_accel), ("--dt", args.dt)):
        _check(name, value)
    _check("--payload", args.payload, positive=False)
    if args.points < 20:
        raise UsageError(f"--points must be at least 20, got {args.points}")
    params = robot_params(args)
    motor = MotorParams.from_toml(args.motor) if args.motor else MotorParams.example()
    task = CycleTask(args.pick, args.place, args.height, payload=args.payload, path_kind=args.path,
                     max_speed=args.max_speed, max_accel=args.max_accel)
    options = SolverOptions(n_points=args.points, mass_model=args.mass_model)
    cycle = plan_cycle(params, motor, task, objective=objective, kappa=kappa, cycle_time=args.cycle_time,
                       options=options)
    return cycle, (params, motor, task, options, objective)


def _write_csv(cycle: Cycle, path: Path, dt: float) -> None:
    import numpy as np

    data = cycle.sample(dt)
    table = np.hstack([data["t"][:, None], data["p"], data["v"], data["a"], data["theta"], data["theta_dot"],
                       data["theta_ddot"], data["tau"]])
    if not np.all(np.isfinite(table)):
        raise UsageError("internal error: non-finite values in the result")  # never written silently
    write_output(path, lambda p: np.savetxt(p, table, delimiter=",", header=",".join(CSV_COLUMNS), comments="",
                                            fmt="%.17g"))


def _table(s: dict[str, Any]) -> str:
    """The human-readable summary of :meth:`Cycle.summary` ``s``, one quantity a line."""

    def triple(values: Iterable[float], fmt: str) -> str:
        return "  ".join(format(v, fmt) for v in values)

    rows = [
        ("cycle time", f"{s['cycle_time_s']:.4f} s  ({s['picks_per_min']:.1f} picks/min)"),
        ("legs", ", ".join(f"{leg['name']} {leg['duration_s']:.4f} s" for leg in s["legs"])),
        ("peak torque", triple(s["peak_torque_Nm"], "8.2f") + "  N·m"),
        ("RMS torque", triple(s["rms_torque_Nm"], "8.2f") + f"  N·m  (continuous {s['continuous_torque_Nm']:.4g} N·m)"),
        ("RMS / continuous", triple(s["rms_ratio"], "8.3f")),
        ("peak speed", triple(s["peak_speed_rad_s"], "8.3f") + "  rad/s"),
        ("envelope margin", triple(s["envelope_margin"], "8.5f")),
        ("copper losses", f"{s['energy_J']:.3f} J per cycle"),
    ]
    return "\n".join(f"{label:<18}{value}" for label, value in rows) + "\n"
