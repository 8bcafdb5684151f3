"""Per-trajectory sizing metrics of the motors: RMS and peak torque, envelope margin, copper energy, step loss.

The motor itself (ratings, envelope, curves, rotor inertia) is :class:`~delta_pin.motor.MotorParams`; here
are the figures one timed trajectory gives it: :func:`motor_metrics` (RMS torque against the continuous
rating, peak against the envelope, copper energy ``E = Σ_k ∫ (τ_k/(G·k_m))² dt``) and, for a stepper,
:func:`step_loss` (where the load exceeds ``pull_out_safety`` times the pull-out curve).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..motor import MotorParams


# ---------------------------------------------------------------------------- metrics
@dataclass(frozen=True)
class MotorMetrics:
    """Sizing figures of one trajectory, per motor (arm side, SI).

    Attributes:
        duration_s: the trajectory's duration [s].
        peak_torque_Nm: max |τ| (3,) [N·m].
        rms_torque_Nm: √(∫τ² dt / duration) (3,) [N·m].
        rms_ratio: RMS torque / continuous rating (3,) [1]; above 1 the motor overheats. The rating is
            G·τ_cont, or the continuous curve at the motor's RMS arm speed √(∫θ̇² dt / duration).
        peak_speed_rad_s: max |θ̇| (3,) [rad/s].
        envelope_margin: 1 − max_t |τ|/τ_avail(θ̇) (3,) [1]; negative where the envelope is exceeded.
        energy_J: copper losses of the three motors Σ_k ∫ (τ_k/(G·k_m))² dt [J].
    """

    duration_s: float
    peak_torque_Nm: np.ndarray
    rms_torque_Nm: np.ndarray
    rms_ratio: np.ndarray
    peak_speed_rad_s: np.ndarray
    envelope_margin: np.ndarray
    energy_J: float

    def as_dict(self) -> dict:
        return {"duration_s": self.duration_s, "peak_torque_Nm": self.peak_torque_Nm.tolist(),
                "rms_torque_Nm": self.rms_torque_Nm.tolist(), "rms_ratio": self.rms_ratio.tolist(),
                "peak_speed_rad_s": self.peak_speed_rad_s.tolist(),
                "envelope_margin": self.envelope_margin.tolist(), "energy_J": self.energy_J}


def envelope_usage(motor: MotorParams, theta_dot: npt.ArrayLike, tau: npt.ArrayLike) -> np.ndarray:
    """|τ|/τ_avail(θ̇) [1] for arm speeds θ̇ [rad/s] and torques τ [N·m] (same shape as τ): ≤ 1 inside the
    envelope (inf where τ_avail = 0 and τ ≠ 0)."""
    avail = motor.available_torque(theta_dot)
    size = np.abs(np.asarray(tau, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(avail > 0.0, size / np.where(avail > 0.0, avail, 1.0), np.where(size > 0.0, np.inf, 0.0))


def motor_metrics(motor: MotorParams, weights: np.ndarray, theta_dot: np.ndarray, tau: np.ndarray) -> MotorMetrics:
    """Sizing figures from samples of a trajectory and their quadrature weights.

    Args:
        weights: (M,) quadrature weights [s] with Σ weights = duration (e.g. Simpson per interval,
            so that torque jumps between intervals are integrated exactly).
        theta_dot: (M, 3) arm speeds [rad/s]; tau: (M, 3) arm torques [N·m].
    """
    weights = np.asarray(weights, dtype=float)
    duration = float(weights.sum())
    tau = np.asarray(tau, dtype=float)
    mean_sq = weights @ tau**2 / duration
    rms = np.sqrt(mean_sq)
    usage = envelope_usage(motor, theta_dot, tau)
    if motor.continuous_torque_speed is None:
        rating: np.ndarray | float = motor.joint_continuous_torque
    else:
        rating = motor.continuous_torque_at(np.sqrt(weights @ np.asarray(theta_dot, dtype=float) ** 2 / duration))
    with np.errstate(divide="ignore"):
        ratio = rms / rating  # inf: an RMS speed beyond the continuous curve's end (no continuous duty there)
    return MotorMetrics(
        duration_s=duration,
        peak_torque_Nm=np.abs(tau).max(axis=0),
        rms_torque_Nm=rms,
        rms_ratio=ratio,
        peak_speed_rad_s=np.abs(theta_dot).max(axis=0),
        envelope_margin=1.0 - usage.max(axis=0),
        energy_J=float(weights @ motor.copper_power(tau).sum(axis=1)),
    )


@dataclass(frozen=True)
class StepLoss:
    """Where a stepper would lose steps: its required torque above ``safety`` times its pull-out curve.

    Attributes:
        safety: the usable fraction of the pull-out curve [1] (:attr:`MotorParams.pull_out_safety`).
        worst_ratio: max_t |τ_k|/(safety·τ_pull-out(θ̇_k)) (3,) [1]; above 1 steps may be lost.
        time_fraction: the share of the duration with that ratio above 1 (3,) [1].
        intervals_s: per motor, the [start, end] times [s] of the stretches above it (sample resolution).
    """

    safety: float
    worst_ratio: np.ndarray
    time_fraction: np.ndarray
    intervals_s: tuple[tuple[tuple[float, float], ...], ...]

    @property
    def at_risk(self) -> bool:
        """Whether any motor exceeds the derated curve anywhere."""
        return bool(np.any(self.worst_ratio > 1.0))

    def as_dict(self) -> dict:
        return {"safety_factor": self.safety, "worst_ratio": self.worst_ratio.tolist(),
                "time_fraction": self.time_fraction.tolist(),
                "intervals_s": [[list(iv) for iv in motor] for motor in self.intervals_s]}


def step_loss(motor: MotorParams, t: npt.ArrayLike, weights: npt.ArrayLike, theta_dot: npt.ArrayLike,
              tau: npt.ArrayLike) -> StepLoss:
    """Where ``motor``'s required torque exceeds ``motor.pull_out_safety`` times its envelope (a stepper's
    pull-out curve), from samples of a trajectory.

    Args:
        t: (M,) sample times [s], non-decreasing; weights: (M,) quadrature weights [s] (Σ = duration).
        theta_dot: (M, 3) arm speeds [rad/s]; tau: (M, 3) arm torques [N·m].
    """
    t = np.asarray(t, dtype=float)
    w = np.asarray(weights, dtype=float)
    safe = motor.pull_out_safety * motor.available_torque(theta_dot)
    size = np.abs(np.asarray(tau, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(safe > 0.0, size / np.where(safe > 0.0, safe, 1.0), np.where(size > 0.0, np.inf, 0.0))
    over = ratio > 1.0
    intervals = []
    for k in range(over.shape[1]):
        edges = np.diff(np.concatenate([[0], over[:, k].astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
        intervals.append(tuple((float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)))
    return StepLoss(motor.pull_out_safety, ratio.max(axis=0), (w @ over) / w.sum(), tuple(intervals))
