"""The sampled control loop on the MuJoCo plant: what a drive cabinet does, tick by tick.

* **Plant.** MuJoCo integrates the delta (RK4) at its own fine step h = T/n, n = ⌈T/timestep⌉ steps
  per controller tick (``mj_step`` with ``nstep = n``: C speed between ticks). Each segment of the
  motion has its plant (a cycle's object rides on the platform from pick to place); the plant
  switches at the first tick at or after the segment's start (the cabinet opens the gripper at a tick),
  carrying the full physics state across (:func:`~delta_pin.sim.mujoco_loop.carry_state`).
* **Model mismatch, in the plant only** (:class:`PlantSpec`): another mass model, a payload error
  [kg] on every segment, and motor friction at the arm. Friction is MuJoCo's own, on the motor joints:
  ``damping`` (viscous, b·θ̇ [N·m·s/rad]) and ``frictionloss`` (Coulomb, c [N·m]: MuJoCo's dry-friction
  constraint, which also holds the joint at rest up to c instead of chattering around θ̇ = 0), with the
  friction constraint as stiff as the closures (solref = 2h, the closures' solimp). Both act inside
  every RK4 stage, so the stepping stays in C; an applied generalized force would need Python at every
  step.
* **Sensors.** The controller sees only encoder angles (:class:`Encoder`): ``bits`` counts per motor
  turn, geared to the arm by the motor's gear ratio G, read as the count below the angle (floor), so
  the resolution at the arm is 2π/(2^bits·G).
* **Actuators.** The commanded torque is held over the tick (zero-order hold), optionally one tick
  later (``delay_ticks``: the computation delay), and clipped by the motor's torque–speed envelope at
  the plant's motor speed at the tick, |τ| ≤ G·τ_peak·max(0, 1 − G·|θ̇|/ω_nl), or the motor's
  catalogue curve where it has one (the cycle's motor model,
  :meth:`~delta_pin.motor.MotorParams.available_torque`).
* **Log** (:class:`ControlRun`): per tick the reference and MuJoCo's platform position, the plant's
  platform velocity and acceleration at the tick (the acceleration with the tick's torque applied,
  from ``mj_forward``, which leaves the stepping unchanged bit for bit), the reference and encoder
  angles, the commanded and the applied torques and the controller's compute time.
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..description import check_mass_model
from ..errors import DeltaPinError, InvalidParametersError, as_real
from ..export.mjcf import SOLIMP, SOLREF_TIMESTEPS
from ..motion import take
from ..motor import MotorParams
from ..params import DeltaParams
from .controllers import Controller, MotorState
from .mujoco_engine import MujocoDelta, captured_warnings
from .mujoco_loop import carry_state
from .tick_reference import TickReference

ENCODER_BITS = 20
"""Encoder counts per motor turn, as a power of two, by default."""
SETTLING_BAND = 1e-5
"""The platform error band [m] of the settling time (10 µm)."""


def _curve_envelope(motor: MotorParams) -> Callable[[float], float] | None:
    """The motor's catalogue envelope at the arm as a float function of |θ̇| [rad/s] → τ [N·m] (piecewise
    linear, 0 beyond its highest speed: ``MotorParams.available_torque``), or None for the straight line."""
    if motor.torque_speed is None:
        return None
    points = np.asarray(motor.joint_torque_speed, dtype=float)
    ws, ts = points[:, 0].tolist(), points[:, 1].tolist()

    def envelope(w: float) -> float:
        if w > ws[-1]:
            return 0.0
        k = min(max(bisect.bisect_right(ws, w) - 1, 0), len(ws) - 2)
        return ts[k] + (ts[k + 1] - ts[k]) * (w - ws[k]) / (ws[k + 1] - ws[k])

    return envelope


@dataclass(frozen=True)
class Encoder:
    """An incremental encoder on the motor shaft, read at the arm.

    Attributes:
        bits: counts per motor turn = 2^bits; gear_ratio: G (the encoder turns G times per arm turn).
    """

    bits: int = ENCODER_BITS
    gear_ratio: float = 1.0

    def __post_init__(self) -> None:
        if isinstance(self.bits, bool) or not isinstance(self.bits, int) or not 1 <= self.bits <= 48:
            raise InvalidParametersError(f"encoder bits must be an integer in 1 … 48 (counts per motor turn 2^bits), "
                                         f"got {self.bits!r}", "encoder_bits", self.bits)
        g = as_real(self.gear_ratio, "gear ratio")
        if not (math.isfinite(g) and g > 0.0):
            raise InvalidParametersError(f"gear ratio must be > 0, got {self.gear_ratio}", "gear_ratio",
                                         self.gear_ratio)

    @property
    def resolution(self) -> float:
        """One count at the arm, 2π/(2^bits·G) [rad]."""
        return 2.0 * math.pi / (2.0**self.bits * self.gear_ratio)

    def read(self, theta: np.ndarray) -> np.ndarray:
        """The angles (3,) [rad] the encoders report for the arm angles θ (3,) [rad]: the count below, times a count."""
        q = self.resolution
        return np.floor(theta / q) * q


@dataclass(frozen=True)
class PlantSpec:
    """What the plant is, where it differs from the controller's model.

    Attributes:
        mass_model: the plant's mass model, or None for the controller's.
        payload_error: mass [kg] added to the payload of every segment in the plant (may be < 0 while the
            payload stays ≥ 0).
        viscous: viscous friction b ≥ 0 at each arm [N·m·s/rad]; coulomb: Coulomb friction c ≥ 0 [N·m].
    """

    mass_model: str | None = None
    payload_error: float = 0.0
    viscous: float = 0.0
    coulomb: float = 0.0

    def __post_init__(self) -> None:
        if self.mass_model is not None:
            check_mass_model(self.mass_model)
        err = as_real(self.payload_error, "payload error", "kg")
        if not math.isfinite(err):
            raise InvalidParametersError(f"payload error must be finite, got {self.payload_error}", "payload_error",
                                         self.payload_error)
        for name, unit in (("viscous", "N·m·s/rad"), ("coulomb", "N·m")):
            value = as_real(getattr(self, name), f"{name} friction", unit)
            if not (math.isfinite(value) and value >= 0.0):
                raise InvalidParametersError(f"{name} friction must be a finite number ≥ 0 {unit}, got {value}",
                                             f"friction_{name}", value)

    @property
    def matches_model(self) -> bool:
        """True if the plant is the controller's model (no mass-model, payload or friction difference)."""
        return self.mass_model is None and self.payload_error == 0.0 and self.viscous == 0.0 and self.coulomb == 0.0

    def robot(self, robot: DeltaParams) -> DeltaParams:
        """The plant's robot for a segment's ``robot``: its payload off by :attr:`payload_error`.

        Raises:
            InvalidParametersError: a payload error that makes the payload negative.
        """
        if self.payload_error == 0.0:
            return robot
        total = robot.payload + self.payload_error
        if total < 0.0:
            raise InvalidParametersError(f"payload error {self.payload_error:g} kg makes the plant's payload negative "
                                         f"({robot.payload:g} kg planned)", "payload_error", self.payload_error)
        return robot.replace(payload=total)


