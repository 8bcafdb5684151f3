"""``delta-pin steps``: the STEP/DIR pulse schedule of a timed pick-and-place cycle for stepper drives.

A subcommand of its own rather than ``cycle --steps OUT.csv``: it has its own drive options
(``--steps-per-rev``, ``--microsteps``, ``--max-pulse-rate``, ``--pull-out-safety``, ``--strict``), its
own refusals and its own summary, and it defaults to the packaged stepper motor, while the cycle options
are shared through :func:`~delta_pin.commands._cycle_inputs.add_cycle_options`.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..cycle.drive_limits import DEFAULT_MAX_PULSE_RATE_HZ, MAX_MICROSTEPS, MAX_STEPS_PER_REV
from ._budget import Budget, add_budget_options
from ._cycle_inputs import add_cycle_options, check_planning_budget, cycle_inputs
from ._outputs import Outputs
from ._progress import progress_bar, progress_callback
from ._robot import add_robot_options
from ._subcommand import Subparsers
from ._usage import UsageError
from ._values import check_count, check_range
from ._writers import fixed, json_text, write_csv

if TYPE_CHECKING:
    from ..cycle.sizing import StepLoss
    from ..cycle.solution import Cycle
    from ..cycle.steps import PulseSchedule

CSV_COLUMNS = ("t_s", "motor", "direction")
"""Columns of the CSV: the pulse time [s], the motor (1–3, legs 1–3) and its DIR (+1: θ increasing, arm down;
−1: up), one row per microstep pulse, in time order."""

PULSE_BYTES = 400
"""Memory per pulse [bytes]: its root-finding batch (a joint motion per iterate) and its CSV row."""

BASE_BYTES = 100e6
"""Memory of the model and the cycle's plan [bytes]."""

DEFAULT_STEPS_PER_REV = 200
DEFAULT_MICROSTEPS = 16


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "steps", help="STEP/DIR pulse schedule of a pick-and-place cycle for stepper drives",
        description="Plans the cycle as delta-pin cycle does (default motor: the packaged illustrative stepper) "
                    "and writes every microstep pulse of each motor, exact on the cycle's time law: pulse k is "
                    "where G·(θ(t) − θ(0))·counts/rad crosses the next half count. Checks the peak pulse rate "
                    "against the drive's limit and reports where the stepper would lose steps.")
    add_cycle_options(p, default_motor="the packaged illustrative stepper, stepper.toml")
    p.add_argument("--steps-per-rev", type=int, default=DEFAULT_STEPS_PER_REV, metavar="N",
                   help=f"full steps per motor revolution, 1 to {MAX_STEPS_PER_REV} (default {DEFAULT_STEPS_PER_REV}: "
                        "1.8° steps)")
    p.add_argument("--microsteps", type=int, default=DEFAULT_MICROSTEPS, metavar="M",
                   help=f"microsteps per full step, a power of two up to {MAX_MICROSTEPS} "
                        f"(default {DEFAULT_MICROSTEPS})")
    p.add_argument("--max-pulse-rate", type=float, default=DEFAULT_MAX_PULSE_RATE_HZ, metavar="HZ",
                   help=f"the drive's STEP input limit [Hz]; a faster schedule is refused "
                        f"(default {DEFAULT_MAX_PULSE_RATE_HZ:g})")
    p.add_argument("--pull-out-safety", type=float, metavar="F",
                   help="usable fraction of the stepper's pull-out curve for the step-loss report, in (0, 1] "
                        "(default: the motor file's, 0.5 in the packaged stepper)")
    p.add_argument("--strict", action="store_true",
                   help="refuse (exit 2, no file) when the stepper would lose steps (torque above the derated curve)")
    add_robot_options(p)
    p.add_argument("-o", "--output", type=Path, metavar="OUT.csv",
                   help="CSV of the pulses: t_s, motor (1–3), direction (±1), in time order (optional)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of a table")
    add_budget_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..cycle.steps import check_pulse_rate, estimate_pulses, pulse_schedule
    from ..errors import InfeasibleError

    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    check_count("--steps-per-rev", args.steps_per_rev, 1, MAX_STEPS_PER_REV)
    check_count("--microsteps", args.microsteps, 1, MAX_MICROSTEPS)
    if args.microsteps & (args.microsteps - 1):
        raise UsageError(f"--microsteps must be a power of two from 1 to {MAX_MICROSTEPS}, got {args.microsteps}")
    check_range("--max-pulse-rate", args.max_pulse_rate, 0.0, 1e9, unit="Hz")
    check_range("--pull-out-safety", args.pull_out_safety, 0.0, 1.0)
    inputs = cycle_inputs(args, default_motor="stepper")
    if args.pull_out_safety is not None:
        inputs = dataclasses.replace(inputs, motor=inputs.motor.replace(pull_out_safety=args.pull_out_safety))
    budget = Budget.from_args(args)
    check_planning_budget(budget, inputs)
    with outputs:
        with progress_bar("planning", None, "solve") as update:
            cycle = inputs.plan(update=update)
        estimate = estimate_pulses(cycle, args.steps_per_rev, args.microsteps)
        check_pulse_rate(estimate.peak_rate_hz, args.max_pulse_rate, "instantaneous, at its peak speed")
        loss = cycle.step_loss
        if args.strict and loss is not None and loss.at_risk:
            k = int(loss.worst_ratio.argmax())
            raise InfeasibleError(
                f"motor {k + 1} would lose steps: its torque reaches {loss.worst_ratio[k]:.3g} × its safe limit "
                f"({loss.safety:g} × pull-out), above it {100 * loss.time_fraction[k]:.1f} % of the cycle (--strict "
                "refuses; plan it slower, e.g. --objective energy --cycle-time S)",
                f"step margin of motor {k + 1}", float(loss.worst_ratio[k]), 1.0, "")
        pulses = float(estimate.pulses.sum())
        budget.check(f"the pulse schedule ({args.steps_per_rev} steps/rev × {args.microsteps} microsteps, "
                     f"gear {inputs.motor.gear_ratio:g})", samples=pulses,
                     memory_bytes=pulses * PULSE_BYTES + BASE_BYTES, advice="fewer --microsteps")
        with progress_bar("pulses", pulses, "pulse") as update:
            schedule = pulse_schedule(cycle, args.steps_per_rev, args.microsteps,
                                      max_pulse_rate_hz=args.max_pulse_rate, progress=progress_callback(update))
        if csv is not None:
            outputs.write(csv, lambda path: write_csv(path, CSV_COLUMNS, schedule.table()))
    summary = steps_summary(cycle, schedule, loss, args.max_pulse_rate)
    sys.stdout.write(json_text(summary) if args.json else _table(summary))
    return 0


