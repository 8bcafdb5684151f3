"""The "Design" blocks of the docs: the default studies' results, baseline vs best.

``python scripts/docs_design.py --run [--objective energy|sustained] [--trials N] [--workers N]`` runs the
default study (``delta-pin design``'s defaults: all four variables, Ø 0.80 × 0.30 m cylinder, 1 kg, 150 picks/min,
seed 0, batches of 4) for that objective (default energy) on a local Dask cluster, and stores its outcome in
``docs/design/default_study.json`` (energy) or ``docs/design/sustained_study.json`` (the best design, the study's
trials, feasible trials, wall time and designs per second) and its figure beside it (``.png``). Without ``--run``
it re-evaluates both studies' stored best designs and the baseline (the thesis robot) and rewrites the blocks of
``docs/guide/design.md`` between ``<!-- design:begin -->`` and ``<!-- design:end -->`` and between
``<!-- design-sustained:begin -->`` and ``<!-- design-sustained:end -->``; ``--check`` only compares (exit 1 if
stale), as a test does.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout this script belongs to
sys.path.insert(0, str(Path(__file__).resolve().parent))  # scripts/, also when a test loads this file
from docs_block import DocsBlock  # noqa: E402 - after the path it needs

PAGE = ROOT / "docs" / "guide" / "design.md"
RESULT = ROOT / "docs" / "design" / "default_study.json"
FIGURE = ROOT / "docs" / "design" / "default_study.png"
BEGIN, END = "<!-- design:begin -->", "<!-- design:end -->"
BLOCK = DocsBlock(PAGE, BEGIN, END)
SUSTAINED_RESULT = ROOT / "docs" / "design" / "sustained_study.json"
SUSTAINED_FIGURE = ROOT / "docs" / "design" / "sustained_study.png"
SUSTAINED_BLOCK = DocsBlock(PAGE, "<!-- design-sustained:begin -->", "<!-- design-sustained:end -->")
#: Per objective: where its study's outcome and figure are stored, and its block of the page.
STUDIES = {"energy": (RESULT, FIGURE, BLOCK), "sustained": (SUSTAINED_RESULT, SUSTAINED_FIGURE, SUSTAINED_BLOCK)}
TRIALS, SEED, BATCH = 200, 0, 4


def run_study(trials: int, workers: int, objective: str = "energy") -> None:
    """Run the default study for ``objective`` and store its outcome and figure."""
    from delta_pin.design import DesignProblem, evaluate_design
    from delta_pin.design.parallel import DaskEvaluator
    from delta_pin.design.search import for_objective
    from delta_pin.design.search import run_study as study
    from delta_pin.viz.design_plots import design_figure

    result_file, figure, _ = STUDIES[objective]
    problem = for_objective(DesignProblem(), objective)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp, DaskEvaluator(workers) as evaluator:
        result = study(problem, objective, trials, evaluator, storage=f"sqlite:///{Path(tmp) / 'design.db'}",
                       seed=SEED, batch=BATCH, progress=lambda done, total: print(f"{done}/{total}", file=sys.stderr))
    elapsed = time.perf_counter() - start
    best = result.best
    if best is None:
        raise SystemExit("the default study found no feasible design")
    baseline = evaluate_design(problem)
    result_file.parent.mkdir(parents=True, exist_ok=True)
    design_figure(result, figure, baseline=baseline.summary(problem.diameter, problem.height),
                  title=f"default {objective} study: {len(result.trials)} trials, Ø 0.80 × 0.30 m, 1 kg, "
                        "150 picks/min")
    result_file.write_text(json.dumps({
        "best": {n: best.row[n] for n in result.variables}, "best_trial": best.number, "trials": len(result.trials),
        "feasible_trials": len(result.feasible), "workers": workers, "batch": BATCH, "seed": SEED,
        "wall_time_s": elapsed, "designs_per_s": result.designs_per_s}, indent=2) + "\n", encoding="utf-8")


def _pct(new: float, old: float) -> str:
    return f"{100.0 * (new / old - 1.0):+.1f} %"


def _at_bound_row(problem, values) -> str:  # type: ignore[no-untyped-def]
    """The table's row of the variables the best design sits on a bound of (within the share the command flags)."""
    from delta_pin.design.space import AT_BOUND_SHARE

    def edge(name: str, side: str) -> float:
        b = problem.space.bound(name)
        return b.low if side == "lower" else b.high

    flags = problem.space.at_bound(values)
    text = "; ".join(f"{name} at its {side} bound {edge(name, side):g}" for name, side in flags.items()) or "none"
    return f"| at a bound (within {AT_BOUND_SHARE:.0%} of the range: widen it) | | {text} | |"


