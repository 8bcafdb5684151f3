"""The MuJoCo simulation loop, once for every controller: the step schedule of a motion, the plant of each
segment, and the stepping (``mujoco.rollout`` when the controls are known in advance, Python otherwise).

* **Schedule** (:func:`step_schedule`). Steps no longer than the time step, aligned with every switch
  time of the motion (:func:`delta_pin.sim.replay.step_grid`): each stretch between two switches is
  cut into equal steps, run with that step as MuJoCo's time step. The motion is evaluated at the step
  boundaries (the reference) and at two Gauss–Legendre nodes inside each step (for step means).
* **Plants.** Each segment of the motion has its own robot (a cycle carries its payload from pick to
  place only), so each segment is stepped on the MuJoCo model of its robot: one model per distinct
  robot, compiled from its MJCF (the platform body's mass and inertia differ). At a segment boundary
  the full physics state (``mjSTATE_FULLPHYSICS``: time, qpos, qvel, actuator and plugin states, …)
  and the constraint solver's warm start ``qacc_warmstart`` carry over to the next model's data, so
  the run continues exactly as one ``mj_step`` loop would with the masses changed at that instant.
* **Stepping** (:func:`simulate`). The controller (:mod:`delta_pin.sim.controllers`) is reset with
  the initial motor state and called at its ticks (every step, or its own period); its torque is held
  until the next tick. If :meth:`~delta_pin.sim.controllers.Controller.planned` gives the whole
  control sequence, each stretch is one ``mujoco.rollout`` call (the same ``mj_step`` sequence as a
  Python loop, bit for bit, without the interpreter between steps); otherwise the loop runs in Python
  and measures the motor angles and rates at every tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Protocol

import numpy as np

from ..errors import InvalidParametersError
from ..export.mjcf import DEFAULT_TIMESTEP
from ..kinematics import JointMotion
from ..motion import Motion, MotionSamples, sample, sample_within, segment_of_stretch, take
from .controllers import Controller, MotorState
from .replay import step_grid

GAUSS_NODES = (0.5 - 0.5 / math.sqrt(3.0), 0.5 + 0.5 / math.sqrt(3.0))
"""Two-point Gauss–Legendre nodes on [0, 1] (equal weights): the step mean of a smooth torque to O(h⁴)."""


class Plant(Protocol):
    """What the loop needs of a MuJoCo model of the delta (:class:`~delta_pin.sim.mujoco_engine.MujocoDelta`)."""

    mujoco: ModuleType
    model: Any
    data: Any
    leg_q: np.ndarray
    actuated_v: np.ndarray
    actuators: np.ndarray

    def to_generalized(self, motion: JointMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray | None = None) -> None: ...


# ---------------------------------------------------------------------------- the schedule
@dataclass(frozen=True)
class StepSchedule:
    """The steps of a replay and the motion evaluated where the replay needs it.

    Attributes:
        t: (S + 1,) step boundaries [s], aligned with the motion's switch times.
        h: (S,) step lengths [s]; stretch: (S,) the stretch (between two switches) of each step;
            segment: (S,) the motion's segment (robot) of each step.
        reference: the motion at ``t`` (each step's start state and its end target; from the right).
        nodes: the motion at the Gauss–Legendre nodes, (2S,) samples, node pairs per step, each in its
            step's stretch.
    """

    t: np.ndarray
    h: np.ndarray
    stretch: np.ndarray
    segment: np.ndarray
    reference: MotionSamples
    nodes: MotionSamples

    @property
    def steps(self) -> int:
        return int(self.h.size)

    def runs(self) -> list[tuple[int, int]]:
        """(first, end) step indices of each run of equal steps (one per stretch)."""
        bounds = np.flatnonzero(np.diff(self.stretch)) + 1
        return list(zip(np.concatenate([[0], bounds]).tolist(), np.concatenate([bounds, [self.steps]]).tolist(),
                        strict=True))


def step_schedule(motion: Motion, timestep: float = DEFAULT_TIMESTEP) -> StepSchedule:
    """Steps no longer than ``timestep`` [s] per stretch of ``motion``, and the motion at their boundaries and nodes."""
    grid = step_grid(motion, timestep)
    t = np.concatenate([grid[0][1][:1]] + [ends[1:] for _, ends in grid])
    h = np.concatenate([np.diff(ends) for _, ends in grid])
    stretch = np.concatenate([np.full(ends.size - 1, k) for k, ends in grid])
    starts = t[:-1]
    node_t = np.stack([starts + x * h for x in GAUSS_NODES], axis=1).reshape(-1)
    node_t = np.clip(node_t, 0.0, motion.duration)
    nodes = sample_within(motion, node_t, np.repeat(stretch, len(GAUSS_NODES)))
    return StepSchedule(t=t, h=h, stretch=stretch, segment=segment_of_stretch(motion)[stretch],
                        reference=sample(motion, t), nodes=nodes)


# ---------------------------------------------------------------------------- stepping
@dataclass(frozen=True)
class Simulation:
    """What :func:`simulate` returns.

    Attributes:
        qpos: (S + 1, nq) MuJoCo's positions at the step boundaries.
        torque: (S, 3) the motor torques applied over each step [N·m].
        ticks: (S,) True where the controller was called at the step's start.
    """

    qpos: np.ndarray
    torque: np.ndarray
    ticks: np.ndarray


def simulate(plants: Sequence[Plant], schedule: StepSchedule, controller: Controller) -> Simulation:
    """Step the plants through ``schedule`` from its exact initial state, under ``controller``.

    Args:
        plants: the plant of each segment of the motion (``schedule.segment`` indexes it); equal robots
            may share one. Their AUTORESET should be disabled, so a diverging run fails instead of
            restarting.
        schedule: the steps (:func:`step_schedule`).
        controller: called at its ticks, its torque held between them (:mod:`delta_pin.sim.controllers`).

    Returns:
        the positions at the step boundaries and the torques applied; the last plant's ``data`` holds
        the final state.
    """
    first = plants[int(schedule.segment[0])]
    q0, v0, _ = first.to_generalized(take(schedule.reference.joints, np.arange(1)))
    first.set_state(q0[0], v0[0])
    controller.reset(measure(first))
    ticks = tick_steps(schedule.t[:-1], controller.period)
    tick_index = np.cumsum(ticks) - 1  # the tick in force at each step
    planned = controller.planned(schedule.t[:-1][ticks])
    if planned is not None:
        torque = np.asarray(planned, dtype=float)[tick_index]
        controls = np.zeros((schedule.steps, first.model.nu))
        controls[:, first.actuators] = torque
        return Simulation(qpos=step_open_loop(plants, schedule, controls), torque=torque, ticks=ticks)
    qpos, torque = step_closed_loop(plants, schedule, controller, ticks)
    return Simulation(qpos=qpos, torque=torque, ticks=ticks)


def tick_steps(starts: np.ndarray, period: float | None) -> np.ndarray:
    """(S,) True at the steps whose start [s] is a controller tick: every step without a ``period`` [s],
    else the first step starting at or after each multiple of the period (rounding-tolerant)."""
    if period is None:
        return np.ones(starts.size, dtype=bool)
    if not (math.isfinite(period) and period > 0.0):
        raise InvalidParametersError(f"a controller's period must be > 0 s, got {period}", "period", period)
    instants = period * np.arange(math.floor(starts[-1] / period + 1e-9) + 1)
    first = np.searchsorted(starts, instants - 1e-9 * period, side="left")
    ticks = np.zeros(starts.size, dtype=bool)
    ticks[first[first < starts.size]] = True
    return ticks


def measure(plant: Plant) -> MotorState:
    """The motor angles and rates of the plant's current state (what the controller sees)."""
    d = plant.data
    return MotorState(theta=d.qpos[plant.leg_q[:, 0]], theta_dot=d.qvel[plant.actuated_v])


def carry_state(source: Plant, target: Plant) -> None:
    """Copy the full physics state and the solver's warm start of ``source``'s data into ``target``'s."""
    mj = source.mujoco
    spec = mj.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mj.mj_stateSize(source.model, spec))
    mj.mj_getState(source.model, source.data, state, spec)
    mj.mj_setState(target.model, target.data, state, spec)
    target.data.qacc_warmstart[:] = source.data.qacc_warmstart