def plant_models(robots: Sequence[DeltaParams], spec: PlantSpec, controller_mass_model: str,
                 timestep: float) -> list[MujocoDelta]:
    """The MuJoCo plant (:class:`~delta_pin.sim.mujoco_engine.MujocoDelta`) of each segment's robot, one per
    distinct robot: the spec's mass model and payload error, its friction on the motor joints, AUTORESET off."""
    mass_model = controller_mass_model if spec.mass_model is None else spec.mass_model
    built: dict[DeltaParams, MujocoDelta] = {}
    for robot in robots:
        plant_robot = spec.robot(robot)
        if plant_robot in built:
            continue
        eng = MujocoDelta(plant_robot, mass_model, timestep=timestep)
        m, mj = eng.model, eng.mujoco
        if hasattr(mj.mjtDisableBit, "mjDSBL_AUTORESET"):  # a diverging run must fail, not restart from qpos0
            m.opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_AUTORESET)
        dofs = eng.actuated_v
        # the robot's own motor friction (which the controller's model knows) plus the spec's mismatch
        m.dof_damping[dofs] = np.asarray(plant_robot.viscous_friction) + spec.viscous
        m.dof_frictionloss[dofs] = np.asarray(plant_robot.coulomb_friction) + spec.coulomb
        m.dof_solref[dofs] = (SOLREF_TIMESTEPS * timestep, 1.0)
        m.dof_solimp[dofs] = SOLIMP
        built[plant_robot] = eng
    return [built[spec.robot(robot)] for robot in robots]


