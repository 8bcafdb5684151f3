"""``delta-pin control``: closed-loop control on the MuJoCo plant (PD, gravity, feed-forward, computed torque)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._budget import Budget, add_budget_options
from ._control_loop import add_loop_options, check_control_budget, control_options
from ._cycle_inputs import DEFAULT_HEIGHT, DEFAULT_PICK, DEFAULT_PLACE, DEFAULT_RATE_FRACTION
from ._inputs import input_file
from ._outputs import Outputs
from ._progress import progress_bar
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._usage import UsageError
from ._values import check_range
from ._writers import json_text, write_csv

if TYPE_CHECKING:  # the library is imported inside the handler, so that --help stays fast
    from ..motion import Motion
    from ..sim.sampled_loop import ControlRun

CONTROLLER_CHOICES = ("pd", "pd-gravity", "pd-feedforward", "computed-torque", "all")
"""``--controller``: one of :data:`delta_pin.sim.servo.CONTROLLERS` or all four (the same list; kept here so that
``--help`` does not import the simulation)."""

COLUMNS = ("x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "ax_m_s2", "ay_m_s2", "az_m_s2", "motor1_rad",
           "motor2_rad", "motor3_rad", "tau_cmd1_Nm", "tau_cmd2_Nm", "tau_cmd3_Nm", "tau1_Nm", "tau2_Nm", "tau3_Nm")
"""A controller's CSV columns, the unit in each name: MuJoCo's platform [m], its velocity [m/s] and acceleration
[m/s²] at the tick, the encoder (motor) angles [rad], the commanded and applied torques at the arms [N·m]
(prefixed ``<controller>_`` when several controllers run)."""
SHARED = ("t_s", "x_ref_m", "y_ref_m", "z_ref_m", "motor_ref1_rad", "motor_ref2_rad", "motor_ref3_rad")
"""The columns all controllers share: the tick time [s] and the reference (platform [m], motor angles [rad])."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "control", help="closed-loop motion control on the MuJoCo plant: PD, gravity, feed-forward, computed torque",
        description="Track a thesis trajectory or a planned pick-and-place cycle in closed loop: the controller runs "
                    "at "
                    "--rate on encoder angles (--encoder-bits per motor turn, through the motor's gear ratio), its "
                    "torque held over each tick (optionally one tick late) and clipped by the motor's torque–speed "
                    "envelope; MuJoCo integrates the plant at its own fine step, which may differ from the "
                    "controller's model (--plant-mass-model, --payload-error, --friction). SI units.")
    what = p.add_argument_group("reference (one of)")
    what.add_argument("--trajectory", type=int, metavar="N", help="one of the thesis's trajectories 1–8")
    what.add_argument("--cycle", action="store_true", help="a pick-and-place cycle (minimum time, then slowed to "
                                                           "--rate-fraction of its speed)")
    cyc = p.add_argument_group("cycle (with --cycle)")
    cyc.add_argument("--pick", type=float, nargs=3, metavar=("X", "Y", "Z"),
                     help=f"pick point [m] (default {' '.join(f'{v:g}' for v in DEFAULT_PICK)}, as delta-pin cycle)")
    cyc.add_argument("--place", type=float, nargs=3, metavar=("X", "Y", "Z"),
                     help=f"place point [m] (default {' '.join(f'{v:g}' for v in DEFAULT_PLACE)}, as delta-pin cycle)")
    cyc.add_argument("--height", type=float, metavar="H",
                     help=f"lift above the higher point [m] (default {DEFAULT_HEIGHT:g})")
    cyc.add_argument("--path", choices=("ph", "corner"), help="ph (default) or corner")
    cyc.add_argument("--payload", type=float, metavar="KG", help="the picked object's mass [kg] (default 0)")
    cyc.add_argument("--rate-fraction", type=float, metavar="F",
                     help="play the minimum-time cycle at this fraction of its speed, in (0, 1] (default "
                          f"{DEFAULT_RATE_FRACTION:g}: the envelope keeps a margin for the feedback)")
    loop = p.add_argument_group("controller and loop")
    loop.add_argument("--controller", choices=CONTROLLER_CHOICES, required=True,
                      help="pd, pd-gravity, pd-feedforward, computed-torque, or all four on the same plant")
    add_loop_options(p, loop)
    loop.add_argument("--motor", type=Path, metavar="FILE.toml",
                      help="motor parameters (envelope, gear ratio, rotor inertia; default: the example motor)")
    add_robot_options(p)
    p.add_argument("-o", "--output", type=Path, metavar="OUT.csv",
                   help="CSV, one row per controller tick (optional)")
    p.add_argument("--plot", type=Path, metavar="OUT.png",
                   help="figure (.png, .svg or .pdf): the controllers' errors and torques overlaid")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of a table")
    add_budget_options(p)
    p.set_defaults(func=run)


