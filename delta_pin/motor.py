"""Motor (servo + gearbox) parameters and the torque–speed envelope, in the core beside the robot's.

Model (all three motors identical), motor side → joint side through the gear ratio G:

* **envelope**: by default a linear torque–speed line from the peak torque at standstill to zero at
  the no-load speed. At the joint: ``|τ| ≤ τ_avail(θ̇) = G·τ_peak·(1 − G·|θ̇|/ω_nl)`` (zero beyond
  the joint no-load speed ω_nl/G). Or a **catalogue curve** ``torque_speed``: (motor speed, peak
  torque) points from 0 to the motor's maximum speed, piecewise linear between them, non-increasing,
  zero beyond the last point (the motor does not run faster: a hard speed limit where the last
  torque is not 0). Either is symmetric in the sign of θ̇ and of τ (four quadrants, braking included);
* **continuous rating**: the RMS torque over a cycle must stay below ``G·τ_cont`` (thermal limit); with
  a ``continuous_torque_speed`` curve, below that curve at the RMS arm speed (the cycle's operating
  point (ω_rms, τ_rms) inside the continuous-duty zone, the usual sizing rule; the RMS speed rather
  than the mean one, since the curve falls with speed: the conservative side);
* **kind**: ``"servo"`` or ``"stepper"``. A stepper's ``torque_speed`` is its pull-out curve; it loses
  steps silently when the load exceeds it, so a cycle reports where the required torque exceeds
  ``pull_out_safety`` (default 0.5) times that curve (:func:`~delta_pin.cycle.sizing.step_loss`);
* **rotor inertia**: ``J_rotor`` (rotor plus gearbox input, motor side) is reflected to the arm
  as ``G²·J_rotor`` and added to the robot's ``I_motor`` for the dynamics (:meth:`MotorParams.apply_to`);
* **copper losses**: a motor's Joule heating is ``(τ_motor/k_m)²`` [W] with the motor constant
  ``k_m = k_t/√R`` [N·m/√W] and ``τ_motor = τ_joint/G``; a trajectory's energy is
  ``E = Σ_k ∫ (τ_k/(G·k_m))² dt`` [J]. The gearbox is taken as lossless and rigid;
* **thermal data** (optional, all or none, :data:`THERMAL_FIELDS`): the torque constant k_t [N·m/A], the
  winding resistance R20 at 20 °C [Ω] (the equivalent resistance with copper losses I²·R at the torque
  current I = τ_motor/k_t: for a three-phase motor with k_t per RMS line current, 1.5 × the line-to-line
  value), rising with copper's :data:`COPPER_ALPHA`, the thermal resistance winding → ambient R_th [K/W],
  the thermal time constant τ_th [s], the maximum winding and the ambient temperatures [°C, stored in °C:
  the key names say so]. ``motor_constant`` must equal k_t/√R20 within :data:`KM_RTOL`
  (:mod:`delta_pin.cycle.thermal` uses them).

Parameters load from TOML like :class:`~delta_pin.params.DeltaParams` (``name = value`` lines, or a
``[motor]`` table); speeds may be given in rpm as ``<name>_rpm`` (the edge conversion).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ._config import RPM, Schema, Suffix, format_number, param
from .errors import InvalidParametersError
from .params import DeltaParams

#: The packaged example motor, relative to the package.
EXAMPLE_FILE = "data/motors/example.toml"

#: The packaged illustrative catalogue motors (:meth:`MotorParams.packaged`), relative to the package.
PACKAGED = {"example": EXAMPLE_FILE, "servo": "data/motors/servo_curve.toml",
            "stepper": "data/motors/stepper.toml"}

KINDS = ("servo", "stepper")
"""Motor kinds: a stepper's torque_speed is its pull-out curve (step loss is reported, :func:`step_loss`)."""

#: A curve point's torque may exceed the one before it by this much, relative (catalogue rounding).
CURVE_RTOL = 1e-9

#: Copper's temperature coefficient of resistance at 20 °C [1/K]: R(T) = R20·(1 + α·(T − 20 °C)).
COPPER_ALPHA = 0.00393

