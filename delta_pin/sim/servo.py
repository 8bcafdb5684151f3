"""Motion controllers of the delta as a drive cabinet runs them: sampled, from encoder angles, at a fixed rate.

Four controllers on the :class:`~delta_pin.sim.controllers.Controller` protocol, each a plain object
(no simulator inside) told the encoder angles at its tick, answering with the three motor torques
to hold until the next tick (:func:`make_controller`):

* ``pd``: independent-joint PD on the motor angles, τ = K_p·e + K_d·ė (the industrial baseline);
* ``pd-gravity``: the same plus gravity compensation from the model, + τ_g(θ) at the measured angles;
* ``pd-feedforward``: the same PD plus the planned inverse-dynamics torque of the reference (its tick
  mean, :meth:`~delta_pin.sim.tick_reference.TickReference.feedforward`);
* ``computed-torque``: the closed-loop inverse dynamics of the *measured* state,
  τ = ID(θ, θ̂̇, θ̈*) with the servo acceleration θ̈* = θ̈_ref + K_d·ė + K_p·e, through Pinocchio's rnea and
  the delta's structure every tick (:class:`~delta_pin.sim.tick_dynamics.TickDynamics`).

with e = θ_ref − θ (θ the encoder angles) at the tick.

**Gains** from a closed-loop bandwidth f [Hz] and damping ζ (:class:`ServoGains`): with ω = 2πf, the
PD loops get K_p = M̂·ω², K_d = 2ζω·M̂ per motor, M̂ the joint-space inertia reflected to the motors
(the diagonal of M(θ) in motor coordinates, for the controller's robot and mass model);
computed-torque gets K_p = ω², K_d = 2ζω on the acceleration (its inverse dynamics supplies M(θ)).
M̂ is the **smallest** diagonal entry over the workspace box (:func:`reflected_inertia`, a lattice that
includes its faces; 0.69 kg·m² for the thesis robot with the example motor, against 1.90 at the box's
lower corners): at any pose motor i's loop then has the natural frequency ω·√(M̂_i/M_ii(θ)) ≤ ω and the
damping ζ·√(M̂_i/M_ii(θ)) ≤ ζ, so the requested bandwidth bounds the loop's everywhere and the
sampled-loop stability limit checked for it (:func:`check_sampled_stability`) holds at every pose;
the price is a lower bandwidth where the arms are heavier (the range is reported).

**Velocity** comes from the encoder angles, not from the simulator: the tracking error's backward
difference ė ≈ (e_k − e_{k−1})/T, and the rate θ̂̇_k = θ̇_ref(t_k) − ė for computed-torque's
Coriolis terms (:class:`ErrorRate`). Differencing the error rather than the angle keeps the
reference's own motion out of the half-tick lag a backward difference has (a plain (θ_k − θ_{k−1})/T
lags the reference rate by θ̈·T/2, up to 0.05 rad/s on the fast thesis trajectories: K_d times that
is several N·m); the lag is left on the error only. Quantization noise: one encoder count q [rad] per
tick gives ė noise ≤ q/T (2e-4 rad/s for 20 bits per motor turn through a 30:1 gearbox at 1 kHz).

**Delay.** A drive with a one-tick computation delay applies the torque computed from the
measurement at t_k over [t_{k+1}, t_{k+2}]; the controllers built with ``delay_ticks=1`` take their
feed-forward and reference acceleration for that interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..dynamics.dispatch import delta_model, torques
from ..errors import InvalidParametersError
from ..kinematics import jacobians, joint_motion
from ..params import DeltaParams
from ..workspace_limits import in_effective_workspace
from .controllers import MotorState
from .tick_dynamics import TickDynamics
from .tick_reference import TickReference

CONTROLLERS = ("pd", "pd-gravity", "pd-feedforward", "computed-torque")
"""The controllers of :func:`make_controller`, from the baseline to computed torque."""

DEFAULT_BANDWIDTH_HZ = 20.0
"""Closed-loop bandwidth [Hz] of the controllers by default: the nominal sampled loop is stable at it from
250 Hz to 4 kHz without delay, at most 1/1.39 of the limit (27.9 Hz at 250 Hz, :func:`stable_bandwidth`), and
at 1 kHz with the one-tick delay (limit 51 Hz); at 250 Hz with the delay the limit is 12.8 Hz."""
DEFAULT_DAMPING = 1.0
"""Damping ratio ζ [1] by default: critically damped, no overshoot of the nominal error dynamics."""
WORKSPACE_GRID = 9
"""Points per axis of the workspace-box lattice M̂ is minimized over (faces included, :func:`reflected_inertia`)."""


def check_controller(name: object) -> str:
    """``name`` if it is one of :data:`CONTROLLERS`, else :class:`InvalidParametersError` listing them."""
    if not isinstance(name, str) or name not in CONTROLLERS:
        raise InvalidParametersError(f"unknown controller {name!r}; expected one of {', '.join(CONTROLLERS)}",
                                     "controller", name)
    return name


# ---------------------------------------------------------------------------- the reflected inertia
@dataclass(frozen=True)
class InertiaRange:
    """The diagonal of the motor-space inertia M(θ) over the workspace box (rest poses of a grid).

    Attributes:
        minimum, maximum: (3,) per motor [kg·m²]; points: number of poses of the grid.
    """

    minimum: np.ndarray
    maximum: np.ndarray
    points: int


def motor_inertia(params: DeltaParams, mass_model: str, p: np.ndarray) -> np.ndarray:
    """M(θ) (N, 3, 3) [kg·m²] in motor coordinates at rest at platform positions p (N, 3) [m].

    Column k is τ(motor acceleration e_k) − τ(rest) of the closed-loop inverse dynamics: at rest the
    platform acceleration of a unit motor acceleration is J_x⁻¹·J_θ·e_k (no velocity terms).
    """
    p = np.atleast_2d(np.asarray(p, dtype=float))
    rest = joint_motion(params, p)
    j_x, j_theta = jacobians(params, p, rest.theta)
    zero = torques(params, rest, "pinocchio", mass_model)
    columns = []
    for k in range(3):
        a = np.linalg.solve(j_x, (j_theta * np.eye(3)[k])[..., None])[..., 0]
        columns.append(torques(params, joint_motion(params, p, None, a), "pinocchio", mass_model) - zero)
    return np.stack(columns, axis=-1)


def reflected_inertia(params: DeltaParams, mass_model: str = "lumped", grid: int = WORKSPACE_GRID) -> InertiaRange:
    """The range of M(θ)'s diagonal over the workspace box (``x_min`` … ``z_max``): a ``grid``³ lattice that
    includes the box's faces (1e-9 of the span inside, the box is open), the points of the effective workspace.

    The diagonal is smallest on the box's top face and largest at its lower corners (for the thesis robot
    with the example motor, 0.69 … 1.90 kg·m²); on the default 9³ lattice the minimum is within 0.3 % of the
    minimum over 20,000 random points of the box (a test checks it).

    Raises:
        InvalidParametersError: no lattice point in the effective workspace.
    """
    frac = np.linspace(0.0, 1.0, grid)
    frac[0], frac[-1] = 1e-9, 1.0 - 1e-9
    axes = [lo + frac * (hi - lo) for lo, hi in ((params.x_min, params.x_max), (params.y_min, params.y_max),
                                                 (params.z_min, params.z_max))]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    points = points[in_effective_workspace(params, points)]
    if points.size == 0:
        raise InvalidParametersError("no point of the workspace box lies in the effective workspace: the controller "
                                     "gains need the robot's inertia there", "workspace", None)
    diag = np.diagonal(motor_inertia(params, mass_model, points), axis1=1, axis2=2)
    return InertiaRange(minimum=diag.min(axis=0), maximum=diag.max(axis=0), points=len(points))


# ---------------------------------------------------------------------------- gains and their stability
def sampled_spectral_radius(bandwidth_hz: float, damping: float, rate_hz: float, delay_ticks: int = 0) -> float:
    """Spectral radius of the nominal sampled loop: < 1 is stable.

    The loop of one motor with the controller's own inertia (computed torque's exact model, or a PD
    loop at M̂): ë = u held over each tick (T = 1/rate), u_k = −ω²·e_k − 2ζω·(e_k − e_{k−1})/T (the
    backward-differenced error of :class:`ErrorRate`), applied at once or ``delay_ticks`` = 1 tick later.
    """
    w, T = 2.0 * math.pi * bandwidth_hz, 1.0 / rate_hz
    n = 3 + delay_ticks  # e, ė, e_{k−1} (, u_{k−1})
    gain = np.zeros(n)
    gain[0], gain[2] = -w * w - 2.0 * damping * w / T, 2.0 * damping * w / T
    applied = gain if delay_ticks == 0 else np.eye(n)[n - 1]
    m = np.zeros((n, n))
    m[0, :2], m[1, :2] = (1.0, T), (0.0, 1.0)
    m[0] += 0.5 * T * T * applied
    m[1] += T * applied
    m[2, 0] = 1.0
    if delay_ticks:
        m[n - 1] = gain
    return float(np.max(np.abs(np.linalg.eigvals(m))))


def stable_bandwidth(damping: float, rate_hz: float, delay_ticks: int = 0) -> float:
    """The largest bandwidth [Hz] below half the rate at which :func:`sampled_spectral_radius` is < 1 (bisection)."""
    lo, hi = 0.0, 0.5 * rate_hz
    if sampled_spectral_radius(hi, damping, rate_hz, delay_ticks) < 1.0:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sampled_spectral_radius(mid, damping, rate_hz, delay_ticks) < 1.0 else (lo, mid)
    return lo


def check_sampled_stability(bandwidth_hz: float, damping: float, rate_hz: float, delay_ticks: int = 0) -> float:
    """The nominal loop's spectral radius, or :class:`InvalidParametersError` if the loop cannot be stable.

    Raises:
        InvalidParametersError: a bandwidth at or above half the rate (Nyquist), or a nominal loop whose
            spectral radius is ≥ 1 (naming the largest stable bandwidth at this rate, damping and delay).
    """
    if not bandwidth_hz < 0.5 * rate_hz:
        raise InvalidParametersError(f"bandwidth {bandwidth_hz:g} Hz must be below half the controller rate "
                                     f"({0.5 * rate_hz:g} Hz at {rate_hz:g} Hz)", "bandwidth", bandwidth_hz)
    radius = sampled_spectral_radius(bandwidth_hz, damping, rate_hz, delay_ticks)
    if not radius < 1.0:
        limit = stable_bandwidth(damping, rate_hz, delay_ticks)
        delay = " with a one-tick delay" if delay_ticks else ""
        raise InvalidParametersError(
            f"bandwidth {bandwidth_hz:g} Hz is unstable at {rate_hz:g} Hz{delay} and damping {damping:g} (the sampled "
            f"loop's spectral radius is {radius:.3f} ≥ 1): the largest stable bandwidth is {limit:.3g} Hz",
            "bandwidth", bandwidth_hz)
    return radius


@dataclass(frozen=True)
class ServoGains:
    """The controllers' gains from a bandwidth and a damping (see the module docstring).

    Attributes:
        bandwidth_hz: f [Hz]; damping: ζ [1]; rate_hz: the controller rate [Hz]; delay_ticks: 0 or 1.
        inertia: the workspace range of the reflected inertia (M̂ = ``inertia.minimum``).
        spectral_radius: the nominal sampled loop's (< 1).
    """

    bandwidth_hz: float
    damping: float
    rate_hz: float
    delay_ticks: int
    inertia: InertiaRange
    spectral_radius: float

    @property
    def omega(self) -> float:
        """ω = 2πf [rad/s]."""
        return 2.0 * math.pi * self.bandwidth_hz

    @property
    def kp(self) -> np.ndarray:
        """The PD loops' K_p = M̂·ω² (3,) [N·m/rad]."""
        return self.inertia.minimum * self.omega**2

    @property
    def kd(self) -> np.ndarray:
        """The PD loops' K_d = 2ζω·M̂ (3,) [N·m·s/rad]."""
        return self.inertia.minimum * 2.0 * self.damping * self.omega

    @property
    def bandwidth_range_hz(self) -> tuple[float, float]:
        """The PD loops' natural frequency over the workspace [Hz]: f·√(M̂/max M_ii) … f."""
        return self.bandwidth_hz * float(np.min(np.sqrt(self.inertia.minimum / self.inertia.maximum))), \
            self.bandwidth_hz


