"""``delta-pin design``: dimensional optimization — an Optuna study of designs evaluated on Dask."""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._budget import Budget, add_budget_options
from ._inputs import input_file
from ._outputs import Outputs
from ._parallel import check_workers
from ._progress import progress_bar
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._usage import UsageError, refuse_same_file
from ._values import check_count, check_range
from ._writers import json_text

if TYPE_CHECKING:  # the library is imported inside the handler, so that --help stays fast
    from ..design.evaluate import DesignProblem, DesignResult
    from ..design.search import StudyOutcome
    from ..motor import MotorParams
    from ..params import DeltaParams

POINT_BYTES = 3_000
"""Memory per sampled workspace point of one evaluation [bytes]: its IK, Jacobians and their SVD."""

BASE_BYTES = 200e6
"""Memory of the models, the study and the evaluator's set-up [bytes]."""

SUSTAINED_PLANS = 8
"""Energy plans of one design's sustained-rate search, budgeted (it usually takes five or six)."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "design", help="search the delta's dimensions (and gear ratio) for the lowest energy per pick or the highest "
                       "sustained rate",
        description="Dimensional optimization: vary L1, L2, RA and the motor's gear ratio within bounds; a "
                    "design is feasible when a vertical cylinder (Ø D × H, placement free) lies in its usable "
                    "workspace (reach, passive angles, dexterity floor) and the standard pick-and-place cycle "
                    "(25/305/25 mm, PH path, the payload from pick to place) at the cylinder's mid-height makes "
                    "the rate within the motor envelope. Optuna (TPE; NSGA-II for pareto) asks designs in "
                    "batches, evaluated in parallel on Dask; the study lives in an Optuna storage and resumes. "
                    "SI units.")
    p.add_argument("--cylinder", type=float, nargs=2, metavar=("D", "H"), default=(0.80, 0.30),
                   help="required workspace: diameter and height of the vertical cylinder [m] (default 0.8 0.3; "
                        "at least 0.305 0.05, to hold the standard cycle)")
    p.add_argument("--payload", type=float, default=1.0, metavar="KG",
                   help="picked object [kg], carried from pick to place (default 1)")
    p.add_argument("--picks-per-min", type=float, default=150.0, metavar="R",
                   help="required rate; the energy is that of the minimum-energy cycle at it (default 150)")
    p.add_argument("--motor", type=Path, metavar="FILE.toml", help="motor parameters (default: the example motor)")
    p.add_argument("--vary", default="L1,L2,RA,gear_ratio", metavar="NAMES",
                   help="comma list of design variables among L1, L2, RA, gear_ratio (default: all four)")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of a design variable, SI (repeatable; defaults L1 0.3:0.9, L2 0.6:1.4, RA 0.1:0.35, "
                        "gear_ratio 10:60)")
    p.add_argument("--mass-scaling", choices=("thesis", "fixed"), default="thesis",
                   help="thesis: arms and rods keep the thesis robot's mass per length (default); fixed: as given")
    p.add_argument("--min-dexterity", type=float, default=0.2, metavar="X",
                   help="floor of the inverse condition number of J = J_x⁻¹·J_θ in the cylinder (default 0.2)")
    p.add_argument("--objective", choices=("energy", "time", "sustained", "pareto"), default="energy",
                   help="energy per cycle at the rate (default), minimum cycle time, sustained cycle time (the highest "
                        "rate the motors keep up indefinitely under their thermal limits), or pareto: energy per "
                        "pick against the sustained rate (NSGA-II)")
    p.add_argument("--trials", type=int, default=100, metavar="N", help="trials to add to the study (default 100)")
    p.add_argument("--batch", type=int, default=4, metavar="N",
                   help="trials asked and evaluated together (default 4); the same seed and batch give the same "
                        "trials with any number of workers")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="the sampler's seed, 0 … 2³² − 1 (default 0)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1, metavar="N",
                       help="processes of a local Dask cluster, at most one per CPU of this process (default 1: "
                            "in this process)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--storage", metavar="URL",
                   help="Optuna storage URL (default: sqlite:///design.db next to -o, else in the current directory)")
    p.add_argument("--study", default="design", metavar="NAME", help="study name in the storage (default design)")
    p.add_argument("--points", type=int, default=None, metavar="N",
                   help="grid points per leg of the minimum-time timing (default 120)")
    p.add_argument("--energy-points", type=int, default=None, metavar="N",
                   help="grid points per leg of the energy timing (default 60)")
    add_robot_options(p)
    p.add_argument("-o", "--output", type=Path, metavar="designs.csv", help="CSV: one row per trial of the study")
    p.add_argument("--best", type=Path, metavar="best.toml",
                   help="the best design as a parameter file (and its motor in best_motor.toml, same stem)")
    p.add_argument("--plot", type=Path, metavar="FILE.png", help="figure: trials, history, Pareto front")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of a table")
    add_budget_options(p)
    p.set_defaults(func=run)


def motor_path(best: Path) -> Path:
    """Where ``--best best.toml`` puts the motor: ``best_motor.toml`` beside it."""
    return best.with_name(f"{best.stem}_motor.toml")


def claim_storage(storage: str) -> None:
    """Refuse an output or an input that is the study's SQLite file (``sqlite:///PATH``), which the study reads
    and writes."""
    from ._in_out import claim_read_write

    if storage.startswith("sqlite:///"):
        refuse_same_file(claim_read_write, Path(storage[len("sqlite:///"):].partition("?")[0]), "--storage")


def default_storage(output: Path | None) -> str:
    """``sqlite:///DIR/design.db`` with DIR the output's directory (or the current one)."""
    folder = output.parent if output is not None else Path(".")
    return f"sqlite:///{folder / 'design.db'}"


