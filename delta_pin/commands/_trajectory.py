"""The trajectory options: ``--trajectory N`` (one of the thesis's) or a straight line ``--start X Y Z --end X Y Z
--vmax V --amax A`` (SI), checked, and the trajectory they ask for."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ._usage import UsageError

if TYPE_CHECKING:  # the heavy library parts are imported where they are used
    import numpy as np

    from ..params import DeltaParams
    from ..straight_line import LSPBProfile, Trajectory

LINE_OPTIONS = ("start", "end", "vmax", "amax")
"""The options of a straight-line trajectory (``--start X Y Z --end X Y Z --vmax V --amax A``)."""


def add_trajectory_options(parser: argparse.ArgumentParser, required: bool = True,
                           group: argparse._ArgumentGroup | None = None) -> argparse._ArgumentGroup:
    """``--trajectory N`` or ``--start X Y Z --end X Y Z --vmax V --amax A`` (SI), in ``group`` (default: a
    new group "trajectory"); with ``required``, :func:`trajectory_from_args` insists on one of them."""
    if group is None:
        group = parser.add_argument_group("trajectory (SI: m, m/s, m/s²)")
    group.add_argument("--trajectory", type=int, metavar="N", help="one of the thesis's trajectories 1–8")
    group.add_argument("--start", type=float, nargs=3, metavar=("X", "Y", "Z"),
                       help="a straight line from this platform position [m] (with --end, --vmax, --amax)")
    group.add_argument("--end", type=float, nargs=3, metavar=("X", "Y", "Z"), help="the line's end [m]")
    group.add_argument("--vmax", type=float, metavar="V", help="the line's cruise speed [m/s]")
    group.add_argument("--amax", type=float, metavar="A", help="the line's acceleration [m/s²]")
    parser.set_defaults(trajectory_required=required)
    return group


def given_line_options(args: argparse.Namespace) -> list[str]:
    """The line options an invocation gives, as ``--name`` in :data:`LINE_OPTIONS` order."""
    return [f"--{name}" for name in LINE_OPTIONS if getattr(args, name) is not None]


def missing_line_options(args: argparse.Namespace) -> list[str]:
    """The line options an invocation leaves out, as ``--name``."""
    return [f"--{name}" for name in LINE_OPTIONS if getattr(args, name) is None]


@dataclass(frozen=True)
class LineRequest:
    """The straight line an invocation asks for, before any sample is made.

    Attributes:
        start, end: (3,) [m]; profile: its LSPB time law; pas1, pas2: its thesis grid (50, 150 for a
        line of one's own); label: ``"thesis trajectory 3"`` or ``"line (…) → (…) m"``.
    """

    start: np.ndarray
    end: np.ndarray
    profile: LSPBProfile
    pas1: int
    pas2: int
    label: str


def line_from_args(args: argparse.Namespace) -> LineRequest | None:
    """The line of ``--trajectory N`` or ``--start --end --vmax --amax`` (see :func:`add_trajectory_options`),
    checked but not sampled (None if optional and absent): what an estimate needs before the samples.

    Raises:
        UsageError: both a built-in trajectory and line options, an incomplete line, or none when required.
        InvalidParametersError: an unknown trajectory, bad end points, speed or acceleration.
    """
    from ..reference import thesis_trajectory
    from ..straight_line import builtin_profile, line_profile

    line = given_line_options(args)
    if args.trajectory is not None:
        if line:
            raise UsageError("give either --trajectory N or --start/--end/--vmax/--amax, not both")
        start, end, profile = builtin_profile(args.trajectory)
        spec = thesis_trajectory(args.trajectory)
        return LineRequest(start, end, profile, spec.pas1, spec.pas2, f"thesis trajectory {args.trajectory}")
    if len(line) == len(LINE_OPTIONS):
        start, end, profile = line_profile(args.start, args.end, args.vmax, args.amax)
        shown = [", ".join(f"{v:g}" for v in point) for point in (start, end)]
        return LineRequest(start, end, profile, 50, 150, f"line ({shown[0]}) → ({shown[1]}) m")
    if line:
        raise UsageError(f"a line trajectory also needs {' '.join(missing_line_options(args))}")
    if args.trajectory_required:
        raise UsageError("give --trajectory N or --start X Y Z --end X Y Z --vmax V --amax A")
    return None


def trajectory_from_args(args: argparse.Namespace, params: DeltaParams, *, dt: float | None = 1e-3,
                         grid: str = "uniform") -> Trajectory | None:
    """The trajectory an invocation asks for (see :func:`add_trajectory_options`), or None if optional and absent.

    Args:
        dt: uniform time step [s] (None: the grid's default); grid: ``"uniform"`` or ``"thesis"``.

    Raises:
        UsageError: both a built-in trajectory and line options, an incomplete line, or none when required.
    """
    from ..straight_line import sample_line, thesis_grid, uniform_grid

    request = line_from_args(args)
    if request is None:
        return None
    if grid == "thesis":
        t, phase = thesis_grid(request.profile, request.pas1, request.pas2)
    elif grid == "uniform":
        t, phase = uniform_grid(request.profile, 1e-3 if dt is None else dt)
    else:
        raise UsageError(f"unknown grid {grid!r}")
    return sample_line(params, request.start, request.end, request.profile, t, phase)
