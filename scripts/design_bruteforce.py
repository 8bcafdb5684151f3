"""Optimizer vs brute force on a two-variable problem: ``python scripts/design_bruteforce.py [--n 30] [--trials 200]``.

The problem: L1 and L2 varied within their default bounds (RA = 0.21 m and the gear ratio 30 fixed), the
default cylinder, payload, rate and motor. A brute-force grid of n × n designs (default 30 × 30 = 900)
and an Optuna study (TPE, seed 0, batches of 4, default 200 trials) are evaluated through the same Dask
path (a LocalCluster of ``--workers`` processes, :class:`~delta_pin.design.parallel.DaskEvaluator`). It
prints both bests and their relative difference, writes ``docs/design/bruteforce.json`` and the figure
``docs/design/bruteforce.png`` (the grid's feasible region and energy with the study's trials on top).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
OUT = ROOT / "docs" / "design"


def main(argv: list[str] | None = None) -> int:
    from delta_pin.design import DesignProblem, DesignSpace
    from delta_pin.design.parallel import DaskEvaluator
    from delta_pin.design.search import run_study
    from delta_pin.viz.design_plots import design_figure

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=30, help="grid points per variable (default 30)")
    parser.add_argument("--trials", type=int, default=200, help="trials of the study (default 200)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    problem = DesignProblem(space=DesignSpace.create(["L1", "L2"]))
    (l1lo, l1hi), (l2lo, l2hi) = ((b.low, b.high) for b in problem.space.bounds)
    designs = [{"L1": float(a), "L2": float(b)} for a in np.linspace(l1lo, l1hi, args.n)
               for b in np.linspace(l2lo, l2hi, args.n)]
    with DaskEvaluator(args.workers) as evaluator, tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        grid = []
        for k in range(0, len(designs), 50):
            grid += evaluator.map(problem, designs[k:k + 50])
            print(f"grid {len(grid)}/{len(designs)}", file=sys.stderr)
        grid_s = time.perf_counter() - start
        start = time.perf_counter()
        study = run_study(problem, "energy", args.trials, evaluator, storage=f"sqlite:///{Path(tmp) / 'bf.db'}",
                          study_name="bruteforce", seed=0, batch=4,
                          progress=lambda done, total: print(f"study {done}/{total}", file=sys.stderr))
        study_s = time.perf_counter() - start
    rows = [r.row() for r in grid]
    feasible = [r for r in rows if r["feasible"]]
    grid_best = min(feasible, key=lambda r: r["energy_J"])
    best = study.best
    assert best is not None
    rel = best.row["energy_J"] / grid_best["energy_J"] - 1.0
    summary = {"grid": args.n * args.n, "grid_feasible": len(feasible), "grid_best": grid_best,
               "grid_s": grid_s, "study_trials": len(study.trials), "study_best": best.row,
               "study_best_trial": best.number, "study_s": study_s, "relative_difference": rel}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bruteforce.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    design_figure(study, OUT / "bruteforce.png", grid=rows,
                  title=f"L1, L2 (RA 0.21 m, G 30): {args.n}×{args.n} grid and {len(study.trials)} TPE trials")
    print(f"grid of {len(rows)} ({len(feasible)} feasible, {grid_s:.0f} s): best {grid_best['energy_J']:.4f} J at "
          f"L1 {grid_best['L1']:.4f}, L2 {grid_best['L2']:.4f}; study of {len(study.trials)} trials ({study_s:.0f} s): "
          f"best {best.row['energy_J']:.4f} J at L1 {best.row['L1']:.4f}, L2 {best.row['L2']:.4f} (trial "
          f"{best.number}); study / grid − 1 = {rel:+.3%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
