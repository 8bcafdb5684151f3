"""``delta-pin cycle``: a timed pick-and-place cycle, motor sizing figures, CSV, plot and JSON.

The options it shares with the other commands that plan a cycle are in :mod:`delta_pin.commands._cycle_inputs`;
here: the command (:func:`register`, :func:`run`), its CSV (:mod:`.csv_table`), its summary (:mod:`.summary`),
the belt-tracking variant (:mod:`.conveyor`) and the sustained rate (:mod:`.sustained`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._budget import Budget, add_budget_options
from .._conveyor import add_sweep_option
from .._cycle_inputs import add_cycle_options, check_planning_budget, cycle_inputs
from .._outputs import Outputs
from .._progress import progress_bar
from .._robot import add_robot_options
from .._subcommand import Subparsers
from .._values import check_range
from .._writers import json_text
from .conveyor import run_conveyor
from .csv_table import write_cycle_csv
from .summary import cycle_summary, summary_table
from .sustained import add_sustained_options, run_sustained, sustained_requested


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "cycle", help="time a pick-and-place cycle and size its motors",
        description="Pick → place → pick along a smooth PH-quintic path (or the corner path: up, across, "
                    "down), timed for minimum time, minimum copper losses (optionally in a fixed cycle time) or "
                    "the seed's cost J = ∫(κ + (1 − κ)u²) dt, within the motors' torque–speed envelope. "
                    "SI units: m, s, kg. The payload rides from pick to place; the platform returns empty.")
    add_cycle_options(p)
    add_sweep_option(p)
    add_sustained_options(p)
    p.add_argument("--dt", type=float, default=1e-3, metavar="S",
                   help="time step of the CSV [s], at most the cycle time (default 0.001; the last step of the "
                        "cycle is shorter, every leg's start is a sample too)")
    add_robot_options(p)
    p.add_argument("-o", "--output", type=Path, metavar="OUT.csv", help="CSV of the timed cycle (optional)")
    p.add_argument("--plot", type=Path, metavar="OUT.png",
                   help="figure (.png, .svg or .pdf): path, torque–speed plane, torques, and the Pareto front "
                        "(energy/kappa objectives)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of a table")
    add_budget_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ...cycle.planner import pareto_front

    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    plot = outputs.add(args.plot, "--plot", "figure")
    check_range("--dt", args.dt, 0.0, None, unit="s")
    inputs = cycle_inputs(args)
    budget = Budget.from_args(args)
    if sustained_requested(args):
        return run_sustained(args, inputs, outputs, csv, plot, budget)
    if inputs.conveyor is not None:
        return run_conveyor(args, inputs, outputs, csv, plot, budget)
    check_planning_budget(budget, inputs, pareto=plot is not None and inputs.objective != "time")
    with outputs, progress_bar("planning", None, "solve") as update:
        cycle = inputs.plan(update=update)
        if csv is not None:
            write_cycle_csv(outputs, csv, cycle, args.dt, budget, update)
        if plot is not None:
            from ...cycle.path import corner_path
            from ...viz.cycle_plots import cycle_figure

            planned = len(cycle.legs) * (1 if inputs.objective == "time" else 2)  # the solves of plan_cycle
            front = None
            if inputs.objective != "time":
                front = pareto_front(inputs.params, inputs.motor, inputs.task, options=inputs.options,
                                     progress=lambda k, total: update(planned + k, planned + total))
            task = inputs.task
            corner = corner_path(task.pick, task.place, task.height) if task.path_kind == "ph" else None
            outputs.write(plot, lambda path: cycle_figure(cycle, path, pareto=front, corner=corner))
        summary = cycle_summary(cycle)
    summary["payload_kg"] = args.payload
    sys.stdout.write(json_text(summary) if args.json else summary_table(summary))
    return 0
