"""``delta-pin workspace``: the discretized workspace, its constraint counts and usable volumes."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from . import Subparsers, UsageError, add_robot_options, robot_params, write_output

PROGRESS_MIN_POINTS = 500_000
"""Grid points from which the command draws a progress bar (about a second of work: below it a bar is noise)."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "workspace", help="analyse the workspace on a motor-angle grid",
        description="Forward kinematics of every motor-angle combination of the grid (theta1_min … "
                    "theta1_max by the step), the passive-angle, singularity and box constraints counted "
                    "separately, the effective workspace's volume and its largest centred cylinder and box.")
    add_robot_options(p, mass_model=False)
    p.add_argument("--step-deg", type=float, metavar="D",
                   help="grid step in degrees (default: the parameters' theta1_step, 5°)")
    p.add_argument("--cell-m", type=float, metavar="M", default=None,
                   help="Cartesian resolution of the volume, cylinder and box estimates in metres (default 0.02)")
    p.add_argument("-o", "--output", type=Path, metavar="OUT.npz",
                   help="write the reachable points, their motor angles and constraint flags to an .npz file")
    p.add_argument("--plot", type=Path, metavar="OUT.png", help="write the four-panel figure to a PNG file")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of a table")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..analysis.workspace import DEFAULT_CELL_M, analyze_workspace

    params = robot_params(args)
    if args.step_deg is not None:
        if not (math.isfinite(args.step_deg) and args.step_deg > 0.0):
            raise UsageError(f"delta-pin workspace: error: --step-deg must be a finite angle > 0°, got {args.step_deg}")
        params = params.replace(theta1_step_deg=args.step_deg)
    with grid_progress_bar() as progress:
        result = analyze_workspace(params, cell_m=DEFAULT_CELL_M if args.cell_m is None else args.cell_m,
                                   progress=progress)
    if args.output is not None:
        write_output(args.output, result.save_npz, prog="delta-pin workspace")
    if args.plot is not None:
        from ..viz.workspace_plots import plot_workspace

        write_output(args.plot, lambda path: plot_workspace(result, path), prog="delta-pin workspace")
    summary = result.summary()
    sys.stdout.write(json.dumps(summary) + "\n" if args.json else _table(summary))
    return 0


@contextmanager
def grid_progress_bar() -> Iterator[Callable[[int, int], None]]:
    """A ``progress(done, total)`` callback drawing a tqdm bar on stderr, closed on exit.

    The bar appears only on a terminal and only for grids of at least :data:`PROGRESS_MIN_POINTS`
    points; off a terminal (a pipe, a log file, the tests) nothing is written.
    """
    bar: Any = None

    def progress(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            if not (sys.stderr.isatty() and total >= PROGRESS_MIN_POINTS):
                bar = False  # decided once, at the first call
                return
            from tqdm import tqdm

            bar = tqdm(total=total, desc="workspace grid", unit="pt", unit_scale=True, file=sys.stderr, leave=False)
        if bar:
            bar.update(done - bar.n)

    try:
        yield progress
    finally:
        if bar:
            bar.close()


def _table(s: dict[str, Any]) -> str:
    """The summary as aligned text lines."""
    def length(v: float | None) -> str:
        return "—" if v is None else f"{v:.4f} m"

    cyl, box = s["cylinder"], s["box"]
    rows = [
        ("grid points", f"{s['grid_points']:>9}  (step {math.degrees(s['theta1_step_rad']):.6g}°)"),
        ("reachable", f"{s['reachable']:>9}"),
        *((f"removed by {name}", f"{count:>9}") for name, count in s["removed"].items()),
        ("effective", f"{s['effective']:>9}"),
        ("volume", f"{s['volume_m3']:>9.4f} m³  (cells of {s['cell_m']} m)"),
        ("cylinder", f"diameter {length(cyl['diameter_m'])}, height {length(cyl['height_m'])}, "
                     f"z from {length(cyl['z_min_m'])} to {length(cyl['z_max_m'])}"),
        ("box (square)", f"width {length(box['width_m'])}, height {length(box['height_m'])}, "
                         f"z from {length(box['z_min_m'])} to {length(box['z_max_m'])}"),
    ]
    lines = [f"{label:<22}{value}" for label, value in rows]
    return "\n".join(lines) + "\n"
