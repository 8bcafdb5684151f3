"""Subcommands of the ``delta-pin`` command line, one module each, and the parts they share.

:mod:`delta_pin.cli` builds the parser from the subcommand modules and turns errors into exit
codes; the subcommands import their shared parts from here, never from :mod:`delta_pin.cli`, so
the dependency runs one way (``cli`` → ``commands``).

Each subcommand module has ``register(subparsers)`` and imports the heavy library parts inside
its handler, so ``--help`` stays fast. The promise every subcommand keeps (exit 2 and one line for a
bad input, no partial output file, a resource budget, progress) is stated in :mod:`delta_pin.commands._usage`;
the parts that keep it are private modules named for what they hold (``_values``, ``_inputs``, ``_outputs``,
``_writers``, ``_budget``, ``_progress``).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TypeAlias

from ..description import MASS_MODELS
from ..params import DeltaParams
from ._inputs import input_file
from ._outputs import Outputs
from ._usage import UsageError

if TYPE_CHECKING:  # the heavy library parts are imported where they are used
    import numpy as np

    from ..straight_line import LSPBProfile, Trajectory

Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"
"""What ``register(subparsers)`` of each subcommand module adds its parser to."""

LINE_OPTIONS = ("start", "end", "vmax", "amax")
"""The options of a straight-line trajectory (``--start X Y Z --end X Y Z --vmax V --amax A``)."""

__all__ = [
    "LINE_OPTIONS",
    "LineRequest",
    "Subparsers",
    "add_robot_options",
    "add_trajectory_options",
    "given_line_options",
    "line_from_args",
    "missing_line_options",
    "robot_params",
    "trajectory_from_args",
    "write_output",
    "write_text",
]


def add_robot_options(parser: argparse.ArgumentParser, mass_model: bool = True) -> None:
    """``--params FILE``, ``--set NAME=VALUE`` and (optionally) ``--mass-model``."""
    group = parser.add_argument_group("robot")
    group.add_argument("--params", metavar="FILE.toml", type=Path,
                       help="robot parameters in TOML (SI; angles in rad, or NAME_deg in degrees)")
    group.add_argument("--set", metavar="NAME=VALUE", action="append", default=[], dest="assignments",
                       help="override one parameter, e.g. --set L1=0.5 or --set theta1_step_deg=2 (repeatable)")
    if mass_model:
        group.add_argument("--mass-model", choices=MASS_MODELS, default="lumped",
                           help="mass model of the description (default: lumped, the thesis's model)")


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


def robot_params(args: argparse.Namespace) -> DeltaParams:
    """The parameters an invocation asks for: defaults, then ``--params`` (checked by :func:`input_file`),
    then ``--set``."""
    path = input_file(args.params, "--params")
    params = DeltaParams.from_toml(path) if path is not None else DeltaParams()
    return params.with_assignments(args.assignments)


def write_text(text: str, output: Path | None, kind: str = "urdf", option: str = "-o/--output") -> None:
    """Write ``text`` to ``output`` (all or nothing, an extension of ``kind``), or to stdout without one."""
    if output is None:
        sys.stdout.write(text)
        return
    outputs = Outputs()
    spec = outputs.add(output, option, kind)
    assert spec is not None
    with outputs:
        outputs.write(spec, lambda path: path.write_text(text, encoding="utf-8"))


def write_output(path: Path, writer: Callable[[Path], object], *, prog: str | None = None) -> None:
    """Run ``writer`` on a temporary file next to ``path`` and rename it into place on success.

    A one-file :class:`Outputs` (any extension). Commands with several files, or with computing still
    to do, declare them on an :class:`Outputs` first instead, so that nothing is computed for an
    output that cannot be written and a failure leaves none of them.

    Args:
        writer: writes the file, e.g. ``lambda p: np.savetxt(p, table)`` or a figure's save.
        prog: the message's prefix (``"delta-pin workspace"`` gives "delta-pin workspace: error: …");
            without it the command line adds its own ("delta-pin: error: …").

    Raises:
        UsageError: ``cannot write PATH: REASON``.
    """
    outputs = Outputs()
    try:
        spec = outputs.add(Path(path), "output", "any")
        assert spec is not None
        with outputs:
            outputs.write(spec, writer)
    except UsageError as exc:
        if prog:
            raise UsageError(f"{prog}: error: {exc}") from None
        raise
