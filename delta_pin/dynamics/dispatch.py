"""One entry point for actuator torques by any of the three methods.

* ``"pinocchio"``: Pinocchio RNEA on the open-chain model plus the closure-constraint Jacobians,
  for any mass model; solved by the delta's per-leg block structure (:mod:`delta_pin.dynamics.leg_solver`,
  the default) or by the generic dense solver (:mod:`delta_pin.dynamics.closed_loop`), which agree to
  rounding error;
* ``"lagrange"``: the thesis's Method A (:mod:`delta_pin.dynamics.lagrange`), lumped model only;
* ``"virtual_work"``: the thesis's Method B (:mod:`delta_pin.dynamics.virtual_work`), lumped model only.

:func:`motion_torques` gives the torques of a :class:`~delta_pin.motion.Motion` at any times, each
sample computed for the robot of its segment (a cycle's payload on its loaded legs only).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ..description import check_mass_model
from ..errors import InvalidParametersError, check_batch
from ..kinematics import JointMotion
from ..motion import Motion, MotionSamples, per_segment, sample, take
from ..params import DeltaParams
from ..pinocchio_model import DeltaModel
from . import lagrange, leg_solver, virtual_work
from .closed_loop import ClosedLoopForces, inverse_dynamics
from .friction import friction_torques, has_friction

METHODS = ("pinocchio", "lagrange", "virtual_work")
"""Names of the inverse-dynamics methods."""


@lru_cache(maxsize=16)
def delta_model(params: DeltaParams, mass_model: str = "lumped") -> DeltaModel:
    """A cached :class:`DeltaModel` (parameters are frozen, so they key the cache), shared by all callers.

    Safe from any number of threads at once: the computations only read its ``pin.Model`` and write
    the calling thread's own ``Data`` (:attr:`DeltaModel.data`). Treat it as read-only; to edit the
    Pinocchio model (an armature, say) build a :class:`DeltaModel` of your own.
    """
    return DeltaModel(params, mass_model)


def check_method(method: str) -> str:
    """Return ``method`` if it is one of :data:`METHODS`, else raise :class:`InvalidParametersError`."""
    if not isinstance(method, str) or method not in METHODS:
        raise InvalidParametersError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}",
                                     "method", method)
    return method


def pinocchio_forces(model: DeltaModel, motion: JointMotion, f_ext: npt.ArrayLike | None = None, *,
                     num_threads: int = 1) -> ClosedLoopForces:
    """Closed-loop inverse dynamics of the delta for a joint motion; τ in motor order 1, 2, 3.

    Args:
        f_ext: external force on the platform [N] (3,) or (N, 3), applied at its centre.
        num_threads: threads of the batched ``rnea`` (used without ``f_ext``).
    """
    q, v, a = model.to_generalized(motion)
    fext = None if f_ext is None else _platform_forces(model, f_ext, len(motion))
    return inverse_dynamics(model.model, model.data, model.constraint_models, model.constraint_datas,
                            model.actuated_v, q, v, a, fext, num_threads=num_threads)


def check_platform_force(f_ext: object, samples: int) -> np.ndarray:
    """A platform force [N] as a finite (3,) array (one for all samples) or (``samples``, 3), else
    :class:`InvalidParametersError` naming its shape or first non-finite sample."""
    force, single = check_batch(f_ext, "f_ext")
    if not single and len(force) not in (1, samples):
        raise InvalidParametersError(f"f_ext must have shape (3,) or ({samples}, 3) for {samples} samples, got "
                                     f"{force.shape}", "f_ext", f_ext)
    return force[0] if single else force


SOLVERS = ("structured", "generic")
"""Solvers of the Pinocchio method: per-leg block structure, or the generic null-space solver."""


def _platform_forces(model: DeltaModel, f_ext: npt.ArrayLike, n: int) -> Callable[[int], pin.StdVec_Force]:
    """``k -> StdVec_Force`` putting the platform force [N] of sample k (f_ext (3,) or (n, 3)) on the platform joint."""
    forces = np.broadcast_to(np.asarray(f_ext, dtype=float), (n, 3))

    def at(k: int) -> pin.StdVec_Force:
        out = pin.StdVec_Force()
        for _ in range(model.model.njoints):
            out.append(pin.Force.Zero())
        # The platform joint frame is parallel to the world frame (a pure translation chain).
        out[model.platform_joint] = pin.Force(forces[k], np.zeros(3))
        return out

    return at


def torques(params: DeltaParams, motion: JointMotion, method: str = "pinocchio", mass_model: str = "lumped",
            f_ext: npt.ArrayLike | None = None, solver: str = "structured", *, num_threads: int = 1) -> np.ndarray:
    """Motor torques τ [N·m], (N, 3), for a joint motion (e.g. ``trajectory.joints``).

    What changes the torques besides the motion: in ``params``, the masses ``m1`` (arm), ``m2`` (one
    forearm rod), ``mp`` (platform) and the **payload** at the platform centre, ``m_elbow`` (each
    elbow), ``I_motor`` + ``dI_motor`` (each motor's rotor inertia about its shaft), ``r_mass`` (the
    lumped model's forearm split) and ``g``, with the geometry (``L1``, ``L2``, ``RA``, ``RB``, ``motor_azimuths``); the
    ``mass_model`` (how those masses are laid out, :data:`~delta_pin.description.MASS_MODELS`); and an
    external platform force ``f_ext``. To carry a payload, pass ``params.replace(payload=kg)``. Every
    method adds the motor friction b·θ̇ + c·sign θ̇ (``viscous_friction``, ``coulomb_friction``), Methods
    A and B at their own motor rates; the closed-loop solvers below (``leg_solver.forces``,
    ``inverse_dynamics``) are the rigid mechanism's torques, without it.

    Args:
        method: ``"pinocchio"`` (any mass model), ``"lagrange"`` (Method A) or ``"virtual_work"`` (Method
            B; both the lumped model).
        mass_model: for ``method="pinocchio"``: ``"lumped"``, ``"distributed"`` or ``"adams"``.
        f_ext: external force on the platform [N], (3,) or (N, 3).
        solver: for ``method="pinocchio"``, one of :data:`SOLVERS`.
        num_threads: for ``method="pinocchio"``, threads of its batched ``rnea`` (default 1: callers
            parallelize; the result is the same bit for bit). Methods A and B are numpy only.

    Raises:
        InvalidParametersError: unknown method or mass model, Method A/B with a mass model
            other than ``lumped`` (they are the thesis's lumped model by construction), or an
            ``f_ext`` that is not a finite (3,), (1, 3) or (N, 3) force.
        SingularConfigurationError: a sample too near a singularity to solve to 9 digits, naming the
            first, its condition number and the limit (:mod:`delta_pin.conditioning`), in every method.
    """
    check_method(method)
    check_mass_model(mass_model)
    if f_ext is not None:
        f_ext = check_platform_force(f_ext, len(motion))
    if method == "pinocchio":
        if not isinstance(solver, str) or solver not in SOLVERS:
            raise InvalidParametersError(f"unknown solver {solver!r}; expected one of {', '.join(SOLVERS)}",
                                         "solver", solver)
        model = delta_model(params, mass_model)
        if solver == "structured":
            tau = leg_solver.forces(model, motion, f_ext, num_threads=num_threads)[0]
        else:
            tau = pinocchio_forces(model, motion, f_ext, num_threads=num_threads).tau
        return tau + friction_torques(params, motion.theta_dot) if has_friction(params) else tau
    if mass_model != "lumped":
        raise InvalidParametersError(
            f"method {method} models only the lumped mass model, not {mass_model!r}", "mass_model", mass_model)
    method_a_or_b = lagrange.torques if method == "lagrange" else virtual_work.torques
    return method_a_or_b(params, motion.p, motion.v, motion.a, f_ext)


def motion_torques(motion: Motion, t: np.ndarray, method: str = "pinocchio", mass_model: str = "lumped", *,
                   side: str = "right", num_threads: int = 1) -> np.ndarray:
    """Motor torques τ [N·m], (N, 3), of a motion at times t (N,) [s], each for the robot of its segment.

    At a segment boundary ``side`` picks the segment: ``"right"`` the one that starts there, ``"left"``
    the one that ends there (a cycle's place instant: without and with the payload).
    """
    return sampled_torques(motion, sample(motion, t, side), method, mass_model, num_threads=num_threads)


def sampled_torques(motion: Motion, samples: MotionSamples, method: str = "pinocchio", mass_model: str = "lumped",
                    *, num_threads: int = 1) -> np.ndarray:
    """Motor torques τ [N·m], (N, 3), of samples of ``motion`` (:func:`~delta_pin.motion.sample`), each
    computed for the robot (``segments[k].params``) of its segment, one batch per segment."""
    segments = motion.segments
    parts = per_segment(samples)
    if len(parts) == 1:  # the whole batch at once: the same call as torques() on it
        return torques(segments[parts[0][0]].params, samples.joints, method, mass_model, num_threads=num_threads)
    out = np.empty((len(samples), 3))
    for k, idx in parts:
        out[idx] = torques(segments[k].params, take(samples.joints, idx), method, mass_model, num_threads=num_threads)
    return out
