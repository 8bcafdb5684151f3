"""The closed loop's and the plant's options (``--rate`` … ``--friction``), shared by ``delta-pin control`` and
``delta-pin record --control``: their defaults, their checks into a
:class:`~delta_pin.sim.control_run.ControlOptions`, and the budget of the runs they ask for."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ..mass_models import MASS_MODELS
from ._budget import Budget
from ._values import check_count, check_range

if TYPE_CHECKING:  # the library is imported inside the handler, so that --help stays fast
    from ..motion import Motion
    from ..sim.control_run import ControlOptions

TICK_BYTES = 2_000
"""Memory per controller tick and controller [bytes]: the logged columns and the loop's per-tick state."""

BASE_BYTES = 200e6
"""Memory of the models (Pinocchio and MuJoCo) and their set-up [bytes]."""

LOOP_DEFAULTS: dict[str, object] = {"rate": 1000.0, "bandwidth": 20.0, "damping": 1.0, "delay": False,
                                    "encoder_bits": 20, "timestep": 1e-4, "hold": 0.25, "plant_mass_model": None,
                                    "payload_error": 0.0, "friction": (0.0, 0.0)}
"""The defaults of :func:`add_loop_options` by destination (``record`` refuses a changed one without ``--control``)."""


def add_loop_options(p: argparse.ArgumentParser, loop: argparse._ArgumentGroup | None = None) -> None:
    """The closed loop's and the plant's options (``--rate`` … ``--friction``, defaults :data:`LOOP_DEFAULTS`),
    shared by ``delta-pin control`` and ``delta-pin record --control``; ``loop``: the group for the loop's
    (default: a new one)."""
    d = LOOP_DEFAULTS
    loop = loop if loop is not None else p.add_argument_group("closed loop (with --control)")
    loop.add_argument("--rate", type=float, default=d["rate"], metavar="HZ",
                      help=f"controller rate [Hz] (default {d['rate']:g})")
    loop.add_argument("--bandwidth", type=float, default=d["bandwidth"], metavar="HZ",
                      help=f"closed-loop bandwidth [Hz] the gains are set for (default {d['bandwidth']:g})")
    loop.add_argument("--damping", type=float, default=d["damping"], metavar="ZETA",
                      help=f"damping ratio of the gains (default {d['damping']:g})")
    loop.add_argument("--delay", action="store_true", help="a one-tick computation delay")
    loop.add_argument("--encoder-bits", type=int, default=d["encoder_bits"], metavar="B",
                      help=f"encoder counts per motor turn, 2^B (default {d['encoder_bits']})")
    loop.add_argument("--timestep", type=float, default=d["timestep"], metavar="S",
                      help=f"the plant's longest MuJoCo step [s] (default {d['timestep']:g})")
    loop.add_argument("--hold", type=float, default=d["hold"], metavar="S",
                      help=f"keep running this long after the reference ends [s] (default {d['hold']:g})")
    plant = p.add_argument_group("plant (model mismatch, in the plant only)")
    plant.add_argument("--plant-mass-model", choices=MASS_MODELS,
                       help="the plant's mass model (default: the controller's, --mass-model)")
    plant.add_argument("--payload-error", type=float, default=d["payload_error"], metavar="KG",
                       help="extra payload in the plant [kg] (default 0)")
    plant.add_argument("--friction", type=float, nargs=2, default=d["friction"], metavar=("VISCOUS", "COULOMB"),
                       help="motor friction in the plant at each arm: N·m·s/rad and N·m (default 0 0)")


def control_options(args: argparse.Namespace) -> ControlOptions:
    """The :class:`~delta_pin.sim.control_run.ControlOptions` of :func:`add_loop_options`, each option's range
    checked (and the gains' stability by the options themselves)."""
    from ..sim.control_run import ControlOptions
    from ..sim.sampled_loop import PlantSpec

    check_range("--rate", args.rate, 0.0, 1e6, unit="Hz")
    check_range("--bandwidth", args.bandwidth, 0.0, 1e6, unit="Hz")
    check_range("--damping", args.damping, 0.0, 100.0)
    check_count("--encoder-bits", args.encoder_bits, 1, 48)
    check_range("--timestep", args.timestep, 0.0, 1.0, unit="s")
    check_range("--hold", args.hold, 0.0, 1e4, unit="s", low_open=False)
    check_range("--payload-error", args.payload_error, -1e4, 1e4, unit="kg", low_open=False)
    check_range("--friction VISCOUS", args.friction[0], 0.0, 1e6, unit="N·m·s/rad", low_open=False)
    check_range("--friction COULOMB", args.friction[1], 0.0, 1e6, unit="N·m", low_open=False)
    plant = PlantSpec(args.plant_mass_model, args.payload_error, *args.friction)
    return ControlOptions(rate_hz=args.rate, bandwidth_hz=args.bandwidth, damping=args.damping,
                          delay_ticks=1 if args.delay else 0, encoder_bits=args.encoder_bits,
                          mass_model=args.mass_model, plant=plant, timestep=args.timestep, hold=args.hold)


def check_control_budget(budget: Budget, motion: Motion, options: ControlOptions, count: int = 1) -> None:
    """Refuse ``count`` closed-loop runs of ``motion`` above ``budget``, before any plant is built."""
    ticks = (motion.duration + options.hold) / options.period + 2
    budget.check(f"{count} closed-loop run{'s' if count > 1 else ''} of {ticks:.4g} ticks at "
                 f"{options.steps_per_tick} plant steps each", samples=count * ticks * options.steps_per_tick,
                 memory_bytes=count * ticks * TICK_BYTES + BASE_BYTES, advice="a larger --timestep or a lower --rate")
