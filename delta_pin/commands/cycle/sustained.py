"""``delta-pin cycle --sustained``: the highest pick rate kept up indefinitely under the motors' thermal limits,
beside the peak-limited one (:mod:`delta_pin.cycle.sustained`); with ``--payload-sweep LO:HI:N`` the datasheet-style
table of both rates against the payload."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

from .._budget import Budget
from .._cycle_inputs import CycleInputs
from .._outputs import Outputs
from .._progress import progress_bar
from .._usage import UsageError
from .._values import check_range, parse_sweep_values
from .._writers import json_text
from .csv_table import write_cycle_csv
from .summary import cycle_summary

if TYPE_CHECKING:
    from ...cycle.sustained import PayloadRow, SustainedRate

#: Most payloads of a sweep.
MAX_PAYLOADS = 50
#: The heaviest payload of a sweep [kg] (as ``--payload``'s range).
MAX_PAYLOAD = 1e4
#: Energy plans one sustained-rate search is budgeted for (it usually takes about ten).
PLANS_PER_SEARCH = 20


def add_sustained_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("sustained rate")
    g.add_argument("--sustained", action="store_true",
                   help="the highest picks/min kept up indefinitely: the shortest cycle whose least-copper-loss "
                        "timing keeps every winding at or below its limit (thermal data in the motor file; else the "
                        "RMS torque within the continuous rating), beside the peak-limited cycle time; -o writes the "
                        "moving cycle at the sustained rate, --plot the winding temperatures")
    g.add_argument("--dwell", type=float, default=None, metavar="S",
                   help="grip dwell at the pick and at the place [s] with --sustained or --payload-sweep, the "
                        "product held at rest (default 0)")
    g.add_argument("--payload-sweep", metavar="LO:HI:N",
                   help="peak-limited and sustained picks/min at N payloads from LO to HI [kg] (the datasheet "
                        "table; implies --sustained, replaces --payload); --plot draws both against the payload")


def sustained_requested(args: argparse.Namespace) -> bool:
    """Whether the run is a sustained-rate one; refuses ``--dwell`` without it."""
    wanted = bool(args.sustained) or args.payload_sweep is not None
    if args.dwell is not None and not wanted:
        raise UsageError("--dwell applies only to --sustained or --payload-sweep")
    return wanted


def parse_payloads(text: str) -> list[float]:
    """``LO:HI:N`` → N payloads from LO to HI [kg], or UsageError naming the value and the limit."""
    return parse_sweep_values("--payload-sweep", text, "kg", 0.0, MAX_PAYLOAD, MAX_PAYLOADS)


def _check(args: argparse.Namespace, inputs: CycleInputs) -> tuple[float, list[float] | None]:
    if inputs.conveyor is not None:
        raise UsageError("--sustained applies to the static cycle, not to a belt (--belt-speed)")
    if args.objective != "time" or args.cycle_time is not None:
        raise UsageError("--sustained times the cycle itself (the least-copper-loss timing at the shortest "
                         "sustainable cycle time): leave out --objective and --cycle-time")
    dwell = 0.0 if args.dwell is None else args.dwell
    check_range("--dwell", dwell, 0.0, 1e4, unit="s", low_open=False)
    payloads = None
    if args.payload_sweep is not None:
        if args.payload != 0.0:
            raise UsageError("--payload-sweep replaces --payload: give one of them")
        if args.output is not None:
            raise UsageError("-o/--output writes one cycle; with --payload-sweep use --json for the table")
        payloads = parse_payloads(args.payload_sweep)
    return dwell, payloads


def run_sustained(args: argparse.Namespace, inputs: CycleInputs, outputs: Outputs, csv: Any, plot: Any,
                  budget: Budget) -> int:
    """The sustained rate of the cycle (its summary, the moving cycle's CSV, the temperature figure), or with
    ``--payload-sweep`` the payload table (and its figure)."""
    from ...cycle.cost import BASE_BYTES, PLAN_BYTES_PER_POINT, PLAN_SAMPLES_PER_POINT
    from ...cycle.sustained import payload_sweep, sustained_rate

    dwell, payloads = _check(args, inputs)
    legs, n, n_energy = len(inputs.task.legs), inputs.options.n_points, inputs.options.n_energy
    points = (legs * n + PLANS_PER_SEARCH * legs * n_energy) * (1 if payloads is None else len(payloads))
    budget.check(f"the sustained-rate search ({legs} legs, about {PLANS_PER_SEARCH} energy plans of {n_energy} points"
                 + ("" if payloads is None else f", at {len(payloads)} payloads") + ")",
                 samples=points * PLAN_SAMPLES_PER_POINT,
                 memory_bytes=max(n, n_energy) * legs * PLAN_BYTES_PER_POINT + BASE_BYTES,
                 advice="fewer --points or --energy-points")
    if payloads is not None:
        with outputs, progress_bar("payloads", len(payloads), "payload") as update:
            rows = payload_sweep(inputs.params, inputs.motor, inputs.task, payloads, dwell=dwell,
                                 options=inputs.options, progress=lambda k, total: update(k))
            if plot is not None:
                from ...viz.thermal_plots import payload_sweep_figure

                outputs.write(plot, lambda path: payload_sweep_figure(rows, path))
        table = {"motor": inputs.motor.name, "dwell_s": dwell,
                 "payload_sweep": [{"payload_kg": r.payload_kg, **r.rate.as_dict()} for r in rows]}
        sys.stdout.write(json_text(table) if args.json else payload_table(rows))
        return 0
    with outputs, progress_bar("sustained rate", None, "plan") as update:
        rate = sustained_rate(inputs.params, inputs.motor, inputs.task, dwell=dwell, options=inputs.options,
                              progress=update)
        if csv is not None:
            write_cycle_csv(outputs, csv, rate.cycle, args.dt, budget, update)
        if plot is not None:
            from ...viz.thermal_plots import sustained_figure

            outputs.write(plot, lambda path: sustained_figure(rate, path))
    summary = {**rate.as_dict(), "payload_kg": args.payload, "motor": inputs.motor.name,
               "sustained_cycle": cycle_summary(rate.cycle)}
    sys.stdout.write(json_text(summary) if args.json else sustained_table(rate))
    return 0


def _temperatures(values: Any) -> str:
    return "  ".join(f"{v:8.2f}" for v in values) + "  °C"


def sustained_table(rate: SustainedRate) -> str:
    """The human-readable summary of a sustained rate, one quantity a line."""
    th, peak = rate.thermal, rate.peak_thermal
    rows = [("peak-limited", f"{rate.peak_cycle_time_s:.4f} s  ({rate.peak_picks_per_min:.1f} picks/min)"),
            ("sustained", f"{rate.cycle_time_s:.4f} s  ({rate.picks_per_min:.1f} picks/min)"),
            ("binding", f"{rate.binding_limit} of motor {rate.binding_motor}"),
            ("moving time", f"{rate.cycle.cycle_time:.4f} s  (" + ", ".join(
                f"{leg.name} {leg.duration:.4f} s" for leg in rate.cycle.legs) + ")"),
            ("dwell", f"{rate.dwell_s:g} s at the pick and at the place"
                      + (f", wait {rate.wait_s:.4f} s at the pick" if rate.wait_s > 0.0 else ""))]
    if th.model == "winding":
        assert th.peak_temp_c is not None
        rows.append(("winding peak", _temperatures(th.peak_temp_c)
                     + f"  (limit {th.max_temp_c:g} °C, ambient {th.ambient_temp_c:g} °C)"))
        rows.append(("  at peak rate", "runaway: no steady state" if peak is None or peak.peak_temp_c is None
                     else _temperatures(peak.peak_temp_c)))
    else:
        rows.append(("RMS / continuous",
                     "  ".join(f"{v:8.3f}" for v in th.usage) + "  (no thermal data: the RMS rule)"))
        if peak is not None:
            rows.append(("  at peak rate", "  ".join(f"{v:8.3f}" for v in peak.usage)))
    rows.append(("envelope margin", "  ".join(f"{v:8.5f}" for v in rate.cycle.metrics.envelope_margin)))
    rows.append(("copper losses", f"{rate.as_dict()['energy_per_pick_J']:.3f} J per pick"))
    return "\n".join(f"{label:<18}{value}" for label, value in rows) + "\n"


def payload_table(rows: list[PayloadRow]) -> str:
    """The datasheet-style table: payload, peak-limited and sustained rate, what binds, the hottest winding."""
    lines = [f"{'payload':>9}  {'peak-limited':>21}  {'sustained':>21}  {'binding':<28}  hottest"]
    for r in rows:
        s = r.rate
        th = s.thermal
        hottest = (f"{float(max(th.peak_temp_c)):.1f} °C" if th.peak_temp_c is not None
                   else f"RMS/cont. {float(max(th.usage)):.3f}")
        binding = f"{s.binding_limit}, motor {s.binding_motor}"
        lines.append(f"{r.payload_kg:6.3f} kg  {s.peak_cycle_time_s:7.4f} s {s.peak_picks_per_min:7.1f}/min  "
                     f"{s.cycle_time_s:7.4f} s {s.picks_per_min:7.1f}/min  {binding:<28}  {hottest}")
    return "\n".join(lines) + "\n"

