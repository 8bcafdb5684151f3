"""The conveyor options of ``delta-pin cycle`` (and of the commands sharing its options): a belt-speed pick with
intercept, a moving place, and the belt-speed sweep (:mod:`delta_pin.cycle.conveyor`)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ._budget import Budget
from ._outputs import Outputs
from ._progress import progress_bar
from ._usage import UsageError
from ._values import check_count, check_range
from ._writers import json_text

if TYPE_CHECKING:
    from ..cycle.conveyor import BeltSweep, ConveyorTask
    from ..cycle.planner import Cycle, CycleTask
    from .cycle import CycleInputs

SOLVES_PER_PLAN = 12
"""Minimum-time solves of one conveyor plan, for the budget: the intercept's secant steps (measured 4–6) and
the legs, with room."""

SOLVES_MAX_SPEED = 12
"""Solves of the highest-belt-speed search, for the budget (measured 4–8)."""

SWEEP_COLUMNS = ("belt_speed_m_s", "feasible", "pick_y_m", "window_lo_m", "window_hi_m", "cycle_time_s",
                 "picks_per_min")
"""Columns of the sweep's CSV; a speed without an intercept has feasible 0 and empty pick and cycle cells."""

MAX_SWEEP = 200
"""Most speeds of a sweep."""

BOUNDS = {"window": "pick window", "envelope": "envelope: the motors cannot match a faster belt"}
"""What bounds the highest belt speed, in words."""