def _problem(args: argparse.Namespace) -> DesignProblem:
    from ..cycle.task import SolverOptions
    from ..design.evaluate import DESIGN_OPTIONS, DesignProblem
    from ..design.search import SEED_MAX, SUSTAINED_OBJECTIVES
    from ..design.space import DesignSpace, parse_bounds
    from ..motor import MotorParams

    check_count("--trials", args.trials, 1, 1_000_000)
    check_count("--batch", args.batch, 1, 10_000)
    check_count("--seed", args.seed, 0, SEED_MAX)
    if not args.study.strip():
        raise UsageError(f"--study needs a name, got {args.study!r}")
    if args.scheduler is None:
        check_workers("--workers", args.workers, cluster="--scheduler")
    check_count("--points", args.points, 20, 1_000_000)
    check_count("--energy-points", args.energy_points, 20, 1_000_000)
    check_range("--cylinder D", args.cylinder[0], 0.0, 100.0, unit="m")
    check_range("--cylinder H", args.cylinder[1], 0.0, 100.0, unit="m")
    check_range("--picks-per-min", args.picks_per_min, 0.0, 1e5, unit="picks/min")
    check_range("--min-dexterity", args.min_dexterity, 0.0, 1.0)
    check_range("--payload", args.payload, 0.0, 1e4, unit="kg", low_open=False)
    vary = [v for v in (s.strip() for s in args.vary.split(",")) if v]
    space = DesignSpace.create(vary, parse_bounds(args.bounds), args.mass_scaling)
    options = SolverOptions(n_points=args.points or DESIGN_OPTIONS.n_points,
                            n_energy=args.energy_points or DESIGN_OPTIONS.n_energy, mass_model=args.mass_model)
    motor_file = input_file(args.motor, "--motor")
    motor = MotorParams.from_toml(motor_file) if motor_file is not None else MotorParams.example()
    return DesignProblem(robot_params(args), motor, space, diameter=args.cylinder[0], height=args.cylinder[1],
                         payload=args.payload, picks_per_min=args.picks_per_min, min_dexterity=args.min_dexterity,
                         options=options, sustained=args.objective in SUSTAINED_OBJECTIVES)


def evaluation_cost(problem: DesignProblem) -> tuple[float, float]:
    """(samples, memory [bytes]) of one design evaluation, estimated before any: the placed cylinder's
    certificate and about as many points again for the placement search, and the cycle's timing grids."""
    from ..cycle.cost import PLAN_SAMPLES_PER_POINT
    from ..design.cylinder import certificate_count
    from ..design.evaluate import sector_of

    points = 2.0 * certificate_count(problem.diameter, problem.height, sector_of(problem.params))
    legs = 2  # pick → place and back
    plans = 1 + (SUSTAINED_PLANS if problem.sustained else 0)
    plan = legs * (problem.options.n_points + plans * problem.options.n_energy) * PLAN_SAMPLES_PER_POINT
    return points + plan, points * POINT_BYTES + BASE_BYTES


