"""Forward-dynamics replay: drive Pinocchio's constrained forward dynamics with computed torques.

The check an ADAMS simulation gave the thesis, done with open tools: the inverse-dynamics torques
of a motion (:class:`~delta_pin.motion.Motion`: a line, a pick-and-place cycle, …) are fed, open
loop, into ``pinocchio.constraintDynamics`` (the three closures with Baumgarte stabilization) and
integrated with classical RK4 from the motion's exact initial state. If inverse and forward dynamics
are consistent, the platform follows the planned path.

* Steps are aligned to the motion's switch times: each stretch between two switches is cut into
  equal steps no longer than ``max_step``, so no RK4 stage straddles an acceleration jump; the
  torques at the stage times are evaluated from the motion within the step's stretch (a stage on
  the stretch's end from the left, :func:`~delta_pin.motion.sample_within`), all stages in one batch.
* Each segment of the motion is played by its own robot: the plant (the Pinocchio model) and the
  feed torques are those of the segment's ``params`` (a cycle drops its payload at the place
  instant, where the platform rests); the state q, q̇ carries across the boundary unchanged.
* Massless bodies (the forearms of the ``lumped`` and ``adams`` models) make the open-chain mass
  matrix singular and ``constraintDynamics`` return NaN. A tiny ``armature`` on the passive joints
  regularizes them (by default only where the mass matrix is singular); the feed torques are
  computed for the same regularized model, and :attr:`Replay.armature_torque_effect` says how
  much the regularization changes them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
import pinocchio as pin

from ..description import check_mass_model
from ..dynamics import leg_solver
from ..dynamics.friction import friction_torques, has_friction
from ..errors import DeltaPinError, InvalidParametersError, as_float_array, as_real
from ..kinematics import JointMotion, closure_gaps
from ..motion import (
    Motion,
    MotionSamples,
    check_motion,
    per_segment,
    sample_within,
    segment_of_stretch,
    segment_robots,
    take,
)
from ..params import DeltaParams
from ..pinocchio_model import DeltaModel

DEFAULT_ARMATURE = 1e-6
"""Rotor-like inertia [kg·m²] added to every passive joint to regularize massless bodies."""
DEFAULT_BAUMGARTE = (100.0, 20.0)
"""Baumgarte gains (Kp [1/s²], Kd [1/s]) of the closure constraints."""


@dataclass(frozen=True)
class Tracking:
    """A simulated motion against its plan, at the step boundaries (M = number of steps + 1).

    Attributes:
        t: (M,) times [s].
        p, p_ref: (M, 3) simulated and planned platform positions [m].
        theta, theta_ref: (M, 3) simulated and planned motor angles [rad].
        error: (M,) platform tracking error |p − p_ref| [m].
        constraint_violation: (M,) largest closure position error [m].
        end_error: tracking error at the end [m]; max_error: its maximum over time [m].
        steps: number of integration steps.
    """

    t: np.ndarray
    p: np.ndarray
    p_ref: np.ndarray
    theta: np.ndarray
    theta_ref: np.ndarray
    error: np.ndarray
    constraint_violation: np.ndarray
    end_error: float
    max_error: float
    steps: int


@dataclass(frozen=True)
class Replay(Tracking):
    """Result of :func:`replay`: the :class:`Tracking` fields, and

    Attributes:
        armature: the passive-joint armature used [kg·m²].
        armature_torque_effect: max |τ(with armature) − τ(without)| along the steps [N·m].
    """

    armature: float
    armature_torque_effect: float


def step_grid(motion: Motion, max_step: float) -> list[tuple[int, np.ndarray]]:
    """Each stretch between consecutive switch times: its index and its step ends (equal steps ≤ ``max_step`` [s])."""
    if not (math.isfinite(as_real(max_step, "max_step", "s")) and max_step > 0.0):
        raise InvalidParametersError(f"max_step must be > 0 s, got {max_step}", "max_step", max_step)
    bounds = motion.switch_times
    grid = []
    for k, (t0, t1) in enumerate(pairwise(bounds)):
        n = max(1, math.ceil((t1 - t0) / max_step - 1e-9))
        grid.append((k, np.linspace(t0, t1, n + 1)))
    return grid


@dataclass(frozen=True)
class _Plant:
    """One segment's robot in the replay: the model integrated, and the model its feed torques come from."""

    model: DeltaModel
    feed: DeltaModel


