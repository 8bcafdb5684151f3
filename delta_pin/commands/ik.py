"""``delta-pin ik``: encoder angles for platform positions (inverse kinematics, elbow-out)."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from . import Outputs, Subparsers, add_robot_options, fixed, json_text, robot_params
from ._points import add_point_options, check_rows, point_or_file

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
                    "0 for each of those; the angles of such a row are left empty).")
    add_point_options(p, NAMES, "m", COLUMNS)
    add_robot_options(p, mass_model=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..calibrate.measurements import column_ranges, read_table
    from ..kinematics import inverse_kinematics, inverse_kinematics_masked, inverse_kinematics_refusals

    point = point_or_file(args, NAMES)
    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    params = robot_params(args)
    if point is not None:
        arm = inverse_kinematics(params, point)
        encoder = params.encoder_angles(arm)
        if args.json:
            sys.stdout.write(json_text({"position_m": point.tolist(), "encoder_angles_rad": encoder.tolist(),
                                        "arm_angles_rad": arm.tolist(), "reachable": True}))
        else:
            print("encoder angles [rad]: " + "  ".join(fixed(v, ".12f") for v in encoder)
                  + "   (" + ", ".join(f"{fixed(float(np.degrees(v)), '.6f')}°" for v in encoder) + ")")
        return 0
    check_rows(args, args.input)
    table = read_table(args.input, COLUMNS, what="--input", ranges=column_ranges(params))
    p = np.stack([table[c] for c in COLUMNS], axis=1)
    arm, closes = inverse_kinematics_masked(params, p)
    refused = inverse_kinematics_refusals(params, p, arm, closes)  # what the one-point form exits 2 for
    reachable = ~(refused.unreachable | refused.upper | refused.singular)
    encoder = np.where(reachable[:, None], params.encoder_angles(np.where(reachable[:, None], arm, 0.0)), 0.0)
    assert csv is not None
    from ..calibrate.measurements import write_table

    with outputs:
        outputs.write(csv, lambda path: write_table(path, OUTPUT_COLUMNS,
                                                    np.hstack([p, encoder, reachable[:, None].astype(float)]),
                                                    reachable, blank=("theta1", "theta2", "theta3")))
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