# ---------------------------------------------------------------------------- the run
@dataclass(frozen=True)
class ControlRun:
    """One closed-loop run (SI), K controller ticks.

    Attributes:
        controller: its name; reference: the :class:`TickReference` it ran on.
        t: (K + 1,) tick times [s], the last the run's end; duration: the motion's end [s].
        p_ref, p: (K + 1, 3) reference and MuJoCo's platform positions [m].
        v: (K, 3) the plant's platform velocity at each tick [m/s]; a: (K, 3) its acceleration with the
            tick's torque applied [m/s²] (None if not logged).
        theta_ref: (K + 1, 3) reference motor angles; theta: (K + 1, 3) the plant's; theta_measured: (K, 3)
            the encoder angles [rad]; theta_dot: (K, 3) the plant's motor rates at the ticks [rad/s].
        tau_cmd: (K, 3) the commanded torques held from each tick (after the delay) [N·m]; tau: (K, 3)
            the applied ones (clipped by the envelope); available: (K, 3) the envelope at the tick's motor
            speed [N·m]; saturated: (K, 3) where clipped.
        step_time_s: (K,) the controller's compute time per tick [s] (its ``step`` call, wall clock).
        rate_hz, steps_per_tick, delay_ticks; timestep: the plant's step h [s].
    """

    controller: str
    reference: TickReference
    t: np.ndarray
    duration: float
    p_ref: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray | None
    theta_ref: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_measured: np.ndarray
    tau_cmd: np.ndarray
    tau: np.ndarray
    available: np.ndarray
    saturated: np.ndarray
    step_time_s: np.ndarray
    rate_hz: float
    steps_per_tick: int
    timestep: float
    delay_ticks: int

    @property
    def error(self) -> np.ndarray:
        """|p − p_ref| (K + 1,) [m]."""
        return np.linalg.norm(self.p - self.p_ref, axis=1)

    @property
    def settling_time(self) -> float | None:
        """Time after the motion's end [s] from which the error stays within :data:`SETTLING_BAND` to the run's
        end (0 if it never leaves it after the end), or None if it is outside the band at the end."""
        after = self.t >= self.duration - 1e-12
        err = self.error[after]
        if err[-1] > SETTLING_BAND:
            return None
        outside = np.flatnonzero(err > SETTLING_BAND)
        if outside.size == 0:
            return 0.0
        return float(self.t[after][outside[-1] + 1] - self.duration)

    def summary(self) -> dict:
        """The ``--json`` figures: errors [m], settling time [s], torques [N·m], saturation, compute time [µs]."""
        err = self.error
        return {"max_error_m": float(err.max()), "rms_error_m": float(np.sqrt(np.mean(err**2))),
                "final_error_m": float(err[-1]), "settling_time_s": self.settling_time,
                "peak_torque_Nm": np.abs(self.tau).max(axis=0).tolist(),
                "rms_torque_Nm": np.sqrt(np.mean(self.tau**2, axis=0)).tolist(),
                "saturated_fraction": float(np.mean(self.saturated.any(axis=1))),
                "step_time_us": float(np.median(self.step_time_s) * 1e6)}


