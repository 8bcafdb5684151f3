"""Excitation trajectories: motor motions that make every identified parameter visible in the torques.

A **finite Fourier series** in each motor angle (Swevers et al.), K harmonics of the base frequency
ω = 2π/T_f:

    θ_i(t) = θ0_i + Σ_k [a_ik/(kω)·sin(kωt) + b_ik/(kω)·(1 − cos(kωt))],
    θ̇_i(t) = Σ_k [a_ik·cos(kωt) + b_ik·sin(kωt)],   θ̈_i(t) = Σ_k kω·[−a_ik·sin(kωt) + b_ik·cos(kωt)],

periodic, smooth (no acceleration jumps, so the only switch times are the ends), and starting and
ending at rest at θ0: the last harmonic's coefficients are set so that θ̇(0) = Σ a_k = 0 and
θ̈(0) = ω·Σ k·b_k = 0 (the first K − 1 are free). :class:`FourierExcitation` is a
:class:`~delta_pin.motion.Motion`: every consumer (torques, replays, the viewer, a CSV) takes it.

:func:`optimize_excitation` chooses the free coefficients for the smallest condition number of the
identification regressor (:func:`~delta_pin.identify.estimate.identification_regressor`, unit-norm
columns) over one period, by Nelder–Mead from a seeded random start, subject to: every sample in the
effective workspace (:func:`~delta_pin.workspace_limits.effective_mask`: the box, the joint and singularity
limits), the motor speeds below ``speed_fraction`` of the motor's highest arm speed, and the nominal
model's torques (with friction) within ``torque_fraction`` of the motor's envelope at that speed. An
infeasible candidate costs 1e6 × (1 + its violation), so the search stays inside. The start is a
random set of coefficients halved until feasible.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from ..errors import DeltaPinError, InfeasibleError, InvalidParametersError, as_count, as_float_array, as_real
from ..kinematics import JointMotion, inverse_kinematics
from ..motion import Segment, check_side
from ..motor import MotorParams
from ..params import DeltaParams
from ..workspace_limits import effective_mask
from .estimate import identification_regressor, model_torques
from .family import mass_family
from .states import motion_from_motors


@dataclass(frozen=True)
class FourierExcitation:
    """A Fourier-series motion of the three motors (see the module docstring); a Motion.

    Attributes:
        params: the robot; period: T_f [s]; cycles: periods played (duration = cycles·T_f).
        theta0: (3,) start and mean-free reference angles [rad]; a, b: (3, K) coefficients [rad/s].
    """

    params: DeltaParams
    period: float
    theta0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    cycles: int = 1

    @classmethod
    def from_free(cls, params: DeltaParams, period: float, theta0: ArrayLike, free: ArrayLike,
                  cycles: int = 1) -> FourierExcitation:
        """The excitation with free coefficients ``free`` (3, 2(K − 1)) [rad/s]: a_1..a_{K−1}, b_1..b_{K−1} per
        motor; a_K and b_K follow from starting at rest."""
        free = np.asarray(free, dtype=float).reshape(3, -1)
        k1 = free.shape[1] // 2
        a = np.empty((3, k1 + 1))
        b = np.empty((3, k1 + 1))
        a[:, :k1], b[:, :k1] = free[:, :k1], free[:, k1:]
        a[:, k1] = -a[:, :k1].sum(axis=1)
        b[:, k1] = -(b[:, :k1] * np.arange(1, k1 + 1)).sum(axis=1) / (k1 + 1)
        return cls(params=params, period=float(period), theta0=np.asarray(theta0, dtype=float), a=a, b=b,
                   cycles=int(cycles))

    @property
    def harmonics(self) -> int:
        return int(self.a.shape[1])

    # -------------------------------------------------------------- the Motion protocol
    @property
    def duration(self) -> float:
        return self.cycles * self.period

    @property
    def switch_times(self) -> np.ndarray:
        """0 and the duration: the series is smooth."""
        return np.array([0.0, self.duration])

    @property
    def segments(self) -> tuple[Segment, ...]:
        return (Segment(0.0, self.duration, self.params),)

    def motor_states(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """θ [rad], θ̇ [rad/s], θ̈ [rad/s²] at times t (N,) [s], each (N, 3)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        w = 2.0 * math.pi / self.period
        k = np.arange(1, self.harmonics + 1)
        phase = w * t[:, None] * k[None, :]  # (N, K)
        s, c = np.sin(phase), np.cos(phase)
        theta = self.theta0 + (s / (k * w)) @ self.a.T + ((1.0 - c) / (k * w)) @ self.b.T
        theta_dot = c @ self.a.T + s @ self.b.T
        theta_ddot = (-s * k * w) @ self.a.T + (c * k * w) @ self.b.T
        return theta, theta_dot, theta_ddot

    def evaluate(self, t: ArrayLike, side: str = "right") -> JointMotion:
        """The joint motion at times t (N,) ⊂ [0, duration] [s] (smooth: ``side`` changes nothing)."""
        check_side(side)
        t = np.atleast_1d(as_float_array(t, "t"))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise InvalidParametersError(f"t must be a 1-D array of finite times [s], got shape {t.shape}", "t", t)
        if t.size and (t.min() < 0.0 or t.max() > self.duration * (1 + 1e-12)):
            raise InvalidParametersError(f"times must lie in [0, {self.duration:g}] s, got {t.min():g} … {t.max():g}",
                                         "t", t)
        return motion_from_motors(self.params, *self.motor_states(t))


