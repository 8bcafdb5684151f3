"""``delta-pin validate``: the validation run on the built-in thesis robot (the README's main job)."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import Subparsers, UsageError


def parse_trajectories(text: str) -> list[int]:
    """``"1-8"``, ``"1,5"`` or ``"1-4,7"`` → sorted unique trajectory numbers within 1–8."""
    from ..reference import THESIS_TRAJECTORIES

    numbers: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if lo > hi:
                    raise ValueError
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
        "validate", help="validation run on the thesis robot: report, plots and summary.json",
        description="Check the thesis robot's dynamics every way: the three inverse-dynamics methods against "
                    "each other, a forward-dynamics replay per mass model, the mass-model study, the thesis's "
                    "stored torques, the ADAMS curves, MuJoCo as a second engine and the open-loop stability of "
                    "each run. Writes DIR/report.md, DIR/summary.json and PNG plots.")
    p.add_argument("--out", type=Path, default=Path("validation"), metavar="DIR",
                   help="output directory (default: ./validation)")
    p.add_argument("--trajectories", default="1-8", metavar="LIST", help="thesis trajectories, e.g. 1-8 or 1,5")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: one per core, at most one per trajectory; 1: no workers)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..viz.validation import validate

    numbers = parse_trajectories(args.trajectories)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be ≥ 1, got {args.workers}")
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create {args.out}: {exc.strerror}") from None
    summary = validate(args.out, numbers, progress=not args.quiet, workers=args.workers)
    print(f"wrote {args.out / 'report.md'} ({summary['meta']['elapsed_s']:.1f} s)")
    return 0
