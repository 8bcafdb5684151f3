"""``delta-pin validate``: the validation run on the built-in thesis robot (the README's main job), or on a robot
of one's own (``--params``, ``--set``)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ._budget import Budget, add_budget_options
from ._outputs import move_into, output_dir, staged_dir
from ._parallel import check_workers
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._usage import UsageError

REPLAY_STEP_S = 1e-4
"""The replays' time step [s] (both engines), for the estimate."""

RUNS_PER_MASS_MODEL = 3
"""Replays per trajectory and mass model the estimate counts: Pinocchio, MuJoCo, and a MuJoCo PD run."""

WRITES = ("report.md", "summary.json", "*.png")
"""What a validation run writes into ``--out`` (:mod:`delta_pin.viz.validation`), as glob patterns: no input may be
one of them."""

PROCESS_BYTES = 500e6
"""Memory of one validation process [bytes]: Pinocchio, MuJoCo and matplotlib loaded, one trajectory's runs."""


def parse_trajectories(text: str) -> list[int]:
    """``"1-8"``, ``"1,5"`` or ``"1-4,7"`` → sorted unique trajectory numbers within 1–8."""
    from ..reference import THESIS_TRAJECTORIES

    numbers: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part[1:]:
                lo, hi = (int(x) for x in part.split("-", 1))
                if lo > hi:
                    raise ValueError
                bounds = [n for n in (lo, hi) if n not in THESIS_TRAJECTORIES]
                if bounds:  # before making the range: 1-1000000000000 is no list to build
                    raise UsageError(f"--trajectories: no thesis trajectory {bounds[0]}; available: 1-8")
                numbers.update(range(lo, hi + 1))
            else:
                numbers.add(int(part))
        except ValueError:
            raise UsageError(f"--trajectories expects numbers or ranges like 1-8 or 1,5, got {text!r}") from None
    bad = sorted(numbers - set(THESIS_TRAJECTORIES))
    if bad:
        raise UsageError(f"--trajectories: no thesis trajectory {bad[0]}; available: 1-8")
    return sorted(numbers)


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "validate", help="validation run on the thesis robot (or --params): report, plots and summary.json",
        description="Check the thesis robot's (or --params's robot's) dynamics every way: the three inverse-dynamics "
                    "methods against each other, a forward-dynamics replay per mass model, the mass-model study, the "
                    "thesis's stored torques (always on the thesis robot, whose they are), the ADAMS curves, MuJoCo as "
                    "a second engine, the open-loop stability of each run and closed-loop control. Writes "
                    "DIR/report.md, DIR/summary.json and PNG plots, all of them or none.")
    p.add_argument("--out", type=Path, default=Path("validation"), metavar="DIR",
                   help="output directory: new (in an existing directory), empty, or with --force (default: "
                        "./validation)")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty DIR (its files of the same name are replaced, the others left alone)")
    p.add_argument("--trajectories", default="1-8", metavar="LIST", help="thesis trajectories, e.g. 1-8 or 1,5")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes, at most one per task and one per CPU of this process (default: one "
                        "per CPU, at most one per trajectory; 1: no workers)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    add_robot_options(p, mass_model=False)  # every mass model is validated
    add_budget_options(p)
    p.set_defaults(func=run)


def robot_label(args: argparse.Namespace) -> str | None:
    """How the report names the robot of ``--params``/``--set`` (None: the thesis robot, the default's own name)."""
    if args.params is None and not args.assignments:
        return None
    base = f"`{args.params}`" if args.params is not None else "the thesis robot"
    return base + (f" with {', '.join(args.assignments)}" if args.assignments else "")


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    from ..analysis.validate import default_workers
    from ..mass_models import MASS_MODELS
    from ..reference import thesis_trajectory

    numbers = parse_trajectories(args.trajectories)
    tasks = len(numbers) * (1 + len(MASS_MODELS))  # each trajectory's torques, and a run per mass model
    check_workers("--workers", args.workers, tasks=tasks)
    params = robot_params(args)
    label = robot_label(args)
    out = output_dir(args.out, "--out", force=args.force, writes=WRITES)
    workers = default_workers(len(numbers)) if args.workers is None else args.workers
    if label is not None:
        from ..straight_line import builtin_trajectory

        for n in numbers:  # in this process, before any worker: a trajectory the robot cannot follow is one line
            builtin_trajectory(n, params, dt=0.01)
    # the replays' steps: the trajectories' durations, which are platform motions (the same for every robot)
    steps = sum(thesis_trajectory(n).duration for n in numbers) / REPLAY_STEP_S
    Budget.from_args(args).check(
        f"the validation of {len(numbers)} trajector{'y' if len(numbers) == 1 else 'ies'} "
        f"{'' if label is None else f'on {label} '}with {workers} worker process{'' if workers == 1 else 'es'}",
        samples=steps * len(MASS_MODELS) * RUNS_PER_MASS_MODEL, memory_bytes=(workers + 1) * PROCESS_BYTES,
        advice="fewer --trajectories or --workers")
    from ..viz.validation import validate

    with staged_dir(out) as scratch:
        assert scratch is not None  # a directory was asked for
        if label is None:  # the default run: the thesis robot, the call as it always was
            validate(scratch, numbers, progress=not args.quiet, workers=args.workers)
        else:
            validate(scratch, numbers, progress=not args.quiet, workers=args.workers, params=params, robot=label)
        move_into(scratch, out)
    print(f"wrote {out / 'report.md'} ({time.perf_counter() - started:.1f} s)")
    return 0

