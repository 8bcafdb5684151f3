"""The options and inputs of a pick-and-place cycle, shared by every command that plans one (``cycle``, ``steps``,
``record --cycle``, ``control --cycle``): the options, their checks, what they ask for (:class:`CycleInputs`) and
the planning's budget."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ._budget import Budget
from ._conveyor import add_conveyor_options, conveyor_task
from ._inputs import input_file
from ._progress import Update
from ._robot import robot_params
from ._usage import UsageError
from ._values import check_count, check_range

if TYPE_CHECKING:  # the library is imported inside the handler, so that --help stays fast
    from ..cycle.conveyor.task import ConveyorTask
    from ..cycle.solution import Cycle
    from ..cycle.task import CycleTask, SolverOptions
    from ..motor import MotorParams
    from ..params import DeltaParams

POINTS_RANGE = (20, 10_000_000)
"""``--points`` per leg: at least 20 (a grid that resolves a fillet); the budget bounds it further."""

DEFAULT_PICK = (-0.1525, 0.0, -0.6)
DEFAULT_PLACE = (0.1525, 0.0, -0.6)
DEFAULT_HEIGHT = 0.025
"""A cycle's pick and place [m] and lift [m] without ``--pick``, ``--place``, ``--height``, in every command that
plans one (``cycle``, ``steps``, ``record --cycle``, ``control --cycle``): the benchmark cycle, 25 mm up, 305 mm
across, 25 mm down, in the middle of the thesis robot's workspace."""

DEFAULT_RATE_FRACTION = 0.9
"""``--rate-fraction`` of ``control --cycle`` and ``record --cycle --control``: the share of its minimum-time speed a
cycle is played at in closed loop (the envelope keeps a margin for the feedback)."""


def add_cycle_options(p: argparse.ArgumentParser | argparse._ArgumentGroup,
                      default_motor: str = "the illustrative example motor") -> None:
    """The options of a cycle (``--pick`` … ``--energy-points``), shared by ``delta-pin cycle``, ``delta-pin record
    --cycle`` and ``delta-pin steps``; ``default_motor`` names the motor used without ``--motor`` in its help
    (:func:`cycle_inputs` takes the same choice). ``--pick`` and ``--place`` parse to None when not given (so that
    ``record`` can tell them given without ``--cycle``); :func:`cycle_inputs` puts in :data:`DEFAULT_PICK` and
    :data:`DEFAULT_PLACE`, as ``control --cycle`` does."""
    p.add_argument("--pick", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   help=f"pick point [m] (default {' '.join(f'{v:g}' for v in DEFAULT_PICK)})")
    p.add_argument("--place", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   help=f"place point [m] (default {' '.join(f'{v:g}' for v in DEFAULT_PLACE)})")
    p.add_argument("--height", type=float, default=DEFAULT_HEIGHT, metavar="H",
                   help=f"lift above the higher of the two points [m] (default {DEFAULT_HEIGHT:g})")
    p.add_argument("--path", choices=("ph", "corner"), default="ph",
                   help="ph: G2 path of PH quintics (default); corner: straight up, across, down, stopping at corners")
    p.add_argument("--objective", default="time", metavar="time|energy|kappa=K",
                   help="minimum time (default), minimum copper losses, or the seed's cost with κ = K ∈ [0, 1]")
    p.add_argument("--cycle-time", type=float, metavar="S",
                   help="with --objective energy: the fixed cycle time [s] to minimize the copper losses in")
    p.add_argument("--motor", type=Path, metavar="FILE.toml",
                   help=f"motor parameters in TOML (default: {default_motor})")
    p.add_argument("--payload", type=float, default=0.0, metavar="KG",
                   help="mass of the picked object [kg], carried from pick to place (default 0)")
    p.add_argument("--max-speed", type=float, metavar="M/S", help="optional platform speed cap [m/s]")
    p.add_argument("--max-accel", type=float, metavar="M/S2", help="optional platform acceleration cap [m/s²]")
    p.add_argument("--max-grip-force", type=float, metavar="N",
                   help="gripper holding force [N]: on the legs that carry the payload, payload·|a − g| stays below it "
                        "(minimum-time objective; needs --payload)")
    p.add_argument("--max-payload-accel", type=float, metavar="M/S2",
                   help="platform acceleration cap [m/s²] on the legs that carry the payload (minimum-time objective)")
    p.add_argument("--max-jerk", type=float, metavar="M/S3",
                   help="platform jerk limit |d³p/dt³| [m/s³] (minimum-time objective; needs the timing extra: CasADi)")
    p.add_argument("--max-torque-rate", type=float, metavar="NM/S",
                   help="limit on each motor's |dτ/dt| at the arm [N·m/s] (minimum-time objective; the timing extra)")
    p.add_argument("--points", type=int, default=1000, metavar="N",
                   help=f"grid points per leg of the minimum-time timing, at least {POINTS_RANGE[0]} (default 1000)")
    p.add_argument("--energy-points", type=int, default=None, metavar="N",
                   help=f"grid points per leg of the energy and kappa timings, at least {POINTS_RANGE[0]} "
                        "(default 300)")
    add_conveyor_options(p)