def step_open_loop(plants: Sequence[Plant], schedule: StepSchedule, controls: np.ndarray) -> np.ndarray:
    """Step from the current state of the first step's plant through ``schedule`` with known controls (S, nu).

    ``mujoco.rollout`` stretch by stretch (each stretch one MuJoCo time step), each on its segment's
    plant. Returns qpos (S + 1, nq) at the step boundaries; the last plant's ``data`` is left in the
    final state.
    """
    from mujoco import rollout

    current = plants[int(schedule.segment[0])]
    mj = current.mujoco
    spec = mj.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mj.mj_stateSize(current.model, spec))
    qpos = np.empty((schedule.steps + 1, current.model.nq))
    qpos[0] = current.data.qpos
    for lo, hi in schedule.runs():
        plant = plants[int(schedule.segment[lo])]
        m = plant.model
        m.opt.timestep = float(schedule.h[lo])
        mj.mj_getState(current.model, current.data, state, spec)
        # rollout steps the plant's ``data`` itself and leaves it in the final state, so its warm start
        # (not part of the physics state) carries into the next stretch exactly as a plain mj_step
        # loop does, also into another segment's plant
        states, _ = rollout.rollout(m, plant.data, state, controls[None, lo:hi],
                                    initial_warmstart=current.data.qacc_warmstart.copy())
        qpos[lo + 1:hi + 1] = states[0, :, 1:1 + m.nq]  # the state vector starts with time, then qpos
        current = plant
    return qpos


def step_closed_loop(plants: Sequence[Plant], schedule: StepSchedule, controller: Controller,
                     ticks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """qpos (S + 1, nq) and the applied torques (S, 3) of a run that calls ``controller`` at the ticks (S,)."""
    current = plants[int(schedule.segment[0])]
    qpos = np.empty((schedule.steps + 1, current.model.nq))
    qpos[0] = current.data.qpos
    torque = np.empty((schedule.steps, 3))
    tau = np.zeros(3)
    for lo, hi in schedule.runs():
        plant = plants[int(schedule.segment[lo])]
        if plant is not current:
            carry_state(current, plant)
            current = plant
        m, d = plant.model, plant.data
        m.opt.timestep = float(schedule.h[lo])
        motor_q, motor_v, act, step = plant.leg_q[:, 0], plant.actuated_v, plant.actuators, plant.mujoco.mj_step
        ctrl, q, v = d.ctrl, d.qpos, d.qvel
        for k in range(lo, hi):
            if ticks[k]:
                tau = controller.step(float(schedule.t[k]), MotorState(theta=q[motor_q], theta_dot=v[motor_v]))
            torque[k] = tau
            ctrl[act] = tau
            step(m, d)
            qpos[k + 1] = q
    return qpos, torque