# ---------------------------------------------------------------------------- the velocity estimate
class ErrorRate:
    """Tracking error and its rate from encoder angles (see the module docstring): e_k = θ_ref(t_k) − θ_k,
    ė_k = (e_k − e_{k−1})/T, θ̂̇_k = θ̇_ref(t_k) − ė_k; at the first tick ė = θ̇_ref − θ̇ of the reset state."""

    def __init__(self, period: float):
        self.period = period
        self._previous: list[float] | None = None
        self._rate0 = [0.0, 0.0, 0.0]

    def reset(self, state: MotorState) -> None:
        self._previous = None
        self._rate0 = [0.0, 0.0, 0.0] if state.theta_dot is None else [float(x) for x in state.theta_dot]

    def update(self, theta_ref: Sequence[float], theta_dot_ref: Sequence[float],
               theta: Sequence[float]) -> tuple[list[float], list[float], list[float]]:
        """e, ė and θ̂̇ (each 3 floats) [rad, rad/s, rad/s] from the reference and the encoder angles at a tick."""
        e = [theta_ref[0] - theta[0], theta_ref[1] - theta[1], theta_ref[2] - theta[2]]
        prev = self._previous
        if prev is None:
            r0 = self._rate0
            ed = [theta_dot_ref[0] - r0[0], theta_dot_ref[1] - r0[1], theta_dot_ref[2] - r0[2]]
        else:
            inv = 1.0 / self.period
            ed = [(e[0] - prev[0]) * inv, (e[1] - prev[1]) * inv, (e[2] - prev[2]) * inv]
        self._previous = e
        return e, ed, [theta_dot_ref[0] - ed[0], theta_dot_ref[1] - ed[1], theta_dot_ref[2] - ed[2]]