def add_conveyor_options(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--belt-speed``, ``--belt-y0``, ``--grip-time``, ``--place-belt-speed``."""
    p.add_argument("--belt-speed", type=float, metavar="U",
                   help="pick on the move from a belt along +y at U [m/s] through the pick's x and z (0: static)")
    p.add_argument("--belt-y0", type=float, metavar="Y",
                   help="the product's y [m] when the robot leaves the place (default: the pick's y)")
    p.add_argument("--grip-time", type=float, metavar="T",
                   help="time the platform moves with the product on a moving belt [s] (default 0.05)")
    p.add_argument("--place-belt-speed", type=float, metavar="U2",
                   help="place on a second belt along +y at U2 [m/s] through the place point (default 0: static)")


SWEEP_OPTION = "--belt-speed-sweep"


def add_sweep_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(SWEEP_OPTION, metavar="LO:HI:N",
                   help="plan N belt speeds from LO to HI [m/s]: -o writes the table (CSV), --plot picks/min and the "
                        "pick window against the belt speed, with the highest belt speed")


def join_sweep_values(argv: list[str]) -> list[str]:
    """``argv`` with ``--belt-speed-sweep -1:1:3`` written as ``--belt-speed-sweep=-1:1:3``.

    argparse reads a value that starts with ``-`` and is not a plain negative number as the next option, so a
    sweep from a negative LO would be refused as "expected one argument" instead of by its range, which names
    the value and the limit.
    """
    out: list[str] = []
    for word in argv:
        if out and out[-1] == SWEEP_OPTION and word.startswith("-") and ":" in word:
            out[-1] = f"{SWEEP_OPTION}={word}"
        else:
            out.append(word)
    return out


def parse_sweep(text: str) -> list[float]:
    """``LO:HI:N`` → N speeds from LO to HI [m/s], or UsageError naming the value and the limit."""
    from ..cycle.conveyor import MAX_BELT_SPEED

    parts = text.split(":")
    if len(parts) != 3:
        raise UsageError(f"--belt-speed-sweep must be LO:HI:N, got {text!r}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
        n = int(parts[2])
    except ValueError:
        raise UsageError(f"--belt-speed-sweep must be LO:HI:N with numbers LO, HI [m/s] and a count N, got "
                         f"{text!r}") from None
    check_range("--belt-speed-sweep LO", lo, 0.0, MAX_BELT_SPEED, unit="m/s", low_open=False)
    check_range("--belt-speed-sweep HI", hi, 0.0, MAX_BELT_SPEED, unit="m/s", low_open=False)
    if lo >= hi:
        raise UsageError(f"--belt-speed-sweep needs LO < HI, got LO = {lo:g} m/s and HI = {hi:g} m/s")
    check_count("--belt-speed-sweep N", n, 2, MAX_SWEEP)
    return [lo + (hi - lo) * k / (n - 1) for k in range(n)]


def conveyor_task(args: argparse.Namespace, task: CycleTask, objective: str) -> ConveyorTask | None:
    """The conveyor task the options ask for, or None without a belt option."""
    from ..cycle.conveyor import DEFAULT_GRIP_TIME, MAX_BELT_SPEED, MIN_GRIP_TIME, ConveyorTask

    sweep = getattr(args, "belt_speed_sweep", None)
    if args.belt_speed is None and args.place_belt_speed is None and sweep is None:
        for flag, value in (("--grip-time", args.grip_time), ("--belt-y0", args.belt_y0)):
            if value is not None:
                raise UsageError(f"{flag} applies only with --belt-speed, --place-belt-speed or --belt-speed-sweep")
        return None
    if sweep is not None and args.belt_speed is not None:
        raise UsageError("--belt-speed-sweep replaces --belt-speed: give one of them")
    check_range("--belt-speed", args.belt_speed, 0.0, MAX_BELT_SPEED, unit="m/s", low_open=False)
    check_range("--place-belt-speed", args.place_belt_speed, 0.0, MAX_BELT_SPEED, unit="m/s", low_open=False)
    check_range("--grip-time", args.grip_time, MIN_GRIP_TIME, 1e3, unit="s", low_open=False)
    check_range("--belt-y0", args.belt_y0, -100.0, 100.0, unit="m", low_open=False)
    if objective != "time":
        raise UsageError("the conveyor options apply only to --objective time")
    return ConveyorTask(task, args.belt_speed or 0.0, DEFAULT_GRIP_TIME if args.grip_time is None else args.grip_time,
                        args.belt_y0, args.place_belt_speed or 0.0)


def run_conveyor(args: argparse.Namespace, inputs: CycleInputs, outputs: Outputs, csv: Any, plot: Any,
                 budget: Budget, table: Callable[[dict[str, Any]], str],
                 write_cycle_csv: Callable[[Outputs, Any, Cycle, float, Budget, Any], None]) -> int:
    """``delta-pin cycle`` with a belt: one plan (its cycle's CSV, a figure, the summary with the conveyor's), or
    with ``--belt-speed-sweep`` the sweep (its table as CSV and JSON, its figure). ``table`` and ``write_cycle_csv``
    are ``cycle``'s own summary table and CSV writer, so that a conveyor cycle's outputs are a cycle's."""
    from ..cycle.conveyor import BeltSpeedLimit, belt_speed_limit, belt_speed_sweep, plan_conveyor
    from .cycle import PLAN_BYTES_PER_POINT, PLAN_SAMPLES_PER_POINT

    task = inputs.conveyor
    assert task is not None
    speeds = parse_sweep(args.belt_speed_sweep) if args.belt_speed_sweep is not None else None
    solves = SOLVES_MAX_SPEED + SOLVES_PER_PLAN * (len(speeds) if speeds is not None else 1)
    points = solves * inputs.options.n_points
    budget.check(f"planning the conveyor cycle ({solves} solves of {inputs.options.n_points} points)",
                 samples=points * PLAN_SAMPLES_PER_POINT,
                 memory_bytes=inputs.options.n_points * 4 * PLAN_BYTES_PER_POINT + 100e6,
                 advice="fewer --points or sweep speeds")
    if speeds is not None:
        with outputs, progress_bar("belt speeds", len(speeds), "speed") as update:
            sweep = belt_speed_sweep(inputs.params, inputs.motor, task, speeds, options=inputs.options,
                                     progress=lambda k, total: update(k))
            if csv is not None:
                outputs.write(csv, lambda path: write_sweep_csv(path, sweep))
            if plot is not None:
                from ..viz.conveyor_plots import sweep_figure

                outputs.write(plot, lambda path: sweep_figure(sweep, path))
        sys.stdout.write(json_text(sweep.as_dict()) if args.json else _sweep_table(sweep))
        return 0
    with outputs, progress_bar("planning", None, "solve") as update:
        plan = plan_conveyor(inputs.params, inputs.motor, task, options=inputs.options, progress=update)
        top = belt_speed_limit(inputs.params, inputs.motor, task, inputs.options, plan.reach) \
            if plan.reach[1] - task.span > task.y0 else BeltSpeedLimit(0.0, "window")
        if csv is not None:
            write_cycle_csv(outputs, csv, plan.cycle, args.dt, budget, update)
        if plot is not None:
            from ..viz.conveyor_plots import conveyor_figure

            outputs.write(plot, lambda path: conveyor_figure(plan, path))
        summary = plan.cycle.summary()
    summary["payload_kg"] = args.payload
    summary["conveyor"] = plan.summary(top)
    if args.json:
        sys.stdout.write(json_text(summary))
    else:
        c = summary["conveyor"]
        sys.stdout.write(table(summary) + "\n".join(f"{label:<18}{value}" for label, value in (
            ("belt", f"{c['belt_speed_m_s']:g} m/s along +y, product at y₀ = {c['belt_y0_m']:g} m when the robot "
                     f"leaves the place; grip {c['grip_time_s']:g} s"),
            ("pick", f"y = {c['pick_y_m']:.5f} m (return leg {c['return_time_s']:.4f} s, intercept residual "
                     f"{c['intercept_residual_m']:.2g} m)"),
            ("pick window", f"[{c['pick_window_m'][0]:.4f}, {c['pick_window_m'][1]:.4f}] m (belt line reachable "
                            f"[{c['belt_reach_m'][0]:.4f}, {c['belt_reach_m'][1]:.4f}] m)"),
            ("max belt speed", f"{top.speed:.4f} m/s (bound by the {BOUNDS[top.bound]})"),
        )) + "\n")
    return 0


def write_sweep_csv(path: Any, sweep: BeltSweep) -> None:
    """The sweep's table at full precision; empty cells where a speed has no intercept."""
    def cell(v: float | None) -> str:
        return "" if v is None else f"{v + 0.0:.17g}"  # + 0.0: no -0

    with open(path, "w", encoding="utf-8", newline="\n") as file:
        file.write(",".join(SWEEP_COLUMNS) + "\n")
        for r in sweep.rows:
            values = (r.belt_speed, 1.0 if r.cycle_time is not None else 0.0, r.pick_y, r.window[0], r.window[1],
                      r.cycle_time, r.picks_per_min)
            if not all(v is None or math.isfinite(v) for v in values):
                raise UsageError("internal error: non-finite values in the result")
            file.write(",".join(cell(v) for v in values) + "\n")


def _sweep_table(sweep: BeltSweep) -> str:
    lines = [f"{'belt speed':>12}  {'pick y':>9}  {'pick window':>19}  {'cycle time':>10}  {'picks/min':>9}"]
    for r in sweep.rows:
        window = f"[{r.window[0]:.4f}, {r.window[1]:.4f}]"
        if r.cycle_time is None:
            lines.append(f"{r.belt_speed:8.4f} m/s  {'—':>9}  {window:>19}  no intercept")
        else:
            lines.append(f"{r.belt_speed:8.4f} m/s  {r.pick_y:9.5f}  {window:>19}  {r.cycle_time:8.4f} s  "
                         f"{r.picks_per_min:9.2f}")
    lines.append(f"highest belt speed {sweep.max_belt_speed:.4f} m/s, bound by the {BOUNDS[sweep.bound]} "
                 f"(belt line reachable "
                 f"[{sweep.reach[0]:.4f}, {sweep.reach[1]:.4f}] m)")
    return "\n".join(lines) + "\n"