def render(objective: str = "energy") -> str:
    """The page's block of the ``objective`` study, every number from a fresh evaluation of the stored best design
    and the baseline."""
    from delta_pin.design import DesignProblem, evaluate_design
    from delta_pin.design.search import for_objective

    result_file, _, block = STUDIES[objective]
    stored = json.loads(result_file.read_text(encoding="utf-8"))
    problem = for_objective(DesignProblem(), objective)
    base = evaluate_design(problem)
    best = evaluate_design(problem, stored["best"])
    assert base.energy_J is not None and best.energy_J is not None
    assert base.cycle_time_s is not None and best.cycle_time_s is not None

    def row(label: str, fmt: str, a: float, b: float, change: bool = True) -> str:
        return f"| {label} | {format(a, fmt)} | {format(b, fmt)} | {_pct(b, a) if change else ''} |"

    energy = row(("**" if objective == "energy" else "") + "energy per cycle at 150 picks/min [J]"
                 + ("**" if objective == "energy" else ""), ".2f", base.energy_J, best.energy_J)
    sustained = []
    if objective == "sustained":
        assert base.sustained_picks_per_min is not None and best.sustained_picks_per_min is not None
        sustained = [row("**sustained rate [picks/min]**", ".1f", base.sustained_picks_per_min,
                         best.sustained_picks_per_min),
                     f"| bound by | {base.sustained_binding} | {best.sustained_binding} | |",
                     row("minimum cycle time, peak-limited [s]", ".4f", base.cycle_time_s, best.cycle_time_s)]
    g0, g1 = base.values["gear_ratio"], best.values["gear_ratio"]
    lines = [
        block.begin,
        "| | baseline (thesis robot) | best design | change |",
        "|---|---|---|---|",
        row("L1 [m]", ".4f", base.values["L1"], best.values["L1"]),
        row("L2 [m]", ".4f", base.values["L2"], best.values["L2"]),
        row("RA [m]", ".4f", base.values["RA"], best.values["RA"]),
        row("gear ratio", ".2f", g0, g1),
        *(sustained or [energy, row("minimum cycle time [s]", ".4f", base.cycle_time_s, best.cycle_time_s)]),
        *([energy] if sustained else []),
        row("RMS torque / continuous rating (worst motor)", ".3f", base.rms_torque_ratio or 0.0,
            best.rms_torque_ratio or 0.0),
        row("peak torque / peak rating (worst motor)", ".3f", base.peak_torque_ratio or 0.0,
            best.peak_torque_ratio or 0.0),
        row("worst dexterity in the cylinder", ".3f", base.min_dexterity or 0.0, best.min_dexterity or 0.0),
        row("moving mass [kg]", ".3f", base.moving_mass_kg, best.moving_mass_kg),
        f"| cylinder placement z [m] | {base.z_bottom_m:.4f} … {base.z_top_m:.4f} | "
        f"{best.z_bottom_m:.4f} … {best.z_top_m:.4f} | |",
        _at_bound_row(problem, best.values),
        "",
        f"The default {objective} study (`--objective {objective}`): {stored['trials']} trials "
        f"({stored['feasible_trials']} feasible), seed {stored['seed']}, "
        f"batches of {stored['batch']} on {stored['workers']} Dask workers, {stored['wall_time_s']:.0f} s "
        f"({stored['designs_per_s']:.2f} designs/s); the best is trial {stored['best_trial']}. Same cylinder "
        "(Ø 0.80 × 0.30 m), payload (1 kg), rate (150 picks/min) and motor (the example motor, its gear ratio "
        "varied) for both.",
        "Generated by `python scripts/docs_design.py` (the study: `--run"
        + ("" if objective == "energy" else f" --objective {objective}") + "`); a test re-evaluates both designs "
        "and compares.",
        block.end,
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="run the default study first (minutes)")
    parser.add_argument("--objective", choices=tuple(STUDIES), default="energy", help="the study --run runs")
    parser.add_argument("--trials", type=int, default=TRIALS)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--check", action="store_true", help=f"only compare; exit 1 if {BLOCK.name} is stale")
    args = parser.parse_args(argv)
    if args.run:
        run_study(args.trials, args.workers, args.objective)
    code = 0
    for objective, (result_file, _, block) in STUDIES.items():
        if not result_file.exists():
            raise SystemExit(f"{result_file.relative_to(ROOT)} is missing: run with --run --objective {objective}")
        text = render(objective)
        code |= block.update(text, args.check, "docs_design.py")
        if not args.check:
            print(text)
    return code


if __name__ == "__main__":
    sys.exit(main())