def parse_objective(text: str) -> tuple[str, float | None]:
    """``time`` | ``energy`` | ``kappa=K`` → (objective, κ)."""
    from ..cycle.timing.energy import check_kappa

    text = text.strip()
    if text in ("time", "energy"):
        return text, None
    name, sep, value = text.partition("=")
    if name.strip() == "kappa" and sep:
        try:
            kappa = float(value)
        except ValueError:
            raise UsageError(f"--objective kappa=K needs a number K in [0, 1], got {value!r}") from None
        return "kappa", check_kappa(kappa)
    raise UsageError(f"--objective must be time, energy or kappa=K, got {text!r}")


@dataclass(frozen=True)
class CycleInputs:
    """What the options of :func:`add_cycle_options` and the robot options ask for, checked."""

    params: DeltaParams
    motor: MotorParams
    task: CycleTask
    options: SolverOptions
    objective: str
    kappa: float | None
    cycle_time: float | None
    conveyor: ConveyorTask | None = None

    def plan(self, progress: Callable[[int, int], None] | None = None, update: Update | None = None) -> Cycle:
        """The planned cycle (:func:`delta_pin.cycle.plan_cycle`, or with a belt the conveyor cycle of
        :func:`delta_pin.cycle.conveyor.plan.plan_conveyor`); ``update``: a progress bar's (:func:`progress_bar`), which
        then shows the legs' solves and, with a rate limit, the IPOPT iterations of its timing."""
        from ..cycle.planner import plan_cycle

        if update is not None:
            progress = progress or update

            def on_iteration(k: int) -> None:
                update(None, note=f"IPOPT iteration {k}")
        if self.conveyor is not None:
            from ..cycle.conveyor.plan import plan_conveyor

            return plan_conveyor(self.params, self.motor, self.conveyor, options=self.options, progress=progress).cycle
        return plan_cycle(self.params, self.motor, self.task, objective=self.objective, kappa=self.kappa,
                          cycle_time=self.cycle_time, options=self.options, progress=progress,
                          on_iteration=on_iteration if update is not None else None)


