"""``delta-pin cycle`` with a belt: one conveyor plan (the cycle's CSV, a figure, the summary with the conveyor's),
or with ``--belt-speed-sweep`` the sweep (its table as CSV and JSON, its figure)."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, Any

from .._budget import Budget
from .._conveyor import parse_sweep
from .._cycle_inputs import CycleInputs
from .._outputs import Outputs
from .._progress import progress_bar
from .._usage import UsageError
from .._writers import json_text
from .csv_table import write_cycle_csv
from .summary import cycle_summary, summary_table

if TYPE_CHECKING:
    from ...cycle.conveyor.sweep import BeltSweep

SWEEP_COLUMNS = ("belt_speed_m_s", "feasible", "pick_y_m", "window_lo_m", "window_hi_m", "cycle_time_s",
                 "picks_per_min")
"""Columns of the sweep's CSV; a speed without an intercept has feasible 0 and empty pick and cycle cells."""

BOUNDS = {"window": "pick window", "envelope": "envelope: the motors cannot match a faster belt"}
"""What bounds the highest belt speed, in words."""


def run_conveyor(args: argparse.Namespace, inputs: CycleInputs, outputs: Outputs, csv: Any, plot: Any,
                 budget: Budget) -> int:
    """``delta-pin cycle`` with a belt: one plan (its cycle's CSV, a figure, the summary with the conveyor's), or
    with ``--belt-speed-sweep`` the sweep (its table as CSV and JSON, its figure). The cycle's CSV and summary table
    are ``cycle``'s own (:func:`.csv_table.write_cycle_csv`, :func:`.summary.summary_table`), so that a conveyor
    cycle's outputs are a cycle's."""
    from ...cycle.conveyor.plan import BeltSpeedLimit, belt_speed_limit, plan_conveyor
    from ...cycle.conveyor.sweep import belt_speed_sweep
    from ...cycle.cost import (
        BASE_BYTES,
        PLAN_BYTES_PER_POINT,
        PLAN_SAMPLES_PER_POINT,
        SOLVES_MAX_SPEED,
        SOLVES_PER_PLAN,
    )

    task = inputs.conveyor
    assert task is not None
    speeds = parse_sweep(args.belt_speed_sweep) if args.belt_speed_sweep is not None else None
    solves = SOLVES_MAX_SPEED + SOLVES_PER_PLAN * (len(speeds) if speeds is not None else 1)
    points = solves * inputs.options.n_points
    budget.check(f"planning the conveyor cycle ({solves} solves of {inputs.options.n_points} points)",
                 samples=points * PLAN_SAMPLES_PER_POINT,
                 memory_bytes=inputs.options.n_points * 4 * PLAN_BYTES_PER_POINT + BASE_BYTES,
                 advice="fewer --points or sweep speeds")
    if speeds is not None:
        with outputs, progress_bar("belt speeds", len(speeds), "speed") as update:
            sweep = belt_speed_sweep(inputs.params, inputs.motor, task, speeds, options=inputs.options,
                                     progress=lambda k, total: update(k))
            if csv is not None:
                outputs.write(csv, lambda path: write_sweep_csv(path, sweep))
            if plot is not None:
                from ...viz.conveyor_plots import sweep_figure

                outputs.write(plot, lambda path: sweep_figure(sweep, path))
        sys.stdout.write(json_text(sweep.as_dict()) if args.json else sweep_table(sweep))
        return 0
    with outputs, progress_bar("planning", None, "solve") as update:
        plan = plan_conveyor(inputs.params, inputs.motor, task, options=inputs.options, progress=update)
        top = belt_speed_limit(inputs.params, inputs.motor, task, inputs.options, plan.reach) \
            if plan.reach[1] - task.span > task.y0 else BeltSpeedLimit(0.0, "window")
        if csv is not None:
            write_cycle_csv(outputs, csv, plan.cycle, args.dt, budget, update)
        if plot is not None:
            from ...viz.conveyor_plots import conveyor_figure

            outputs.write(plot, lambda path: conveyor_figure(plan, path))
        summary = cycle_summary(plan.cycle)
    summary["payload_kg"] = args.payload
    summary["conveyor"] = plan.summary(top)
    if args.json:
        sys.stdout.write(json_text(summary))
    else:
        c = summary["conveyor"]
        sys.stdout.write(summary_table(summary) + "\n".join(f"{label:<18}{value}" for label, value in (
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


def sweep_table(sweep: BeltSweep) -> str:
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
