"""A design study on a Dask cluster started from the command line: ``python scripts/design_cluster.py [--trials 1000]
[--workers 2]``.

It does on this machine what a user does on several: starts ``dask scheduler`` (on 127.0.0.1, a free port, written
to a scheduler file) and ``--workers`` ``dask worker ADDRESS --nworkers 1 --nthreads 1`` processes of this
environment, then runs the default design study (``delta-pin design``'s defaults: L1, L2, RA and the gear ratio
varied, the Ø 0.80 × 0.30 m cylinder, 1 kg, 150 picks/min, the example motor; TPE, ``--seed``, batches of
``--batch``) through :class:`~delta_pin.design.parallel.DaskEvaluator` with the scheduler's address — the path of
``design --scheduler`` — with a progress bar on stderr. It prints the study's wall time and designs/s, the same
study's first ``--inline`` trials evaluated in this process for the ratio, and the machine's yardstick
(``scripts/yardstick.py``). Every process it started is stopped (SIGTERM, the workers first) before it returns.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
DASK = Path(sys.executable).with_name("dask")  # the entry point of this environment's distributed


def start_cluster(folder: Path, workers: int) -> tuple[str, list[subprocess.Popen]]:
    """A scheduler and ``workers`` one-thread workers, each in its own session; (address, processes)."""
    # the workers import this checkout's delta_pin, as every machine of a cluster needs the same one
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
           "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    info = folder / "scheduler.json"
    procs: list[subprocess.Popen] = []

    def spawn(*argv: str, log: str) -> subprocess.Popen:
        with open(folder / log, "w", encoding="utf-8") as out:
            procs.append(subprocess.Popen([str(DASK), *argv], env=env, stdout=out, stderr=subprocess.STDOUT,
                                          start_new_session=True))
        return procs[-1]

    try:
        scheduler = spawn("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                          "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(info), log="scheduler.log")
        deadline = time.monotonic() + 60
        while not info.exists() or not info.read_text(encoding="utf-8").strip().endswith("}"):
            if scheduler.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the scheduler did not start: " + (folder / "scheduler.log").read_text("utf-8"))
            time.sleep(0.05)
        address = json.loads(info.read_text(encoding="utf-8"))["address"]
        for k in range(workers):
            spawn("worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard", log=f"worker{k}.log")
    except BaseException:
        stop_cluster(procs)
        raise
    return address, procs


def stop_cluster(procs: list[subprocess.Popen]) -> None:
    """SIGTERM to each, the workers first and each to its end (a worker stopped by its own signal and the
    scheduler's close at once is killed by its nanny after 8 s)."""
    for proc in procs[::-1]:
        if proc.poll() is None:
            proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, 9)
            proc.wait()


def main(argv: list[str] | None = None) -> int:
    import distributed
    import yardstick  # scripts/yardstick.py (scripts/ is on the path when this file runs)
    from tqdm import tqdm

    from delta_pin.design import DesignProblem
    from delta_pin.design.parallel import DaskEvaluator, InlineEvaluator
    from delta_pin.design.search import run_study

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=1000, help="trials of the study (default 1000)")
    parser.add_argument("--workers", type=int, default=2, help="dask worker processes (default 2)")
    parser.add_argument("--batch", type=int, default=4, help="trials per batch (default 4, the command's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--inline", type=int, default=8,
                        help="trials of the same study evaluated in this process, for the ratio (default 8)")
    args = parser.parse_args(argv)
    problem = DesignProblem()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        address, procs = start_cluster(folder, args.workers)
        try:
            with distributed.Client(address, timeout=30, set_as_default=False) as client:
                client.wait_for_workers(args.workers, timeout=120)
            bar = tqdm(total=args.trials, desc=f"{args.workers} dask workers", unit="trial", file=sys.stderr)

            def progress(done: int, total: int) -> None:
                bar.update(done - bar.n)

            with DaskEvaluator(scheduler=address) as evaluator:
                start = time.perf_counter()
                outcome = run_study(problem, "energy", args.trials, evaluator, storage=f"sqlite:///{folder / 'c.db'}",
                                    seed=args.seed, batch=args.batch, progress=progress)
                cluster_s = time.perf_counter() - start
            bar.close()
        finally:
            stop_cluster(procs)
        start = time.perf_counter()
        first = run_study(problem, "energy", args.inline, InlineEvaluator(), storage=f"sqlite:///{folder / 'i.db'}",
                          seed=args.seed, batch=args.batch)
        inline_s = time.perf_counter() - start
    cluster_rate, inline_rate = args.trials / cluster_s, args.inline / inline_s
    best = outcome.best
    print(f"cluster: {args.trials} trials ({len(outcome.feasible)} feasible) on {args.workers} dask workers in "
          f"{cluster_s:.1f} s: {cluster_rate:.3f} designs/s"
          + (f"; best {best.row['energy_J']:.3f} J (trial {best.number})" if best is not None else ""))
    print(f"in this process: the study's first {args.inline} trials in {inline_s:.1f} s: {inline_rate:.3f} designs/s")
    print(f"ratio: {cluster_rate / inline_rate:.2f}x on {args.workers} workers")
    print(f"1000 trials at the cluster's rate: {1000 / cluster_rate:.0f} s")
    print(f"yardstick: rnea_us {yardstick.rnea_us():.2f} µs (targets at 2 µs)")
    # the inline trials are a prefix of the cluster's: the same seed and batch give the same designs
    same = all(a.row == b.row for a, b in zip(first.trials, outcome.trials, strict=False))
    print(f"the in-process trials equal the cluster's first {args.inline}: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
