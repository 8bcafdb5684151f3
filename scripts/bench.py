"""Benchmarks of delta_pin, measured in one run on one machine: ``python scripts/bench.py [--json]``.

Each figure is the median over repeats. Ratios only mean something between numbers of the same
run, so the table prints them side by side.

* ``pinocchio_id_us``: closed-loop Pinocchio inverse dynamics (structured solver) per sample over a
  10,000-sample trajectory, including the closed-form joint motion it needs.
* ``method_a_us`` / ``method_b_us``: Methods A and B per sample, vectorized over the same samples.
* ``scalar_a_us``: Method A one sample at a time in plain Python (``lagrange.torques_reference``),
  a stand-in for a straightforward scalar implementation such as the thesis's.
* ``rnea_us``: one bare ``pin.rnea`` call on the delta model: the Python-call floor per sample.
* ``generic_id_us``: the generic dense closed-loop solver, for comparison.
* ``workspace_5deg_s``, ``workspace_1deg_s``: the workspace grid (FK and constraints of every motor
  angle combination); ``*_full_s`` add the volume, cylinder and box; ``workspace_1deg_peak_mb``
  is the peak resident memory of the 1° run (each workspace run in a fresh process).
* ``cycle_leg_1000_s``: minimum-time timing of the default pick-and-place cycle's path (25/305/25 mm,
  example motor) on a 1,000-point grid: graded grid, coefficients, passes, margin check.
* ``cycle_plan_s``: the whole default cycle (both legs at 1,000 points, workspace and holding checks).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time

import pinocchio as pin

from delta_pin import DeltaParams, builtin_trajectory
from delta_pin import lagrange, virtual_work
from delta_pin.dynamics import delta_model, pinocchio_forces, torques

SAMPLES = 10_000


def median_time(fn, repeats: int) -> float:
    """Median wall time [s] of ``fn()`` over ``repeats`` runs (after one warm-up run)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def workspace_child(step_deg: float, full: bool) -> None:
    """Time one workspace run (the grid alone, or the full analysis) and print its peak RSS [MB]."""
    from delta_pin.workspace import analyze_workspace, evaluate_grid

    params = DeltaParams().replace(theta1_step_deg=step_deg)
    start = time.perf_counter()
    if full:
        analyze_workspace(params, progress=False)
    else:
        evaluate_grid(params, progress=False)
    elapsed = time.perf_counter() - start
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({"seconds": elapsed, "peak_mb": peak_mb}))


def workspace_run(step_deg: float, repeats: int) -> dict[str, float]:
    """Median grid and full-analysis times [s] and the largest peak memory [MB], each run in a fresh process."""
    runs = {"grid": [], "full": []}
    for _ in range(repeats):
        for kind in runs:
            out = subprocess.run([sys.executable, __file__, "--workspace-child", str(step_deg), kind], check=True,
                                 capture_output=True, text=True).stdout
            runs[kind].append(json.loads(out.strip().splitlines()[-1]))
    return {"grid_s": statistics.median(r["seconds"] for r in runs["grid"]),
            "full_s": statistics.median(r["seconds"] for r in runs["full"]),
            "peak_mb": max(r["peak_mb"] for r in runs["grid"] + runs["full"])}


def cycle_run(repeats: int) -> dict[str, float]:
    """Median times [s] of the default cycle's minimum-time timing (one leg) and of the whole plan."""
    from delta_pin.cycle import MotorParams, pick_place_path, plan_cycle, time_optimal
    from delta_pin.cycle.limits import Limits

    motor = MotorParams.example()
    robot = motor.apply_to(DeltaParams())
    pick, place = [-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6]
    path = pick_place_path(pick, place, 0.025)
    limits = Limits.from_motor(motor)
    return {"cycle_leg_1000_s": median_time(lambda: time_optimal(robot, path, limits, 1000), repeats),
            "cycle_plan_s": median_time(lambda: plan_cycle(DeltaParams(), motor, pick, place), repeats)}


