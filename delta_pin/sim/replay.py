"""Forward-dynamics replay: drive Pinocchio's constrained forward dynamics with computed torques.

The check an ADAMS simulation gave the thesis, done with open tools: the inverse-dynamics torques
of a trajectory are fed, open loop, into ``pinocchio.constraintDynamics`` (the three closures with
Baumgarte stabilization) and integrated with classical RK4 from the trajectory's exact initial
state. If inverse and forward dynamics are consistent, the platform follows the planned path.

* Steps are aligned to the LSPB switch times: each phase is cut into equal steps no longer than
  ``max_step``, so no RK4 stage straddles an acceleration jump; the torques at the stage times
  are evaluated from the analytic trajectory with the phase of the step (all stages in one batch).
* Massless bodies (the forearms of the ``lumped`` and ``adams`` models) make the open-chain mass
  matrix singular and ``constraintDynamics`` return NaN. A tiny ``armature`` on the passive joints
  regularizes them (by default only where the mass matrix is singular); the feed torques are
  computed for the same regularized model, and :attr:`Replay.armature_torque_effect` says how
  much the regularization changes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..description import check_mass_model
from ..dynamics import leg_solver
from ..errors import DeltaPinError, InvalidParametersError, as_float_array, as_real
from ..kinematics import closure_gaps
from ..model import DeltaModel
from ..params import DeltaParams
from ..trajectory import ACCELERATE, CRUISE, DECELERATE, Trajectory, sample_line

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


def step_grid(trajectory: Trajectory, max_step: float) -> list[tuple[int, np.ndarray]]:
    """Per LSPB phase, its phase index and the step-end times (equal steps ≤ ``max_step`` [s])."""
    if not (math.isfinite(as_real(max_step, "max_step", "s")) and max_step > 0.0):
        raise InvalidParametersError(f"max_step must be > 0 s, got {max_step}", "max_step", max_step)
    prof = trajectory.profile
    bounds = prof.switch_times
    grid = []
    for phase, (t0, t1) in zip((ACCELERATE, CRUISE, DECELERATE), zip(bounds[:-1], bounds[1:])):
        if t1 - t0 <= 1e-12 * prof.duration:  # the cruise of a triangular profile
            continue
        n = max(1, math.ceil((t1 - t0) / max_step - 1e-9))
        grid.append((phase, np.linspace(t0, t1, n + 1)))
    return grid


def replay(params: DeltaParams, trajectory: Trajectory, mass_model: str = "distributed", *,
           max_step: float = 1e-3, armature: float | None = None,
           baumgarte: tuple[float, float] = DEFAULT_BAUMGARTE, torque_params: DeltaParams | None = None) -> Replay:
    """Integrate the constrained forward dynamics driven by the trajectory's inverse-dynamics torques.

    Args:
        params, trajectory: the robot and the planned motion (only its end points and profile are used).
        mass_model: ``lumped``, ``distributed`` or ``adams``.
        max_step: longest RK4 step [s]; steps are aligned to the LSPB switches.
        armature: passive-joint armature [kg·m²]; default: :data:`DEFAULT_ARMATURE` if the open-chain
            mass matrix at the initial state is singular (massless bodies), else 0.
        baumgarte: (Kp, Kd) of the closures.
        torque_params: the robot the feed torques are computed for (default ``params``); a different
            one (say, a wrong payload) shows how the replay exposes a model error.

    Raises:
        DeltaPinError: the forward dynamics produced non-finite accelerations (e.g. armature 0 with
            massless bodies).
    """
    check_mass_model(mass_model)
    gains = as_float_array(baumgarte, "baumgarte")
    if gains.shape != (2,) or not np.all(np.isfinite(gains) & (gains >= 0.0)):
        raise InvalidParametersError(f"baumgarte gains (Kp, Kd) must be two finite numbers ≥ 0, got {baumgarte!r}",
                                     "baumgarte", baumgarte)
    dm = DeltaModel(params, mass_model)
    model, data = dm.model, dm.data
    passive = np.setdiff1d(np.arange(model.nv), dm.actuated_v)
    grid = step_grid(trajectory, max_step)
    if armature is None:
        armature = DEFAULT_ARMATURE if _mass_matrix_singular(dm, trajectory) else 0.0
    if not math.isfinite(as_real(armature, "armature", "kg·m²")) or armature < 0.0:
        raise InvalidParametersError(f"armature must be ≥ 0 kg·m², got {armature}", "armature", armature)

    # All RK4 stage times of a phase: t_k + j·h/2, j = 0 … 2n (shared between neighbouring steps).
    stage_t = [np.linspace(ends[0], ends[-1], 2 * (ends.size - 1) + 1) for _, ends in grid]
    stage_phase = [np.full(t.size, ph) for (ph, _), t in zip(grid, stage_t)]
    states = sample_line(params, trajectory.start, trajectory.end, trajectory.profile,
                         np.concatenate(stage_t), np.concatenate(stage_phase))
    q_ref, v_ref, a_ref = dm.to_generalized(states.joints)
    feed = dm if torque_params is None or torque_params == params else DeltaModel(torque_params, mass_model)
    plain = leg_solver.forces(feed, states.joints)[0]
    for m in {id(dm): dm, id(feed): feed}.values():
        m.model.armature = np.zeros(model.nv)
        m.model.armature[passive] = armature  # rnea, hence the solver, includes armature·a
    tau = leg_solver.forces(feed, states.joints)[0]
    effect = float(np.max(np.abs(tau - plain)))

    for cm in dm.constraint_models:
        cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(*map(float, gains)))
    pin.initConstraintDynamics(model, data, dm.constraint_models, dm.constraint_datas)
    prox = pin.ProximalSettings(1e-12, 0.0, 1)
    generalized = np.zeros((tau.shape[0], model.nv))
    generalized[:, dm.actuated_v] = tau

    def accel(q, v, k):
        acc = pin.constraintDynamics(model, data, q, v, generalized[k], dm.constraint_models,
                                     dm.constraint_datas, prox)
        return acc

    q, v = q_ref[0].copy(), v_ref[0].copy()
    out_q, out_t, ref_index = [q.copy()], [0.0], [0]
    base = 0
    for (_, ends), t_stage in zip(grid, stage_t):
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
                raise DeltaPinError(
                    f"forward dynamics diverged at t = {ends[k + 1]:.6g} s ({mass_model} model, armature "
                    f"{armature} kg·m²): massless bodies need a positive armature")
            out_q.append(q.copy())
            out_t.append(ends[k + 1])
            ref_index.append(i2)
        base += t_stage.size
    out_q = np.array(out_q)
    ref_index = np.array(ref_index)
    p = out_q[:, dm.platform_q]
    p_ref = q_ref[ref_index][:, dm.platform_q]
    theta = out_q[:, dm.leg_q[:, 0]]
    theta_ref = q_ref[ref_index][:, dm.leg_q[:, 0]]
    violation = np.max(np.abs(closure_gaps(params, out_q[:, dm.leg_q], p)), axis=(1, 2))
    error = np.linalg.norm(p - p_ref, axis=1)
    return Replay(t=np.array(out_t), p=p, p_ref=p_ref, theta=theta, theta_ref=theta_ref, error=error,
                  constraint_violation=violation, end_error=float(error[-1]), max_error=float(error.max()),
                  armature=armature, armature_torque_effect=effect, steps=len(out_t) - 1)


def _mass_matrix_singular(dm: DeltaModel, trajectory: Trajectory) -> bool:
    """True if the open-chain mass matrix at the trajectory's start is (numerically) singular."""
    q0 = dm.to_generalized(trajectory.joints)[0][0]
    mass = pin.crba(dm.model, dm.data, q0)
    mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
    eig = np.linalg.eigvalsh(mass)
    return bool(eig[0] <= 1e-9 * eig[-1])
