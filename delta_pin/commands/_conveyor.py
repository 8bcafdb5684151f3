"""The conveyor options of a cycle (``delta-pin cycle`` and the commands sharing its options): a belt-speed pick
with intercept, a moving place, and ``cycle``'s belt-speed sweep (:mod:`delta_pin.cycle.conveyor`); checked
into a :class:`~delta_pin.cycle.conveyor.task.ConveyorTask`. Planning it is ``cycle``'s (:mod:`.cycle.conveyor`)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ._usage import UsageError
from ._values import check_range, parse_sweep_values

if TYPE_CHECKING:
    from ..cycle.conveyor.task import ConveyorTask
    from ..cycle.task import CycleTask

MAX_SWEEP = 200
"""Most speeds of a sweep."""


def add_conveyor_options(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--belt-speed``, ``--belt-y0``, ``--grip-time``, ``--place-belt-speed``."""
    p.add_argument("--belt-speed", type=float, metavar="U",
                   help="pick on the move from a belt along +y at U [m/s] through the pick's x and z (0: static)")
    p.add_argument("--belt-y0", type=float, metavar="Y",
                   help="the product's y [m] when the robot leaves the place (default: the pick's y)")
    p.add_argument("--grip-time", type=float, metavar="T",
                   help="time the platform moves with the product on a moving belt [s] (default 0.05)")
    p.add_argument("--place-belt-speed", type=float, metavar="U2",
                   help="place on a second belt along +y at U2 [m/s] through the place point (default 0: static)")


SWEEP_OPTION = "--belt-speed-sweep"


def add_sweep_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(SWEEP_OPTION, metavar="LO:HI:N",
                   help="plan N belt speeds from LO to HI [m/s]: -o writes the table (CSV), --plot picks/min and the "
                        "pick window against the belt speed, with the highest belt speed")


def join_sweep_values(argv: list[str]) -> list[str]:
    """``argv`` with ``--belt-speed-sweep -1:1:3`` written as ``--belt-speed-sweep=-1:1:3``.

    argparse reads a value that starts with ``-`` and is not a plain negative number as the next option, so a
    sweep from a negative LO would be refused as "expected one argument" instead of by its range, which names
    the value and the limit.
    """
    out: list[str] = []
    for word in argv:
        if out and out[-1] == SWEEP_OPTION and word.startswith("-") and ":" in word:
            out[-1] = f"{SWEEP_OPTION}={word}"
        else:
            out.append(word)
    return out


def parse_sweep(text: str) -> list[float]:
    """``LO:HI:N`` → N speeds from LO to HI [m/s], or UsageError naming the value and the limit."""
    from ..cycle.conveyor.task import MAX_BELT_SPEED

    return parse_sweep_values(SWEEP_OPTION, text, "m/s", 0.0, MAX_BELT_SPEED, MAX_SWEEP)


def conveyor_task(args: argparse.Namespace, task: CycleTask, objective: str) -> ConveyorTask | None:
    """The conveyor task the options ask for, or None without a belt option."""
    from ..cycle.conveyor.task import DEFAULT_GRIP_TIME, MAX_BELT_SPEED, MIN_GRIP_TIME, ConveyorTask

    sweep = getattr(args, "belt_speed_sweep", None)
    if args.belt_speed is None and args.place_belt_speed is None and sweep is None:
        for flag, value in (("--grip-time", args.grip_time), ("--belt-y0", args.belt_y0)):
            if value is not None:
                raise UsageError(f"{flag} applies only with --belt-speed, --place-belt-speed or --belt-speed-sweep")
        return None
    if sweep is not None and args.belt_speed is not None:
        raise UsageError("--belt-speed-sweep replaces --belt-speed: give one of them")
    check_range("--belt-speed", args.belt_speed, 0.0, MAX_BELT_SPEED, unit="m/s", low_open=False)
    check_range("--place-belt-speed", args.place_belt_speed, 0.0, MAX_BELT_SPEED, unit="m/s", low_open=False)
    check_range("--grip-time", args.grip_time, MIN_GRIP_TIME, 1e3, unit="s", low_open=False)
    check_range("--belt-y0", args.belt_y0, -100.0, 100.0, unit="m", low_open=False)
    if objective != "time":
        raise UsageError("the conveyor options apply only to --objective time")
    return ConveyorTask(task, args.belt_speed or 0.0, DEFAULT_GRIP_TIME if args.grip_time is None else args.grip_time,
                        args.belt_y0, args.place_belt_speed or 0.0)
