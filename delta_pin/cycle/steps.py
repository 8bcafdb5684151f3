"""STEP/DIR pulse schedules: every microstep pulse of a stepper drive along a timed motion, exactly.

A drive with ``steps_per_rev`` full steps and ``microsteps`` microsteps per full step counts
n = steps_per_rev·microsteps per motor revolution, i.e. ``counts_per_rad`` = n/(2π) per radian of the
motor shaft. Through a gearbox G the motor-side angle is θ_motor(t) = G·(θ_arm(t) − θ_arm(0)), so the
commanded count c(t) = θ_motor(t)·counts_per_rad starts at 0 and the drive's position N(t) =
floor(c(t) + ½) (round to the nearest count) changes by one each time c crosses a half-count boundary
m + ½: a pulse on STEP with DIR +1 upwards, −1 downwards.

The pulse times are found on the motion's own time law (:meth:`~delta_pin.motion.Motion.evaluate`),
not on a sampled copy of it:

1. **Monotone stretches.** The motion is smooth between its switch times; each stretch between two
   switches is split into :data:`NODES_PER_STRETCH` equal pieces, and wherever θ̇ of a motor changes
   sign between two nodes its zero (a reversal) is found by bisection. Between consecutive break
   points (nodes and that motor's reversals) θ is monotone — unless θ̇ changed sign twice within
   one piece (a few tens of µs on a cycle), which the tests rule out on a dense independent grid.
2. **Crossings.** On a monotone piece from c_a to c_b the boundaries crossed are known in advance
   (N goes from N(c_a) to N(c_b) one count at a time), so each pulse is one root c(t) = m + ½ in a
   known bracket: safeguarded Newton (the slope is θ̇ from the same evaluation; a step outside the
   bracket bisects instead), all pulses of a chunk at once, to :data:`COUNT_TOLERANCE` counts or the
   bracket's floating-point width.

The pulse rate the drive must accept is reported per motor as the shortest interval between two
consecutive pulses of one direction (a reversal is a DIR change, not a frequency): ``peak_pulse_rate_hz``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import ConvergenceError, InfeasibleError, InvalidParametersError, as_count, as_float_array, as_real
from ..motion import Motion
from .drive_limits import MAX_MICROSTEPS, MAX_STEPS_PER_REV

NODES_PER_STRETCH = 4
"""Pieces per stretch between switch times in which θ̇'s sign is checked (see the module docstring)."""

COUNT_TOLERANCE = 1e-9
"""Root-finding tolerance on c(t) [counts]; c's rounding error is ~1e-12 counts at 10⁴ counts."""

MAX_ITERATIONS = 200
"""Safeguarded-Newton iterations at most (bisection alone needs ~55 to reach a double's resolution)."""

CHUNK = 50_000
"""Pulses root-found per batch (bounds the evaluation's memory, drives the progress callback)."""


@dataclass(frozen=True)
class PulseSchedule:
    """Every STEP pulse of three motors along a motion, in time order.

    Attributes:
        t: (P,) pulse times [s], non-decreasing (ties: motor order).
        motor: (P,) motor index 0, 1, 2 (legs 1–3).
        direction: (P,) DIR of each pulse, +1 (θ increasing: arm down) or −1.
        counts_per_rad: microstep counts per radian of the motor shaft [1/rad].
        gear_ratio: G, motor angle per arm angle [1].
        steps_per_rev, microsteps: the drive's full steps per revolution and microsteps per step.
        duration: the motion's duration [s].
        theta0: (3,) arm angles at t = 0 [rad] (the count's origin).
    """

    t: np.ndarray
    motor: np.ndarray
    direction: np.ndarray
    counts_per_rad: float
    gear_ratio: float
    steps_per_rev: int
    microsteps: int
    duration: float
    theta0: np.ndarray

    @property
    def counts_per_arm_rad(self) -> float:
        """Counts per radian at the arm, G·counts_per_rad [1/rad]."""
        return self.gear_ratio * self.counts_per_rad

    @property
    def pulse_counts(self) -> np.ndarray:
        """(3,) pulses per motor (either direction)."""
        return np.bincount(self.motor, minlength=3)

    @property
    def net_counts(self) -> np.ndarray:
        """(3,) Σ direction per motor: the drive's position at the end [counts]."""
        return np.bincount(self.motor, weights=self.direction, minlength=3).astype(int)

    @property
    def peak_pulse_rate_hz(self) -> np.ndarray:
        """(3,) per motor, 1 / the shortest interval between consecutive pulses of one direction [Hz]
        (0 for a motor with no two such pulses: it steps at most once between reversals)."""
        rates = np.zeros(3)
        for k in range(3):
            mine = self.motor == k
            t, d = self.t[mine], self.direction[mine]
            same = d[1:] == d[:-1]
            if np.any(same):
                shortest = float(np.min(np.diff(t)[same]))
                rates[k] = math.inf if shortest <= 0.0 else 1.0 / shortest
        return rates

    def count(self, t: npt.ArrayLike) -> np.ndarray:
        """The drive's position [counts] of each motor at times t (M,) [s], every pulse at or before t
        counted: (M, 3) integers."""
        times = np.atleast_1d(as_float_array(t, "t"))
        out = np.zeros((times.size, 3), dtype=int)
        for k in range(3):
            mine = self.motor == k
            running = np.concatenate([[0], np.cumsum(self.direction[mine])])
            out[:, k] = running[np.searchsorted(self.t[mine], times, side="right")]
        return out

    def table(self) -> np.ndarray:
        """(P, 3) float rows t [s], motor (1–3), direction (±1): the CSV of ``delta-pin steps``."""
        return np.column_stack([self.t, self.motor + 1.0, self.direction.astype(float)])