# ---------------------------------------------------------------------------- the controllers
class SampledServo:
    """What the four controllers share: the reference at their ticks, the gains, the error rate.

    ``step(t, measured)`` takes the encoder angles ``measured.theta`` at tick t = k·T (``measured.theta_dot``
    is not used: the rate comes from :class:`ErrorRate`) and returns the torques (3,) [N·m] for the hold
    interval that starts ``delay_ticks`` ticks later. A tick before the start (t = −T, what a delayed
    drive computed before the motion began) sees the reference at rest at its start.

    Attributes:
        name: one of :data:`CONTROLLERS`; period: T [s]; gains; reference; delay_ticks.
    """

    name = ""

    def __init__(self, reference: TickReference, gains: ServoGains, mass_model: str = "lumped"):
        self.reference = reference
        self.gains = gains
        self.mass_model = mass_model
        self.period: float | None = reference.period
        self.delay_ticks = gains.delay_ticks
        self.rate = ErrorRate(reference.period)
        self._theta = reference.theta.tolist()
        self._theta_dot = reference.theta_dot.tolist()
        self._last = reference.ticks - 1
        self._kp, self._kd = gains.kp.tolist(), gains.kd.tolist()

    def reset(self, state: MotorState) -> None:
        self.rate.reset(state)

    def planned(self, ticks: np.ndarray) -> None:
        """None: the torques depend on the measurements."""
        return None

    def tick(self, t: float) -> int:
        """The tick index k of time t = k·T [s] (−1 for the tick before the start).

        Raises:
            InvalidParametersError: a t that is no tick of this reference.
        """
        k = round(t / self.reference.period)
        if not (-1 <= k <= self._last and abs(t - k * self.reference.period) <= 1e-6 * self.reference.period):
            raise InvalidParametersError(f"t = {t!r} s is no tick of this controller (period "
                                         f"{self.reference.period:g} s, {self._last + 1} ticks)", "t", t)
        return k

    def step(self, t: float, measured: MotorState) -> np.ndarray:
        k = self.tick(t)
        here = max(k, 0)
        apply = min(k + self.delay_ticks, self._last)
        theta = measured.theta.tolist()
        e, ed, rate = self.rate.update(self._theta[here], self._theta_dot[here], theta)
        return np.array(self.torque(here, max(apply, 0), theta, rate, e, ed))

    def torque(self, k: int, apply: int, theta: list[float], rate: list[float], e: list[float],
               ed: list[float]) -> list[float]:
        """The torques for hold interval ``apply`` from the state at tick ``k`` (the subclasses' law)."""
        raise NotImplementedError

    def _pd(self, e: list[float], ed: list[float]) -> list[float]:
        kp, kd = self._kp, self._kd
        return [kp[0] * e[0] + kd[0] * ed[0], kp[1] * e[1] + kd[1] * ed[1], kp[2] * e[2] + kd[2] * ed[2]]


