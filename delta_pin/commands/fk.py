"""``delta-pin fk``: platform positions for encoder angles (forward kinematics), optionally corrected."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import Outputs, Subparsers, add_robot_options, fixed, input_file, json_text, robot_params
from ._points import add_point_options, check_rows, point_or_file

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
                    "precision), or a CSV of many (a reachable column, 0 for those; their position is left empty).")
    add_point_options(p, NAMES, "rad", COLUMNS)
    p.add_argument("--residual", type=Path, metavar="FILE.npz",
                   help="add a learned residual correction (delta-pin calibrate --residual; give the calibrated "
                        "--params it was saved with)")
    add_robot_options(p, mass_model=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..calibrate.measurements import column_ranges, read_table, write_table
    from ..calibrate.residual import load_residual
    from ..conditioning import COND_MAX
    from ..errors import singular_mask
    from ..kinematics import assembly_branch, forward_kinematics, forward_kinematics_masked

    point = point_or_file(args, NAMES)
    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    residual_file = input_file(args.residual, "--residual")
    params = robot_params(args)
    residual = None
    if residual_file is not None:
        residual = load_residual(residual_file)
        residual.check_robot(params)
    if point is not None:
        p = forward_kinematics(params, params.arm_angles(point))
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
    table = read_table(args.input, COLUMNS, what="--input", ranges=column_ranges(params))
    theta = np.stack([table[c] for c in COLUMNS], axis=1)
    arm = params.arm_angles(theta)
    p, closes = forward_kinematics_masked(params, arm)
    p = np.where(closes[:, None], p, 0.0)
    # what the one-point form exits 2 for besides open loops: κ(J_x) ≥ COND_MAX
    singular = closes & singular_mask(assembly_branch(params, p, np.where(closes[:, None], arm, 0.0)).inverse_condition,
                                      1.0 / COND_MAX)
    reachable = closes & ~singular
    p = np.where(reachable[:, None], p, 0.0)
    if residual is not None:
        p = p + np.where(reachable[:, None], residual.predict(theta), 0.0)
    assert csv is not None
    with outputs:
        outputs.write(csv, lambda path: write_table(path, OUTPUT_COLUMNS,
                                                    np.hstack([theta, p, reachable[:, None].astype(float)]),
                                                    reachable, blank=("x", "y", "z")))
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
