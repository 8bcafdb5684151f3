"""``delta-pin record``: a ROS 2 recording (rosbag2: MCAP or SQLite 3) of a trajectory or a pick-and-place cycle."""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from ._budget import Budget, add_budget_options
from ._control_loop import LOOP_DEFAULTS, add_loop_options, check_control_budget, control_options
from ._cycle_inputs import DEFAULT_RATE_FRACTION, add_cycle_options, check_planning_budget, cycle_inputs
from ._inputs import input_file
from ._limits import LimitWatch, add_strict_option, warn_or_refuse
from ._outputs import Outputs, move_into, output_dir, staged_dir
from ._progress import progress_bar
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._trajectory import add_trajectory_options, given_line_options, line_from_args
from ._usage import UsageError
from ._values import check_range

if TYPE_CHECKING:  # the library is imported inside the handler, so that --help stays fast
    from ..export.recording import RobotStates
    from ..params import DeltaParams
    from ..straight_line import Trajectory

FORMAT_CHOICES = ("mcap", "sqlite3")

CONTROLLERS = ("pd", "pd-gravity", "pd-feedforward", "computed-torque")
"""``--control``: one of :data:`delta_pin.sim.servo.CONTROLLERS` (the same list; kept here so that ``--help`` does
not import the simulation)."""

DEFAULT_DT = 1e-3
"""The time between samples without --control [s]."""

SAMPLE_BYTES = 4_000
"""Memory per recorded sample [bytes]: every joint's state, the TF transforms and the serialized messages."""