def run_loop(name: str, reference: TickReference, controller: Controller, plants: Sequence[MujocoDelta],
             encoder: Encoder, motor: MotorParams, *, steps_per_tick: int, log_acceleration: bool = True) -> ControlRun:
    """Run ``controller`` on ``plants`` (one per segment of the reference's motion) through the reference's ticks.

    Args:
        plants: MuJoCo plants built for the step h = T/``steps_per_tick`` (:func:`plant_models`); their data
            are reset first.
        encoder: what the controller measures; motor: the envelope the commands are clipped to.
        log_acceleration: log the plant's platform acceleration at each tick (one ``mj_forward`` per tick).

    Raises:
        DeltaPinError: MuJoCo warned (a huge control or state: the loop diverged) or the state became
            non-finite; naming the time.
    """
    engines = list(plants)
    if len(engines) != len(reference.motion.segments):
        raise InvalidParametersError(f"need one MuJoCo plant per segment ({len(reference.motion.segments)}), got "
                                     f"{len(plants)}", "plants", len(plants))
    for eng in engines:
        eng.mujoco.mj_resetData(eng.model, eng.data)
    period, ticks = reference.period, reference.ticks
    if controller.period is not None and abs(controller.period - period) > 1e-9 * period:
        raise InvalidParametersError(f"the controller ticks every {controller.period:g} s, the reference every "
                                     f"{period:g} s", "period", controller.period)
    segment = reference.segment.tolist()
    delay = int(getattr(controller, "delay_ticks", 0))
    peak, speed = float(motor.joint_peak_torque), float(motor.joint_no_load_speed)
    curve = _curve_envelope(motor)
    plant = engines[segment[0]]
    mj = plant.mujoco
    start = reference.motion.evaluate([0.0])
    q0, v0, _ = plant.to_generalized(take(start, np.arange(1)))
    plant.set_state(q0[0], v0[0])
    theta0 = start.theta[0]
    controller.reset(MotorState(theta=theta0.copy(), theta_dot=start.theta_dot[0].copy()))
    pending = controller.step(-period, MotorState(theta=encoder.read(theta0))) if delay else None
    # index lists, and Python floats in the loop: numpy's per-call cost on 3-vectors would exceed the work
    motor_q, motor_v = [int(i) for i in plant.leg_q[:, 0]], [int(i) for i in plant.actuated_v]
    pq, pv = [int(i) for i in plant.platform_q], [int(i) for i in plant.platform_v]
    act = [int(i) for i in plant.actuators]
    act_slice = act == list(range(plant.model.nu))
    count = encoder.resolution
    floor, clock = math.floor, time.perf_counter
    log: list[tuple[list[float], ...]] = []
    accel: list[list[float]] = []
    step_time: list[float] = []
    k = 0
    with captured_warnings(mj) as warnings:
        for k in range(ticks):
            here = engines[segment[k]]
            if here is not plant:
                carry_state(plant, here)
                plant = here
            m, d = plant.model, plant.data
            qpos, qvel = d.qpos.tolist(), d.qvel.tolist()
            th = [qpos[i] for i in motor_q]
            reading = [floor(x / count) * count for x in th]
            state = MotorState(theta=np.array(reading))
            t0 = clock()
            out = controller.step(k * period, state)
            step_time.append(clock() - t0)
            cmd = [float(x) for x in (out if pending is None else pending)]
            if delay:
                pending = out
            avail = ([peak * max(0.0, 1.0 - abs(qvel[i]) / speed) for i in motor_v] if curve is None
                     else [curve(abs(qvel[i])) for i in motor_v])
            tau = [min(max(c, -lim), lim) for c, lim in zip(cmd, avail, strict=True)]
            if act_slice:
                d.ctrl[:] = tau
            else:
                d.ctrl[act] = tau
            log.append(([qpos[i] for i in pq], th, [qvel[i] for i in pv], reading, cmd, tau, avail,
                        [qvel[i] for i in motor_v]))
            if log_acceleration:
                mj.mj_forward(m, d)
                qacc = d.qacc.tolist()
                accel.append([qacc[i] for i in pv])
            mj.mj_step(m, d, steps_per_tick)
            if warnings:
                break
        qpos = plant.data.qpos.tolist()
    end = ([qpos[i] for i in pq], [qpos[i] for i in motor_q])
    p, theta = (np.array([row[j] for row in log] + [end[j]]) for j in (0, 1))
    v, measured, cmd_log, applied, avail_log, rates = (np.array([row[j] for row in log]) for j in (2, 3, 4, 5, 6, 7))
    finite = np.all(np.isfinite(p), axis=1) & np.all(np.isfinite(theta), axis=1)
    if warnings or not np.all(finite) or len(log) < ticks:
        if not np.all(finite):
            k = min(k, int(np.argmax(~finite)))
        detail = warnings[0] if warnings else "non-finite state"
        raise DeltaPinError(f"the {name} loop diverged at t = {k * period:.6g} s (MuJoCo: {detail}): the gains are too "
                            "high for this plant and rate")
    saturated = np.abs(cmd_log) > avail_log
    return ControlRun(controller=name, reference=reference, t=reference.t, duration=reference.duration,
                      p_ref=reference.p, p=p, v=v, a=np.array(accel) if log_acceleration else None,
                      theta_ref=reference.theta, theta=theta, theta_dot=rates, theta_measured=measured, tau_cmd=cmd_log,
                      tau=applied, available=avail_log,
                      saturated=saturated, step_time_s=np.array(step_time), rate_hz=1.0 / period,
                      steps_per_tick=steps_per_tick, timestep=period / steps_per_tick, delay_ticks=delay)