class IndependentPD(SampledServo):
    """``pd``: τ = K_p·e + K_d·ė, per motor (no model)."""

    name = "pd"

    def torque(self, k: int, apply: int, theta: list[float], rate: list[float], e: list[float],
               ed: list[float]) -> list[float]:
        return self._pd(e, ed)


class _ModelServo(SampledServo):
    """A controller with the robot model: one :class:`TickDynamics` per robot of the reference's segments."""

    def __init__(self, reference: TickReference, gains: ServoGains, mass_model: str = "lumped"):
        super().__init__(reference, gains, mass_model)
        built: dict[DeltaParams, TickDynamics] = {}
        for robot in reference.robots:
            if robot not in built:
                built[robot] = TickDynamics(delta_model(robot, mass_model))
        self._dynamics = [built[robot] for robot in reference.robots]
        self._segment = reference.segment.tolist()

    def dynamics_at(self, k: int) -> TickDynamics:
        """The model of the robot moving the reference at tick k."""
        return self._dynamics[self._segment[k]]


class GravityPD(_ModelServo):
    """``pd-gravity``: τ = τ_g(θ) + K_p·e + K_d·ė, τ_g the model's holding torque at the measured angles."""

    name = "pd-gravity"

    def torque(self, k: int, apply: int, theta: list[float], rate: list[float], e: list[float],
               ed: list[float]) -> list[float]:
        g = self.dynamics_at(k).gravity(theta)
        pd = self._pd(e, ed)
        return [g[0] + pd[0], g[1] + pd[1], g[2] + pd[2]]