#: The optional thermal fields, given all together or not at all.
THERMAL_FIELDS = ("torque_constant", "winding_resistance", "thermal_resistance", "thermal_time_constant",
                  "max_winding_temp_c", "ambient_temp_c")

#: motor_constant and k_t/√R20 may differ by this much, relative: catalogue figures rounded to 2–3 digits.
KM_RTOL = 0.01

#: A curve of this type: rows (motor speed [rad/s], torque [N·m]).
Curve = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class MotorParams:
    """One motor with its gearbox [SI, motor side unless stated]; the robot has three of them.

    The four ratings are required; :meth:`example` loads the documented example motor
    (``delta_pin/data/motors/example.toml``).
    """

    # Physical ranges, checked before any maths: up to a 1e6 N·m servo, 1e5 rad/s (about 1e6 rpm) at
    # the motor, a 1e4:1 gearbox (below 1: a speed-up).
    peak_torque: float = param("N·m", "peak (stall) torque of the motor", low=0.0, low_open=True, high=1e6)
    continuous_torque: float = param("N·m", "continuous (rated) torque of the motor", low=0.0, low_open=True,
                                     high=1e6)
    no_load_speed: float = param("rad/s", "motor speed at which the envelope reaches zero torque (with a "
                                 "torque_speed curve: its highest speed)", suffix=RPM,
                                 low=0.0, low_open=True, high=1e5)
    motor_constant: float = param("N·m/√W", "motor constant k_m = k_t/√R (copper losses (τ/k_m)² W)", low=0.0,
                                  low_open=True, high=1e3)
    gear_ratio: float = param("1", "gear ratio G = motor speed / arm speed", 1.0, low=1e-3, high=1e4)
    rotor_inertia: float = param("kg·m²", "rotor (+ gearbox input) inertia about the motor shaft", 0.0, low=0.0,
                                 high=10.0)
    name: str = param("", "a label for reports", "motor")
    torque_speed: tuple[tuple[float, float], ...] | None = param(
        "rad/s, N·m", "catalogue peak-torque curve: (motor speed, torque) points from 0 to the maximum speed, "
        "piecewise linear (None: the straight line)", None, suffix=RPM, columns=2)
    continuous_torque_speed: tuple[tuple[float, float], ...] | None = param(
        "rad/s, N·m", "catalogue continuous-torque curve, likewise (None: continuous_torque at every speed)", None,
        suffix=RPM, columns=2)
    kind: str = param("", "servo or stepper (a stepper's torque_speed is its pull-out curve)", "servo")
    pull_out_safety: float = param("1", "a stepper's usable fraction of its pull-out curve (step-loss report)", 0.5,
                                   low=0.0, low_open=True, high=1.0)
    # Thermal data (optional, all or none): a 1e3 N·m/A torque constant, 1e3 Ω, 1e3 K/W and a day's time
    # constant bound any servo catalogue; temperatures within what an insulation class survives.
    torque_constant: float | None = param("N·m/A", "torque constant k_t (thermal data)", None, low=0.0,
                                          low_open=True, high=1e3)
    winding_resistance: float | None = param("Ω", "winding resistance R20 at 20 °C, copper losses I²·R at "
                                             "I = τ/k_t (thermal data)", None, low=0.0, low_open=True, high=1e3)
    thermal_resistance: float | None = param("K/W", "thermal resistance winding → ambient R_th (thermal data)",
                                             None, low=0.0, low_open=True, high=1e3)
    thermal_time_constant: float | None = param("s", "thermal time constant τ_th = R_th·C of the winding "
                                                "(thermal data)", None, low=0.0, low_open=True, high=1e5)
    max_winding_temp_c: float | None = param("°C", "maximum winding temperature (thermal data)", None, low=-50.0,
                                             high=300.0)
    ambient_temp_c: float | None = param("°C", "ambient temperature (thermal data)", None, low=-50.0, high=100.0)

    def __post_init__(self) -> None:
        for name in ("torque_speed", "continuous_torque_speed"):  # any rows of two numbers → tuples (SI)
            object.__setattr__(self, name, SCHEMA.coerce(name, getattr(self, name)))
        _validate(vars(self))

    # -- construction ------------------------------------------------------------------
    def replace(self, **overrides: Any) -> MotorParams:
        """A copy with some fields changed (validated). ``<speed>_rpm`` keys are accepted; the errors
        speak the unit each value was written in."""
        return MotorParams.from_dict(overrides, self)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: MotorParams | None = None) -> MotorParams:
        """Motor parameters from a mapping of field names to values (on top of ``base``, if given)."""
        normalised = _from_curves(SCHEMA.normalise(values), base)
        if base is None:
            SCHEMA.check_complete(normalised)
        _validate({**(vars(base) if base is not None else {}), **normalised}, SCHEMA.written(values))
        return cls(**normalised) if base is None else dataclasses.replace(base, **normalised)

    @classmethod
    def from_toml(cls, path: str | Path, base: MotorParams | None = None) -> MotorParams:
        """Motor parameters from a TOML file of ``name = value`` lines (a ``[motor]`` table is also accepted)."""
        return cls.from_dict(SCHEMA.load(path), base)

    @classmethod
    def example(cls) -> MotorParams:
        """The documented example motor, read from the packaged ``data/motors/example.toml``."""
        return cls.packaged("example")

    @classmethod
    def packaged(cls, which: str) -> MotorParams:
        """A packaged illustrative motor: ``"example"`` (the straight line), ``"servo"`` (a catalogue curve,
        flat to the rated speed, then falling) or ``"stepper"`` (a hybrid stepper's pull-out curve)."""
        if not isinstance(which, str) or which not in PACKAGED:
            raise InvalidParametersError(f"unknown packaged motor {which!r}; known: {', '.join(PACKAGED)}",
                                         "motor", which)
        text = resources.files("delta_pin").joinpath(PACKAGED[which]).read_text(encoding="utf-8")
        return cls.from_dict(SCHEMA.loads(text, f"delta_pin/{PACKAGED[which]}"))

    # -- joint side --------------------------------------------------------------------
    @property
    def joint_peak_torque(self) -> float:
        """G·τ_peak [N·m]: the envelope at standstill, at the arm."""
        return self.gear_ratio * self.peak_torque

    @property
    def joint_continuous_torque(self) -> float:
        """G·τ_cont [N·m] at the arm."""
        return self.gear_ratio * self.continuous_torque

    @property
    def joint_no_load_speed(self) -> float:
        """ω_nl/G [rad/s]: the arm speed at which the envelope reaches zero."""
        return self.no_load_speed / self.gear_ratio

    @property
    def reflected_inertia(self) -> float:
        """G²·J_rotor [kg·m²], added to each arm's inertia about its shaft."""
        return self.gear_ratio**2 * self.rotor_inertia

    @property
    def has_thermal(self) -> bool:
        """Whether the thermal data (:data:`THERMAL_FIELDS`) are given (all of them, or none is)."""
        return self.torque_constant is not None

    def winding_resistance_at(self, temp_c: npt.ArrayLike) -> np.ndarray:
        """R(T) = R20·(1 + α·(T − 20 °C)) [Ω] at winding temperatures T [°C] (any shape).

        Raises:
            InvalidParametersError: the motor has no thermal data.
        """
        if self.winding_resistance is None:
            raise InvalidParametersError(f"motor {self.name!r} has no thermal data ({', '.join(THERMAL_FIELDS)})",
                                         "winding_resistance", None)
        return self.winding_resistance * (1.0 + COPPER_ALPHA * (np.asarray(temp_c, dtype=float) - 20.0))

    @property
    def copper_loss_at_peak(self) -> float:
        """(τ_peak/k_m)² [W]: one motor's Joule heating at peak torque (the energy normalization)."""
        return (self.peak_torque / self.motor_constant) ** 2

    @property
    def envelope_shape(self) -> Curve | None:
        """The catalogue curve normalized, (speed/ω_max, torque/τ_peak) points from (0, 1) to (1, ·), or None
        for the straight line (:class:`~delta_pin.cycle.timing.constraints.Limits` scales it per motor)."""
        if self.torque_speed is None:
            return None
        w_end, t_0 = self.torque_speed[-1][0], self.torque_speed[0][1]
        return tuple((w / w_end, t / t_0) for w, t in self.torque_speed)

    @property
    def joint_torque_speed(self) -> np.ndarray:
        """The envelope at the arm as (M, 2) points (arm speed [rad/s], torque [N·m]), 0 to the highest arm
        speed: the catalogue curve, or the straight line's two ends."""
        curve = self.torque_speed if self.torque_speed is not None else \
            ((0.0, self.peak_torque), (self.no_load_speed, 0.0))
        return np.array(curve, dtype=float) * np.array([1.0 / self.gear_ratio, self.gear_ratio])

    @property
    def joint_continuous_torque_speed(self) -> np.ndarray:
        """The continuous rating at the arm as (M, 2) points (arm speed [rad/s], torque [N·m]); without a
        curve, G·τ_cont from 0 to the highest arm speed."""
        curve = self.continuous_torque_speed if self.continuous_torque_speed is not None else \
            ((0.0, self.continuous_torque), (self.no_load_speed, self.continuous_torque))
        return np.array(curve, dtype=float) * np.array([1.0 / self.gear_ratio, self.gear_ratio])

    def available_torque(self, theta_dot: npt.ArrayLike) -> np.ndarray:
        """τ_avail(θ̇) [N·m] at the arm for arm speeds θ̇ [rad/s] (any shape): G·τ_peak·max(0, 1 − |θ̇|/(ω_nl/G))
        on the straight line, else the catalogue curve interpolated (0 beyond its highest speed)."""
        w = np.abs(np.asarray(theta_dot, dtype=float))
        if self.torque_speed is None:
            return self.joint_peak_torque * np.maximum(0.0, 1.0 - w / self.joint_no_load_speed)
        curve = self.joint_torque_speed
        return np.interp(w, curve[:, 0], curve[:, 1], right=0.0)

    def continuous_torque_at(self, theta_dot: npt.ArrayLike) -> np.ndarray:
        """The continuous rating [N·m] at the arm for arm speeds θ̇ [rad/s]: G·τ_cont, or the continuous curve
        interpolated (0 beyond its highest speed)."""
        w = np.abs(np.asarray(theta_dot, dtype=float))
        if self.continuous_torque_speed is None:
            return np.full(w.shape, self.joint_continuous_torque)
        curve = self.joint_continuous_torque_speed
        return np.interp(w, curve[:, 0], curve[:, 1], right=0.0)

    def copper_power(self, tau_joint: npt.ArrayLike) -> np.ndarray:
        """Joule heating (τ_joint/(G·k_m))² [W] of each motor for arm torques τ [N·m] (same shape)."""
        return (np.asarray(tau_joint, dtype=float) / (self.gear_ratio * self.motor_constant)) ** 2

    def apply_to(self, params: DeltaParams) -> DeltaParams:
        """The robot with the reflected rotor inertia added to ``I_motor``, so to every motor's (``dI_motor`` kept)."""
        return params.replace(I_motor=params.I_motor + self.reflected_inertia)

    def as_dict(self) -> dict:
        """Field name → value (SI); the curves only when given (None has no TOML form, and the default
        is None: ``MotorParams.from_dict(m.as_dict()) == m``)."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


SCHEMA = Schema(MotorParams, subject="motor ", noun="motor parameter", table="motor", file_label="motor file",
                file_key="motor")
"""How :class:`MotorParams` is written in files and overrides (:mod:`delta_pin._config`)."""


def _from_curves(values: dict[str, Any], base: MotorParams | None) -> dict[str, Any]:
    """The ratings a curve gives, where not written: peak_torque and no_load_speed from ``torque_speed``
    (its first torque, its last speed), continuous_torque from ``continuous_torque_speed`` (its first
    torque). A curve that replaces a base's curve brings its own ratings."""
    out = dict(values)
    for curve, fills in (("torque_speed", (("peak_torque", 0, 1), ("no_load_speed", -1, 0))),
                         ("continuous_torque_speed", (("continuous_torque", 0, 1),))):
        rows = out.get(curve)
        if rows is None:
            continue
        for name, row, col in fills:
            if name not in out:
                out[name] = rows[row][col]
    return out