def replay(params: DeltaParams | None, motion: Motion, mass_model: str = "distributed", *,
           max_step: float = 1e-3, armature: float | None = None,
           baumgarte: tuple[float, float] = DEFAULT_BAUMGARTE, torque_params: DeltaParams | None = None) -> Replay:
    """Integrate the constrained forward dynamics driven by the motion's inverse-dynamics torques.

    Args:
        params: the robot (checked to be every segment's), or None to take each segment's robot from
            the motion (a cycle's robot changes at the place instant).
        motion: the planned motion (a :class:`~delta_pin.straight_line.Trajectory`, a cycle, …).
        mass_model: ``lumped``, ``distributed`` or ``adams``.
        max_step: longest RK4 step [s]; steps are aligned to the motion's switch times.
        armature: passive-joint armature [kg·m²]; default: :data:`DEFAULT_ARMATURE` if the open-chain
            mass matrix at the initial state is singular (massless bodies), else 0.
        baumgarte: (Kp, Kd) of the closures.
        torque_params: the robot the feed torques are computed for on every segment (default: each
            segment's own); a different one (say, a wrong payload) shows how the replay exposes a
            model error.

    Raises:
        InvalidParametersError: bad options, a malformed motion, or ``params`` not the motion's robot.
        DeltaPinError: the forward dynamics produced non-finite accelerations (e.g. armature 0 with
            massless bodies).
    """
    check_mass_model(mass_model)
    gains = as_float_array(baumgarte, "baumgarte")
    if gains.shape != (2,) or not np.all(np.isfinite(gains) & (gains >= 0.0)):
        raise InvalidParametersError(f"baumgarte gains (Kp, Kd) must be two finite numbers ≥ 0, got {baumgarte!r}",
                                     "baumgarte", baumgarte)
    baumgarte = (float(gains[0]), float(gains[1]))
    motion = check_motion(motion)
    plants = _plants(segment_robots(motion, params), mass_model, torque_params)
    grid = step_grid(motion, max_step)
    stages = _stage_samples(motion, grid)
    first = plants[0].model
    q_ref, v_ref, _ = first.to_generalized(stages.joints)
    if armature is None:
        armature = DEFAULT_ARMATURE if _mass_matrix_singular(first, q_ref[0]) else 0.0
    if not math.isfinite(as_real(armature, "armature", "kg·m²")) or armature < 0.0:
        raise InvalidParametersError(f"armature must be ≥ 0 kg·m², got {armature}", "armature", armature)
    tau, effect = _feed_torques(plants, stages, armature)
    generalized = np.zeros((tau.shape[0], first.model.nv))
    generalized[:, first.actuated_v] = tau
    segment = segment_of_stretch(motion)
    stretch_plant = [plants[int(segment[k])] for k, _ in grid]
    out_q, out_t, ref_index = _integrate(stretch_plant, grid, generalized, q_ref[0], v_ref[0], baumgarte,
                                         f"{mass_model} model, armature {armature} kg·m²")
    robot = motion.segments[0].params  # the geometry, which every segment shares
    p = out_q[:, first.platform_q]
    p_ref = q_ref[ref_index][:, first.platform_q]
    error = np.linalg.norm(p - p_ref, axis=1)
    violation = np.max(np.abs(closure_gaps(robot, out_q[:, first.leg_q], p)), axis=(1, 2))
    return Replay(t=out_t, p=p, p_ref=p_ref, theta=out_q[:, first.leg_q[:, 0]],
                  theta_ref=q_ref[ref_index][:, first.leg_q[:, 0]], error=error, constraint_violation=violation,
                  end_error=float(error[-1]), max_error=float(error.max()), armature=armature,
                  armature_torque_effect=effect, steps=len(out_t) - 1)


def _plants(robots: list[DeltaParams], mass_model: str, torque_params: DeltaParams | None) -> list[_Plant]:
    """The plant of each segment, one Pinocchio model per distinct robot (its armature is set later)."""
    models: dict[DeltaParams, DeltaModel] = {}
    wrong = None if torque_params is None else DeltaModel(torque_params, mass_model)
    plants = []
    for robot in robots:
        if robot not in models:
            models[robot] = DeltaModel(robot, mass_model)
        model = models[robot]
        feed = model if wrong is None or torque_params == robot else wrong
        plants.append(_Plant(model, feed))
    return plants


def _stage_samples(motion: Motion, grid: list[tuple[int, np.ndarray]]) -> MotionSamples:
    """The motion at every RK4 stage time t_k + j·h/2, j = 0 … 2n, of each stretch (shared by neighbouring
    steps), each in the step's stretch: one batch, stretch after stretch."""
    stage_t = [np.linspace(ends[0], ends[-1], 2 * (ends.size - 1) + 1) for _, ends in grid]
    stretch = np.concatenate([np.full(t.size, k) for (k, _), t in zip(grid, stage_t, strict=True)])
    return sample_within(motion, np.concatenate(stage_t), stretch)


