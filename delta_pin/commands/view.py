"""``delta-pin view``: the robot in meshcat, live or as a self-contained HTML animation."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from .. import interrupts
from ._budget import Budget, add_budget_options
from ._limits import LimitWatch, add_strict_option, nowhere, warn_or_refuse
from ._outputs import Outputs
from ._progress import progress_bar, progress_callback
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._trajectory import LINE_OPTIONS, add_trajectory_options, given_line_options, line_from_args, missing_line_options
from ._usage import UsageError
from ._values import check_range

if TYPE_CHECKING:  # the library parts are imported in the handler, so --help stays fast
    from ..motion import Motion
    from ..pinocchio_model import DeltaModel

_REPEAT_PAUSE = 1.0  # s the live viewer holds the end pose before playing the motion again

FPS_RANGE = (0.0, 1000.0)
"""``--fps`` lies in (0, 1000] frames/s: beyond any display's refresh rate is no animation."""

HTML_BYTES_PER_FRAME = 20_000
"""Memory of one frame of an HTML animation [bytes]: meshcat's keyframes of every drawn link and their
encoding in the page (measured: 16.6 KB; the page itself holds 2.5 KB of it)."""

LIVE_BYTES_PER_FRAME = 1_000
"""Memory of one frame played live [bytes]: its joint positions and platform point."""