@dataclass(frozen=True)
class ExcitationResult:
    """The optimized excitation, its regressor's condition number and the search's figures."""

    excitation: FourierExcitation
    condition_number: float
    start_condition_number: float
    evaluations: int
    peak_speed: np.ndarray
    peak_torque_fraction: float


def _violation(params: DeltaParams, joints: JointMotion | None, tau: np.ndarray | None, speed_limit: float,
               motor: MotorParams, torque_fraction: float) -> float:
    if joints is None or tau is None:
        return 1.0
    outside = 1.0 - float(np.mean(effective_mask(params, joints.p)))
    speed = float(np.max(np.abs(joints.theta_dot))) / speed_limit - 1.0
    avail = motor.available_torque(joints.theta_dot) * torque_fraction
    torque = float(np.max(np.abs(tau) - avail)) / max(float(motor.joint_peak_torque), 1e-300)
    return max(outside, 0.0) + max(speed, 0.0) + max(torque, 0.0)


def optimize_excitation(params: DeltaParams, mass_model: str = "lumped", *, motor: MotorParams | None = None,
                        period: float = 2.0, harmonics: int = 4, cycles: int = 1, samples: int = 100,
                        iterations: int = 300, seed: int = 0, center: ArrayLike | None = None,
                        speed_fraction: float = 0.5, torque_fraction: float = 0.8, rotor: bool = True,
                        progress: Callable[[int, int], None] | None = None) -> ExcitationResult:
    """The excitation of smallest regressor condition number found (see the module docstring).

    Args:
        motor: the motors' envelope (default the example motor, ``MotorParams.example()``).
        period: T_f [s]; harmonics: K ≥ 2; cycles: periods in the motion; samples: per period, for the
            condition number and the constraints; iterations: Nelder–Mead's budget; seed: the random start.
        center: the platform position [m] the motion starts and ends at (default the workspace box's centre).
        speed_fraction, torque_fraction: of the motor's highest arm speed and of its envelope.
        rotor: the regressor of an identification with the rotor inertias (:func:`~.family.free_fields`).
        progress: called with (evaluations done, iterations).

    Raises:
        InvalidParametersError: bad arguments; InfeasibleError: no feasible start found (the box or the
            motor too small for any motion about ``center``).
    """
    motor = MotorParams.example() if motor is None else motor
    period = as_real(period, "period", "s")
    if not (math.isfinite(period) and 1e-3 <= period <= 1e3):
        raise InvalidParametersError(f"period must lie in [0.001, 1000] s, got {period}", "period", period)
    harmonics = as_count(harmonics, "harmonics", 2)
    cycles = as_count(cycles, "cycles", 1)
    samples = as_count(samples, "samples", 10)
    iterations = as_count(iterations, "iterations", 0)
    if center is None:
        center = [(params.x_min + params.x_max) / 2, (params.y_min + params.y_max) / 2,
                  (params.z_min + params.z_max) / 2]
    theta0 = np.asarray(inverse_kinematics(params, center), dtype=float)
    family = mass_family(params, mass_model, rotor)
    t = np.linspace(0.0, period, samples, endpoint=False)
    speed_limit = speed_fraction * motor.joint_no_load_speed
    n_free = 3 * 2 * (harmonics - 1)
    count = [0]

    def assess(x: np.ndarray) -> tuple[float, float, JointMotion | None, np.ndarray | None]:
        exc = FourierExcitation.from_free(params, period, theta0, x, cycles)
        try:
            joints = exc.evaluate(t)
            tau = model_torques(params, mass_model, joints)
        except DeltaPinError:
            return math.inf, 1.0, None, None
        viol = _violation(params, joints, tau, speed_limit, motor, torque_fraction)
        phi = identification_regressor(family, joints, True)[0]
        phi = phi.reshape(-1, phi.shape[-1])
        norms = np.linalg.norm(phi, axis=0)
        cond = float(np.linalg.cond(phi / norms)) if np.all(norms > 0) else math.inf
        return cond, viol, joints, tau

    def cost(x: np.ndarray) -> float:
        count[0] += 1
        if progress is not None:
            progress(min(count[0], iterations), iterations)
        cond, viol, _, _ = assess(x)
        if viol > 0 or not math.isfinite(cond):
            return 1e6 * (1.0 + viol)
        return cond

    rng = np.random.default_rng(seed)
    x0 = rng.normal(size=n_free) * speed_limit / harmonics
    for _ in range(40):
        cond0, viol0, _, _ = assess(x0)
        if viol0 == 0 and math.isfinite(cond0):
            break
        x0 = 0.5 * x0
    else:
        raise InfeasibleError(f"no feasible excitation about {center} m: even 1e-12 of the random start leaves the "
                              "workspace or the motor envelope", "excitation", None, None)
    best = x0
    if iterations:
        res = scipy.optimize.minimize(cost, x0, method="Nelder-Mead",
                                      options={"maxfev": iterations, "xatol": 1e-6, "fatol": 1e-6})
        if cost(np.asarray(res.x)) < cond0:
            best = np.asarray(res.x)
    cond, _, joints, tau = assess(best)
    assert joints is not None and tau is not None  # the best is feasible: the start was
    excitation = FourierExcitation.from_free(params, period, theta0, best, cycles)
    avail = motor.available_torque(joints.theta_dot)
    return ExcitationResult(excitation=excitation, condition_number=cond, start_condition_number=cond0,
                            evaluations=count[0], peak_speed=np.max(np.abs(joints.theta_dot), axis=0),
                            peak_torque_fraction=float(np.max(np.abs(tau) / np.maximum(avail, 1e-300))))
