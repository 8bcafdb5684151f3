"""``delta-pin ik``: encoder angles for platform positions (inverse kinematics, elbow-out)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ._limits import LimitWatch, add_strict_option, from_row, nowhere, rows_subject, warn_or_refuse
from ._outputs import Outputs
from ._points import CHUNK, add_point_options, check_rows, point_or_file
from ._progress import progress_bar
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._writers import fixed, json_text

if TYPE_CHECKING:  # NumPy and the library are imported when a command runs, so that --help stays fast
    import numpy as np

    from ..params import DeltaParams

NAMES = ("X", "Y", "Z")
COLUMNS = ("x", "y", "z")
OUTPUT_COLUMNS = ("x", "y", "z", "theta1", "theta2", "theta3", "reachable")


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "ik", help="encoder angles for platform positions (inverse kinematics)",
        description="Inverse kinematics (elbow-out) of the robot, per-leg geometry and encoder offsets included: "
                    "the encoder angles θ_encoder = θ − offset [rad] a drive commands to put the platform centre at "
                    "X Y Z [m] (base frame), for the points forward kinematics (fk) gives back: the lower assembly "
                    "branch, away from the parallel singularity where the branches meet. One point (exit 2 when it is "
                    "out of reach, on the upper branch or at that singularity), or a CSV of many (a reachable column, "
                    "0 for each of those; the angles of such a row are left empty). Points that leave the workspace "
                    "limits are answered with a warning on stderr (--strict refuses them).")
    add_point_options(p, NAMES, "m", COLUMNS)
    add_strict_option(p, "a point (or a file with rows)")
    add_robot_options(p, mass_model=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..kinematics import inverse_kinematics
    from ..tables import column_ranges, read_table, write_table

    point = point_or_file(args, NAMES)
    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    params = robot_params(args)
    if point is not None:
        arm = inverse_kinematics(params, point)
        watch = LimitWatch(params, nowhere)
        watch.update(np.zeros(1), point, arm)
        shown = ", ".join(f"{v:g}" for v in point)
        warn_or_refuse("delta-pin ik", f"the point ({shown}) m", watch, args.strict, "such a point")
        encoder = params.encoder_angles(arm)
        if args.json:
            sys.stdout.write(json_text({"position_m": point.tolist(), "encoder_angles_rad": encoder.tolist(),
                                        "arm_angles_rad": arm.tolist(), "reachable": True}))
        else:
            print("encoder angles [rad]: " + "  ".join(fixed(v, ".12f") for v in encoder)
                  + "   (" + ", ".join(f"{fixed(float(np.degrees(v)), '.6f')}°" for v in encoder) + ")")
        return 0
    check_rows(args, args.input)
    with progress_bar(f"reading {args.input}", None, "row"):
        table = read_table(args.input, COLUMNS, what="--input", ranges=column_ranges(params))
    p = np.stack([table[c] for c in COLUMNS], axis=1)
    watch = LimitWatch(params, from_row)
    with progress_bar("ik", len(p), "point") as update:
        encoder, refused = solve_rows(params, p, watch, progress=update)
    reachable = ~(refused.unreachable | refused.upper | refused.singular)
    subject, verb = rows_subject(watch, len(p), f"--input {args.input}")
    warn_or_refuse("delta-pin ik", subject, watch, args.strict, "such rows", verb)
    assert csv is not None
    with outputs, progress_bar(f"writing {csv.path}", len(p), "row") as update:
        outputs.write(csv, lambda path: write_table(path, OUTPUT_COLUMNS,
                                                    np.hstack([p, encoder, reachable[:, None].astype(float)]),
                                                    reachable, blank=("theta1", "theta2", "theta3"), progress=update))
    rows = {key: (np.flatnonzero(mask) + 1).tolist() for key, mask in (
        ("unreachable_rows", refused.unreachable), ("upper_branch_rows", refused.upper),
        ("singular_rows", refused.singular))}
    summary = {"points": len(p), "reachable": int(reachable.sum()), **rows, "output": str(args.output)}
    if args.json:
        sys.stdout.write(json_text(summary))
    else:
        refusals = "".join(f", {len(rows[key])} {what}" for key, what in (
            ("upper_branch_rows", "on the upper assembly branch"), ("singular_rows", "at a parallel singularity"))
            if rows[key])
        print(f"{len(p)} points, {int(reachable.sum())} reachable{refusals}; wrote {args.output}")
    return 0


@dataclass(frozen=True)
class RowRefusals:
    """The rows the one-point form exits 2 for, each (N,) bool: a leg cannot close, the upper assembly branch, the
    parallel singularity."""

    unreachable: np.ndarray
    upper: np.ndarray
    singular: np.ndarray


def solve_rows(params: DeltaParams, p: np.ndarray, watch: LimitWatch | None = None, *, chunk: int = CHUNK,
               progress: Callable[[int], None] | None = None) -> tuple[np.ndarray, RowRefusals]:
    """Inverse kinematics of platform positions p (N, 3) [m], :data:`CHUNK` rows at a time.

    Every step is row by row, so the numbers are those of one call on all rows, bit for bit (a test checks it).

    Args:
        watch: checks the rows answered against the workspace limits (rows counted from 1).
        progress: ``progress(rows done)`` after each chunk.

    Returns:
        The encoder angles (N, 3) [rad], 0 in a refused row, and the refusals.
    """
    import numpy as np

    from ..kinematics import inverse_kinematics_masked, inverse_kinematics_refusals

    n = len(p)
    encoder = np.zeros((n, 3))
    masks = {name: np.zeros(n, dtype=bool) for name in ("unreachable", "upper", "singular")}
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        arm, closes = inverse_kinematics_masked(params, p[a:b])
        refused = inverse_kinematics_refusals(params, p[a:b], arm, closes)
        ok = ~(refused.unreachable | refused.upper | refused.singular)
        encoder[a:b] = np.where(ok[:, None], params.encoder_angles(np.where(ok[:, None], arm, 0.0)), 0.0)
        for name, mask in masks.items():
            mask[a:b] = getattr(refused, name)
        if watch is not None:
            watch.update(np.arange(a, b)[ok] + 1.0, p[a:b][ok], arm[ok])
        if progress is not None:
            progress(b)
    return encoder, RowRefusals(**masks)
