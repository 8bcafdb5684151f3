"""Motor controllers as plain objects: what a drive computes at each tick from what it measures.

DESIGN. A :class:`Controller` holds no simulator: it is told the measured motor state at a tick and
answers with the three motor torques, so the same object could run on a real drive. The simulation
loop (:func:`delta_pin.sim.mujoco_loop.simulate`) lives once, for every controller:

* it calls :meth:`Controller.reset` with the initial state, then :meth:`Controller.step` at each
  tick and holds the returned torque until the next one (a zero-order hold, as a drive's PWM does);
* a tick is every simulation step when ``period`` is None, else the first step start at or after
  each multiple of ``period`` [s] (a drive's own control rate, slower than the simulation);
* when the torques do not depend on the measurements, :meth:`Controller.planned` returns them for
  every step in advance and the loop hands the whole sequence to ``mujoco.rollout`` (no Python
  between steps); otherwise it returns None and the loop steps in Python.

Measurements are the motor angles and rates at the tick (:class:`MotorState`): exact in
:func:`~delta_pin.sim.mujoco_loop.simulate`; the sampled loop of :mod:`delta_pin.sim.sampled_loop`
passes encoder angles alone (``theta_dot`` None) to the controllers of :mod:`delta_pin.sim.servo`,
which estimate the rates themselves.

Implementations: :class:`FeedForward` (the step-mean torques of a motion, known in advance) and
:class:`PDController` (a PD loop on the motor angles around a feed-forward, its reference sampled at
each tick and held like the torque).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParametersError, as_float_array

DEFAULT_PD_GAINS = (1e4, 200.0)
"""Kp [N·m/rad], Kd [N·m·s/rad] of the PD loop: ~100 rad/s, critically damped, on an arm of
~1 kg·m², far below the 1e4 rad/s step rate (so holding it over a step is harmless)."""


def check_gains(gains: object) -> tuple[float, float]:
    """PD gains (Kp [N·m/rad], Kd [N·m·s/rad]) as floats.

    Raises:
        InvalidParametersError: not two finite numbers ≥ 0.
    """
    values = as_float_array(gains, "pd")
    if values.shape != (2,) or not all(math.isfinite(g) and g >= 0.0 for g in values):
        raise InvalidParametersError(f"PD gains (Kp, Kd) must be two finite numbers ≥ 0, got {gains!r}", "pd", gains)
    return float(values[0]), float(values[1])


@dataclass(frozen=True)
class MotorState:
    """What a controller measures at a tick.

    Attributes:
        theta: (3,) motor angles [rad]; theta_dot: (3,) motor rates [rad/s], or None where only the
            angles are measured (encoders).
    """

    theta: np.ndarray
    theta_dot: np.ndarray | None = None


@runtime_checkable
class Controller(Protocol):
    """Motor torques from measurements, tick by tick (see the module docstring).

    Attributes:
        period: the control period [s], or None to tick at every simulation step.
    """

    period: float | None

    def reset(self, state: MotorState) -> None:
        """Start over from the initial measured state."""
        ...

    def step(self, t: float, measured: MotorState) -> np.ndarray:
        """The motor torques (3,) [N·m] to hold from time t [s] until the next tick."""
        ...

    def planned(self, ticks: np.ndarray) -> np.ndarray | None:
        """The torques (S, 3) [N·m] :meth:`step` would return at the tick times (S,) [s] whatever it
        measured, or None if they depend on the measurements."""
        ...


class _Table:
    """Values (S, 3) held from each of the times (S,) [s] (strictly increasing) until the next."""

    def __init__(self, times: ArrayLike, values: ArrayLike, name: str):
        self.times = as_float_array(times, f"{name} times")
        self.values = as_float_array(values, name)
        if self.times.ndim != 1 or self.values.shape != (self.times.size, 3):
            raise InvalidParametersError(f"{name} needs times (S,) and values (S, 3), got {self.times.shape} and "
                                         f"{self.values.shape}", name, self.values.shape)
        if self.times.size == 0 or np.any(np.diff(self.times) <= 0.0) or not np.all(np.isfinite(self.times)):
            raise InvalidParametersError(f"{name} needs finite, strictly increasing times", name, self.times)
        if not np.all(np.isfinite(self.values)):
            raise InvalidParametersError(f"{name} needs finite values, got NaN or inf", name, self.values)

    def index(self, t: ArrayLike) -> np.ndarray:
        """Index of the entry in force at each time t [s] (the last entry whose time is ≤ t)."""
        k = np.searchsorted(self.times, t, side="right") - 1
        if np.any(k < 0):
            raise InvalidParametersError(f"time {np.min(t)!r} s precedes the first entry at {self.times[0]!r} s",
                                         "t", np.min(t))
        return k


class FeedForward:
    """The torques of a motion, known in advance: ``torque[k]`` [N·m] from ``times[k]`` [s] on.

    For a replay, ``times`` are the step starts and ``torque`` the step means of the inverse-dynamics
    torques, so each step gets the right impulse even where the acceleration jumps.
    """

    period: float | None = None

    def __init__(self, times: ArrayLike, torque: ArrayLike):
        self.table = _Table(times, torque, "feed-forward")

    @property
    def torque(self) -> np.ndarray:
        """(S, 3) [N·m]."""
        return self.table.values

    def reset(self, state: MotorState) -> None:
        """Nothing to reset: the torques do not depend on the state."""

    def step(self, t: float, measured: MotorState) -> np.ndarray:
        return self.table.values[int(self.table.index(t))]

    def planned(self, ticks: np.ndarray) -> np.ndarray:
        return self.table.values[self.table.index(ticks)]


class PDController:
    """A PD loop on the motor angles around a feed-forward: τ = τ_ff + Kp·(θ_ref − θ) + Kd·(θ̇_ref − θ̇).

    The reference θ_ref, θ̇_ref (S, 3) [rad, rad/s] is given at ``times`` (S,) [s] and, like the
    torque, held from each time to the next (a drive samples its setpoint at its tick).

    Attributes:
        feed_forward: the feed-forward; gains: (Kp [N·m/rad], Kd [N·m·s/rad]).
        feedback: (ticks, 3) the loop's own torque Kp·e + Kd·ė at each tick since :meth:`reset` [N·m].
    """

    period: float | None = None

    def __init__(self, feed_forward: FeedForward, times: ArrayLike, theta_ref: ArrayLike, theta_dot_ref: ArrayLike,
                 gains: tuple[float, float] = DEFAULT_PD_GAINS):
        self.gains = check_gains(gains)
        if not isinstance(feed_forward, FeedForward):
            raise InvalidParametersError(f"feed_forward must be a FeedForward, got {type(feed_forward).__name__}",
                                         "feed_forward", feed_forward)
        self.feed_forward = feed_forward
        self.reference = _Table(times, theta_ref, "PD reference angles")
        self.rate_reference = _Table(times, theta_dot_ref, "PD reference rates")
        self._feedback: list[np.ndarray] = []

    @property
    def feedback(self) -> np.ndarray:
        return np.array(self._feedback).reshape(-1, 3)

    def reset(self, state: MotorState) -> None:
        self._feedback = []
        self.feed_forward.reset(state)

    def step(self, t: float, measured: MotorState) -> np.ndarray:
        if measured.theta_dot is None:
            raise InvalidParametersError("PDController needs measured motor rates (theta_dot); with encoder angles "
                                         "alone use the controllers of delta_pin.sim.servo", "theta_dot", None)
        kp, kd = self.gains
        k = int(self.reference.index(t))
        fb = kp * (self.reference.values[k] - measured.theta) + kd * (self.rate_reference.values[k]
                                                                      - measured.theta_dot)
        self._feedback.append(fb)
        return self.feed_forward.step(t, measured) + fb

    def planned(self, ticks: np.ndarray) -> None:
        """None: the loop's torque depends on the measurements."""
        return None