def cycle_inputs(args: argparse.Namespace, default_motor: str = "example") -> CycleInputs:
    """Check the options of :func:`add_cycle_options` (and the robot options) and build what they ask for;
    nothing is planned yet; without ``--motor`` the packaged ``default_motor``
    (:meth:`~delta_pin.motor.MotorParams.packaged`). Raises :class:`UsageError` or a package error,
    naming the value and the limit."""
    from ..cycle.task import DEFAULT_ENERGY_POINTS, CycleTask, SolverOptions
    from ..motor import MotorParams

    objective, kappa = parse_objective(args.objective)
    if args.cycle_time is not None and objective != "energy":
        raise UsageError("--cycle-time applies only to --objective energy")
    check_range("--cycle-time", args.cycle_time, 0.0, 1e4, unit="s")
    check_range("--max-speed", args.max_speed, 0.0, 1e3, unit="m/s")
    check_range("--max-accel", args.max_accel, 0.0, 1e5, unit="m/s²")
    check_range("--payload", args.payload, 0.0, 1e4, unit="kg", low_open=False)
    check_range("--max-grip-force", args.max_grip_force, 0.0, 1e6, unit="N")
    check_range("--max-payload-accel", args.max_payload_accel, 0.0, 1e5, unit="m/s²")
    check_range("--max-jerk", args.max_jerk, 0.0, 1e9, unit="m/s³")
    check_range("--max-torque-rate", args.max_torque_rate, 0.0, 1e9, unit="N·m/s")
    for flag, value in (("--max-grip-force", args.max_grip_force), ("--max-payload-accel", args.max_payload_accel),
                        ("--max-jerk", args.max_jerk), ("--max-torque-rate", args.max_torque_rate)):
        if value is not None and objective != "time":
            raise UsageError(f"{flag} applies only to --objective time")
    if args.max_grip_force is not None and args.payload == 0.0:
        raise UsageError("--max-grip-force needs a --payload > 0 kg (the product it holds)")
    check_count("--points", args.points, *POINTS_RANGE)
    if args.energy_points is not None:
        check_count("--energy-points", args.energy_points, *POINTS_RANGE)
    motor_file = input_file(args.motor, "--motor")
    params = robot_params(args)
    motor = MotorParams.from_toml(motor_file) if motor_file is not None else MotorParams.packaged(default_motor)
    task = CycleTask(DEFAULT_PICK if args.pick is None else args.pick,
                     DEFAULT_PLACE if args.place is None else args.place, args.height, payload=args.payload,
                     path_kind=args.path,
                     max_speed=args.max_speed, max_accel=args.max_accel, max_grip_force=args.max_grip_force,
                     max_payload_accel=args.max_payload_accel, max_jerk=args.max_jerk,
                     max_torque_rate=args.max_torque_rate)
    energy_points = DEFAULT_ENERGY_POINTS if args.energy_points is None else args.energy_points
    options = SolverOptions(n_points=args.points, n_energy=energy_points, mass_model=args.mass_model)
    return CycleInputs(params, motor, task, options, objective, kappa, args.cycle_time,
                       conveyor_task(args, task, objective))


def check_planning_budget(budget: Budget, inputs: CycleInputs, pareto: bool = False) -> None:
    """Refuse a plan above ``budget`` before any solve (``pareto``: the Pareto front of the figure too)."""
    from ..cycle.cost import (
        BASE_BYTES,
        PLAN_BYTES_PER_POINT,
        PLAN_SAMPLES_PER_POINT,
        RATE_BYTES_PER_POINT,
        RATE_SAMPLES_PER_POINT,
        SOLVES_PER_PLAN,
    )
    from ..cycle.planner import DEFAULT_KAPPAS

    legs, n, n_energy = len(inputs.task.legs), inputs.options.n_points, inputs.options.n_energy
    front_solves = legs * len(DEFAULT_KAPPAS) if pareto else 0
    points = legs * n + (legs * n_energy if inputs.objective != "time" else 0)
    points *= 1 if inputs.conveyor is None else SOLVES_PER_PLAN  # the intercept's solves
    points += front_solves * n_energy + (legs * n if front_solves else 0)
    rated = inputs.task.max_jerk is not None or inputs.task.max_torque_rate is not None
    budget.check(f"planning the cycle ({legs} legs of {n} points)",
                 samples=points * PLAN_SAMPLES_PER_POINT + (legs * n * RATE_SAMPLES_PER_POINT if rated else 0),
                 memory_bytes=points * PLAN_BYTES_PER_POINT + BASE_BYTES + (n * RATE_BYTES_PER_POINT if rated else 0),
                 advice="fewer --points")
