"""``delta-pin torques``: motor torques along a straight-line LSPB trajectory, by up to three methods."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._budget import Budget, add_budget_options
from ._limits import LimitWatch, add_strict_option, warn_or_refuse
from ._outputs import Outputs
from ._progress import progress_bar
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._trajectory import add_trajectory_options, line_from_args
from ._usage import UsageError
from ._writers import fixed, write_csv

if TYPE_CHECKING:  # NumPy and the library are imported when a command runs, so that --help stays fast
    import numpy as np

POSITION_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "motor1_rad", "motor2_rad", "motor3_rad")
"""The CSV's first columns: time [s], platform position [m], motor (arm) angles θ of legs 1–3 [rad]."""

CHUNK = 20_000
"""Samples evaluated at a time: the progress bar's step, and a bound on the temporaries."""

BYTES_PER_SAMPLE = 200
"""Memory of one sample [bytes]: its row of the table (7 + 3 per method float64 columns, at most
16 × 8 = 128 B), its time and phase (16 B), and the CSV writer's copy of its chunk (measured in
total: 110–170 B). A test runs the command and compares its peak memory with this estimate."""

PLOT_BYTES_PER_SAMPLE = 1000
"""What ``--plot`` adds per sample [bytes]: matplotlib's copies of every line (measured: about 700 B)."""

CHUNK_BYTES = 100e6
"""Memory of the evaluation of one chunk [bytes] (joint motion, three methods' temporaries; measured:
about 40 MB for 20 000 samples), and the model."""


def columns(methods: list[str]) -> list[str]:
    """The CSV header: :data:`POSITION_COLUMNS`, then ``<method>_tau<k>_Nm`` for each method and motor."""
    return [*POSITION_COLUMNS, *(f"{m}_tau{k}_Nm" for m in methods for k in (1, 2, 3))]


def memory_estimate(samples: float, plot: bool) -> float:
    """The command's memory [bytes] beyond the interpreter's, for ``samples`` samples (with a figure or not)."""
    return samples * (BYTES_PER_SAMPLE + (PLOT_BYTES_PER_SAMPLE if plot else 0)) + CHUNK_BYTES


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "torques", help="motor torques along a straight-line trajectory",
        description="Motor torques [N·m] along a straight line with a trapezoidal (LSPB) speed profile, by "
                    "Pinocchio's closed-loop inverse dynamics and/or the thesis's Methods A (lagrange) and B "
                    "(virtual_work). --mass-model applies to the pinocchio method; Methods A and B are the "
                    "thesis's lumped model by construction. Prints one line: samples, peak torque per motor, "
                    "the file written; warns on stderr when the line leaves the workspace limits.")
    add_trajectory_options(p)
    p.add_argument("--methods", default="pinocchio,lagrange,virtual_work", metavar="M[,M...]",
                   help="comma-separated methods among pinocchio, lagrange, virtual_work (default: all)")
    add_robot_options(p)
    sampling = p.add_mutually_exclusive_group()
    sampling.add_argument("--dt", type=float, default=1e-3, metavar="S",
                          help="uniform time step [s], at most the duration (default 0.001)")
    sampling.add_argument("--thesis-grid", action="store_true", help="the thesis's 251-sample grid")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.csv", help="CSV output")
    p.add_argument("--plot", type=Path, metavar="OUT.png",
                   help="also plot the torques per motor (.png, .svg or .pdf)")
    add_strict_option(p, "a line")
    add_budget_options(p)
    p.set_defaults(func=run)


def parse_methods(text: str) -> list[str]:
    from ..dynamics.dispatch import check_method

    methods = [m.strip() for m in text.split(",") if m.strip()]
    if not methods:
        raise UsageError("--methods needs at least one of pinocchio, lagrange, virtual_work")
    return [check_method(m) for m in dict.fromkeys(methods)]


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..dynamics.dispatch import torques
    from ..straight_line import grid_size, sample_line, thesis_grid, uniform_grid

    methods = parse_methods(args.methods)
    budget = Budget.from_args(args)
    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    plot = outputs.add(args.plot, "--plot", "figure")
    assert csv is not None  # -o is required
    params = robot_params(args)
    line = line_from_args(args)
    assert line is not None  # the options are required: line_from_args raised instead
    grid = "thesis" if args.thesis_grid else "uniform"
    samples = grid_size(line.profile, args.dt, grid, line.pas1, line.pas2)
    budget.check(f"the {line.label} at dt = {args.dt:g} s" if grid == "uniform" else f"the {line.label}",
                 samples=samples, memory_bytes=memory_estimate(samples, plot is not None), advice="a larger --dt")
    if grid == "thesis":
        t, phase = thesis_grid(line.profile, line.pas1, line.pas2)
    else:
        t, phase = uniform_grid(line.profile, args.dt)
    header = columns(methods)
    table = np.empty((len(t), len(header)))
    watch = LimitWatch(params)
    with outputs:
        with progress_bar("torques", len(t), "sample") as update:
            for a in range(0, len(t), CHUNK):
                b = min(a + CHUNK, len(t))
                traj = sample_line(params, line.start, line.end, line.profile, t[a:b], phase[a:b])
                table[a:b, 0], table[a:b, 1:4], table[a:b, 4:7] = traj.t, traj.p, traj.theta
                for k, m in enumerate(methods):
                    table[a:b, 7 + 3 * k:10 + 3 * k] = torques(params, traj.joints, m,
                                                               args.mass_model if m == "pinocchio" else "lumped")
                watch.update(traj.t, traj.p, traj.theta)
                update(b)
        warn_or_refuse("delta-pin torques", f"the {line.label}", watch, args.strict, "such a line")
        with progress_bar(f"writing {csv.path}", len(t), "row") as update:
            outputs.write(csv, lambda path: write_csv(path, header, table, progress=update))
        if plot is not None:
            outputs.write(plot, lambda path: _plot(path, table, methods, args.mass_model))
    peak = np.abs(table[:, 7:10]).max(axis=0)
    written = csv.path if plot is None else f"{csv.path} and {plot.path}"
    print(f"{len(t)} samples, t = 0 … {fixed(float(t[-1]), '.6g')} s; peak |τ| per motor "
          f"{' / '.join(fixed(v, '.2f') for v in peak)} N·m ({methods[0]}); wrote {written}")
    return 0


def _plot(path: Path, table: np.ndarray, methods: list[str], mass_model: str) -> None:
    from ..viz.plots import torque_figure

    labels = {"pinocchio": f"Pinocchio ({mass_model})", "lagrange": "Method A (Lagrange)",
              "virtual_work": "Method B (virtual work)"}
    styles: dict[str, dict[str, Any]] = {labels["lagrange"]: {"linestyle": "--"},
                                         labels["virtual_work"]: {"linestyle": ":", "linewidth": 2}}
    series = {labels[m]: table[:, 7 + 3 * k:10 + 3 * k] for k, m in enumerate(methods)}
    torque_figure(table[:, 0], series, path, title="Motor torques along the trajectory", styles=styles)