def _feed_torques(plants: list[_Plant], stages: MotionSamples, armature: float) -> tuple[np.ndarray, float]:
    """Motor torques (N, 3) [N·m] at the stages for each segment's feed model with ``armature`` on the
    passive joints of every model, and max |τ(with armature) − τ(without)| [N·m]."""
    def forces(model: DeltaModel, joints: JointMotion) -> np.ndarray:
        tau = np.asarray(leg_solver.forces(model, joints)[0])
        # the motors also overcome their friction (the plant's own, applied at its state in _integrate)
        return tau + friction_torques(model.params, joints.theta_dot) if has_friction(model.params) else tau

    plain = _per_segment(stages, lambda k, joints: forces(plants[k].feed, joints))
    for model in {id(m): m for p in plants for m in (p.model, p.feed)}.values():
        passive = np.setdiff1d(np.arange(model.model.nv), model.actuated_v)
        model.model.armature = np.zeros(model.model.nv)
        model.model.armature[passive] = armature  # rnea, hence the solver, includes armature·a
    tau = _per_segment(stages, lambda k, joints: forces(plants[k].feed, joints))
    return tau, float(np.max(np.abs(tau - plain)))


def _per_segment(samples: MotionSamples, fn: Callable[[int, JointMotion], np.ndarray]) -> np.ndarray:
    """``fn(segment, joints)`` (n_k, 3) of each segment's samples, assembled in sample order (N, 3)."""
    parts = per_segment(samples)
    if len(parts) == 1:
        return fn(parts[0][0], samples.joints)
    out = np.empty((len(samples), 3))
    for k, idx in parts:
        out[idx] = fn(k, take(samples.joints, idx))
    return out


def _integrate(stretch_plant: list[_Plant], grid: list[tuple[int, np.ndarray]], generalized: np.ndarray,
               q0: np.ndarray, v0: np.ndarray, baumgarte: tuple[float, float], what: str
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Classical RK4 through the steps of every stretch, each on its segment's plant, from (q0, v0).

    Args:
        stretch_plant: the plant of each stretch of ``grid``; generalized: (N, nv) the generalized
            forces at the stages of :func:`_stage_samples` (2n + 1 per stretch of n steps).

    Returns:
        q (M, nq) at the step boundaries, their times (M,) [s] and the index (M,) of each one's stage.
    """
    for model in {id(p.model): p.model for p in stretch_plant}.values():
        for cm in model.constraint_models:
            cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(*baumgarte))
        pin.initConstraintDynamics(model.model, model.data, model.constraint_models, model.constraint_datas)
    prox = pin.ProximalSettings(1e-12, 0.0, 1)
    q, v = q0.copy(), v0.copy()
    out_q, out_t, ref_index = [q.copy()], [0.0], [0]
    base = 0
    for plant, (_, ends) in zip(stretch_plant, grid, strict=True):
        dm = plant.model

        friction = has_friction(dm.params)

        def accel(q: np.ndarray, v: np.ndarray, k: int, dm: DeltaModel = dm, friction: bool = friction) -> np.ndarray:
            force = generalized[k]
            if friction:  # the motors' friction at the plant's own rates, in every RK4 stage
                force = force.copy()
                force[dm.actuated_v] -= friction_torques(dm.params, v[dm.actuated_v])
            return pin.constraintDynamics(dm.model, dm.data, q, v, force, dm.constraint_models,
                                          dm.constraint_datas, prox)

        for k in range(ends.size - 1):
            h = ends[k + 1] - ends[k]
            i0, i1, i2 = base + 2 * k, base + 2 * k + 1, base + 2 * k + 2
            k1v, k1a = v, accel(q, v, i0)
            k2v, k2a = v + 0.5 * h * k1a, accel(q + 0.5 * h * k1v, v + 0.5 * h * k1a, i1)
            k3v, k3a = v + 0.5 * h * k2a, accel(q + 0.5 * h * k2v, v + 0.5 * h * k2a, i1)
            k4v, k4a = v + h * k3a, accel(q + h * k3v, v + h * k3a, i2)
            q = q + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
            v = v + h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                raise DeltaPinError(f"forward dynamics diverged at t = {ends[k + 1]:.6g} s ({what}): massless "
                                    "bodies need a positive armature")
            out_q.append(q.copy())
            out_t.append(ends[k + 1])
            ref_index.append(i2)
        base += 2 * (ends.size - 1) + 1
    return np.array(out_q), np.array(out_t), np.array(ref_index)


def _mass_matrix_singular(dm: DeltaModel, q0: np.ndarray) -> bool:
    """True if the open-chain mass matrix at configuration ``q0`` (nq,) is (numerically) singular."""
    mass = pin.crba(dm.model, dm.data, q0)
    mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
    eig = np.linalg.eigvalsh(mass)
    return bool(eig[0] <= 1e-9 * eig[-1])