def steps_summary(cycle: Cycle, schedule: PulseSchedule, loss: StepLoss | None, max_rate_hz: float) -> dict[str, Any]:
    """The JSON summary of ``delta-pin steps --json`` (SI; per-motor lists in motor order)."""
    return {
        "cycle_time_s": cycle.cycle_time,
        "picks_per_min": cycle.picks_per_min,
        "motor": cycle.motor.name,
        "kind": cycle.motor.kind,
        "steps_per_rev": schedule.steps_per_rev,
        "microsteps": schedule.microsteps,
        "gear_ratio": schedule.gear_ratio,
        "counts_per_rad": schedule.counts_per_rad,
        "counts_per_arm_rad": schedule.counts_per_arm_rad,
        "pulse_counts": schedule.pulse_counts.tolist(),
        "net_counts": schedule.net_counts.tolist(),
        "peak_pulse_rate_hz": schedule.peak_pulse_rate_hz.tolist(),
        "max_pulse_rate_hz": max_rate_hz,
        "step_loss": loss.as_dict() if loss is not None else None,
    }


def _table(s: dict[str, Any]) -> str:
    """The human-readable summary of :func:`steps_summary` ``s``, one quantity a line."""

    def triple(values: list[float], fmt: str) -> str:
        return "  ".join(fixed(v, fmt) for v in values)

    rows = [
        ("cycle time", f"{s['cycle_time_s']:.4f} s  ({s['picks_per_min']:.1f} picks/min)"),
        ("motor", f"{s['motor']} ({s['kind']})"),
        ("drive", f"{s['steps_per_rev']} steps/rev × {s['microsteps']} microsteps, gear {s['gear_ratio']:g}: "
                  f"{s['counts_per_arm_rad']:.2f} counts/rad at the arm"),
        ("pulses", triple(s["pulse_counts"], "8d") + f"  per cycle (net at the end {s['net_counts']})"),
        ("peak pulse rate", triple([r / 1e3 for r in s["peak_pulse_rate_hz"]], "8.2f")
         + f"  kHz  (drive limit {s['max_pulse_rate_hz'] / 1e3:g} kHz)"),
    ]
    loss = s["step_loss"]
    if loss is None:
        rows.append(("step-loss risk", "not a stepper (closed loop: no step loss)"))
    else:
        rows.append(("step-loss risk", triple([100.0 * f for f in loss["time_fraction"]], "7.1f")
                     + f"  % of the cycle above {loss['safety_factor']:g} × pull-out (worst "
                     + " / ".join(f"{r:.2f}" for r in loss["worst_ratio"]) + "×)"))
    return "\n".join(f"{label:<18}{value}" for label, value in rows) + "\n"