def _check_curve(name: str, rows: Curve, written: Mapping[str, Suffix] | None) -> None:
    """A catalogue curve: ≥ 2 rows, speeds from 0 strictly increasing to ≤ 1e5 rad/s, torques finite, ≥ 0,
    > 0 at standstill, ≤ 1e6 N·m and not increasing with speed."""
    rpm = (written or {}).get(name) is RPM
    label = f"motor {name}_rpm" if rpm else f"motor {name}"

    def speed(w: float) -> str:
        return f"{format_number(w / RPM.scale)} rpm" if rpm else f"{format_number(w)} rad/s"

    if len(rows) < 2:
        raise InvalidParametersError(f"{label} needs at least two (speed, torque) points, got {len(rows)}", name,
                                     rows)
    for w, t in rows:
        if not (math.isfinite(w) and math.isfinite(t)):
            raise InvalidParametersError(f"{label} values must be finite, got ({w}, {t})", name, (w, t))
        if not (0.0 <= w <= 1e5):
            raise InvalidParametersError(f"{label} speeds must lie in [0, {speed(1e5)}], got {speed(w)}", name, w)
        if not (0.0 <= t <= 1e6):
            raise InvalidParametersError(f"{label} torques must lie in [0, 1e+06] N·m, got {format_number(t)} N·m",
                                         name, t)
    if rows[0][0] != 0.0:
        raise InvalidParametersError(f"{label} must start at speed 0, got {speed(rows[0][0])}", name, rows[0][0])
    if not rows[0][1] > 0.0:
        raise InvalidParametersError(f"{label} needs a torque > 0 N·m at standstill, got {format_number(rows[0][1])} "
                                     "N·m", name, rows[0][1])
    for (w0, t0), (w1, t1) in itertools.pairwise(rows):
        if not w1 > w0:
            raise InvalidParametersError(f"{label} speeds must increase, got {speed(w1)} after {speed(w0)}", name, w1)
        if t1 > t0 * (1.0 + CURVE_RTOL):
            raise InvalidParametersError(
                f"{label} torques must not increase with speed, got {format_number(t1)} N·m at {speed(w1)} after "
                f"{format_number(t0)} N·m at {speed(w0)}", name, t1)


