"""The motors' winding temperature for a cycle repeated forever: the thermal limit of a sustained rate.

Model (per motor, first order, the motor's thermal data :data:`~delta_pin.motor.THERMAL_FIELDS`)::

    C·dT/dt = P(T) − (T − T_amb)/R_th,   C = τ_th/R_th,
    P(T) = I²·R20·(1 + α·(T − 20 °C)),   I = τ_joint/(G·k_t)

with α = :data:`~delta_pin.motor.COPPER_ALPHA` and τ_joint the arm torque of the cycle's quadrature samples
(:attr:`~delta_pin.cycle.solution.Cycle.quadrature`: reflected rotor inertia and friction included, as in the
sizing metrics). For θ = T − T_amb and p = I²·R20 the model is linear in θ::

    dθ/dt = −k(t)·θ + f(t),   k = (1 − α·p·R_th)/τ_th,   f = β·p·R_th/τ_th,   β = 1 + α·(T_amb − 20 °C).

The input is the quadrature's: each sample's loss held over its Simpson weight (the pieces tile the cycle in
order and their mean loss is the sizing metrics' copper energy over the cycle time). On a piece of length h
with constant k, f the solution is exact, θ ← e^{−kh}·θ + f·h·φ(kh) with φ(x) = (1 − e^{−x})/x, so one
period is an affine map θ(P) = A·θ(0) + B (A = e^{−∫k dt}, the monodromy) and the periodic steady state is
θ(0) = B/(1 − A), in closed form: no simulation of hours. It exists iff ∫k dt > 0, that is
α·mean(I²)·R20·R_th < 1; otherwise the resistance grows faster with the temperature than the cooling and the
winding runs away (:class:`~delta_pin.errors.InfeasibleError`). Within a piece θ moves monotonically towards
f/k, so the peak over the period is the largest piece boundary: exact too.

Without thermal data the limit is the sizing rule of :func:`~delta_pin.cycle.sizing.motor_metrics`: the RMS
torque against the continuous rating at the RMS speed (:attr:`MotorMetrics.rms_ratio`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .._config import format_number
from ..errors import InfeasibleError, InvalidParametersError
from ..motor import COPPER_ALPHA, THERMAL_FIELDS, MotorParams

if TYPE_CHECKING:
    from .solution import Cycle

#: Largest |∫k dt| accumulated in one vectorized run of the recurrence [1]: e^{±300} stays finite in float64.
_CHUNK_EXPONENT = 300.0


@dataclass(frozen=True)
class ThermalState:
    """The thermal limit of a cycle repeated forever, per motor 1 / 2 / 3.

    Attributes:
        model: ``"winding"`` (the first-order winding model, the motor's thermal data) or ``"rms"`` (no
            thermal data: the RMS torque against the continuous rating at the RMS speed).
        usage: (3,) [1] the share of the limit used, ≤ 1 within it: ``(T_peak − T_amb)/(T_max − T_amb)``
            (winding) or the sizing metrics' ``rms_ratio`` (rms).
        binding: the index (0, 1, 2) of the motor with the highest usage.
        period_s: the cycle time [s].
        peak_temp_c, mean_temp_c: (3,) peak and time-mean winding temperature of the periodic state [°C], or
            None (rms).
        margin_K: (3,) ``T_max − T_peak`` [K] (negative: over the limit), or None (rms).
        t: (N + 1,) times [s] from 0 to the period, the pieces' boundaries; temp_c: (N + 1, 3) [°C] the winding
            temperature there over one period (first row = last row), or None (rms, and t empty).
        max_temp_c, ambient_temp_c: the motor's limit and ambient [°C], or None (rms).
        monodromy: (3,) A = e^{−∫k dt} over one period [1], the period map θ ← A·θ + B's gain, or None (rms).
    """

    model: str
    usage: np.ndarray
    binding: int
    period_s: float
    peak_temp_c: np.ndarray | None = None
    mean_temp_c: np.ndarray | None = None
    margin_K: np.ndarray | None = None
    t: np.ndarray = field(default_factory=lambda: np.empty(0))
    temp_c: np.ndarray | None = None
    max_temp_c: float | None = None
    ambient_temp_c: float | None = None
    monodromy: np.ndarray | None = None

    @property
    def within_limit(self) -> bool:
        """Whether every motor stays at or below its limit (usage ≤ 1)."""
        return bool(np.all(self.usage <= 1.0))

    def warm_up(self, periods: int) -> np.ndarray:
        """(periods + 1, 3) the winding temperature [°C] at the start of periods 0 … ``periods`` from a cold start
        (the ambient): θ_n = θ*·(1 − Aⁿ), exactly, with θ* the periodic state's and A the :attr:`monodromy`."""
        if self.monodromy is None or self.temp_c is None or self.ambient_temp_c is None:
            raise InvalidParametersError("the warm-up needs the winding model (thermal data)", "model", self.model)
        n = np.arange(periods + 1)[:, None]
        return self.ambient_temp_c + (self.temp_c[0] - self.ambient_temp_c) * -np.expm1(n * np.log(self.monodromy))

    def as_dict(self) -> dict:
        """JSON-ready: lists for the per-motor arrays (the period's temperature curve left out)."""
        def listed(a: np.ndarray | None) -> list | None:
            return None if a is None else a.tolist()
        return {"model": self.model, "usage": self.usage.tolist(), "binding_motor": self.binding + 1,
                "period_s": self.period_s, "peak_temp_C": listed(self.peak_temp_c),
                "mean_temp_C": listed(self.mean_temp_c), "margin_K": listed(self.margin_K),
                "max_temp_C": self.max_temp_c, "ambient_temp_C": self.ambient_temp_c}


