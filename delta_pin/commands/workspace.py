"""``delta-pin workspace``: the discretized workspace, its constraint counts and usable volumes."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._budget import Budget, add_budget_options
from ._outputs import Outputs
from ._progress import progress_bar
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._values import check_range
from ._writers import fixed, json_text

if TYPE_CHECKING:
    from ..analysis.workspace import WorkspaceResult
    from ..params import DeltaParams

STEP_RANGE_DEG = (0.0, 360.0)
"""``--step-deg`` lies in (0, 360] (a grid finer than the budget allows is refused by the estimate)."""

CELL_RANGE_M = (0.0, 10.0)
"""``--cell-m`` lies in (0, 10] m."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "workspace", help="analyse the workspace on a motor-angle grid",
        description="Forward kinematics of every motor-angle combination of the grid (theta1_min … "
                    "theta1_max by the step), the passive-angle, singularity and box constraints counted "
                    "separately, the effective workspace's volume and its largest centred cylinder and box "
                    "(estimated on Cartesian cells, independently of the grid).")
    add_robot_options(p, mass_model=False)
    p.add_argument("--step-deg", type=float, metavar="D",
                   help="grid step in degrees, in (0, 360] (default: the parameters' theta1_step, 5°)")
    p.add_argument("--cell-m", type=float, metavar="M", default=None,
                   help="Cartesian resolution of the volume, cylinder and box estimates in metres, in (0, 10] "
                        "(default 0.02)")
    p.add_argument("-o", "--output", type=Path, metavar="OUT.npz",
                   help="write the reachable points, their motor angles and constraint flags to an .npz file")
    p.add_argument("--plot", type=Path, metavar="OUT.png",
                   help="write the four-panel figure (.png, .svg or .pdf)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of a table")
    add_budget_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..analysis.volume import DEFAULT_CELL_M
    from ..analysis.workspace import analyze_workspace, workspace_cost

    check_range("--step-deg", args.step_deg, *STEP_RANGE_DEG, unit="°")
    cell_m = DEFAULT_CELL_M if args.cell_m is None else check_range("--cell-m", args.cell_m, *CELL_RANGE_M, unit="m")
    assert cell_m is not None
    budget = Budget.from_args(args)
    outputs = Outputs()
    npz = outputs.add(args.output, "-o/--output", "npz")
    plot = outputs.add(args.plot, "--plot", "figure")
    params = robot_params(args)
    if args.step_deg is not None:
        params = params.replace(theta1_step_deg=args.step_deg)
    cost = workspace_cost(params, cell_m)
    step = f"{math.degrees(params.theta1_step):.6g}°"
    def count(x: float) -> str:
        return f"{x:.3g}" if math.isfinite(x) else "more than 1e+308"

    budget.check(f"the workspace analysis ({count(cost.grid_points)} grid points at {step}, {count(cost.cells)} "
                 f"cells of {cell_m:g} m)", samples=cost.samples, memory_bytes=cost.memory_bytes,
                 advice="a larger --step-deg or --cell-m")
    totals = cost.stage_totals()
    offsets = dict(zip(totals, [sum(list(totals.values())[:k]) for k in range(len(totals))], strict=True))
    with outputs:
        with progress_bar("workspace", cost.samples, "pt") as update:
            result = analyze_workspace(params, cell_m=cell_m,
                                       on_stage=lambda stage, done, total: update(offsets[stage] + min(
                                           done, totals[stage])))
        if npz is not None:
            outputs.write(npz, result.save_npz)
        if plot is not None:
            from ..viz.workspace_plots import plot_workspace

            outputs.write(plot, lambda path: plot_workspace(result, path))
    from ..workspace_limits import limits_rule

    summary = result.summary()
    summary["limits"] = {"rule": limits_rule(params), "thesis_geometry": params.is_thesis_geometry,
                         "sources": params.limit_sources()}
    summary["notes"] = notes(result)
    sys.stdout.write(json_text(summary) if args.json else _table(summary))
    for note in summary["notes"]:
        if not args.json:
            print(f"note: {note}")
    return 0


def notes(result: WorkspaceResult) -> list[str]:
    """Why the grid's counts and the Cartesian volume of one run seem to disagree, when they do.

    The counts are of motor-angle grid points, the volume, cylinder and box of Cartesian cells: two
    samplings of one set, which only a too coarse grid or too large cells make contradict each other.
    """
    out = []
    step = f"{math.degrees(result.params.theta1_step):.6g}°"
    if result.effective == 0 and result.volume_m3 > 0.0:
        out.append(f"no grid point is effective, yet the Cartesian estimate finds {result.volume_m3:.4g} m³: the "
                   f"{step} grid ({len(result.grid_rad)} angles per motor) is too coarse to sample the workspace; "
                   "use a smaller --step-deg")
    if result.effective > 0 and result.volume_m3 == 0.0:
        out.append(f"{result.effective} grid points are effective, yet no cell of {result.cell_m:g} m has its "
                   "centre in the workspace: use a smaller --cell-m")
    return out + emptiness_notes(result)