BASE_BYTES = 100e6
"""Memory of the scene and the drawing modules [bytes]."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "view", help="show the robot in meshcat: a live viewer, or a self-contained HTML animation",
        description="Show the robot as built (base, motors, arms, each forearm's two rods with ball joints, platform) "
                    "in meshcat, at a pose or "
                    "moving along a straight-line trajectory whose path is drawn. Without --html it starts a "
                    "viewer on 127.0.0.1 only, prints its URL and plays the motion in real time, repeating "
                    "until Ctrl-C. With --html it writes one HTML file that needs no network: the scene and "
                    "the animation with play controls. Poses come from the closed-form kinematics, so the "
                    "loops are closed in every frame.")
    what = p.add_argument_group(
        "what to show (one of them; default: the platform at the centre of the workspace box)")
    what.add_argument("--position", nargs=3, type=float, metavar=("X", "Y", "Z"),
                      help="a static pose: the platform centre [m]")
    add_trajectory_options(p, required=False, group=what)
    show = p.add_argument_group("display")
    show.add_argument("--frames", action="store_true",
                      help="draw the link frames as triads (x red, y green, z blue), like RViz's tf view")
    show.add_argument("--workspace", action="store_true",
                      help="overlay the largest usable box and cylinder of the effective workspace (translucent)")
    show.add_argument("--torque-colors", action="store_true",
                      help="colour each arm by its motor's torque (blue −, grey 0, red +; a pose: holding torque)")
    show.add_argument("--fps", type=float, metavar="FPS",
                      help=f"animation frame rate [1/s], in (0, {FPS_RANGE[1]:g}] (default: 30)")
    show.add_argument("--html", type=Path, metavar="OUT.html",
                      help="write a self-contained HTML file (.html) instead of starting a live viewer")
    show.add_argument("--no-wait", action="store_true",
                      help="live viewer: play the motion once (or just draw the pose), then stop the server "
                           "and exit")
    show.add_argument("--open", action="store_true", help="live viewer: open its URL in the web browser")
    add_strict_option(show, "a pose or a line")
    add_robot_options(p, mass_model=False)
    add_budget_options(p)
    p.set_defaults(func=run)


def _mode(args: argparse.Namespace) -> str:
    """``"position"``, ``"trajectory"`` or ``"line"``, after checking the options fit together."""
    given = []
    if args.position is not None:
        given.append("--position")
    if args.trajectory is not None:
        given.append("--trajectory")
    line = given_line_options(args)
    if line:
        given.append("/".join(line))
    if len(given) > 1:
        raise UsageError(f"delta-pin view: choose one of --position, --trajectory or --start/--end/--vmax/--amax, "
                         f"got {' and '.join(given)}")
    if line and len(line) < len(LINE_OPTIONS):
        missing = ", ".join(missing_line_options(args))
        raise UsageError(f"delta-pin view: a line needs --start, --end, --vmax and --amax; missing {missing}")
    if args.html is not None and (args.no_wait or args.open):
        raise UsageError("delta-pin view: --no-wait and --open are for the live viewer, not for --html")
    return "trajectory" if args.trajectory is not None else "line" if line else "position"


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..pinocchio_model import DeltaModel
    from ..straight_line import sample_line
    from ..viz.frame_sampling import DEFAULT_FPS, animation_samples, configurations, frame_count
    from ..viz.html_export import write_html

    mode = _mode(args)
    fps = DEFAULT_FPS if args.fps is None else args.fps
    check_range("--fps", fps, *FPS_RANGE, unit="frames/s")
    budget = Budget.from_args(args)
    outputs = Outputs()
    html = outputs.add(args.html, "--html", "html")
    params = robot_params(args)
    model = DeltaModel(params)
    position = None
    motion = None
    frames = 1.0
    line = line_from_args(args)  # _mode has checked the options: no error of its own here
    if line is not None:
        # the line itself, sampled only where the viewer needs it (its frames), not on a grid of its own
        motion = sample_line(params, line.start, line.end, line.profile, line.profile.distinct_switch_times)
        frames = frame_count(motion.duration, fps) + len(motion.segments)
        per_frame = HTML_BYTES_PER_FRAME if html is not None else LIVE_BYTES_PER_FRAME
        budget.check(f"the animation of the {line.label} ({motion.duration:.4g} s at {fps:g} frames/s)",
                     samples=frames, memory_bytes=frames * per_frame + BASE_BYTES, advice="a smaller --fps")
        samples = animation_samples(model, motion, fps)  # an unreachable frame fails before a file or server
        watch = LimitWatch(params)
        watch.update(samples.t, samples.p, samples.theta)
        warn_or_refuse("delta-pin view", f"the {line.label}", watch, args.strict, "such a line")
    else:
        position = args.position if args.position is not None else [
            0.5 * (params.x_min + params.x_max), 0.5 * (params.y_min + params.y_max),
            0.5 * (params.z_min + params.z_max)]
        configurations(model, position)  # an unreachable pose fails before a server starts
        from ..kinematics import inverse_kinematics

        watch = LimitWatch(params, nowhere)
        watch.update(np.zeros(1), np.asarray(position, dtype=float), inverse_kinematics(params, position))
        shown = ", ".join(f"{v:g}" for v in position)
        warn_or_refuse("delta-pin view", f"the pose ({shown}) m", watch, args.strict, "such a pose")

    if html is not None:
        with outputs, progress_bar("recording", frames, "frame") as update:
            outputs.write(html, lambda path: write_html(
                path, model, position=position, motion=motion, frames=args.frames, fps=fps, workspace=args.workspace,
                torque_colors=args.torque_colors,
                title=f"delta_pin: {_describe(args, mode)}", progress=progress_callback(update)))
        return 0
    return _live(model, position, motion, fps, args)


def _live(model: DeltaModel, position: list[float] | None, motion: Motion | None, fps: float,
          args: argparse.Namespace) -> int:
    """Serve the scene until Ctrl-C or SIGTERM (or once, with --no-wait); the server is stopped on every way out.

    Run inside another program (a test), the signals are handled as the command line's entry handles them
    (:mod:`delta_pin.interrupts`): the drawing imports (≈ 1 s) and the scene set-up run to their end, then the
    signal stops the viewer.
    """
    from ..viz.meshcat_import import import_drawing_modules
    from ..viz.meshcat_server import MeshcatServer
    from ..viz.scene import DeltaScene

    try:
        with interrupts.installed():
            import_drawing_modules()  # imports run deferred: a signal cannot leave a library half imported
            with MeshcatServer() as server:
                print(server.url, flush=True)
                print("delta-pin view: open the URL above in a browser" + ("" if args.no_wait else "; Ctrl-C stops"),
                      file=sys.stderr, flush=True)
                with interrupts.deferred():  # the scene is set up whole or not at all
                    scene = DeltaScene(model, server.visualizer(), frames=args.frames,
                                       workspace=args.workspace, torque_colors=args.torque_colors)
                if args.open:
                    import webbrowser

                    webbrowser.open(server.url, new=2)
                if motion is None:
                    scene.show_position(position)
                else:
                    scene.play(motion, fps)
                for entry in scene.legend:  # a live page has no legend: say what the colours mean here
                    if entry.label != "platform path":
                        print(f"delta-pin view: {entry.label}", file=sys.stderr, flush=True)
                while not args.no_wait:  # until Ctrl-C: hold the pose, or replay the motion after a pause
                    if motion is None:
                        time.sleep(3600.0)
                    else:
                        time.sleep(_REPEAT_PAUSE)
                        scene.play(motion, fps)
    except KeyboardInterrupt:  # the normal way to leave the live viewer (Ctrl-C, or SIGTERM)
        print("delta-pin view: stopped", file=sys.stderr)
    return 0


def _describe(args: argparse.Namespace, mode: str) -> str:
    if mode == "trajectory":
        return f"thesis trajectory {args.trajectory}"
    if mode == "line":
        return f"line {tuple(args.start)} → {tuple(args.end)} m"
    return "pose" if args.position is None else f"pose {tuple(args.position)} m"
