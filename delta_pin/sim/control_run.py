"""Closed-loop motion control of a motion on the MuJoCo plant: options, one call, every controller on one plant.

:func:`run_control` puts together what :mod:`delta_pin.sim.tick_reference` (the reference at the
ticks), :mod:`delta_pin.sim.servo` (gains and controllers) and :mod:`delta_pin.sim.sampled_loop` (the
plant, sensors, actuators and the loop) provide, for one motion and any of the four controllers,
each from the reference's initial state on the same plant. What the controller knows is the motion's
robots (each segment's ``params``: payload and rotor inertia included) with ``mass_model``; what the
plant is, is :class:`~delta_pin.sim.sampled_loop.PlantSpec` on top of them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..description import check_mass_model
from ..dynamics.holding import check_holding
from ..errors import InvalidParametersError, as_real
from ..export.mjcf import DEFAULT_TIMESTEP
from ..motion import Motion, check_motion
from ..motor import MotorParams
from .sampled_loop import ENCODER_BITS, ControlRun, Encoder, PlantSpec, plant_models, run_loop
from .servo import (
    CONTROLLERS,
    DEFAULT_BANDWIDTH_HZ,
    DEFAULT_DAMPING,
    InertiaRange,
    ServoGains,
    check_controller,
    check_sampled_stability,
    make_controller,
    reflected_inertia,
)
from .tick_reference import TickReference, tick_reference

DEFAULT_RATE_HZ = 1000.0
"""Controller rate [Hz] by default (a drive's position loop)."""
DEFAULT_HOLD_S = 0.25
"""How long [s] the run goes on after the motion ends, holding its end point: settling (about 6/(ζω) at 20 Hz)."""


MAX_STEPS_PER_TICK = 1_000_000
"""The most plant steps per controller tick :class:`ControlOptions` accepts (a finer plant step is no plant)."""


@dataclass(frozen=True)
class ControlOptions:
    """How the loop runs (SI; rates in Hz).

    Attributes:
        rate_hz: controller rate; bandwidth_hz, damping: the gains' (:class:`~delta_pin.sim.servo.ServoGains`);
        delay_ticks: 0, or 1 for a one-tick computation delay; encoder_bits: counts per motor turn 2^bits;
        mass_model: the controller's model; plant: what the plant is (:class:`PlantSpec`);
        timestep: the plant's longest MuJoCo step [s] (each tick is cut into equal steps no longer);
        hold: how long the run goes on after the motion ends [s];
        log_acceleration: log the plant's acceleration at every tick (one ``mj_forward`` per tick).

    Raises:
        InvalidParametersError: any value outside its domain (rate, bandwidth, damping, timestep ≤ 0,
            hold < 0, a delay other than 0 or 1, bad encoder bits, an unknown mass model), or gains the
            sampled loop cannot be stable with (:func:`~delta_pin.sim.servo.check_sampled_stability`).
    """

    rate_hz: float = DEFAULT_RATE_HZ
    bandwidth_hz: float = DEFAULT_BANDWIDTH_HZ
    damping: float = DEFAULT_DAMPING
    delay_ticks: int = 0
    encoder_bits: int = ENCODER_BITS
    mass_model: str = "lumped"
    plant: PlantSpec = field(default_factory=PlantSpec)
    timestep: float = DEFAULT_TIMESTEP
    hold: float = DEFAULT_HOLD_S
    log_acceleration: bool = True

    def __post_init__(self) -> None:
        for name, unit in (("rate_hz", "Hz"), ("bandwidth_hz", "Hz"), ("damping", ""), ("timestep", "s")):
            value = as_real(getattr(self, name), name, unit)
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidParametersError(f"{name.removesuffix('_hz')} must be a finite number > 0"
                                             f"{' ' + unit if unit else ''}, got {value}", name, value)
        steps = self.period / float(self.timestep)  # may be inf for a denormal step: compared, never ceil'ed
        if not steps <= MAX_STEPS_PER_TICK:
            raise InvalidParametersError(
                f"timestep {float(self.timestep):g} s gives more than {MAX_STEPS_PER_TICK:,} plant steps per "
                f"controller tick ({self.period:g} s); use a timestep ≥ {self.period / MAX_STEPS_PER_TICK:g} s",
                "timestep", self.timestep)
        hold = as_real(self.hold, "hold", "s")
        if not (math.isfinite(hold) and hold >= 0.0):
            raise InvalidParametersError(f"hold must be a finite time ≥ 0 s, got {hold}", "hold", hold)
        if isinstance(self.delay_ticks, bool) or self.delay_ticks not in (0, 1):
            raise InvalidParametersError(f"the computation delay must be 0 or 1 tick, got {self.delay_ticks!r}",
                                         "delay", self.delay_ticks)
        Encoder(self.encoder_bits)  # its own checks
        check_mass_model(self.mass_model)
        if not isinstance(self.plant, PlantSpec):
            raise InvalidParametersError(f"plant must be a PlantSpec, got {type(self.plant).__name__}", "plant",
                                         self.plant)
        check_sampled_stability(self.bandwidth_hz, self.damping, self.rate_hz, self.delay_ticks)

    @property
    def period(self) -> float:
        """T = 1/rate [s]."""
        return 1.0 / self.rate_hz

    @property
    def steps_per_tick(self) -> int:
        """n = ⌈T/timestep⌉: the plant's steps per tick (each T/n [s])."""
        return max(1, math.ceil(self.period / self.timestep - 1e-9))

    @property
    def plant_step(self) -> float:
        """The plant's step h = T/n [s]."""
        return self.period / self.steps_per_tick


def motion_gains(reference: TickReference, options: ControlOptions) -> ServoGains:
    """The gains for the robots of the reference's motion: M̂ the smallest reflected inertia over the workspace
    and over the segments' robots (the lightest load), the range over all of them."""
    ranges = [reflected_inertia(robot, options.mass_model) for robot in dict.fromkeys(reference.robots)]
    inertia = InertiaRange(minimum=np.min([r.minimum for r in ranges], axis=0),
                           maximum=np.max([r.maximum for r in ranges], axis=0), points=ranges[0].points)
    radius = check_sampled_stability(options.bandwidth_hz, options.damping, options.rate_hz, options.delay_ticks)
    return ServoGains(options.bandwidth_hz, options.damping, options.rate_hz, options.delay_ticks, inertia, radius)


def check_plant_holding(reference: TickReference, motor: MotorParams, options: ControlOptions) -> None:
    """Refuse a motor that cannot hold the plant at rest at some tick of the reference (before any plant is built).

    The cycle's own check (:func:`~delta_pin.dynamics.holding.check_holding`): the
    static torque of each segment's plant robot (its payload error and mass model) at every reference position of
    that segment, against the envelope at standstill G·τ_peak with no planning margin, since the loop clips at the
    envelope itself: a motor below it can only saturate (every tick clipped) and drop the platform, not track it.

    Raises:
        InfeasibleError: naming the motor, the first point and its tick time, the torque needed and the limit.
    """
    mass_model = options.plant.mass_model or options.mass_model
    for index, robot in enumerate(reference.robots):
        ticks = np.flatnonzero(reference.segment == index)
        if ticks.size == 0:
            continue
        plant = options.plant.robot(robot)
        times = reference.t[ticks]

        def when(i: int, t: np.ndarray = times) -> str:
            return f"t = {t[i]:.4g} s of the reference"

        check_holding(plant, reference.p[ticks], motor.joint_peak_torque, mass_model,
                      what=f" with a {plant.payload:g} kg payload" if plant.payload else "", where=when)


def run_control(motion: Motion, controllers: str | Sequence[str], motor: MotorParams,
                options: ControlOptions | None = None, *,
                progress: Callable[[str], None] | None = None) -> dict[str, ControlRun]:
    """Run each controller on ``motion`` in closed loop on the MuJoCo plant, from its initial state.

    Args:
        motion: the reference (its segments' robots are the controller's model; see the module docstring).
        controllers: one name of :data:`~delta_pin.sim.servo.CONTROLLERS`, ``"all"``, or a sequence of names.
        motor: the motors' envelope and gear ratio (a :class:`~delta_pin.motor.MotorParams`).
        options: how the loop runs (default :class:`ControlOptions`).
        progress: called with each controller's name when its run is done.

    Returns:
        controller name → its :class:`~delta_pin.sim.sampled_loop.ControlRun`, in the order given.

    Raises:
        InvalidParametersError: an unknown controller or bad options;
        MissingDependencyError: no MuJoCo;
        InfeasibleError: a motor too weak to hold the plant at rest somewhere on the reference
            (:func:`check_plant_holding`);
        DeltaPinError: a loop that diverges; the kinematics' errors if the robot is driven out of reach.
    """
    options = ControlOptions() if options is None else options
    if not isinstance(options, ControlOptions):
        raise InvalidParametersError(f"options must be ControlOptions, got {type(options).__name__}", "options",
                                     options)
    if not isinstance(controllers, (str, list, tuple)):
        raise InvalidParametersError(f"controllers must be a name, 'all' or a sequence of names, got "
                                     f"{type(controllers).__name__}", "controllers", controllers)
    names = list(CONTROLLERS) if controllers == "all" else [controllers] if isinstance(controllers, str) \
        else list(controllers)
    names = [check_controller(n) for n in names]
    if not names:
        raise InvalidParametersError("no controller given", "controllers", controllers)
    motion = check_motion(motion)
    reference = tick_reference(motion, options.period, options.hold)
    check_plant_holding(reference, motor, options)
    gains = motion_gains(reference, options)
    encoder = Encoder(options.encoder_bits, float(motor.gear_ratio))
    plants = plant_models(reference.robots, options.plant, options.mass_model, options.plant_step)
    runs = {}
    for name in names:
        controller = make_controller(name, reference, gains, options.mass_model)
        runs[name] = run_loop(name, reference, controller, plants, encoder, motor,
                              steps_per_tick=options.steps_per_tick, log_acceleration=options.log_acceleration)
        if progress is not None:
            progress(name)
    return runs