class FeedForwardPD(SampledServo):
    """``pd-feedforward``: τ = τ_ff + K_p·e + K_d·ė, τ_ff the tick mean of the planned torque."""

    name = "pd-feedforward"

    def __init__(self, reference: TickReference, gains: ServoGains, mass_model: str = "lumped"):
        super().__init__(reference, gains, mass_model)
        self._ff = reference.feedforward(mass_model).tolist()

    def torque(self, k: int, apply: int, theta: list[float], rate: list[float], e: list[float],
               ed: list[float]) -> list[float]:
        ff, pd = self._ff[apply], self._pd(e, ed)
        return [ff[0] + pd[0], ff[1] + pd[1], ff[2] + pd[2]]


class ComputedTorque(_ModelServo):
    """``computed-torque``: τ = ID(θ, θ̂̇, θ̈_ref + K_d·ė + K_p·e) with K_p = ω², K_d = 2ζω (acceleration gains)."""

    name = "computed-torque"

    def __init__(self, reference: TickReference, gains: ServoGains, mass_model: str = "lumped"):
        super().__init__(reference, gains, mass_model)
        self._acc = reference.theta_ddot.tolist()
        self._wp, self._wd = gains.omega**2, 2.0 * gains.damping * gains.omega

    def torque(self, k: int, apply: int, theta: list[float], rate: list[float], e: list[float],
               ed: list[float]) -> list[float]:
        acc, wp, wd = self._acc[apply], self._wp, self._wd
        servo = [acc[0] + wd * ed[0] + wp * e[0], acc[1] + wd * ed[1] + wp * e[1], acc[2] + wd * ed[2] + wp * e[2]]
        return self.dynamics_at(k).torque(theta, rate, servo)


_CLASSES: dict[str, type[SampledServo]] = {c.name: c for c in (IndependentPD, GravityPD, FeedForwardPD,
                                                                 ComputedTorque)}


def make_controller(name: str, reference: TickReference, gains: ServoGains, mass_model: str = "lumped") -> SampledServo:
    """The controller ``name`` (one of :data:`CONTROLLERS`) on ``reference`` with ``gains``; its model is the
    reference's robots with ``mass_model``.

    Raises:
        InvalidParametersError: an unknown controller, or gains for another rate than the reference's period.
    """
    cls = _CLASSES[check_controller(name)]
    if abs(gains.rate_hz * reference.period - 1.0) > 1e-9:
        raise InvalidParametersError(f"the gains are for {gains.rate_hz:g} Hz, the reference's ticks for "
                                     f"{1.0 / reference.period:g} Hz", "gains", gains.rate_hz)
    return cls(reference, gains, mass_model)