def counts_per_rad(steps_per_rev: int, microsteps: int) -> float:
    """Microstep counts per radian of the motor shaft, steps_per_rev·microsteps/(2π) [1/rad].

    Raises:
        InvalidParametersError: steps_per_rev not an integer in [1, :data:`MAX_STEPS_PER_REV`], microsteps
            not a power of two in [1, :data:`MAX_MICROSTEPS`].
    """
    steps = as_count(steps_per_rev, "steps_per_rev")
    if steps > MAX_STEPS_PER_REV:
        raise InvalidParametersError(f"steps_per_rev must lie in [1, {MAX_STEPS_PER_REV}], got {steps}",
                                     "steps_per_rev", steps_per_rev)
    micro = as_count(microsteps, "microsteps")
    if micro > MAX_MICROSTEPS or micro & (micro - 1):
        raise InvalidParametersError(f"microsteps must be a power of two from 1 to {MAX_MICROSTEPS}, got {micro}",
                                     "microsteps", microsteps)
    return steps * micro / (2.0 * math.pi)


def _gear(motion: Motion, gear_ratio: float | None) -> float:
    if gear_ratio is None:
        motor = getattr(motion, "motor", None)
        gear_ratio = getattr(motor, "gear_ratio", None)
        if gear_ratio is None:
            raise InvalidParametersError("gear_ratio is needed for a motion without a motor", "gear_ratio", None)
    g = as_real(gear_ratio, "gear_ratio")
    if not (math.isfinite(g) and g > 0.0):
        raise InvalidParametersError(f"gear_ratio must be finite and > 0, got {g}", "gear_ratio", gear_ratio)
    return g


def _rate_limit(max_pulse_rate_hz: float | None) -> float | None:
    if max_pulse_rate_hz is None:
        return None
    rate = as_real(max_pulse_rate_hz, "max_pulse_rate_hz", "Hz")
    if not (math.isfinite(rate) and rate > 0.0):
        raise InvalidParametersError(f"max_pulse_rate_hz must be finite and > 0 Hz, got {rate}", "max_pulse_rate_hz",
                                     max_pulse_rate_hz)
    return rate


def _nodes(motion: Motion) -> np.ndarray:
    """The switch times with :data:`NODES_PER_STRETCH` − 1 equally spaced times inside every stretch [s]."""
    sw = np.asarray(motion.switch_times, dtype=float)
    frac = np.arange(NODES_PER_STRETCH) / NODES_PER_STRETCH
    inner = (sw[:-1, None] + frac[None, :] * np.diff(sw)[:, None]).ravel()
    return np.concatenate([inner, sw[-1:]])


