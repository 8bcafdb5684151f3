"""The sustained pick rate: the shortest cycle the robot keeps up indefinitely, under its motors' thermal limits.

A datasheet's cycle rate is one the robot repeats all day, not its peak-limited minimum cycle time
(:func:`~delta_pin.cycle.planner.plan_cycle` with the time objective): at that rate the windings may heat past
their limit. The sustained rate is the shortest period S whose least-copper-loss timing keeps every motor's winding
at or below its limit in the periodic steady state (:mod:`delta_pin.cycle.thermal`; without thermal data, the RMS
torque within the continuous rating), every torque within the envelope.

The period
----------
One period is the moving cycle pick → place → pick plus a grip dwell D [s] at the pick and one at the place, with
the platform at rest. The product is held through both dwells (the gripper closes as the dwell at the pick starts
and opens as the one at the place ends: the heavier, conservative choice), so they cost the loaded robot's holding
torque at rest (gravity; friction is zero at rest). S = T_move + 2·D.

The search
----------
The energy objective minimizes the copper losses at 20 °C (∫I²R20 dt ∝ ∫τ² dt), so for a moving time T_move the
fixed-rate energy plan is the coolest timing to first order (the resistance's temperature rise weighs the same
losses a little differently over the period, well within the search's tolerance). The winding's peak temperature
falls as S grows, so S is found by a bracketing root search (Illinois regula falsi on log usage against log S,
a safeguarded bisection) on ``max usage = 1`` between the peak-limited period (infeasible, else it is the answer
and the envelope binds) and the period of the free minimum-energy timing (κ = 0; the least loss per cycle at any
moving time); a runaway end stands in its mean rise without the copper's α. If even that is too hot, the robot
has to wait: the search moves to a wait W [s] at the pick before its dwell (the empty robot at rest, holding),
S = T₀ + 2·D + W; if holding alone overheats a motor there is no sustained rate at all.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..dynamics.dispatch import torques
from ..errors import ConvergenceError, InfeasibleError, InvalidParametersError, as_float_array
from ..motor import COPPER_ALPHA, MotorParams
from ..params import DeltaParams
from .conveyor.task import check_number
from .planner import fixed_time, prepare
from .sizing import motor_metrics
from .solution import Cycle, Leg, rest_motion
from .task import DEFAULT_OPTIONS, CycleTask, SolverOptions
from .thermal import ThermalState, periodic_temperature, winding_loss_20
from .timing.energy import kappa_timing

#: The search stops when the feasible and infeasible periods are this close, relative [1] ...
PERIOD_RTOL = 1e-5
#: ... or when the feasible period's hottest winding is this close to its limit [K] (usage within this share of
#: the limit's rise above ambient, for the RMS rule: of 1).
TEMPERATURE_TOL_K = 0.05
#: Most evaluations of one search (each an energy plan of the legs); the bracket shrinks at least by half every
#: few, so this is never reached on a continuous usage.
MAX_EVALUATIONS = 60

#: The exponent p of the first guess rise ∝ S^−p from the feasible end when the other one runs away [1]: the
#: copper losses of a fixed path go as S⁻³ and spread over S (a guess only; the bracket is kept).
SLOPE_GUESS = 4.0

#: The limit that sets the sustained rate.
BINDING_LIMITS = ("torque envelope", "winding temperature", "rms torque")


@dataclass(frozen=True)
class SustainedRate:
    """The highest rate kept up indefinitely, beside the peak-limited one.

    Attributes:
        cycle: the moving cycle at the sustained rate: the fixed-rate energy plan (``objective == "energy"``), the
            minimum-time cycle when the envelope binds, or the free minimum-energy cycle when the robot waits.
        peak: the minimum-time (peak-limited) cycle.
        dwell_s: the grip dwell at the pick and at the place [s]; wait_s: the extra wait at the pick [s].
        thermal: the thermal state at the sustained rate (dwells and wait included).
        peak_thermal: at the peak-limited rate, or None where the windings run away there.
        binding_limit: one of :data:`BINDING_LIMITS`: the envelope (the peak-limited rate is sustainable), the
            winding temperature (thermal data) or the RMS rule (none).
        evaluations: the cycles the search evaluated (the peak-limited and the free minimum-energy one included).
    """

    cycle: Cycle
    peak: Cycle
    dwell_s: float
    wait_s: float
    thermal: ThermalState
    peak_thermal: ThermalState | None
    binding_limit: str
    evaluations: int

    @property
    def cycle_time_s(self) -> float:
        """The sustained period S [s]: moving time, two dwells and the wait."""
        return self.cycle.cycle_time + 2.0 * self.dwell_s + self.wait_s

    @property
    def picks_per_min(self) -> float:
        return 60.0 / self.cycle_time_s

    @property
    def peak_cycle_time_s(self) -> float:
        """The peak-limited period [s]: the minimum moving time and two dwells."""
        return self.peak.cycle_time + 2.0 * self.dwell_s

    @property
    def peak_picks_per_min(self) -> float:
        return 60.0 / self.peak_cycle_time_s

    @property
    def binding_motor(self) -> int:
        """The motor (1, 2, 3) of the binding limit: the hottest, or the one nearest its envelope."""
        if self.binding_limit == "torque envelope":
            return int(np.argmin(self.peak.metrics.envelope_margin)) + 1
        return self.thermal.binding + 1

    def as_dict(self) -> dict:
        """JSON-ready summary (SI; temperatures in °C, as named)."""
        peak = self.peak_thermal
        return {"sustained_cycle_time_s": self.cycle_time_s, "sustained_picks_per_min": self.picks_per_min,
                "cycle_time_s": self.peak_cycle_time_s, "picks_per_min": self.peak_picks_per_min,
                "moving_time_s": self.cycle.cycle_time, "dwell_s": self.dwell_s, "wait_s": self.wait_s,
                "binding_limit": self.binding_limit, "binding_motor": self.binding_motor,
                "thermal": self.thermal.as_dict(), "peak_thermal": None if peak is None else peak.as_dict(),
                "envelope_margin": self.cycle.metrics.envelope_margin.tolist(),
                "energy_per_pick_J": period_energy(self.cycle, self.dwell_s, self.wait_s),
                "evaluations": self.evaluations}


def _holding(leg: Leg, at_end: bool, mass_model: str) -> np.ndarray:
    """(3,) the arm torques holding ``leg``'s robot at rest at its start or end [N·m]."""
    s = np.array([leg.path.length if at_end else 0.0])
    return torques(leg.params, rest_motion(leg.params, leg.path, s), "pinocchio", mass_model)[0]