CYCLE_OPTIONS = ("pick", "place", "height", "path", "payload", "rate_fraction")


def reference_motion(args: argparse.Namespace) -> tuple[Motion, str, Any]:
    """The reference an invocation asks for, a label for it, and the motor (:class:`MotorParams`).

    Raises:
        UsageError: neither or both of --trajectory and --cycle, cycle options without --cycle.
    """
    from ..motor import MotorParams

    if (args.trajectory is None) == (not args.cycle):
        raise UsageError("give one of --trajectory N or --cycle")
    given = [f"--{name.replace('_', '-')}" for name in CYCLE_OPTIONS if getattr(args, name) is not None]
    if args.trajectory is not None and given:
        raise UsageError(f"{given[0]} applies only to --cycle")
    check_range("--pick", None if args.pick is None else max(map(abs, args.pick)), None, 100.0, unit="m")
    check_range("--place", None if args.place is None else max(map(abs, args.place)), None, 100.0, unit="m")
    check_range("--height", args.height, 0.0, 100.0, unit="m")
    check_range("--payload", args.payload, 0.0, 1e4, unit="kg", low_open=False)
    check_range("--rate-fraction", args.rate_fraction, 0.0, 1.0)
    motor_file = input_file(args.motor, "--motor")
    params = robot_params(args)
    motor = MotorParams.from_toml(motor_file) if motor_file is not None else MotorParams.example()
    if args.trajectory is not None:
        from ..straight_line import builtin_trajectory

        return builtin_trajectory(args.trajectory, motor.apply_to(params)), f"trajectory {args.trajectory}", motor
    return planned_cycle(args, params, motor)


def planned_cycle(args: argparse.Namespace, params: Any, motor: Any) -> tuple[Motion, str, Any]:
    """The minimum-time cycle of the cycle options, slowed to the rate fraction."""
    from ..cycle.planner import plan_cycle
    from ..cycle.task import CycleTask, SolverOptions
    from ..sim.time_scaled import TimeScaled

    fraction = DEFAULT_RATE_FRACTION if args.rate_fraction is None else args.rate_fraction
    task = CycleTask(DEFAULT_PICK if args.pick is None else args.pick,
                     DEFAULT_PLACE if args.place is None else args.place,
                     DEFAULT_HEIGHT if args.height is None else args.height,
                     payload=0.0 if args.payload is None else args.payload,
                     path_kind="ph" if args.path is None else args.path)
    # check the fraction before the planning's second or so
    TimeScaled.check_fraction(fraction)
    with progress_bar("planning", None, "solve") as update:
        cycle = plan_cycle(params, motor, task, options=SolverOptions(mass_model=args.mass_model), progress=update)
    slowed = TimeScaled(cycle, fraction)
    return slowed, (f"cycle at {fraction:g} of its minimum-time speed ({slowed.duration:.4f} s; minimum "
                    f"{cycle.cycle_time:.4f} s)"), motor