def _theta(motion: Motion, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    m = motion.evaluate(t)
    return np.asarray(m.theta, dtype=float), np.asarray(m.theta_dot, dtype=float)


@dataclass(frozen=True)
class PulseEstimate:
    """What a pulse schedule will need, from the motion at its nodes (no pulse generated).

    Attributes:
        pulses: (3,) Σ|Δθ_motor|·counts_per_rad over the nodes, per motor (the schedule has as many,
            up to the boundaries crossed twice within a node interval).
        peak_rate_hz: (3,) max |θ̇_motor|·counts_per_rad at the nodes [Hz], the instantaneous pulse rate.
    """

    pulses: np.ndarray
    peak_rate_hz: np.ndarray


def estimate_pulses(motion: Motion, steps_per_rev: int = 200, microsteps: int = 16, *,
                    gear_ratio: float | None = None) -> PulseEstimate:
    """The pulse count and the instantaneous peak pulse rate of :func:`pulse_schedule`, cheaply (a few
    evaluations per switch time of the motion), to check a budget or a drive's limit first."""
    cpr = counts_per_rad(steps_per_rev, microsteps) * _gear(motion, gear_ratio)
    theta, theta_dot = _theta(motion, _nodes(motion))
    return PulseEstimate(np.abs(np.diff(theta, axis=0)).sum(axis=0) * cpr, np.abs(theta_dot).max(axis=0) * cpr)


def check_pulse_rate(rates: npt.ArrayLike, limit: float | None, what: str) -> None:
    """Raise :class:`InfeasibleError` naming the motor, its rate and the limit if a rate of ``rates`` (3,) [Hz]
    exceeds ``limit`` [Hz] (None: no limit); ``what`` says which rate it is."""
    rates = np.asarray(rates, dtype=float)
    limit = _rate_limit(limit)
    if limit is None or np.all(rates <= limit):
        return
    k = int(np.argmax(rates))
    raise InfeasibleError(f"motor {k + 1} needs a STEP rate of {rates[k] / 1e3:.4g} kHz ({what}), above the drive's "
                          f"limit of {limit / 1e3:.4g} kHz: fewer microsteps, a lower gear ratio or a slower cycle",
                          f"pulse rate of motor {k + 1}", float(rates[k]), limit, "Hz")


def _reversals(motion: Motion, nodes: np.ndarray, theta_dot: np.ndarray) -> list[np.ndarray]:
    """Per motor, the times [s] where θ̇ changes sign strictly between two nodes, by bisection."""
    out = []
    for k in range(3):
        w = theta_dot[:, k]
        i = np.flatnonzero(w[:-1] * w[1:] < 0.0)
        lo, hi = nodes[i], nodes[i + 1]
        sign_lo = np.sign(w[i])
        for _ in range(60):  # the bracket halves to a double's resolution (60 halvings of ≤ 0.1 s)
            if lo.size == 0:
                break
            mid = 0.5 * (lo + hi)
            same = np.sign(_theta(motion, mid)[1][:, k]) == sign_lo
            lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
        out.append(0.5 * (lo + hi))
    return out


def _crossings(motion: Motion, k: int, lo: np.ndarray, hi: np.ndarray, c_lo: np.ndarray, c_hi: np.ndarray,
               target: np.ndarray, direction: np.ndarray, scale: float, theta0: float) -> np.ndarray:
    """Times t ∈ [lo, hi] [s] where c(t) = scale·(θ_k(t) − θ0) equals ``target`` [counts], c monotone in the
    bracket with ``direction`` (±1): safeguarded Newton, all at once."""
    lo, hi = lo.copy(), hi.copy()
    with np.errstate(divide="ignore", invalid="ignore"):  # a flat end (c_lo = c_hi) takes the midpoint
        t = lo + (hi - lo) * np.clip((target - c_lo) / (c_hi - c_lo), 0.0, 1.0)
    t = np.where(np.isfinite(t), t, 0.5 * (lo + hi))
    active = np.arange(t.size)
    resolution = 4.0 * np.finfo(float).eps * max(motion.duration, 1e-300)
    residual = math.inf
    for _ in range(MAX_ITERATIONS):
        if active.size == 0:
            return t
        theta, theta_dot = _theta(motion, t[active])
        f = direction[active] * (scale * (theta[:, k] - theta0) - target[active])  # increasing in t
        slope = direction[active] * scale * theta_dot[:, k]
        below, above = f < 0.0, f > 0.0
        lo[active] = np.where(below, t[active], lo[active])
        hi[active] = np.where(above, t[active], hi[active])
        done = (np.abs(f) <= COUNT_TOLERANCE) | (hi[active] - lo[active] <= resolution)
        residual = float(np.max(np.abs(f))) if f.size else 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = t[active] - f / slope
        inside = np.isfinite(newton) & (newton > lo[active]) & (newton < hi[active])
        step = np.where(inside, newton, 0.5 * (lo[active] + hi[active]))
        t[active] = np.where(done, t[active], step)
        active = active[~done]
    raise ConvergenceError(f"pulse times of motor {k + 1}: {active.size} crossings unresolved after "
                           f"{MAX_ITERATIONS} iterations", "pulse root finder", MAX_ITERATIONS, residual)


def pulse_schedule(motion: Motion, steps_per_rev: int = 200, microsteps: int = 16, *,
                   gear_ratio: float | None = None, max_pulse_rate_hz: float | None = None,
                   progress: Callable[[int, int], None] | None = None) -> PulseSchedule:
    """The STEP/DIR pulses of the three motors along ``motion`` (a :class:`~delta_pin.motion.Motion`, e.g. a
    planned :class:`~delta_pin.cycle.solution.Cycle`), exact on its time law (module docstring).

    Args:
        steps_per_rev: full steps per motor revolution (200 for a 1.8° motor).
        microsteps: microsteps per full step, a power of two up to :data:`MAX_MICROSTEPS`.
        gear_ratio: G (motor angle per arm angle); default the motion's ``motor.gear_ratio`` (a cycle's).
        max_pulse_rate_hz: the drive's STEP input limit [Hz], or None not to check it; checked on the
            instantaneous rate before any pulse is generated and on the schedule after.
        progress: ``progress(done, total)`` over the pulses root-found.

    Raises:
        InvalidParametersError: a bad count, gear ratio or rate.
        InfeasibleError: a motor's pulse rate above ``max_pulse_rate_hz``, naming the motor, the rate and the limit.
        ConvergenceError: a crossing the root finder did not resolve (not expected: it bisects at worst).
    """
    cpr = counts_per_rad(steps_per_rev, microsteps)
    gear = _gear(motion, gear_ratio)
    limit = _rate_limit(max_pulse_rate_hz)
    scale = gear * cpr
    nodes = _nodes(motion)
    theta, theta_dot = _theta(motion, nodes)
    check_pulse_rate(np.abs(theta_dot).max(axis=0) * scale, limit, "instantaneous, at its peak speed")
    theta0 = theta[0].copy()
    reversals = _reversals(motion, nodes, theta_dot)

    jobs = []  # per motor: the brackets, their end counts, targets and directions of every pulse
    for k in range(3):
        extra = reversals[k]
        t_break = np.concatenate([nodes, extra])
        theta_break = np.concatenate([theta[:, k], _theta(motion, extra)[0][:, k]]) if extra.size else theta[:, k]
        order = np.argsort(t_break, kind="stable")
        t_break, c_break = t_break[order], scale * (theta_break[order] - theta0[k])
        level = np.floor(c_break + 0.5).astype(np.int64)  # the drive's position N = round(c) at the breaks
        steps = np.diff(level)
        n = np.abs(steps)
        piece = np.repeat(np.arange(steps.size), n)
        d = np.sign(steps)[piece]
        m = np.arange(piece.size) - np.repeat(np.cumsum(n) - n, n)  # 0, 1, … within each piece
        target = level[piece] + d * (m + 0.5)  # the half-count boundaries, in the order they are crossed
        jobs.append((t_break[piece], t_break[piece + 1], c_break[piece], c_break[piece + 1], target, d))

    total = int(sum(job[4].size for job in jobs))
    times, motors, directions, done = [], [], [], 0
    for k, (lo, hi, c_lo, c_hi, target, d) in enumerate(jobs):
        for start in range(0, target.size, CHUNK):
            part = slice(start, start + CHUNK)
            times.append(_crossings(motion, k, lo[part], hi[part], c_lo[part], c_hi[part], target[part],
                                    d[part].astype(float), scale, float(theta0[k])))
            done += times[-1].size
            if progress is not None:
                progress(done, total)
        motors.append(np.full(target.size, k, dtype=np.int64))
        directions.append(d.astype(np.int64))
    t_all = np.concatenate(times) if times else np.zeros(0)
    motor_all, dir_all = np.concatenate(motors), np.concatenate(directions)
    order = np.lexsort((motor_all, t_all))
    schedule = PulseSchedule(t_all[order], motor_all[order], dir_all[order], cpr, gear, int(steps_per_rev),
                             int(microsteps), float(motion.duration), theta0)
    check_pulse_rate(schedule.peak_pulse_rate_hz, limit, "the shortest pulse interval of the schedule")
    return schedule