NEARLY_EMPTY = 0.01
"""An effective workspace under this fraction of the reachable grid points, or a usable cylinder under this
fraction of the effective volume, is reported as nearly empty, with the constraint to blame."""


def emptiness_notes(result: WorkspaceResult) -> list[str]:
    """An empty or nearly empty effective workspace or cylinder (:data:`NEARLY_EMPTY`), never silent: the
    constraint that removes the most reachable grid points, its limits, where they come from and how to change
    them. Nothing when neither is nearly empty (or nothing is reachable on the grid)."""
    from ..workspace_limits import most_removing

    r = result
    worst = most_removing(r.violations)
    if worst is None or r.reachable == 0 or (r.effective == 0 and r.volume_m3 > 0.0):
        return []  # nothing removed, nothing reachable, or a grid too coarse to see the workspace (notes says so)
    if r.effective < NEARLY_EMPTY * r.reachable:
        what = ("the effective workspace is empty" if r.effective == 0 else
                f"the effective workspace is nearly empty ({r.effective} of {r.reachable} reachable grid points)")
    elif r.volume_m3 > 0.0 and r.cylinder.volume_m3 < NEARLY_EMPTY * r.volume_m3:
        what = ("no usable cylinder fits in the effective workspace" if r.cylinder.volume_m3 == 0.0 else
                f"the usable cylinder is only {r.cylinder.volume_m3 / r.volume_m3:.2%} of the effective volume")
    else:
        return []
    name, removed, alone = worst
    return [f"{what}: {name} removes the most reachable grid points ({removed} of {r.reachable}, {alone} of them "
            f"by it alone); {_limit_text(r.params, name)}"]


def _limit_text(params: DeltaParams, constraint: str) -> str:
    """A constraint's limits, where their values come from, and the option that changes them."""
    from ..derived_limits import ROBOT_LIMITS
    from ..params import SCHEMA
    from ..workspace_limits import LIMIT_FIELDS

    fields = LIMIT_FIELDS[constraint]
    values = []
    for name in fields:
        suffix = SCHEMA.specs[name].suffix
        value = getattr(params, name)
        values.append(f"{name}_{suffix.text} = {value / suffix.scale:.6g}" if suffix is not None
                      else f"{name} = {value:.6g}")
    sources = {params.limit_sources()[n] for n in fields if n in ROBOT_LIMITS}
    if "given" in sources:
        origin, tail = "given in the parameters", " (leave it out for this robot's own value)"
    elif "thesis" in sources:
        origin, tail = "the thesis robot's own", ""
    elif "derived" in sources:
        origin, tail = "derived from the robot's geometry", ""
    else:
        origin, tail = "the same for every robot", ""
    example = fields[0] + ("_deg" if SCHEMA.specs[fields[0]].suffix is not None else "")
    return (f"its limit{'s' if len(fields) > 1 else ''} {', '.join(values)}, {origin}, "
            f"change{'' if len(fields) > 1 else 's'} with --set {example}=VALUE or in the --params file{tail}")


def _table(s: dict[str, Any]) -> str:
    """The summary as aligned text lines."""
    def length(v: float | None) -> str:
        return "—" if v is None else f"{fixed(v, '.4f')} m"

    cyl, box = s["cylinder"], s["box"]
    rows = [
        ("grid points", f"{s['grid_points']:>9}  (step {math.degrees(s['theta1_step_rad']):.6g}°)"),
        ("reachable", f"{s['reachable']:>9}  grid points whose loops close"),
        *((f"removed by {name}", f"{count:>9}") for name, count in s["removed"].items()),
        ("", "           (each constraint counted over all reachable points: they overlap)"),
        ("effective", f"{s['effective']:>9}  grid points satisfying every constraint"),
        ("volume", f"{fixed(s['volume_m3'], '>9.4f')} m³  (cells of {s['cell_m']} m, independent of the grid)"),
        ("cylinder", f"diameter {length(cyl['diameter_m'])}, height {length(cyl['height_m'])}, "
                     f"z from {length(cyl['z_min_m'])} to {length(cyl['z_max_m'])}"),
        ("box (square)", f"width {length(box['width_m'])}, height {length(box['height_m'])}, "
                         f"z from {length(box['z_min_m'])} to {length(box['z_max_m'])}"),
    ]
    lines = [f"{label:<22}{value}".rstrip() for label, value in rows]
    lines.append(f"{'limits':<22}{s['limits']['rule']}")
    return "\n".join(lines) + "\n"
