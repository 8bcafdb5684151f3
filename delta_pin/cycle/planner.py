"""A pick-and-place cycle: paths, legs, timing by objective, the resampled trajectory and its metrics.

The cycle is pick → place → pick ("and back"). The picked object (``payload``) is carried from pick
to place and the platform returns empty; the robot's own ``params.payload`` (e.g. a gripper) rides
on both legs. Each leg starts and ends at rest: the PH path is one leg each way, the corner path
(only G0 at its corners) three. Without friction and with an envelope symmetric in speed, a leg
played backwards in time is admissible on the reversed path, so with equal loads the return leg
takes exactly as long as the outward one (a test checks it).

A plan takes the robot (:class:`~delta_pin.params.DeltaParams`), its motors
(:class:`~delta_pin.motor.MotorParams`), a :class:`CycleTask` — *what* to do: pick, place,
lift, payload, path kind, platform caps — and :class:`SolverOptions` — *how* to compute it: grid
sizes, the envelope's planning margin, the mass model. Both are frozen and validated when made, so a
task can be planned with several objectives or motors (:func:`plan_cycle`, :func:`pareto_front`).

Objectives (:func:`plan_cycle`):

* ``"time"``: minimum time per leg (:func:`~delta_pin.cycle.timing.phase_plane.time_optimal`);
* ``"kappa"``: the seed's J_κ = ∫(κ + (1 − κ)·u²) dt per leg with the same κ
  (:mod:`delta_pin.cycle.timing.energy`; κ = 1 is minimum time, κ = 0 minimum energy);
* ``"energy"``: minimum copper losses — alone (κ = 0) or with a fixed cycle time S: one barrier problem
  with the constraint that the legs add up to S, its multiplier the common weight w on time
  (``w·T + ∫u² dt`` per leg; :mod:`delta_pin.cycle.timing.fixed_time`).

A :class:`Cycle` is a :class:`~delta_pin.motion.Motion`: its switch times are every grid point of
every leg's time law (s̈ may jump at each), its segments are its legs with their robots (the
payload on the loaded legs only), so it can be replayed, simulated and shown like a line.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..dynamics.holding import check_holding
from ..errors import InfeasibleError, InvalidParametersError, as_float_array, as_real
from ..motor import MotorParams
from ..params import DeltaParams
from .coefficients import PathDynamics, path_dynamics
from .grid_laws import JerkLaw, TimeLaw
from .path import PlanarPath, check_in_workspace
from .solution import Cycle, Leg
from .task import DEFAULT_OPTIONS, CycleTask, SolverOptions
from .timing.constraints import Limits
from .timing.energy import check_kappa, kappa_timing
from .timing.fixed_time import fixed_time_timing
from .timing.grid import graded_grid
from .timing.jerk import jerk_limited_time
from .timing.phase_plane import MinimumTime, time_optimal

OBJECTIVES = ("time", "energy", "kappa")


def check_holding_along(params: DeltaParams, path: PlanarPath, limits: Limits, mass_model: str, what: str) -> None:
    """Raise unless every motor can hold the platform at every point of ``path`` (1 mm sampling).

    Raises:
        InfeasibleError: naming the first point along the path, the motor, the torque needed.
    """
    samples = path.sample()
    s = samples.s
    check_holding(params, samples.p, limits.torque, mass_model, margin=limits.margin, what=what,
                  where=lambda i: f"arc length {s[i]:.4g} m along the path")


@dataclass(frozen=True)
class Setup:
    """Limits and the minimum-time legs of a cycle: what every objective starts from.

    ``legs``: per leg (name, path, the robot moving it, load [kg], its minimum-time solution).
    """

    task: CycleTask
    options: SolverOptions
    limits: Limits
    legs: tuple[tuple[str, PlanarPath, DeltaParams, float, MinimumTime], ...]

    @property
    def minimum_time(self) -> float:
        return float(sum(res.duration for *_, res in self.legs))

    def minimum_time_laws(self) -> list[TimeLaw]:
        return [res.law for *_, res in self.legs]

    def energy_dynamics(self) -> list[PathDynamics]:
        """Coefficients of every leg on the energy grid (graded by its minimum-time law)."""
        n, mass_model = self.options.n_energy, self.options.mass_model
        return [path_dynamics(prm, p, _energy_grid(p, res.law, n), mass_model=mass_model)
                for _, p, prm, _, res in self.legs]

    def cycle(self, motor: MotorParams, laws: Sequence[TimeLaw | JerkLaw], objective: str, kappa: float | None = None,
              weight: float | None = None) -> Cycle:
        legs = tuple(Leg(n, p, prm, load, law) for (n, p, prm, load, _), law in zip(self.legs, laws, strict=True))
        return Cycle(legs, motor, self.limits, self.task.path_kind, objective, kappa, weight,
                     mass_model=self.options.mass_model, minimum_time=self.minimum_time,
                     max_grip_force=self.task.max_grip_force, max_payload_accel=self.task.max_payload_accel)


def _check_type(name: str, value: object, kind: type) -> None:
    # The signature changed from keywords to these objects: say so rather than fail on an attribute.
    if not isinstance(value, kind):
        raise InvalidParametersError(f"{name} must be a {kind.__name__}, got {type(value).__name__} {value!r}",
                                     name, value)


class _Counter:
    """Leg solves done and expected, reported to a ``progress(done, total)`` callback (or to nothing)."""

    def __init__(self, progress: Callable[[int, int], None] | None, total: int) -> None:
        if progress is not None and not callable(progress):
            raise InvalidParametersError(f"progress must be a callable progress(done, total) or None, got "
                                         f"{progress!r}", "progress", progress)
        self.progress, self.done, self.total = progress, 0, total

    def step(self, count: int = 1) -> None:
        self.done += count
        self.total = max(self.total, self.done)
        if self.progress is not None:
            self.progress(self.done, self.total)

    def expect(self, count: int) -> None:
        self.total += count


def prepare(params: DeltaParams, motor: MotorParams, task: CycleTask, options: SolverOptions,
           counter: _Counter | None = None) -> Setup:
    """Check the task against the robot and motor (workspace, holding torque) and time every leg fastest."""
    _check_type("task", task, CycleTask)
    _check_type("options", options, SolverOptions)
    limits = Limits.from_motor(motor, margin=options.margin, max_speed=task.max_speed, max_accel=task.max_accel)
    out = task.path
    check_in_workspace(params, out)
    robot = motor.apply_to(params)
    loaded = robot.replace(payload=robot.payload + task.payload)
    for what, p, prm in ((f" with a {task.payload:g} kg payload" if task.payload else "", out, loaded),
                         ("", out.reversed(), robot)):
        check_holding_along(prm, p, limits, options.mass_model, what)
    carrying = loaded_limits(limits, task, params.g)
    legs = []
    for name, leg_path, is_loaded in task.legs:
        prm = loaded if is_loaded else robot
        legs.append((name, leg_path, prm, task.payload if is_loaded else 0.0,
                     time_optimal(prm, leg_path, carrying if is_loaded else limits, options.n_points,
                                  mass_model=options.mass_model)))
        if counter is not None:
            counter.step()
    return Setup(task, options, limits, tuple(legs))


def loaded_limits(limits: Limits, task: CycleTask, gravity: float) -> Limits:
    """The limits of the legs that carry the payload: the acceleration cap lowered to ``max_payload_accel`` and
    the grip limit |a − g| ≤ max_grip_force/payload (gravity g₀ [m/s²] along −z).

    Raises:
        InfeasibleError: a grip force that cannot even hold the product's weight (with the planning margin).
    """
    if task.max_grip_force is None and task.max_payload_accel is None:
        return limits
    accel = limits.max_accel
    if task.max_payload_accel is not None:
        accel = task.max_payload_accel if accel is None else min(accel, task.max_payload_accel)
    grip = None
    if task.max_grip_force is not None:
        grip = task.max_grip_force / task.payload
        weight = task.payload * gravity
        if grip * (1.0 - limits.margin) <= gravity:
            raise InfeasibleError(
                f"max_grip_force {task.max_grip_force:.6g} N cannot hold the {task.payload:g} kg product still: its "
                f"weight is {weight:.6g} N (with the planning margin {limits.margin:g}, more than "
                f"{weight / (1.0 - limits.margin):.6g} N is needed)", "grip force", task.max_grip_force,
                weight / (1.0 - limits.margin), "N")
    return dataclasses.replace(limits, max_accel=accel, grip_accel=grip, gravity=gravity)


def _check_second_order(task: CycleTask, objective: str) -> None:
    """The gripper limits are folded into the minimum-time solver only: refuse them with other objectives."""
    for name, value in (("max_grip_force", task.max_grip_force), ("max_payload_accel", task.max_payload_accel),
                        ("max_jerk", task.max_jerk), ("max_torque_rate", task.max_torque_rate)):
        if value is not None and objective != "time":
            raise InvalidParametersError(f"{name} applies to the minimum-time objective only, not {objective!r}",
                                         name, value)


def plan_cycle(params: DeltaParams, motor: MotorParams, task: CycleTask, *, objective: str = "time",
               kappa: float | None = None, cycle_time: float | None = None,
               options: SolverOptions = DEFAULT_OPTIONS,
               progress: Callable[[int, int], None] | None = None,
               on_iteration: Callable[[int], object] | None = None) -> Cycle:
    """Plan the cycle pick → place → pick of ``task`` and time it by ``objective``.

    Args:
        params: the robot (``params.payload`` rides on both legs); motor: its three motors.
        task: what to do (points, lift, payload, path kind, platform caps).
        objective: ``"time"``, ``"energy"`` (with ``cycle_time`` S [s]: minimum energy in S) or
            ``"kappa"`` (with ``kappa`` ∈ [0, 1]).
        options: how to compute it (grid sizes, planning margin, mass model).
        progress: ``progress(done, total)`` after every leg's timing solve (with a fixed cycle time, after each
            joint solve of the legs, counted as one per leg; the total grows when the margin check asks for another).
        on_iteration: with a rate limit, ``on_iteration(k)`` after each IPOPT iteration of the rate-limited
            timing, k counted over its legs (:func:`~delta_pin.cycle.timing.jerk.jerk_limited_time`; a leg takes
            seconds to minutes).

    Raises:
        InvalidParametersError: bad input (κ outside [0, 1], …; the task's and options' own checks run
            when they are made).
        InfeasibleError: a cycle time below the minimum, a motor too weak to hold the platform.
        UnreachableError: a path leaves the effective workspace (naming the first point).
        InfeasibleError: a motor too weak to hold the platform, no admissible motion, a cycle time
            below the minimum.
        ConvergenceError: a timing solver did not converge (the margin check, the fixed-time search).
    """
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise InvalidParametersError(f"unknown objective {objective!r}; expected one of {', '.join(OBJECTIVES)}",
                                     "objective", objective)
    if objective == "kappa":
        if kappa is None:
            raise InvalidParametersError("the kappa objective needs a value of kappa in [0, 1]", "kappa", kappa)
        kappa = check_kappa(kappa)
    elif kappa is not None:
        raise InvalidParametersError(f"kappa applies only to the kappa objective, not {objective!r}", "kappa", kappa)
    if cycle_time is not None:
        if objective != "energy":
            raise InvalidParametersError("a fixed cycle time applies only to the energy objective", "cycle_time",
                                         cycle_time)
        if not (math.isfinite(as_real(cycle_time, "cycle_time", "s")) and cycle_time > 0.0):
            raise InvalidParametersError(f"cycle time must be > 0 s, got {cycle_time}", "cycle_time", cycle_time)
    legs = len(task.legs) if isinstance(task, CycleTask) else 0
    if isinstance(task, CycleTask):
        _check_second_order(task, objective)
    fastest = objective == "time" or (objective == "kappa" and kappa == 1.0)
    counter = _Counter(progress, legs * (1 if fastest else 2))
    setup = prepare(params, motor, task, options, counter)
    if fastest:
        cycle = setup.cycle(motor, setup.minimum_time_laws(), objective, 1.0 if objective == "kappa" else None)
        if task.max_jerk is None and task.max_torque_rate is None:
            return cycle
        counter.expect(len(setup.legs))
        counter.step(0)  # the new total, before the rate-limited solves' seconds to minutes
        rated = []
        iterations = 0  # of IPOPT, over the legs

        def tick(k: int, before: int) -> None:
            nonlocal iterations
            iterations = before + k
            if on_iteration is not None:
                on_iteration(iterations)

        for *_, res in setup.legs:
            rated.append(jerk_limited_time(res.dyn, res.limits, bang_bang=res, max_jerk=task.max_jerk,
                                           max_torque_rate=task.max_torque_rate,
                                           on_iteration=None if on_iteration is None else
                                           functools.partial(tick, before=iterations)).law)
            counter.step()
        return dataclasses.replace(cycle, legs=tuple(dataclasses.replace(leg, law=law)
                                                     for leg, law in zip(cycle.legs, rated, strict=True)),
                                   max_jerk=task.max_jerk, max_torque_rate=task.max_torque_rate, bang_bang=cycle)
    if cycle_time is not None and cycle_time < setup.minimum_time * (1.0 - 1e-9):
        raise InfeasibleError(
            f"cycle time {cycle_time:.6g} s is shorter than the minimum {setup.minimum_time:.6g} s of this cycle "
            "with this motor", "cycle time", cycle_time, setup.minimum_time, "s")
    dyns = setup.energy_dynamics()
    if cycle_time is None:
        k = 0.0 if kappa is None else kappa
        laws = []
        for d in dyns:
            laws.append(kappa_timing(d, setup.limits, k).law)
            counter.step()
        return setup.cycle(motor, laws, objective, k)
    laws, weight = fixed_time(dyns, setup.limits, cycle_time, fastest=setup.minimum_time_laws(), counter=counter)
    return setup.cycle(motor, laws, objective, None, weight)


#: κ values of a Pareto sweep: denser where the cycle time changes fastest (small κ).
DEFAULT_KAPPAS = (1.0, 0.8, 0.6, 0.45, 0.35, 0.27, 0.2, 0.15, 0.1, 0.06, 0.03, 0.0)


@dataclass(frozen=True)
class ParetoPoint:
    """One point of the time–energy front: κ, the cycle time [s] and its copper losses [J]."""

    kappa: float
    cycle_time_s: float
    energy_J: float


def pareto_front(params: DeltaParams, motor: MotorParams, task: CycleTask, *,
                 kappas: Iterable[float] = DEFAULT_KAPPAS, options: SolverOptions = DEFAULT_OPTIONS,
                 progress: Callable[[int, int], None] | None = None) -> list[ParetoPoint]:
    """Cycle time and copper losses of the J_κ-optimal cycles of ``task`` for each κ (κ = 1: minimum time).

    Each κ < 1 is warm-started from the previous solution; the energies are those of
    :attr:`Cycle.metrics` (resampled, independent inverse dynamics). ``progress(done, total)`` follows
    the leg solves (minimum time, then one per leg and κ < 1).
    """
    values = as_float_array(kappas, "kappas")
    if values.ndim != 1 or values.size == 0:
        raise InvalidParametersError(f"kappas must be a non-empty sequence of κ values in [0, 1], got {kappas!r}",
                                     "kappas", kappas)
    kappas = [check_kappa(k) for k in values]
    legs = len(task.legs) if isinstance(task, CycleTask) else 0
    if isinstance(task, CycleTask):
        _check_second_order(task, "pareto front")
    counter = _Counter(progress, legs * (1 + sum(1 for k in kappas if k != 1.0)))
    setup = prepare(params, motor, task, options, counter)
    dyns: list[PathDynamics] | None = None
    starts: list[np.ndarray | None] = []
    points = []
    for k in sorted(kappas, reverse=True):
        if k == 1.0:
            cycle = setup.cycle(motor, setup.minimum_time_laws(), "kappa", 1.0)
        else:
            if dyns is None:
                dyns = setup.energy_dynamics()
                starts = [None] * len(dyns)
            results = []
            for d, x0 in zip(dyns, starts, strict=True):
                results.append(kappa_timing(d, setup.limits, k, start=x0))
                counter.step()
            starts = [r.law.x for r in results]
            cycle = setup.cycle(motor, [r.law for r in results], "kappa", k)
        points.append(ParetoPoint(k, cycle.cycle_time, cycle.metrics.energy_J))
    return points


def _energy_grid(path: PlanarPath, law: TimeLaw, n: int) -> np.ndarray:
    """The energy optimization's grid: graded by arc length, turning and the minimum-time law's
    time (less by time than the minimum-time grid: slower laws spread their time more evenly)."""
    return graded_grid(path, n, (0.3, 0.3, 0.4), law)


def fixed_time(dyns: Sequence[PathDynamics], limits: Limits, cycle_time: float, *,
               fastest: Sequence[TimeLaw] | None = None, counter: _Counter | None = None
               ) -> tuple[list[TimeLaw], float]:
    """Minimum copper losses with the legs' durations adding up to ``cycle_time`` [s].

    Minimizes ``Σ_legs ∫u² dt`` subject to ``Σ_legs T = S`` in one barrier problem whose time weight w (the
    multiplier of the constraint, one for all legs) is solved for with the legs' grid speeds
    (:func:`~delta_pin.cycle.timing.fixed_time.fixed_time_timing`). w > 0 for cycles faster than the
    minimum-energy one, w < 0 (bounded below by the cheapest holding effort) for slower ones.

    Args:
        fastest: the legs' minimum-time laws (any grid), the start; else solved on the energy grids.

    Returns:
        the legs' laws and w.

    Raises:
        ConvergenceError: S not reached (too close to the minimum, or too long: even lingering costs less than
            the weight allows; ``residual`` ΣT − S [s]), or the margin check did not settle.
    """
    def solved() -> None:  # one joint solve of all legs per margin-check round
        if counter is not None:
            if counter.done >= counter.total:
                counter.expect(len(dyns))
            counter.step(len(dyns))

    timings, weight = fixed_time_timing(dyns, limits, cycle_time, fastest=fastest, on_round=solved)
    return [r.law for r in timings], weight