def _validate(m: Mapping[str, Any], written: Mapping[str, Suffix] | None = None) -> None:
    """Check field values (SI) before any maths; messages in the units of ``written``."""
    for name in ("name", "kind"):
        if not isinstance(m.get(name, ""), str):
            raise InvalidParametersError(f"motor {name} must be a string, got {m[name]!r}", name, m[name])
    if m.get("kind", "servo") not in KINDS:
        raise InvalidParametersError(f"motor kind must be one of {', '.join(KINDS)}, got {m['kind']!r}", "kind",
                                     m["kind"])
    curves = {}
    for name in ("torque_speed", "continuous_torque_speed"):  # first: the ratings may come from them
        rows = m.get(name)
        if rows is not None:
            _check_curve(name, rows, written)
            curves[name] = np.array(rows, dtype=float)
    SCHEMA.check_values({k: v for k, v in m.items() if not (k in THERMAL_FIELDS and v is None)}, written)
    _check_thermal(m)
    for name, rating, row, col in (("torque_speed", "peak_torque", 0, 1), ("torque_speed", "no_load_speed", -1, 0),
                                   ("continuous_torque_speed", "continuous_torque", 0, 1)):
        if name in curves and abs(m[rating] - curves[name][row, col]) > CURVE_RTOL * abs(m[rating]):
            where = "first torque" if col == 1 else "last speed"
            raise InvalidParametersError(
                f"{SCHEMA.label(rating, written)} ({SCHEMA.quantity(rating, m[rating], written)}) must equal the "
                f"{where} of {name} "
                f"({SCHEMA.quantity(rating, float(curves[name][row, col]), written)}), or be left out", rating,
                m[rating])
    if "continuous_torque_speed" in curves:
        _check_below(m, curves)
    if m["continuous_torque"] > m["peak_torque"]:
        raise InvalidParametersError(
            f"motor continuous_torque ({SCHEMA.quantity('continuous_torque', m['continuous_torque'])}) must not "
            f"exceed peak_torque ({SCHEMA.quantity('peak_torque', m['peak_torque'])})",
            "continuous_torque", m["continuous_torque"])