def measure(repeats: int) -> dict[str, float]:
    params = DeltaParams()
    spec = builtin_trajectory(5, params, dt=1e-3)
    traj = builtin_trajectory(5, params, dt=spec.profile.duration / (SAMPLES - 1))
    n = len(traj)
    model = delta_model(params, "lumped")
    q, v, a = model.to_generalized(traj.joints)
    p_list, v_list, a_list = traj.p.tolist(), traj.v.tolist(), traj.a.tolist()
    short = slice(0, 2000)  # the scalar loop and the generic solver are slow: time a slice
    out = {
        "samples": n,
        "pinocchio_id_us": median_time(lambda: torques(params, traj.joints, "pinocchio"), repeats) / n * 1e6,
        "method_a_us": median_time(lambda: lagrange.torques(params, traj.p, traj.v, traj.a), repeats) / n * 1e6,
        "method_b_us": median_time(lambda: virtual_work.torques(params, traj.p, traj.v, traj.a), repeats) / n * 1e6,
        "scalar_a_us": median_time(lambda: lagrange.torques_reference(params, p_list[short], v_list[short],
                                                                      a_list[short]), repeats) / 2000 * 1e6,
        "rnea_us": median_time(lambda: [pin.rnea(model.model, model.data, q[k], v[k], a[k]) for k in range(n)],
                               repeats) / n * 1e6,
    }
    sub = builtin_trajectory(5, params, dt=spec.profile.duration / 1999)
    out["generic_id_us"] = median_time(lambda: pinocchio_forces(model, sub.joints), repeats) / len(sub) * 1e6
    five, one = workspace_run(5.0, repeats), workspace_run(1.0, max(1, repeats // 2))
    out["workspace_5deg_s"], out["workspace_5deg_full_s"] = five["grid_s"], five["full_s"]
    out["workspace_1deg_s"], out["workspace_1deg_full_s"] = one["grid_s"], one["full_s"]
    out["workspace_1deg_peak_mb"] = one["peak_mb"]
    out.update(cycle_run(repeats))
    return out


def table(r: dict[str, float]) -> str:
    rows = [
        ("closed-loop Pinocchio ID (structured)", f"{r['pinocchio_id_us']:.2f} µs/sample", "target ≤ 20"),
        ("closed-loop Pinocchio ID (generic dense)", f"{r['generic_id_us']:.2f} µs/sample", ""),
        ("bare pin.rnea call (floor)", f"{r['rnea_us']:.2f} µs/sample", ""),
        ("Method A, vectorized", f"{r['method_a_us']:.3f} µs/sample", "target ≤ 2"),
        ("Method B, vectorized", f"{r['method_b_us']:.3f} µs/sample", "target ≤ 2"),
        ("Method A, plain-Python scalar loop", f"{r['scalar_a_us']:.2f} µs/sample",
         f"{r['scalar_a_us'] / r['method_a_us']:.0f}× slower than vectorized (target ≥ 30×)"),
        ("workspace, 5° grid (37³)", f"{r['workspace_5deg_s']:.3f} s", "target < 0.5"),
        ("workspace, 5° grid + volume, cylinder, box", f"{r['workspace_5deg_full_s']:.3f} s", ""),
        ("workspace, 1° grid (181³)", f"{r['workspace_1deg_s']:.2f} s", "target < 10"),
        ("workspace, 1° grid + volume, cylinder, box", f"{r['workspace_1deg_full_s']:.2f} s", ""),
        ("workspace, 1° grid peak memory", f"{r['workspace_1deg_peak_mb']:.0f} MB", "target < 2000"),
        ("cycle: minimum time, one leg, 1000 points", f"{r['cycle_leg_1000_s']:.3f} s", "target < 0.5"),
        ("cycle: default cycle planned (two legs)", f"{r['cycle_plan_s']:.3f} s", ""),
    ]
    width = max(len(a) for a, _, _ in rows)
    lines = [f"{'quantity':<{width}}  {'median':>18}  note", "-" * (width + 40)]
    lines += [f"{a:<{width}}  {b:>18}  {c}" for a, b, c in rows]
    lines.append(f"(pinocchio ID / rnea floor: {r['pinocchio_id_us'] / r['rnea_us']:.1f}×; "
                 f"generic / structured: {r['generic_id_us'] / r['pinocchio_id_us']:.1f}×; {r['samples']} samples)")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per measurement (median)")
    parser.add_argument("--workspace-child", nargs=2, metavar=("STEP_DEG", "KIND"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.workspace_child is not None:
        step, kind = args.workspace_child
        workspace_child(float(step), kind == "full")
        return 0
    result = measure(args.repeats)
    print(json.dumps(result, indent=2) if args.json else table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
