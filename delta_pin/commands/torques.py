"""``delta-pin torques``: motor torques along a straight-line LSPB trajectory, by up to three methods."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from . import Subparsers, UsageError, add_robot_options, add_trajectory_options, robot_params, trajectory_from_args


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "torques", help="motor torques along a straight-line trajectory",
        description="Motor torques [N·m] along a straight line with a trapezoidal (LSPB) speed profile, by "
                    "Pinocchio's closed-loop inverse dynamics and/or the thesis's Methods A (lagrange) and B "
                    "(virtual_work). --mass-model applies to the pinocchio method; Methods A and B are the "
                    "thesis's lumped model by construction.")
    add_trajectory_options(p)
    p.add_argument("--methods", default="pinocchio,lagrange,virtual_work", metavar="M[,M...]",
                   help="comma-separated methods among pinocchio, lagrange, virtual_work (default: all)")
    add_robot_options(p)
    sampling = p.add_mutually_exclusive_group()
    sampling.add_argument("--dt", type=float, default=1e-3, metavar="S", help="uniform time step [s] (default 0.001)")
    sampling.add_argument("--thesis-grid", action="store_true", help="the thesis's 251-sample grid")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.csv", help="CSV output")
    p.add_argument("--plot", type=Path, metavar="OUT.png", help="also plot the torques per motor")
    p.set_defaults(func=run)


def parse_methods(text: str) -> list[str]:
    from ..dynamics.dispatch import check_method

    methods = [m.strip() for m in text.split(",") if m.strip()]
    if not methods:
        raise UsageError("--methods needs at least one of pinocchio, lagrange, virtual_work")
    return [check_method(m) for m in dict.fromkeys(methods)]


def run(args: argparse.Namespace) -> int:
    from ..dynamics.dispatch import torques
    from ..viz.plots import torque_figure

    methods = parse_methods(args.methods)
    params = robot_params(args)
    traj = trajectory_from_args(args, params, dt=None if args.thesis_grid else args.dt,
                                grid="thesis" if args.thesis_grid else "uniform")
    assert traj is not None  # the options are required: trajectory_from_args raised instead
    results = {m: torques(params, traj.joints, m, args.mass_model if m == "pinocchio" else "lumped")
               for m in methods}
    columns = [traj.t[:, None], traj.p, traj.theta, *results.values()]
    table = np.hstack(columns)
    if not np.all(np.isfinite(table)):
        raise UsageError("internal error: non-finite values in the result")  # never written silently
    header = ["t", "x", "y", "z", "theta1", "theta2", "theta3"] + [f"{m}_tau{k}" for m in methods for k in (1, 2, 3)]
    try:
        np.savetxt(args.output, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    except OSError as exc:
        raise UsageError(f"cannot write {args.output}: {exc.strerror}") from None
    if args.plot:
        labels = {"pinocchio": f"Pinocchio ({args.mass_model})", "lagrange": "Method A (Lagrange)",
                  "virtual_work": "Method B (virtual work)"}
        styles: dict[str, dict[str, Any]] = {labels["lagrange"]: {"linestyle": "--"},
                                             labels["virtual_work"]: {"linestyle": ":", "linewidth": 2}}
        torque_figure(traj.t, {labels[m]: tau for m, tau in results.items()}, args.plot,
                      title="Motor torques along the trajectory", styles=styles)
    return 0