def _check_below(m: Mapping[str, Any], curves: Mapping[str, np.ndarray]) -> None:
    """The continuous curve at or below the peak envelope (both piecewise linear: checked at every
    breakpoint of either) and ending no faster than it."""
    cont = curves["continuous_torque_speed"]
    peak = curves.get("torque_speed")
    if peak is None:
        peak = np.array([[0.0, m["peak_torque"]], [m["no_load_speed"], 0.0]])
    if cont[-1, 0] > peak[-1, 0] * (1.0 + CURVE_RTOL):
        raise InvalidParametersError(
            f"motor continuous_torque_speed reaches {format_number(cont[-1, 0] / RPM.scale)} rpm, beyond the peak "
            f"envelope's highest speed {format_number(peak[-1, 0] / RPM.scale)} rpm", "continuous_torque_speed",
            float(cont[-1, 0]))
    w = np.union1d(cont[:, 0], peak[:, 0])
    w = w[w <= cont[-1, 0]]
    over = np.interp(w, cont[:, 0], cont[:, 1]) - np.interp(w, peak[:, 0], peak[:, 1])
    if np.any(over > CURVE_RTOL * m["peak_torque"]):
        i = int(np.argmax(over))
        raise InvalidParametersError(
            f"motor continuous_torque_speed ({format_number(float(np.interp(w[i], cont[:, 0], cont[:, 1])))} N·m at "
            f"{format_number(w[i] / RPM.scale)} rpm) must not exceed the peak envelope there "
            f"({format_number(float(np.interp(w[i], peak[:, 0], peak[:, 1])))} N·m)", "continuous_torque_speed",
            float(w[i]))


