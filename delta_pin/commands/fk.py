"""``delta-pin fk``: platform positions for encoder angles (forward kinematics), optionally corrected."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from ._inputs import input_file
from ._limits import (
    LimitWatch,
    add_strict_option,
    check_turn,
    from_row,
    nowhere,
    rows_subject,
    warn_or_refuse,
)
from ._outputs import Outputs
from ._points import CHUNK, add_point_options, check_rows, point_or_file
from ._progress import progress_bar
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._writers import fixed, json_text

if TYPE_CHECKING:  # NumPy and the library are imported when a command runs, so that --help stays fast
    import numpy as np

    from ..params import DeltaParams

NAMES = ("T1", "T2", "T3")
COLUMNS = ("theta1", "theta2", "theta3")
OUTPUT_COLUMNS = ("theta1", "theta2", "theta3", "x", "y", "z", "reachable")


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "fk", help="platform positions for encoder angles (forward kinematics)",
        description="Forward kinematics of the robot, per-leg geometry and encoder offsets included: the platform "
                    "centre [m] (base frame) for the encoder angles T1 T2 T3 [rad] (θ = θ_encoder + offset), on the "
                    "lower assembly branch (the one ik serves). One point (exit 2 when the loops cannot close or the "
                    "angles are at a parallel singularity, where the position is not determined to working "
                    "precision), or a CSV of many (a reachable column, 0 for those; their position is left empty). "
                    "An angle beyond one turn (±2π rad) is refused; angles that leave the workspace limits are "
                    "computed with a warning on stderr (--strict refuses them).")
    add_point_options(p, NAMES, "rad", COLUMNS)
    p.add_argument("--residual", type=Path, metavar="FILE.npz",
                   help="add a learned residual correction (delta-pin calibrate --residual; give the calibrated "
                        "--params it was saved with)")
    add_strict_option(p, "angles (or a file with rows)")
    add_robot_options(p, mass_model=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..calibrate.residual import load_residual
    from ..kinematics import forward_kinematics
    from ..tables import column_ranges, read_table, write_table

    point = point_or_file(args, NAMES)
    if point is not None:
        for name, value in zip(NAMES, point, strict=True):
            check_turn(name, float(value))
    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    residual_file = input_file(args.residual, "--residual")
    params = robot_params(args)
    residual = None
    if residual_file is not None:
        residual = load_residual(residual_file)
        residual.check_robot(params)
    if point is not None:
        arm = params.arm_angles(point)
        p = forward_kinematics(params, arm)
        watch = LimitWatch(params, nowhere)
        watch.update(np.zeros(1), p, arm)
        shown = ", ".join(f"{v:g}" for v in point)
        warn_or_refuse("delta-pin fk", f"the pose of the angles ({shown}) rad", watch, args.strict, "such angles")
        correction = np.zeros(3) if residual is None else residual.predict(point)
        p = p + correction
        if args.json:
            sys.stdout.write(json_text({"encoder_angles_rad": point.tolist(), "position_m": p.tolist(),
                                        "residual_correction_m": correction.tolist() if residual else None,
                                        "reachable": True}))
        else:
            print("platform position [m]: " + "  ".join(fixed(v, ".12f") for v in p))
        return 0
    check_rows(args, args.input)
    with progress_bar(f"reading {args.input}", None, "row"):
        table = read_table(args.input, COLUMNS, what="--input", ranges=column_ranges(params))
    theta = np.stack([table[c] for c in COLUMNS], axis=1)
    watch = LimitWatch(params, from_row)
    with progress_bar("fk", len(theta), "point") as update:
        p, closes, singular = solve_rows(params, theta, watch, progress=update)
    reachable = closes & ~singular
    subject, verb = rows_subject(watch, len(theta), f"--input {args.input}")
    warn_or_refuse("delta-pin fk", subject, watch, args.strict, "such rows", verb)
    if residual is not None:
        p = p + np.where(reachable[:, None], residual.predict(theta), 0.0)
    assert csv is not None
    with outputs, progress_bar(f"writing {csv.path}", len(theta), "row") as update:
        outputs.write(csv, lambda path: write_table(path, OUTPUT_COLUMNS,
                                                    np.hstack([theta, p, reachable[:, None].astype(float)]),
                                                    reachable, blank=("x", "y", "z"), progress=update))
    singular_rows = (np.flatnonzero(singular) + 1).tolist()
    summary = {"points": len(theta), "reachable": int(reachable.sum()),
               "unreachable_rows": (np.flatnonzero(~closes) + 1).tolist(), "singular_rows": singular_rows,
               "output": str(args.output), "residual": None if residual_file is None else str(residual_file)}
    if args.json:
        sys.stdout.write(json_text(summary))
    else:
        refused = f", {len(singular_rows)} at a parallel singularity" if singular_rows else ""
        print(f"{len(theta)} points, {int(reachable.sum())} reachable{refused}; wrote {args.output}")
    return 0


def solve_rows(params: DeltaParams, theta: np.ndarray, watch: LimitWatch | None = None, *, chunk: int = CHUNK,
               progress: Callable[[int], None] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward kinematics of encoder angles theta (N, 3) [rad], :data:`CHUNK` rows at a time.

    Every step is row by row, so the numbers are those of one call on all rows, bit for bit (a test checks it).

    Args:
        watch: checks the closed, non-singular rows against the workspace limits (rows counted from 1).
        progress: ``progress(rows done)`` after each chunk.

    Returns:
        p (N, 3) [m], 0 where a row is refused; closes (N,): the loops close; singular (N,): they close at a
        parallel singularity (κ(J_x) ≥ COND_MAX), what the one-point form exits 2 for besides open loops.
    """
    import numpy as np

    from ..conditioning import COND_MAX
    from ..errors import singular_mask
    from ..kinematics import assembly_branch, forward_kinematics_masked

    n = len(theta)
    p, closes, singular = np.zeros((n, 3)), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        arm = params.arm_angles(theta[a:b])
        pc, cc = forward_kinematics_masked(params, arm)
        pc = np.where(cc[:, None], pc, 0.0)
        sc = cc & singular_mask(assembly_branch(params, pc, np.where(cc[:, None], arm, 0.0)).inverse_condition,
                                1.0 / COND_MAX)
        ok = cc & ~sc
        p[a:b] = np.where(ok[:, None], pc, 0.0)
        closes[a:b], singular[a:b] = cc, sc
        if watch is not None:
            watch.update(np.arange(a, b)[ok] + 1.0, pc[ok], arm[ok])
        if progress is not None:
            progress(b)
    return p, closes, singular