def period_samples(cycle: Cycle, dwell_s: float, wait_s: float = 0.0
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One period as pieces in order: the wait (empty, at the pick), the dwell at the pick (loaded), the loaded
    legs, the dwell at the place (loaded), the empty legs; each leg as its quadrature samples.

    Returns:
        weights (M,) [s] (Σ = the period), theta_dot (M, 3) [rad/s], tau (M, 3) [N·m].
    """
    q = cycle.quadrature
    loaded = [k for k, leg in enumerate(cycle.legs) if leg.load_kg > 0.0] or [0]
    hold_pick = _holding(cycle.legs[loaded[0]], False, cycle.mass_model)
    # the wait is before the grip: the robot as it arrives back at the pick (the end of the last leg)
    hold_wait = _holding(cycle.legs[-1], True, cycle.mass_model)
    hold_place = _holding(cycle.legs[loaded[-1]], True, cycle.mass_model)
    split = int(np.searchsorted(q.leg, loaded[-1], side="right"))  # the samples up to the last loaded leg's end
    rest = np.zeros((1, 3))
    weights = np.concatenate([[wait_s, dwell_s], q.weights[:split], [dwell_s], q.weights[split:]])
    speed = np.concatenate([rest, rest, q.theta_dot[:split], rest, q.theta_dot[split:]])
    tau = np.concatenate([hold_wait[None], hold_pick[None], q.tau[:split], hold_place[None], q.tau[split:]])
    return weights, speed, tau


def _limit_state(motor: MotorParams, weights: np.ndarray, speed: np.ndarray, tau: np.ndarray) -> ThermalState:
    """The winding's periodic state with thermal data, else the RMS rule, of pieces held constant."""
    if motor.has_thermal:
        return periodic_temperature(motor, weights, tau)
    ratio = np.asarray(motor_metrics(motor, weights, speed, tau).rms_ratio, dtype=float)
    usage = np.where(np.isfinite(ratio), ratio, np.inf)
    return ThermalState(model="rms", usage=usage, binding=int(np.argmax(usage)), period_s=float(weights.sum()))


def period_thermal(cycle: Cycle, dwell_s: float, wait_s: float = 0.0) -> ThermalState:
    """The thermal limit of ``cycle`` repeated forever with its dwells and wait (:func:`period_samples`): the
    winding's periodic steady state with thermal data, else the RMS rule over the whole period.

    Raises:
        InfeasibleError: thermal runaway.
    """
    return _limit_state(cycle.motor, *period_samples(cycle, dwell_s, wait_s))


def holding_thermal(cycle: Cycle) -> ThermalState:
    """The limit of holding the empty platform at the pick forever: what an ever longer wait tends to.

    Raises:
        InfeasibleError: thermal runaway at rest.
    """
    hold = _holding(cycle.legs[-1], True, cycle.mass_model)
    return _limit_state(cycle.motor, np.ones(1), np.zeros((1, 3)), hold[None])


def period_energy(cycle: Cycle, dwell_s: float, wait_s: float = 0.0) -> float:
    """The copper losses of one period at 20 °C [J]: moving, dwells and wait."""
    weights, _, tau = period_samples(cycle, dwell_s, wait_s)
    return float(weights @ cycle.motor.copper_power(tau).sum(axis=1))


def _excess(state: ThermalState) -> float:
    """max usage − 1 (> 0: over the limit)."""
    return float(np.max(state.usage)) - 1.0


def _linear_excess(cycle: Cycle, dwell_s: float, wait_s: float) -> float:
    """max usage − 1 of the winding's mean rise without the resistance's temperature rise, R_th·β·mean P20 [1]:
    a finite stand-in for a runaway period's excess (its true one is infinite), so the search can interpolate."""
    motor = cycle.motor
    assert motor.thermal_resistance is not None and motor.max_winding_temp_c is not None
    assert motor.ambient_temp_c is not None
    weights, _, tau = period_samples(cycle, dwell_s, wait_s)
    p20 = weights @ winding_loss_20(motor, tau)
    beta = 1.0 + COPPER_ALPHA * (motor.ambient_temp_c - 20.0)
    rise = motor.thermal_resistance * beta * p20 / weights.sum()
    return float(np.max(rise)) / (motor.max_winding_temp_c - motor.ambient_temp_c) - 1.0


def _usage_tol(motor: MotorParams) -> float:
    """:data:`TEMPERATURE_TOL_K` as a share of the limit (the winding's rise above ambient; 1 for the RMS rule)."""
    if motor.has_thermal:
        assert motor.max_winding_temp_c is not None and motor.ambient_temp_c is not None
        return TEMPERATURE_TOL_K / (motor.max_winding_temp_c - motor.ambient_temp_c)
    return 1e-4


class _Search:
    """Illinois regula falsi for max usage = 1 over a bracket usage(lo) > 1 ≥ usage(hi), keeping the feasible end.

    The steps interpolate log usage linearly in log x: a winding's rise above ambient goes about as a power of the
    period (the losses of a fixed path ∝ S⁻³, spread over S), so the secant lands close to the root at once. A
    runaway end (usage ∞) is bisected away. ``evaluate(x)`` returns (max usage − 1, value); :meth:`run` returns the
    feasible end x and its value."""

    def __init__(self, evaluate: Callable[[float], tuple[float, object]], lo: float, g_lo: float, hi: float,
                 g_hi: float, value: object, tol: float) -> None:
        self.evaluate, self.tol = evaluate, tol
        self.lo, self.g_lo, self.hi, self.g_hi, self.value = lo, g_lo, hi, g_hi, value

    def run(self, evaluations: int) -> tuple[float, object]:
        side = 0
        f_lo, f_hi = math.log1p(self.g_lo), math.log1p(self.g_hi)  # log usage: > 0 at lo, ≤ 0 at hi
        while self.hi - self.lo > PERIOD_RTOL * self.hi and self.g_hi < -self.tol:
            if evaluations >= MAX_EVALUATIONS:
                raise ConvergenceError(f"the sustained-rate search did not settle in {MAX_EVALUATIONS} plans "
                                       f"(bracket {self.lo:.9g}–{self.hi:.9g} s)", "evaluations", evaluations,
                                       MAX_EVALUATIONS)
            b = math.log(self.hi)
            if self.lo > 0.0 and math.isfinite(f_lo):
                x = math.exp(b - f_hi * (b - math.log(self.lo)) / (f_hi - f_lo))
            elif side == 0:  # a runaway (or zero) end has no slope: guess the rise ∝ S^−SLOPE_GUESS from hi
                x = math.exp(b + f_hi / SLOPE_GUESS)
            else:
                x = 0.5 * (self.lo + self.hi)  # and then bisect it away
            # inside the bracket's middle 98 %: a flat usage would park regula falsi at one end
            width = self.hi - self.lo
            x = min(max(x, self.lo + 0.01 * width), self.hi - 0.01 * width)
            g, value = self.evaluate(x)
            evaluations += 1
            if g > 0.0:
                self.lo, self.g_lo, f_lo = x, g, math.log1p(g)
                if side == -1:
                    f_hi *= 0.5  # Illinois: the same end moved twice, so halve the other's weight
                side = -1
            else:
                self.hi, self.g_hi, self.value, f_hi = x, g, value, math.log1p(g)
                if side == 1:
                    f_lo *= 0.5
                side = 1
        return self.hi, self.value


def sustained_rate(params: DeltaParams, motor: MotorParams, task: CycleTask, *, dwell: float = 0.0,
                   options: SolverOptions = DEFAULT_OPTIONS,
                   progress: Callable[[int, int], None] | None = None) -> SustainedRate:
    """The highest pick rate ``task`` keeps up indefinitely on this robot and motor (see the module's text).

    Args:
        dwell: the grip dwell at the pick and at the place [s], ≥ 0 (the platform at rest, holding the product).
        progress: ``progress(done, total)`` after each plan of the search (the total is an estimate).

    Raises:
        InvalidParametersError: a negative dwell; a task with rate or grip limits (the energy plan has none).
        InfeasibleError: holding the platform alone overheats a motor (no sustained rate); the task's own refusals
            (:func:`~delta_pin.cycle.planner.plan_cycle`).
        ConvergenceError: the search did not settle.
    """
    checked = check_number("dwell", dwell, "s")
    assert checked is not None  # not optional
    dwell = checked
    if not isinstance(task, CycleTask):
        raise InvalidParametersError(f"task must be a CycleTask, got {type(task).__name__} {task!r}", "task", task)
    for name in ("max_grip_force", "max_payload_accel", "max_jerk", "max_torque_rate"):
        if getattr(task, name, None) is not None:
            raise InvalidParametersError(f"{name} applies to the minimum-time objective only; the sustained rate "
                                         "is timed by the energy plan", name, getattr(task, name))
    count = [0]
    total = [1 + 12]

    def tick() -> None:
        count[0] += 1
        total[0] = max(total[0], count[0] + 1)
        if progress is not None:
            progress(count[0], total[0])

    setup = prepare(params, motor, task, options)
    peak = setup.cycle(motor, setup.minimum_time_laws(), "time")
    tol = _usage_tol(motor)

    def state(cycle: Cycle, wait: float = 0.0) -> tuple[float, ThermalState | None]:
        try:
            s = period_thermal(cycle, dwell, wait)
        except InfeasibleError:  # runaway: over the limit, by the rise without the copper's α (for the secant)
            return max(_linear_excess(cycle, dwell, wait), 1.0), None
        return _excess(s), s

    g_peak, peak_state = state(peak)
    tick()
    if g_peak <= 0.0:
        assert peak_state is not None
        return SustainedRate(peak, peak, dwell, 0.0, peak_state, peak_state, "torque envelope", count[0])
    limit = "winding temperature" if motor.has_thermal else "rms torque"
    dyns = setup.energy_dynamics()
    free = setup.cycle(motor, [kappa_timing(d, setup.limits, 0.0).law for d in dyns], "kappa", 0.0)
    g_free, free_state = state(free)
    tick()
    if g_free <= 0.0:
        assert free_state is not None

        def moving(t: float) -> tuple[float, object]:
            """The fixed-rate energy plan of moving time t [s]."""
            try:
                laws, weight = fixed_time(dyns, setup.limits, t, fastest=setup.minimum_time_laws())
            except ConvergenceError:  # no plan this close to the minimum: count it as over the limit
                tick()
                return math.inf, None
            planned = setup.cycle(motor, laws, "energy", None, weight)
            g, at = state(planned)
            tick()
            return g, (planned, at)

        # the minimum moving time's one timing is the minimum-time one: the peak's excess
        _, found = _Search(moving, setup.minimum_time, g_peak, free.cycle_time, g_free, (free, free_state),
                           tol).run(count[0])
        assert isinstance(found, tuple)
        best, best_state = found
        return SustainedRate(best, peak, dwell, 0.0, best_state, peak_state, limit, count[0])
    # even the least loss per cycle overheats: the robot waits at the pick; holding alone is the limit of that
    try:
        hold = holding_thermal(free)
    except InfeasibleError as e:
        raise InfeasibleError(f"holding the platform at rest: {e}; no sustained rate at any cycle time",
                              e.quantity, e.required, e.available, e.unit) from None
    if _excess(hold) >= 0.0:
        j = hold.binding
        raise InfeasibleError(
            f"holding the platform at rest overheats motor {j + 1} (usage {float(hold.usage[j]):.4g} of its "
            f"{limit} limit): no sustained rate at any cycle time", f"{limit} of motor {j + 1}",
            float(hold.usage[j]), 1.0, "1")

    def waiting(w: float) -> tuple[float, object]:
        """The free minimum-energy cycle with a wait w [s] at the pick."""
        g, s = state(free, w)
        tick()
        return g, s

    lo, g_lo, hi = 0.0, g_free, free.cycle_time
    g_hi, s_hi = waiting(hi)
    while g_hi > 0.0:  # doubling: holding alone is within the limit, so a long enough wait is
        lo, g_lo, hi = hi, g_hi, 2.0 * hi
        g_hi, s_hi = waiting(hi)
    wait, s = _Search(waiting, lo, g_lo, hi, g_hi, s_hi, tol).run(count[0])
    assert isinstance(s, ThermalState)
    return SustainedRate(free, peak, dwell, wait, s, peak_state, limit, count[0])


@dataclass(frozen=True)
class PayloadRow:
    """One payload of a datasheet-style sweep: the payload [kg] and its :class:`SustainedRate`."""

    payload_kg: float
    rate: SustainedRate


def payload_sweep(params: DeltaParams, motor: MotorParams, task: CycleTask, payloads: Sequence[float], *,
                  dwell: float = 0.0, options: SolverOptions = DEFAULT_OPTIONS,
                  progress: Callable[[int, int], None] | None = None) -> list[PayloadRow]:
    """Peak-limited and sustained rates of ``task`` at each payload [kg] (its own payload replaced).

    ``progress(done, total)`` after each payload.

    Raises:
        InvalidParametersError: payloads not a non-empty 1-D sequence of finite masses ≥ 0 kg, and what
            :func:`sustained_rate` raises.
    """
    values = as_float_array(payloads, "payloads")
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)) or np.any(values < 0.0):
        raise InvalidParametersError(f"payloads must be a non-empty sequence of masses ≥ 0 kg, got {payloads!r}",
                                     "payloads", payloads)
    payloads = values.tolist()
    rows = []
    for k, m in enumerate(payloads):
        rows.append(PayloadRow(float(m), sustained_rate(params, motor, dataclasses.replace(task, payload=float(m)),
                                                       dwell=dwell, options=options)))
        if progress is not None:
            progress(k + 1, len(payloads))
    return rows
