"""``delta-pin calibrate``: fit the per-leg geometry to measured positions, or plan the poses to measure."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ._budget import Budget, add_budget_options
from ._inputs import input_file
from ._outputs import Outputs, move_into, output_dir, staged_dir
from ._points import check_rows
from ._progress import progress_bar
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._usage import UsageError
from ._values import check_count, check_range
from ._writers import json_text

if TYPE_CHECKING:  # the library is imported inside the handler, so that --help stays fast
    from ..calibrate.fit import Calibration

LOSS_CHOICES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
PLAN_CANDIDATES = (10, 100_000)
"""``--candidates`` lies in this range."""
BYTES_PER_CANDIDATE = 3000
"""Memory per plan candidate [bytes]: its Jacobian block (3 × 18 floats), the info matrix (15 × 15) and the
exchange's temporaries."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate", help="kinematic calibration from measured positions, or plan the poses to measure",
        description="Fit each leg's L1, L2, RA, RB, azimuth and encoder offset to measured platform positions "
                    "(a CSV with theta1,theta2,theta3 — encoder angles [rad] — and x,y,z — the platform centre in "
                    "the base frame [m] — and optionally sigma_m [m]) by nonlinear least squares; parameters the "
                    "data cannot separate are fixed at nominal and named. Writes the calibrated robot as a "
                    "parameter file every command accepts. With --plan N: propose N poses to measure instead.")
    p.add_argument("measurements", nargs="?", type=Path, metavar="MEASUREMENTS.csv",
                   help="the measured poses (not with --plan)")
    p.add_argument("-o", "--output", type=Path, metavar="OUT",
                   help="the calibrated parameter file (.toml); with --plan the poses (.csv)")
    p.add_argument("--plan", type=int, metavar="N",
                   help="propose N measurement poses inside the workspace maximizing the O1 observability index")
    p.add_argument("--candidates", type=int, metavar="M",
                   help=f"--plan: random workspace poses to choose from, in [{PLAN_CANDIDATES[0]}, "
                        f"{PLAN_CANDIDATES[1]}] (default 2000)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed of the plan and the residual fit")
    p.add_argument("--loss", choices=LOSS_CHOICES, default="linear",
                   help="least-squares loss (SciPy's; default linear, the others are robust to outliers)")
    p.add_argument("--f-scale", type=float, metavar="K", default=3.0,
                   help="robust losses: residuals beyond about K·σ weigh less (default 3)")
    p.add_argument("--outlier-k", type=float, metavar="K", default=4.0,
                   help="list the poses whose error after the fit exceeds K·σ (default 4)")
    p.add_argument("--max-change", type=float, nargs=2, default=(5.0, 5.0), metavar=("PERCENT", "DEGREES"),
                   help="warn when a length moves by more than PERCENT of its leg's L1 or an angle by more than "
                        "DEGREES from nominal (default 5 5)")
    p.add_argument("--strict", action="store_true",
                   help="refuse (exit 2, nothing written) a calibration with warnings: implausible changes, a noise "
                        "estimate not to be believed, copied rows, no better predictions than nominal")
    p.add_argument("--residual", choices=("mlp", "gp"),
                   help="also fit a learned residual (scikit-learn) of the encoder angles, saved beside the TOML "
                        "as NAME.residual.npz (apply it with delta-pin fk --residual)")
    p.add_argument("--report", type=Path, metavar="DIR",
                   help="write figures (residuals, parameters, singular values) and summary.md/json into DIR (new, "
                        "empty, or with --force)")
    p.add_argument("--force", action="store_true",
                   help="write the report into a non-empty DIR (its files of the same name are replaced)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_robot_options(p, mass_model=False)
    add_budget_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.force and args.report is None:
        raise UsageError("--force applies to --report DIR (a file output is replaced, as every -o is)")
    if args.plan is not None:
        return _plan(args)
    if args.measurements is None:
        raise UsageError("give MEASUREMENTS.csv to calibrate, or --plan N to propose poses")
    if args.candidates is not None:
        raise UsageError("--candidates belongs to --plan")
    check_range("--f-scale", args.f_scale, 0.0, 1e6)
    check_range("--outlier-k", args.outlier_k, 0.0, 1e6)
    check_range("--max-change PERCENT", args.max_change[0], 0.0, 100.0)
    check_range("--max-change DEGREES", args.max_change[1], 0.0, 180.0, unit="°")
    check_count("--seed", args.seed, 0, 2**32 - 1)
    if args.output is None:
        raise UsageError("calibrate needs -o CALIBRATED.toml")
    input_file(args.measurements, "MEASUREMENTS.csv")
    outputs = Outputs()
    toml = outputs.add(args.output, "-o/--output", "toml")
    assert toml is not None
    from ..calibrate.residual import residual_path

    npz = outputs.add(residual_path(args.output), "--residual", "npz") if args.residual else None
    report = None
    if args.report is not None:
        from ..viz.calibration_plots import REPORT_FILES

        report = output_dir(args.report, "--report", force=args.force, writes=REPORT_FILES)
    nominal = robot_params(args)
    check_rows(args, args.measurements, "MEASUREMENTS")
    from ..calibrate.fit import calibrate_kinematics
    from ..calibrate.measurements import read_measurements

    data = read_measurements(args.measurements, nominal)
    # no count to show: a bar of the elapsed time (the fit and its leave-one-out refits take seconds)
    with progress_bar("calibrating", None, "step"):
        cal = calibrate_kinematics(nominal, data, loss=args.loss, f_scale=args.f_scale, outlier_k=args.outlier_k,
                                   max_length_change=args.max_change[0] / 100.0,
                                   max_angle_change=math.radians(args.max_change[1]), strict=args.strict)
    model = None
    if args.residual:
        from ..calibrate.residual import fit_residual

        with progress_bar(f"fitting the {args.residual} residual", None, "step"):
            model = fit_residual(args.residual, cal.data.theta, -cal.residual_after, cal.calibrated, seed=args.seed)
    with staged_dir(report) as scratch:
        if scratch is not None:
            from ..viz.calibration_plots import write_report

            with progress_bar("drawing the report", None, "figure"):
                write_report(cal, scratch)
        with outputs:
            outputs.write(toml, lambda path: path.write_text(cal.calibrated.to_toml(), encoding="utf-8"))
            if npz is not None and model is not None:
                outputs.write(npz, model.save)
            if scratch is not None and report is not None:
                move_into(scratch, report)
    summary = cal.summary()
    summary["output"] = str(args.output)
    summary["residual_model"] = None if npz is None else str(npz.path)
    for warning in cal.warnings:
        print(f"delta-pin calibrate: warning: {warning} (--strict refuses such a calibration)", file=sys.stderr)
    if args.json:
        sys.stdout.write(json_text(summary))
    else:
        sys.stdout.write(summary_text(cal, [str(args.output)] + ([str(npz.path)] if npz is not None else [])))
    return 0


def length(value: float | None) -> str:
    """A length [m] for the text output: mm from 1 mm up, else µm; ``—`` for None."""
    if value is None:
        return "—"
    return f"{value * 1e3:.4g} mm" if value >= 1e-3 else f"{value * 1e6:.4g} µm"


def summary_text(cal: Calibration, written: list[str]) -> str:
    """The text output: what was counted and fitted, then the RMS position errors labelled by what they measure."""
    e = cal.errors()
    n = int(cal.free.sum())
    counted = f"{cal.poses} poses" + (f" in {len(cal.pose)} rows" if len(cal.pose) != cal.poses else "") + (
        f" ({cal.input_rows - len(cal.pose)} copied rows dropped)" if cal.input_rows != len(cal.pose) else "")
    rows = [("nominal, at the measured poses", e["rms_error_before_m"], ""),
            ("calibrated, in-sample", e["rms_error_in_sample_m"], "  at the poses it was fitted to: not a test"),
            ("calibrated, leave-one-out", e["rms_error_leave_one_out_m"],
             "  each pose predicted by the fit without it, against its measurement"),
            ("calibrated, expected model error", e["rms_error_expected_m"],
             "  over the workspace, against the true robot, from the standard errors")]
    width = max(len(label) for label, _, _ in rows) + 1
    lines = [f"{counted}: {3 * len(cal.pose)} equations, {n} parameters identified (fixed at nominal: "
             f"{', '.join(cal.identifiability.fixed) or 'none'}), {cal.dof} residual degrees of freedom",
             "RMS position error:"]
    lines += [f"  {label + ':':<{width}} {length(value):>10}{note}" for label, value, note in rows]
    lines.append(f"{len(cal.outliers)} outlier(s); {len(cal.warnings)} warning(s); wrote {' and '.join(written)}")
    return "\n".join(lines) + "\n"


def _plan(args: argparse.Namespace) -> int:
    from ..calibrate.pose_plan import DEFAULT_CANDIDATES, MAX_POSES, plan_poses

    if args.measurements is not None:
        raise UsageError("give either MEASUREMENTS.csv or --plan N, not both")
    for option in ("residual", "report"):
        if getattr(args, option) is not None:
            raise UsageError(f"--{option} belongs to a calibration, not to --plan")
    candidates = DEFAULT_CANDIDATES if args.candidates is None else args.candidates
    check_count("--candidates", candidates, *PLAN_CANDIDATES)
    check_count("--plan", args.plan, 1, min(MAX_POSES, candidates))
    check_count("--seed", args.seed, 0, 2**32 - 1)
    if args.output is None:
        raise UsageError("--plan needs -o POSES.csv")
    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    assert csv is not None
    params = robot_params(args)
    Budget.from_args(args).check(f"the plan's {candidates} candidate poses", samples=candidates,
                                 memory_bytes=candidates * BYTES_PER_CANDIDATE, advice="fewer --candidates")
    from ..calibrate.measurements import Measurements, write_measurements

    with progress_bar("planning poses", None, "pose"):
        plan = plan_poses(params, args.plan, candidates=candidates, seed=args.seed)
    with outputs:
        outputs.write(csv, lambda path: write_measurements(path, Measurements(plan.theta, plan.positions)))
    summary = plan.summary() | {"output": str(args.output)}
    if args.json:
        sys.stdout.write(json_text(summary))
    else:
        print(f"{args.plan} poses planned from {candidates} candidates: O1 {plan.o1:.4g}, {plan.gain:.3g}× the median "
              f"of random sets of {args.plan} ({plan.o1_random:.4g}); wrote {args.output}")
    return 0