def run(args: argparse.Namespace) -> int:
    from ..sim.control_run import run_control

    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    plot = outputs.add(args.plot, "--plot", "figure")
    options = control_options(args)
    plant = options.plant
    motion, label, motor = reference_motion(args)
    count = 4 if args.controller == "all" else 1
    check_control_budget(Budget.from_args(args), motion, options, count)
    with outputs, progress_bar("control", count, "controller") as update:
        done: list[str] = []

        def progress(name: str) -> None:
            done.append(name)
            update(len(done))

        runs = run_control(motion, args.controller, motor, options, progress=progress)
        if csv is not None:
            outputs.write(csv, lambda path: write_table(runs, path))
        if plot is not None:
            from ..viz.control_plots import control_figure

            outputs.write(plot, lambda path: control_figure(runs, path, title=f"Closed loop on {label}"))
    summary = {"reference": label, "rate_hz": options.rate_hz, "bandwidth_hz": options.bandwidth_hz,
               "damping": options.damping, "delay_ticks": options.delay_ticks, "plant_step_s": options.plant_step,
               "plant": {"mass_model": plant.mass_model or options.mass_model, "payload_error_kg": plant.payload_error,
                         "friction_viscous_Nms_rad": plant.viscous, "friction_coulomb_Nm": plant.coulomb},
               "controllers": {name: r.summary() for name, r in runs.items()}}
    sys.stdout.write(json_text(summary) if args.json else _table(summary))
    return 0


def write_table(runs: dict[str, ControlRun], path: Path) -> None:
    """One row per controller tick: the shared columns, then each controller's (prefixed when several)."""
    import numpy as np

    first = next(iter(runs.values()))
    ticks = first.tau.shape[0]
    blocks = [first.t[:ticks, None], first.p_ref[:ticks], first.theta_ref[:ticks]]
    header = list(SHARED)
    for name, r in runs.items():
        prefix = f"{name}_" if len(runs) > 1 else ""
        if r.a is None:
            raise UsageError("internal error: the run logged no acceleration")
        blocks += [r.p[:ticks], r.v, r.a, r.theta_measured, r.tau_cmd, r.tau]
        header += [prefix + c for c in COLUMNS]
    write_csv(path, header, np.hstack(blocks))


def _table(s: dict[str, Any]) -> str:
    """The comparison table: one row per controller."""
    def triple(values: list[float]) -> str:
        return " / ".join(f"{v:.1f}" for v in values)

    lines = [f"{s['reference']}, {s['rate_hz']:g} Hz, bandwidth {s['bandwidth_hz']:g} Hz, ζ = {s['damping']:g}"
             f"{', one-tick delay' if s['delay_ticks'] else ''}; plant {s['plant']['mass_model']}, payload error "
             f"{s['plant']['payload_error_kg']:g} kg, friction {s['plant']['friction_viscous_Nms_rad']:g} N·m·s/rad + "
             f"{s['plant']['friction_coulomb_Nm']:g} N·m, step {s['plant_step_s']:g} s",
             f"{'controller':<16} {'max error':>10} {'RMS error':>10} {'final':>10} {'settling':>9} "
             f"{'peak torque [N·m]':>22} {'RMS torque [N·m]':>22} {'saturated':>9} {'step':>8}"]
    for name, r in s["controllers"].items():
        settle = "—" if r["settling_time_s"] is None else f"{r['settling_time_s']:.3f} s"
        lines.append(f"{name:<16} {r['max_error_m']:>8.3g} m {r['rms_error_m']:>8.3g} m {r['final_error_m']:>8.3g} m "
                     f"{settle:>9} {triple(r['peak_torque_Nm']):>22} {triple(r['rms_torque_Nm']):>22} "
                     f"{100 * r['saturated_fraction']:>8.1f}% {r['step_time_us']:>5.1f} µs")
    return "\n".join(lines) + "\n"