def _check_thermal(m: Mapping[str, Any]) -> None:
    """The thermal data all given or none; the winding hotter than the ambient; k_t/√R20 = motor_constant
    within :data:`KM_RTOL` (one motor, not two that disagree on its copper losses)."""
    given = [name for name in THERMAL_FIELDS if m.get(name) is not None]
    if not given:
        return
    missing = [name for name in THERMAL_FIELDS if m.get(name) is None]
    if missing:
        raise InvalidParametersError(f"motor thermal data incomplete: given {', '.join(given)}; missing "
                                     f"{', '.join(missing)} (give all six or none)", missing[0], None)
    if not m["max_winding_temp_c"] > m["ambient_temp_c"]:
        raise InvalidParametersError(
            f"motor max_winding_temp_c ({format_number(m['max_winding_temp_c'])} °C) must exceed ambient_temp_c "
            f"({format_number(m['ambient_temp_c'])} °C)", "max_winding_temp_c", m["max_winding_temp_c"])
    k_m = m["torque_constant"] / math.sqrt(m["winding_resistance"])
    if abs(k_m - m["motor_constant"]) > KM_RTOL * m["motor_constant"]:
        raise InvalidParametersError(
            f"motor motor_constant ({format_number(m['motor_constant'])} N·m/√W) must equal torque_constant/"
            f"√winding_resistance ({format_number(m['torque_constant'])}/√{format_number(m['winding_resistance'])}"
            f" = {format_number(k_m)} N·m/√W) within {KM_RTOL:.0%}", "motor_constant", m["motor_constant"])