def run(args: argparse.Namespace) -> int:
    from ..design.evaluate import evaluate_design
    from ..design.parallel import make_evaluator, require
    from ..design.search import check_storage, run_study

    outputs = Outputs()
    csv_file = outputs.add(args.output, "-o/--output", "csv")
    plot = outputs.add(args.plot, "--plot", "figure")
    best_file = outputs.add(args.best, "--best", "toml")
    motor_file = outputs.add(motor_path(args.best), "--best (its motor)", "toml") if args.best is not None else None
    problem = _problem(args)
    samples, memory = evaluation_cost(problem)
    Budget.from_args(args).check(f"one design evaluation (a Ø {problem.diameter:g} × {problem.height:g} m cylinder)",
                                 samples=samples, memory_bytes=memory, advice="a smaller --cylinder or fewer --points")
    require("optuna")  # before any work: say what to install
    if args.scheduler is not None or args.workers > 1:
        require("distributed")
    storage = args.storage or default_storage(args.output)
    claim_storage(storage)
    check_storage(problem, args.objective, storage, args.study, args.seed)  # before any work, creating nothing
    with outputs:
        with progress_bar("baseline design", None, "design"):
            baseline = evaluate_design(problem)
        with make_evaluator(args.workers, args.scheduler) as evaluator, \
                progress_bar("design trials", args.trials, "trial") as progress:
            result = run_study(problem, args.objective, args.trials, evaluator, storage=storage,
                               study_name=args.study, seed=args.seed, batch=args.batch, progress=progress)
        best = result.best
        chosen = evaluate_design(problem, {n: best.row[n] for n in problem.space.names}) if best is not None else None
        if csv_file is not None:
            outputs.write(csv_file, lambda path: _write_csv(result, path))
        if plot is not None:
            from ..viz.design_plots import design_figure

            outputs.write(plot, lambda path: design_figure(
                result, path, baseline=baseline.summary(problem.diameter, problem.height),
                title=f"{args.study}: Ø {problem.diameter:g} × {problem.height:g} m, {problem.payload:g} kg, "
                      f"{problem.picks_per_min:g} picks/min"))
        if chosen is not None and best_file is not None and motor_file is not None:
            outputs.write(best_file, lambda path: path.write_text(
                robot_toml(chosen.params, chosen, motor_file.path.name), encoding="utf-8"))
            outputs.write(motor_file, lambda path: path.write_text(motor_toml(chosen.motor), encoding="utf-8"))
    summary = _summary(problem, result, chosen, baseline, storage, args.study)
    sys.stdout.write(json_text(summary) if args.json else summary_table(summary))
    if chosen is None:  # a valid study whose answer is no: exit 1 (not a bad input), the trials written
        closest = result.closest
        what = "" if closest is None else (
            f": the closest, trial {closest.number} ({_values(closest.row, problem.space.names)}), fails on "
            f"{infeasibility(closest.row)}")
        print(f"delta-pin design: no design in the bounds holds the Ø {problem.diameter:g} × {problem.height:g} m "
              f"cylinder at {problem.picks_per_min:g} picks/min after {len(result.trials)} trials{what}",
              file=sys.stderr)
        return 1
    return 0


def infeasibility(row: dict[str, Any]) -> str:
    """What made a trial infeasible, from its row: the binding cause (the workspace and which of its constraints,
    the cycle rate, the holding torque, the torque envelope, the planner) and its reason with the number and the
    limit, e.g. ``the cycle rate: the minimum cycle time 0.45 s exceeds the rate's 0.4 s (150 picks/min)``."""
    from ..design.evaluate import CAUSES

    kind, _, detail = str(row["constraint"]).partition(":")
    cause = CAUSES.get(kind, kind) + (f" ({detail} constraint)" if detail else "")
    reason = str(row["reason"])
    prefix = f"{CAUSES.get(kind, kind)}: "
    return f"the {cause}: {reason[len(prefix):] if reason.startswith(prefix) else reason}"


def _values(row: dict[str, Any], names: tuple[str, ...]) -> str:
    return ", ".join(f"{n} = {row[n]:.4g}" for n in names)


def _summary(problem: DesignProblem, result: StudyOutcome, chosen: DesignResult | None, baseline: DesignResult,
             storage: str, study: str) -> dict[str, Any]:
    out: dict[str, Any] = {
        "objective": result.objective,
        "best": None if chosen is None else chosen.summary(problem.diameter, problem.height),
        "baseline": baseline.summary(problem.diameter, problem.height),
        "trials": len(result.trials),
        "feasible_trials": len(result.feasible),
        "evaluated": result.evaluated,
        "designs_per_s": result.designs_per_s,
        "study": study,
        "storage": storage,
    }
    if chosen is not None and result.best is not None:
        out["best"]["trial"] = result.best.number
        # a bound the best design sits on stopped the search, not the physics: say so, so the user widens it
        out["best"]["at_bound"] = problem.space.at_bound(chosen.values)
        out["bounds"] = {b.name: [b.low, b.high] for b in problem.space.bounds}
    if result.objective == "pareto":
        out["front"] = [{**{n: t.row[n] for n in result.variables}, "trial": t.number, "energy_J": t.row["energy_J"],
                         "cycle_time_s": t.row["cycle_time_s"],
                         "sustained_cycle_time_s": t.row["sustained_cycle_time_s"],
                         "sustained_picks_per_min": t.row["sustained_picks_per_min"]} for t in result.front()]
    return out