def _binding(usage: np.ndarray) -> int:
    """The first motor whose usage is the highest to rounding (a symmetric cycle's motors 1 and 3 tie)."""
    return int(np.flatnonzero(usage >= usage.max() * (1.0 - 1e-9))[0])


def _phi(x: np.ndarray) -> np.ndarray:
    """(1 − e^{−x})/x, 1 at 0 (expm1: no cancellation for small x)."""
    safe = np.where(x == 0.0, 1.0, x)
    return np.where(x == 0.0, 1.0, -np.expm1(-safe) / safe)


def _psi(x: np.ndarray) -> np.ndarray:
    """(x − 1 + e^{−x})/x² = (1 − φ(x))/x, 1/2 at 0; its series below |x| = 1e-3 (cancellation; error ~x³/120)."""
    small = np.abs(x) < 1e-3
    safe = np.where(small, 1.0, x)
    return np.where(small, 0.5 - x / 6.0 + x**2 / 24.0, (safe + np.expm1(-safe)) / safe**2)


def _affine_run(decay: np.ndarray, gain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """θ_n = a_n·θ_0 + b_n at the N + 1 boundaries of pieces with θ ← e^{−decay}·θ + gain, (N, 3) each.

    Vectorized by cumulative sums of the exponents, in runs short enough for e^{±S} to stay finite."""
    n = decay.shape[0]
    a, b = np.ones((n + 1, 3)), np.zeros((n + 1, 3))
    size = np.abs(decay).max(axis=1)
    run = np.floor(np.cumsum(size) / _CHUNK_EXPONENT).astype(int)
    # a piece of exponent beyond the chunk (a long dwell) is a run of its own, stepped directly: e^{+S} of it
    # would overflow
    big = np.flatnonzero(size > _CHUNK_EXPONENT)
    cuts = sorted({*(np.flatnonzero(np.diff(run)) + 1).tolist(), *big.tolist(), *(big + 1).tolist(), n})
    start = 0
    for end in cuts:
        if end <= start:
            continue
        if end - start == 1 and size[start] > _CHUNK_EXPONENT:
            back = np.exp(-decay[start])
            a[end], b[end] = back * a[start], back * b[start] + gain[start]
        else:
            s = np.cumsum(decay[start:end], axis=0)  # ∫k over the run's pieces, ≤ 2·_CHUNK_EXPONENT in size
            back = np.exp(-s)
            a[start + 1:end + 1] = back * a[start]
            b[start + 1:end + 1] = back * (b[start] + np.cumsum(gain[start:end] * np.exp(s), axis=0))
        start = end
    return a, b


def winding_loss_20(motor: MotorParams, tau: np.ndarray) -> np.ndarray:
    """I²·R20 [W] (same shape as ``tau``): the copper losses at 20 °C of arm torques τ [N·m], I = τ/(G·k_t)."""
    assert motor.torque_constant is not None and motor.winding_resistance is not None  # thermal data
    return (np.asarray(tau, dtype=float) / (motor.gear_ratio * motor.torque_constant)) ** 2 * motor.winding_resistance


def _thermal_data(motor: MotorParams) -> tuple[float, float, float]:
    """(R_th [K/W], τ_th [s], T_amb [°C]) of a motor with thermal data."""
    if not motor.has_thermal:
        raise InvalidParametersError(f"motor {motor.name!r} has no thermal data ({', '.join(THERMAL_FIELDS)})",
                                     "torque_constant", None)
    assert motor.thermal_resistance is not None and motor.thermal_time_constant is not None
    assert motor.ambient_temp_c is not None
    return motor.thermal_resistance, motor.thermal_time_constant, motor.ambient_temp_c


def _rates(motor: MotorParams, loss_20: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k [1/s], f [K/s]) of the linear model dθ/dt = −k·θ + f (module doc) for losses I²·R20 = ``loss_20`` [W]."""
    r_th, tau_th, t_amb = _thermal_data(motor)
    return ((1.0 - COPPER_ALPHA * loss_20 * r_th) / tau_th,
            (1.0 + COPPER_ALPHA * (t_amb - 20.0)) * loss_20 * r_th / tau_th)


def periodic_temperature(motor: MotorParams, durations: npt.ArrayLike, tau: npt.ArrayLike) -> ThermalState:
    """The winding's periodic steady state for arm torques held piecewise constant and repeated forever.

    Args:
        motor: a motor with thermal data (:attr:`MotorParams.has_thermal`).
        durations: (N,) the pieces' lengths [s], ≥ 0, in order (Σ = the period, > 0).
        tau: (N, 3) the arm torque of each motor on each piece [N·m].

    Raises:
        InvalidParametersError: no thermal data, or inputs of the wrong shape, negative, not finite.
        InfeasibleError: thermal runaway, α·mean(I²)·R20·R_th ≥ 1 for a motor: no steady state.
    """
    r_th, _, t_amb = _thermal_data(motor)
    h = np.asarray(durations, dtype=float)
    torque = np.asarray(tau, dtype=float)
    if h.ndim != 1 or torque.shape != (h.size, 3):
        raise InvalidParametersError(f"durations (N,) and tau (N, 3) expected, got shapes {h.shape} and "
                                     f"{torque.shape}", "tau", torque.shape)
    if not (np.all(np.isfinite(h)) and np.all(np.isfinite(torque))) or np.any(h < 0.0) or not h.sum() > 0.0:
        raise InvalidParametersError("durations must be finite and ≥ 0 with a positive sum, and torques finite",
                                     "durations", float(h.sum()))
    assert motor.winding_resistance is not None and motor.max_winding_temp_c is not None  # has_thermal
    period = float(h.sum())
    p = winding_loss_20(motor, torque)
    runaway = COPPER_ALPHA * r_th * (h @ p) / period
    if np.any(runaway >= 1.0):
        j = int(np.argmax(runaway))
        raise InfeasibleError(
            f"thermal runaway of motor {j + 1}: α·mean(I²)·R20·R_th = {COPPER_ALPHA:g}/K · "
            f"{format_number((h @ p)[j] / period / motor.winding_resistance)} A² · "
            f"{format_number(motor.winding_resistance)} Ω · {format_number(r_th)} K/W = "
            f"{format_number(runaway[j])} ≥ 1: its resistance rises faster with the temperature than the "
            "winding cools, so no steady state exists", f"winding temperature of motor {j + 1}",
            float(runaway[j]), 1.0, "1")
    k, f = _rates(motor, p)
    x = k * h[:, None]
    a, b = _affine_run(x, f * h[:, None] * _phi(x))
    theta0 = b[-1] / -np.expm1(-x.sum(axis=0))  # B/(1 − A); 1 − A > 0 (no runaway)
    theta = a * theta0 + b
    # ∫θ over a piece: θ_n·h·φ(kh) + f·h²·ψ(kh) (exact for the exponential)
    mean = (theta[:-1] * h[:, None] * _phi(x) + f * h[:, None] ** 2 * _psi(x)).sum(axis=0) / period
    temp = t_amb + theta
    temp[-1] = temp[0]  # the period's end is its start (equal to rounding)
    peak = temp.max(axis=0)
    usage = (peak - t_amb) / (motor.max_winding_temp_c - t_amb)
    return ThermalState(model="winding", usage=usage, binding=_binding(usage), period_s=period,
                        peak_temp_c=peak, mean_temp_c=t_amb + mean, margin_K=motor.max_winding_temp_c - peak,
                        t=np.concatenate([[0.0], np.cumsum(h)]), temp_c=temp,
                        max_temp_c=motor.max_winding_temp_c, ambient_temp_c=t_amb,
                        monodromy=np.exp(-x.sum(axis=0)))


def temperature_run(motor: MotorParams, durations: npt.ArrayLike, loss_20: npt.ArrayLike,
                    start_c: npt.ArrayLike) -> np.ndarray:
    """The winding temperatures [°C] at the N + 1 boundaries of pieces of constant copper loss, from ``start_c``:
    the model of the module doc stepped exactly, once (no periodicity assumed).

    Args:
        motor: a motor with thermal data.
        durations: (N,) the pieces' lengths [s], ≥ 0, in order.
        loss_20: (N, 3) each motor's loss at 20 °C, I²·R20 [W], on each piece (its mean over the piece: exact
            when the current is constant there).
        start_c: (3,) the temperatures at the start [°C].

    Returns:
        (N + 1, 3) [°C]; a winding past runaway keeps rising (finite for finite times).

    Raises:
        InvalidParametersError: no thermal data, shapes that do not match, values negative or not finite.
    """
    t_amb = _thermal_data(motor)[2]
    h = np.asarray(durations, dtype=float)
    p = np.asarray(loss_20, dtype=float)
    theta0 = np.asarray(start_c, dtype=float) - t_amb
    if h.ndim != 1 or p.shape != (h.size, 3) or theta0.shape != (3,):
        raise InvalidParametersError(f"durations (N,), loss_20 (N, 3) and start_c (3,) expected, got shapes "
                                     f"{h.shape}, {p.shape} and {theta0.shape}", "loss_20", p.shape)
    if not (np.all(np.isfinite(h)) and np.all(np.isfinite(p)) and np.all(np.isfinite(theta0))) or np.any(h < 0.0) \
            or np.any(p < 0.0):
        raise InvalidParametersError("durations and losses must be finite and ≥ 0, the start temperatures finite",
                                     "loss_20", None)
    k, f = _rates(motor, p)
    x = k * h[:, None]
    a, b = _affine_run(x, f * h[:, None] * _phi(x))
    return t_amb + a * theta0 + b


def equilibrium_temperature(motor: MotorParams, loss_20: npt.ArrayLike) -> np.ndarray:
    """The winding temperatures [°C] a constant loss I²·R20 = ``loss_20`` (3,) [W] settles at:
    T_amb + β·p·R_th/(1 − α·p·R_th) (module doc); +inf where it runs away (α·p·R_th ≥ 1)."""
    t_amb = _thermal_data(motor)[2]
    k, f = _rates(motor, np.asarray(loss_20, dtype=float))  # θ* = f/k, the rest point of dθ/dt = −k·θ + f
    return np.where(k > 0.0, t_amb + f / np.where(k > 0.0, k, 1.0), np.inf)


def thermal_state(cycle: Cycle) -> ThermalState:
    """The thermal limit of ``cycle`` repeated forever: the winding model's periodic steady state on the
    quadrature samples (:func:`periodic_temperature`) if the motor has thermal data, else the RMS rule of the
    sizing metrics (``cycle.metrics.rms_ratio``).

    Raises:
        InvalidParametersError: not a :class:`~delta_pin.cycle.solution.Cycle`.
        InfeasibleError: thermal runaway (:func:`periodic_temperature`).
    """
    from .solution import Cycle

    if not isinstance(cycle, Cycle):
        raise InvalidParametersError(f"thermal_state needs a planned Cycle, got {type(cycle).__name__}", "cycle",
                                     cycle)
    if cycle.motor.has_thermal:
        q = cycle.quadrature
        return periodic_temperature(cycle.motor, q.weights, q.tau)
    ratio = np.asarray(cycle.metrics.rms_ratio, dtype=float)
    return ThermalState(model="rms", usage=ratio, binding=_binding(ratio), period_s=cycle.cycle_time)