BASE_BYTES = 100e6
"""Memory of the model and writer set-up [bytes]."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "record", help="write a ROS 2 recording (MCAP or SQLite 3) for Foxglove, RViz and ros2 bag play",
        description="Record a motion as rosbag2: /joint_states (every joint of the URDF, passive ones included; "
                    "efforts = the motor torques of delta-pin torques, 0 where no motor acts), /tf, /tf_static, "
                    "/robot_description and the platform path (/platform_path, a LINE_STRIP marker), one sample "
                    "every --dt. With --control CONTROLLER the motion recorded is the MuJoCo plant's tracking it "
                    "in closed loop (as delta-pin control runs it), one sample per controller tick, efforts = the "
                    "applied torques. OUT.mcap or OUT.db3 is one file (Foxglove opens an .mcap directly); any other "
                    "name is a new bag directory. SI units; time stamps start at --start-time.")
    what = p.add_argument_group("what to record (one of them)")
    add_trajectory_options(p, required=False, group=what)
    what.add_argument("--cycle", action="store_true",
                      help="a pick-and-place cycle, planned from the options below as delta-pin cycle does")
    add_cycle_options(p.add_argument_group("cycle (with --cycle; as in delta-pin cycle)"))
    loop = p.add_argument_group("closed loop (with --control; as in delta-pin control)")
    loop.add_argument("--control", choices=CONTROLLERS, metavar="CONTROLLER",
                      help=f"record the plant tracking the motion in closed loop with this controller "
                           f"({', '.join(CONTROLLERS)})")
    loop.add_argument("--rate-fraction", type=float, metavar="F",
                      help="with --cycle: play the minimum-time cycle at this fraction of its speed, in (0, 1] "
                           f"(default {DEFAULT_RATE_FRACTION:g}, as delta-pin control)")
    add_loop_options(p, loop)
    add_robot_options(p)
    out = p.add_argument_group("output")
    out.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.mcap",
                     help="the recording: OUT.mcap or OUT.db3 (one file, replaced if it exists), or BAGDIR, a name "
                          "without an extension (a bag directory: new, empty, or with --force)")
    add_strict_option(out, "a line")
    out.add_argument("--force", action="store_true",
                     help="write a bag directory into a non-empty BAGDIR (its files of the same name are replaced, "
                          "the others left alone)")
    out.add_argument("--format", choices=FORMAT_CHOICES, default=None,
                     help="storage format (default: from the suffix, .db3 → sqlite3, else mcap)")
    out.add_argument("--dt", type=float, default=None, metavar="S",
                     help="time between samples [s] (default 0.001; with --control the controller's ticks)")
    out.add_argument("--start-time", type=float, default=0.0, metavar="S",
                     help="time stamp of the first sample [s] (default 0; play with --clock and use_sim_time)")
    add_budget_options(p)
    p.set_defaults(func=run)


def _mode(args: argparse.Namespace) -> str:
    """``"trajectory"`` (a built-in or a line) or ``"cycle"``, after checking the options fit together."""
    line = given_line_options(args)
    trajectory = args.trajectory is not None or bool(line)
    cycle_only = ("pick", "place", "cycle_time", "max_speed", "max_accel") + (() if args.control else ("motor",))
    cycle_given = [f"--{name.replace('_', '-')}" for name in cycle_only if getattr(args, name) is not None]
    if args.cycle and trajectory:
        raise UsageError("delta-pin record: give either --trajectory N (or a line) or --cycle, not both")
    if args.cycle:
        return "cycle"
    if cycle_given:
        raise UsageError(f"delta-pin record: {', '.join(cycle_given)} {'needs' if len(cycle_given) == 1 else 'need'} "
                         "--cycle")
    if not trajectory:
        raise UsageError("delta-pin record: give --trajectory N, --start X Y Z --end X Y Z --vmax V --amax A, or "
                         "--cycle [--pick X Y Z --place X Y Z]")
    return "trajectory"


def run(args: argparse.Namespace) -> int:
    from ..export.recording import storage_of, write_recording

    mode = _mode(args)
    if args.control is not None and args.dt is not None:
        raise UsageError("--dt does not apply with --control: the recording has one sample per controller tick "
                         "(set --rate)")
    if args.control is None:
        given = _changed_loop_options(args)
        if given:
            raise UsageError(f"{given[0]} applies only with --control")
    if args.rate_fraction is not None and not (args.control and mode == "cycle"):
        raise UsageError("--rate-fraction applies only with --control and --cycle")
    dt = DEFAULT_DT if args.dt is None else args.dt
    check_range("--dt", dt, 0.0, None, unit="s")
    check_range("--start-time", args.start_time, 0.0, 1e9, unit="s", low_open=False)
    # a format that contradicts the suffix fails before any computing
    storage, single_file = storage_of(args.output, args.format)
    outputs = Outputs()
    if single_file:
        outputs.add(args.output, "-o/--output", "recording")
        if args.force:
            raise UsageError("--force applies to a bag directory; a file (.mcap, .db3) is replaced as every -o is")
    else:
        if args.output.suffix:  # the format follows the extension: .txt names no recording
            raise UsageError(f"-o/--output {args.output}: writes a rosbag2 recording, so it needs the extension "
                             f".mcap or .db3, or none for a bag directory (got '{args.output.suffix}')")
        output_dir(args.output, "-o/--output", force=args.force)
    budget = Budget.from_args(args)
    if args.control is not None:
        params, states = _control_states(args, mode, budget)
    elif mode == "cycle":
        params, states = _cycle_states(args, dt, budget)
    else:
        params, states = _trajectory_states(args, dt, budget)
    with outputs, progress_bar("recording", None, "sample"), staged_dir(
            args.output if not single_file and args.output.exists() else None) as scratch:
        def write(path: Path) -> None:
            write_recording(path, states, params, args.mass_model, storage=storage, start_time=args.start_time)

        def write_named(path: Path) -> None:
            # the storage file's metadata names its own file: written under the output's name, not the temporary
            # one (which would make each run's bytes differ and name a file that is gone), then moved onto it
            with tempfile.TemporaryDirectory(prefix=".delta-pin-record-", dir=path.parent) as folder:
                named = Path(folder) / args.output.name
                write(named)
                os.replace(named, path)

        if single_file:
            outputs.write(outputs.files[0], write_named)
        else:  # write_recording fills a scratch directory and moves it into place (into an existing one: its files)
            try:
                if scratch is None:
                    write(args.output)
                else:
                    write(scratch / args.output.name)
                    move_into(scratch / args.output.name, args.output)
            except OSError as exc:
                raise UsageError(f"cannot write {args.output}: {exc.strerror or exc}") from None
    span = float(states.t[-1] - states.t[0]) if len(states.t) else 0.0
    print(f"wrote {args.output}: a rosbag2 recording ({storage}) of {len(states.t)} samples over {span:.4g} s")
    return 0


def _changed_loop_options(args: argparse.Namespace) -> list[str]:
    """The loop and plant options given a value other than their default (they need --control)."""
    changed = []
    for dest, default in LOOP_DEFAULTS.items():
        value = getattr(args, dest)
        if (tuple(value) if isinstance(value, list) else value) != default:  # nargs=2 parses to a list
            changed.append(f"--{dest.replace('_', '-')}")
    return changed


def _check_limits(args: argparse.Namespace, label: str, params: DeltaParams, traj: Trajectory) -> None:
    """The warning of a line that leaves the workspace limits, as ``delta-pin torques`` gives it (``--strict``
    refuses it)."""
    watch = LimitWatch(params)
    watch.update(traj.t, traj.p, traj.theta)
    warn_or_refuse("delta-pin record", f"the {label}", watch, args.strict, "such a line")


def _check_samples(budget: Budget, what: str, samples: float) -> None:
    budget.check(what, samples=samples, memory_bytes=samples * SAMPLE_BYTES + BASE_BYTES, advice="a larger --dt")


def _trajectory_states(args: argparse.Namespace, dt: float, budget: Budget) -> tuple[DeltaParams, RobotStates]:
    """A thesis trajectory or a line, and its torques as ``delta-pin torques`` computes them (same grid)."""
    from ..dynamics.dispatch import torques
    from ..export.recording import RobotStates
    from ..straight_line import grid_size, sample_line, uniform_grid

    params = robot_params(args)
    line = line_from_args(args)
    assert line is not None  # _mode saw a trajectory or a line; line_from_args raised if incomplete
    _check_samples(budget, f"the {line.label} at dt = {dt:g} s", grid_size(line.profile, dt))
    t, phase = uniform_grid(line.profile, dt)
    traj = sample_line(params, line.start, line.end, line.profile, t, phase)
    _check_limits(args, line.label, params, traj)
    tau = torques(params, traj.joints, "pinocchio", args.mass_model)
    return params, RobotStates.from_joint_motion(traj.t, traj.joints, tau)


def _cycle_states(args: argparse.Namespace, dt: float, budget: Budget) -> tuple[DeltaParams, RobotStates]:
    """A planned cycle on the grid of ``delta-pin cycle``'s CSV (every --dt, plus its legs' ends), with its torques."""
    from ..export.recording import states_from_motion
    from ..motion import check_step, uniform_count

    inputs = cycle_inputs(args)
    check_planning_budget(budget, inputs)
    with progress_bar("planning", None, "solve") as update:
        cycle = inputs.plan(update=update)
    step = check_step(dt, cycle.cycle_time, "cycle")
    _check_samples(budget, f"the cycle's recording ({cycle.cycle_time:.4g} s at dt = {step:g} s)",
                   uniform_count(cycle.cycle_time, step, include=len(cycle.legs)))
    data = cycle.sample(step)
    assert data.tau is not None  # a cycle's samples carry its torques
    return inputs.params, states_from_motion(cycle, data.t, data.tau)


def _control_states(args: argparse.Namespace, mode: str, budget: Budget) -> tuple[DeltaParams, RobotStates]:
    """The plant of a closed-loop run at the controller's ticks: the joints closed in closed form about MuJoCo's
    platform position, velocity and acceleration at each tick, the efforts the applied (clipped) torques."""
    from ..export.recording import RobotStates
    from ..kinematics import joint_motion
    from ..motion import Motion
    from ..motor import MotorParams
    from ..sim.control_run import run_control
    from ..sim.time_scaled import TimeScaled
    from ..straight_line import grid_size, sample_line, uniform_grid

    options = control_options(args)
    motion: Motion
    if mode == "cycle":
        inputs = cycle_inputs(args)
        check_planning_budget(budget, inputs)
        fraction = DEFAULT_RATE_FRACTION if args.rate_fraction is None else args.rate_fraction
        TimeScaled.check_fraction(fraction)
        with progress_bar("planning", None, "solve") as update:
            motion = TimeScaled(inputs.plan(update=update), fraction)
        params, motor = inputs.params, inputs.motor
    else:
        motor_file = input_file(args.motor, "--motor")
        motor = MotorParams.from_toml(motor_file) if motor_file is not None else MotorParams.example()
        params = robot_params(args)
        line = line_from_args(args)
        assert line is not None  # _mode saw a trajectory or a line
        _check_samples(budget, f"the {line.label} at dt = {DEFAULT_DT:g} s", grid_size(line.profile, DEFAULT_DT))
        t, phase = uniform_grid(line.profile, DEFAULT_DT)
        line_motion = sample_line(motor.apply_to(params), line.start, line.end, line.profile, t, phase)
        _check_limits(args, line.label, params, line_motion)
        motion = line_motion
    check_control_budget(budget, motion, options)
    with progress_bar("control", None, "run"):
        run = run_control(motion, args.control, motor, options)[args.control]
    ticks = run.tau.shape[0]
    if run.a is None:
        raise UsageError("internal error: the run logged no acceleration")
    joints = joint_motion(params, run.p[:ticks], run.v, run.a)
    return params, RobotStates.from_joint_motion(run.t[:ticks], joints, run.tau)
