"""A motion as a drive's controller sees it: the reference sampled at its ticks, and its tick means.

A controller running at period T [s] ticks at t_k = k·T and holds its torque until t_{k+1} (a
zero-order hold). :func:`tick_reference` evaluates a :class:`~delta_pin.motion.Motion` once for the
whole run, vectorized, at what the controllers need:

* θ_ref, θ̇_ref and p_ref at every tick (the setpoint a drive samples);
* the **tick mean** of the reference acceleration over each hold interval [t_k, t_{k+1}],
  (θ̇_ref(t_{k+1}) − θ̇_ref(t_k))/T, exact: a held acceleration equal to it gives the hold interval the
  reference's velocity change, even where the acceleration jumps inside the interval (an LSPB
  switch, every grid point of a cycle's time law), which a point sample at t_k would miss by up to
  the jump times T;
* the tick mean of the planned inverse-dynamics torque (:meth:`TickReference.feedforward`), exact on
  each piece between switches (two-point Gauss–Legendre per piece, the pieces cut at every switch and
  tick): the feed-forward that gives each hold interval the right impulse.

After the motion ends the reference rests at its end point (the run goes on to show settling); its
torque there is the holding torque of the last segment's robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..dynamics.dispatch import sampled_torques, torques
from ..errors import InvalidParametersError, as_real
from ..kinematics import joint_motion
from ..motion import Motion, check_motion, sample, sample_within, stretch_of
from ..params import DeltaParams
from .mujoco_loop import GAUSS_NODES


@dataclass(frozen=True)
class TickReference:
    """A motion sampled at the ticks t_k = k·T, k = 0 … K (K hold intervals), held at its end after it ends.

    Attributes:
        motion: the motion; period: T [s]; duration: the motion's duration [s].
        t: (K + 1,) tick times [s] (the last ends the run, at or after duration + hold).
        p: (K + 1, 3) platform reference [m]; theta, theta_dot: (K + 1, 3) motor reference [rad, rad/s].
        theta_ddot: (K, 3) the mean reference acceleration over each hold interval [rad/s²].
        segment: (K + 1,) index into ``motion.segments`` of the robot at each tick (from the right; the
            last segment after the end).
    """

    motion: Motion
    period: float
    duration: float
    t: np.ndarray
    p: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    segment: np.ndarray
    _feedforward: dict[str, np.ndarray] = field(default_factory=dict, repr=False, compare=False)

    @property
    def ticks(self) -> int:
        """K, the number of hold intervals."""
        return int(self.t.size - 1)

    @property
    def robots(self) -> list[DeltaParams]:
        """The robot of each segment of the motion."""
        return [s.params for s in self.motion.segments]

    def robot_at(self, k: int) -> DeltaParams:
        """The robot moving the reference at tick k."""
        return self.motion.segments[int(self.segment[k])].params

    def feedforward(self, mass_model: str = "lumped") -> np.ndarray:
        """The mean planned inverse-dynamics torque (K, 3) [N·m] over each hold interval, each segment's robot.

        Computed once per mass model (Pinocchio, structured solver), then kept.
        """
        if mass_model not in self._feedforward:
            self._feedforward[mass_model] = _tick_means(self, mass_model)
        return self._feedforward[mass_model]


def tick_reference(motion: Motion, period: float, hold: float = 0.0) -> TickReference:
    """The reference of ``motion`` at the ticks of a controller with period ``period`` [s], run until at
    least ``hold`` [s] after the motion ends.

    Raises:
        InvalidParametersError: a period ≤ 0 or a hold < 0 (not finite), a motion that is not a Motion.
    """
    motion = check_motion(motion)
    period = as_real(period, "controller period", "s")
    hold = as_real(hold, "hold", "s")
    if not (math.isfinite(period) and period > 0.0):
        raise InvalidParametersError(f"the controller period must be > 0 s, got {period}", "period", period)
    if not (math.isfinite(hold) and hold >= 0.0):
        raise InvalidParametersError(f"the hold after the motion must be ≥ 0 s, got {hold}", "hold", hold)
    duration = float(motion.duration)
    ticks = max(1, math.ceil((duration + hold) / period - 1e-9))
    t = period * np.arange(ticks + 1)
    moving = t <= duration
    samples = sample(motion, t[moving])
    last = len(motion.segments) - 1
    end = motion.evaluate([duration], "left")
    theta = np.repeat(end.theta, t.size, axis=0)
    p = np.repeat(end.p, t.size, axis=0)
    theta_dot = np.zeros_like(theta)
    segment = np.full(t.size, last)
    theta[moving], theta_dot[moving], p[moving] = samples.theta, samples.theta_dot, samples.p
    segment[moving] = samples.segment
    # the velocity change over each hold interval: exact through any jump of the acceleration in it
    return TickReference(motion=motion, period=period, duration=duration, t=t, p=p, theta=theta,
                         theta_dot=theta_dot, theta_ddot=np.diff(theta_dot, axis=0) / period, segment=segment)


def _tick_means(ref: TickReference, mass_model: str) -> np.ndarray:
    """Tick means (K, 3) of the planned torque: Gauss–Legendre on every piece between ticks and switches."""
    motion, duration, t = ref.motion, ref.duration, ref.t
    switches = np.asarray(motion.switch_times, dtype=float)
    inner = switches[(switches > 0.0) & (switches < min(duration, t[-1]))]
    cuts = np.union1d(t, np.append(inner, duration) if duration < t[-1] else inner)
    lo, hi = cuts[:-1], cuts[1:]
    tick = np.searchsorted(t, lo, side="right") - 1
    length = hi - lo
    out = np.zeros((ref.ticks, 3))
    moving = hi <= duration
    if np.any(moving):
        a, h = lo[moving], length[moving]
        stretch = stretch_of(switches, a + 0.5 * h)
        nodes = np.stack([a + x * h for x in GAUSS_NODES], axis=1).reshape(-1)
        tau = sampled_torques(motion, sample_within(motion, nodes, np.repeat(stretch, len(GAUSS_NODES))), "pinocchio",
                              mass_model)
        mean = tau.reshape(-1, len(GAUSS_NODES), 3).mean(axis=1)
        np.add.at(out, tick[moving], mean * h[:, None])
    if not np.all(moving):
        robot = motion.segments[-1].params
        end = motion.evaluate([duration], "left").p
        hold = torques(robot, joint_motion(robot, end), "pinocchio", mass_model)[0]
        np.add.at(out, tick[~moving], hold[None, :] * length[~moving, None])
    return out / ref.period