def summary_table(s: dict[str, Any]) -> str:
    """The table of a study's JSON summary: the baseline and the best design (and the bounds it sits on), the front."""
    lines = [f"study {s['study']} ({s['objective']}): {s['trials']} trials, {s['feasible_trials']} feasible; "
             f"{s['evaluated']} evaluated now at {s['designs_per_s']:.3g} designs/s"]
    for label in ("baseline", "best"):
        d = s[label]
        if d is None:
            lines.append(f"{label:<9} none feasible")
            continue
        names = [k for k in ("L1", "L2", "RA", "gear_ratio") if k in d]
        head = ", ".join(f"{k} {d[k]:.4g}" for k in names)
        if d["feasible"]:
            cyl = d["cylinder"]
            sustained = "" if d.get("sustained_cycle_time_s") is None else (
                f", sustained {d['sustained_cycle_time_s']:.4f} s ({d['sustained_picks_per_min']:.1f} picks/min, "
                f"{d['sustained_binding']})")
            lines.append(f"{label:<9} {head}: {d['energy_J']:.3f} J per cycle, minimum cycle {d['cycle_time_s']:.4f} s "
                         f"({d['picks_per_min']:.1f} picks/min){sustained}, dexterity ≥ {d['min_dexterity']:.3f}, "
                         f"moving mass {d['moving_mass_kg']:.3f} kg, cylinder z {cyl['z_bottom_m']:.4f} … "
                         f"{cyl['z_top_m']:.4f} m")
        else:
            lines.append(f"{label:<9} {head}: infeasible — {d['reason']}")
    best = s["best"]
    if best is not None and best.get("at_bound"):
        lines.append("at bound  " + "; ".join(
            f"{name} {best[name]:.4g} at its {side} bound {s['bounds'][name][0 if side == 'lower' else 1]:g}"
            for name, side in best["at_bound"].items()) + ": the optimum may lie beyond, widen --bounds")
    front = s.get("front", [])
    lines += [f"front     trial {p['trial']}: sustained {p['sustained_cycle_time_s']:.4f} s "
              f"({p['sustained_picks_per_min']:.1f} picks/min), {p['energy_J']:.3f} J" for p in front]
    return "\n".join(lines) + "\n"


def _write_csv(result: StudyOutcome, path: Path) -> None:
    rows = [{"trial": t.number, **t.row} for t in result.trials]
    columns = ["trial", *result.variables] + [k for k in (rows[0] if rows else {}) if k not in ("trial",
                                                                                                  *result.variables)]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})


def _toml_value(value: object) -> str:
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string (JSON's escapes are TOML's)
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    assert isinstance(value, (int, float)), value  # the parameter classes hold numbers, tuples and strings only
    return repr(float(value))


def robot_toml(params: DeltaParams, result: DesignResult, motor_file: str = "best_motor.toml") -> str:
    """``best.toml``: every robot parameter (SI, masses already scaled; the box lifted to the cylinder and
    the determinant thresholds off, as the design was evaluated) in a ``[robot]`` table, under comments
    made from those values (``motor_file``: the name of the motor's file beside it)."""
    from ..design.evaluate import BOX_MARGIN_M

    head = ["# delta-pin design: the best design, a parameter file for --params (SI units).",
            f"# Design variables: {_values(result.values, tuple(result.values))}; its motor: {motor_file}.",
            f"# Energy {result.energy_J:.6g} J per cycle at the rate, minimum cycle time {result.cycle_time_s:.6g} s.",
            f"# The workspace box is the required cylinder's bounding box (+{BOX_MARGIN_M * 100:g} cm: x, y within "
            f"±{params.x_max:.6g} m, z {params.z_min:.6g} … {params.z_max:.6g} m), det_jx_min = {params.det_jx_min:g} "
            f"and det_jtheta_min = {params.det_jtheta_min:g}:",
            f"# the design's dexterity floor, dexterity_min = {params.dexterity_min:g}, replaces the determinant "
            "thresholds.",
            "[robot]"]
    body = [f"{name} = {_toml_value(value)}" for name, value in params.as_dict().items()]
    return "\n".join(head + body) + "\n"


def motor_toml(motor: MotorParams) -> str:
    """``best_motor.toml``: the design's motor in a ``[motor]`` table (for ``delta-pin cycle --motor``), under a
    comment made from its values (its name too, when the design changed its gear ratio:
    :func:`~delta_pin.design.space.motor_label`)."""
    head = ["# delta-pin design: the best design's motor (SI, motor side).",
            f"# At the arm (× {motor.gear_ratio:.6g}): peak {motor.joint_peak_torque:.4g} N·m, continuous "
            f"{motor.joint_continuous_torque:.4g} N·m, no-load speed {motor.joint_no_load_speed:.4g} rad/s.",
            "[motor]"]
    body = [f"{name} = {_toml_value(value)}" for name, value in motor.as_dict().items()]
    return "\n".join(head + body) + "\n"
