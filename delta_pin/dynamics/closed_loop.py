"""Actuated inverse dynamics of any Pinocchio model closed by rigid constraints.

Pinocchio computes the open-chain inverse dynamics ``b = rnea(q, v, a) = M·a + h(q, v)``; in a
closed mechanism those generalized forces are supplied by the actuators and the constraints:

    Sᵀ·τ + J_cᵀ·λ = b,

with ``S`` selecting the actuated velocity coordinates (passive joints carry no torque) and
``J_c`` the constraint Jacobian. With ``N`` an orthonormal basis of ker J_c (the directions the
mechanism can move in), ``Nᵀ·J_cᵀ = 0``, so the actuator torques solve the square system
``(Nᵀ·Sᵀ)·τ = Nᵀ·b`` and the constraint forces follow from ``J_cᵀ·λ = b − Sᵀ·τ``. This works for
redundant constraint rows (a planar loop written with 3-D point constraints) and reports, rather
than least-squares-guesses, any mechanism whose torques are not unique (over-actuated) or do not
exist for an arbitrary motion (under-actuated), and the first sample at a singularity.

Nothing here knows about deltas: it serves any model, constraint list and actuated-joint list,
so its inputs are checked as a new user's would need: malformed ``actuated_v``, q, v or a raise
:class:`InvalidParametersError` naming the value and the limit (not numpy's or Pinocchio's error).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..conditioning import COND_MAX
from ..errors import InvalidParametersError, SingularConfigurationError, as_float_array, check_conditioned

ExternalForces: TypeAlias = "Callable[[int], pin.StdVec_Force] | pin.StdVec_Force"
"""External forces for :func:`open_chain_forces`: ``k -> StdVec_Force`` per sample, or one for all samples."""


@dataclass(frozen=True)
class ClosedLoopForces:
    """Result of :func:`inverse_dynamics`, N samples.

    Attributes:
        tau: (N, n_actuated) actuator efforts [N·m or N], in the order of ``actuated_v``.
        constraint_forces: (N, n_constraint_rows) λ, in each constraint's own frame and sign
            (minimum-norm where constraint rows are redundant).
        mobility: dimension of ker J_c (= n_actuated for a well-posed mechanism).
    """

    tau: np.ndarray
    constraint_forces: np.ndarray
    mobility: int


def constraint_jacobians(model: pin.Model, data: pin.Data, constraint_models: pin.StdVec_RigidConstraintModel,
                         constraint_datas: pin.StdVec_RigidConstraintData, q: np.ndarray) -> np.ndarray:
    """J_c at each configuration, (N, n_rows, nv). Refreshes joint Jacobians and every constraint first."""
    q = np.atleast_2d(q)
    rows = sum(cm.residualSize() for cm in constraint_models)
    out = np.empty((q.shape[0], rows, model.nv))
    for k, qk in enumerate(q):
        pin.computeJointJacobians(model, data, qk)
        for cm, cd in zip(constraint_models, constraint_datas, strict=True):
            cm.calc(model, data, cd)
        out[k] = pin.getConstraintsJacobian(model, data, constraint_models, constraint_datas)
    return out


def _check_threads(num_threads: object) -> int:
    if isinstance(num_threads, (bool, np.bool_)) or not isinstance(num_threads, (int, np.integer)) or num_threads < 1:
        raise InvalidParametersError(f"num_threads must be an integer ≥ 1, got {num_threads!r}", "num_threads",
                                     num_threads)
    return int(num_threads)


def batched_rnea(model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, num_threads: int = 1) -> np.ndarray:
    """``rnea(q_k, v_k, a_k)`` of every sample in one ``pin.rneaInParallel`` call, (N, nv).

    Bit-identical to a Python loop of ``pin.rnea`` (the same C++ per sample; a test checks it). The
    model pool is made for each call: it copies the model as it is now (a cached pool would miss later
    edits such as ``model.armature``), and ``rneaInParallel`` releases the GIL, so one pool shared
    between calls would be raced on by threads. Making it costs about 0.1 ms (measured: under 1 % of
    a 3,459-sample call).

    Args:
        q: (N, nq); v, a: (N, nv). num_threads: OpenMP threads (default 1: callers parallelize).
    """
    num_threads = _check_threads(num_threads)
    pool = pin.ModelPool(model, num_threads)
    # Transposed (N, n) C-ordered arrays are the (n, N) column-major batches it takes: no copies.
    out = pin.rneaInParallel(num_threads, pool, q.T, v.T, a.T)
    return out.reshape(model.nv, q.shape[0]).T  # one sample comes back as a 1-D vector


def open_chain_forces(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                      fext: ExternalForces | None = None, *, num_threads: int = 1) -> np.ndarray:
    """The open chains' generalized forces ``b = rnea(q, v, a[, fext])`` of each sample, any model, (N, nv).

    Without external forces, one batched call (:func:`batched_rnea`, ``data`` unused); with them,
    one ``pin.rnea`` per sample on ``data`` (Pinocchio has no batched form taking forces).

    Args:
        fext: optional external forces, a callable ``k -> StdVec_Force`` (one ``pin.Force`` per
            joint, in the joint's local frame) or one ``StdVec_Force`` for every sample.
        num_threads: threads of the batched call.
    """
    q, v, a = (np.atleast_2d(x) for x in (q, v, a))
    if fext is None:
        return batched_rnea(model, q, v, a, num_threads)
    out = np.empty((q.shape[0], model.nv))
    for k in range(q.shape[0]):
        out[k] = pin.rnea(model, data, q[k], v[k], a[k], fext(k) if callable(fext) else fext)
    return out


def _show(x: object) -> str:
    """``x`` as a short literal for error messages (lists of numpy scalars print as plain numbers)."""
    if isinstance(x, (list, tuple)) and any(isinstance(e, (bool, np.bool_)) for e in x):
        return repr(list(x))
    try:
        return repr(np.asarray(x).tolist())
    except (TypeError, ValueError):
        return repr(x)


def actuated_indices(actuated_v: ArrayLike, nv: int) -> np.ndarray:
    """``actuated_v`` checked as distinct velocity indices 0 ≤ i < nv, as an (n_actuated,) int array.

    Numpy integer types are accepted; bools, floats (even integral ones: 2.0 is a typo as likely as
    a count) and negative indices (numpy would wrap them around) are not.

    Raises:
        InvalidParametersError: not 1-D, not integers, out of range or repeated; the message names
            the value and the limit.
    """
    shown = _show(actuated_v)
    try:
        arr = np.asarray(actuated_v)
    except (TypeError, ValueError):
        arr = np.asarray(None)  # ragged or otherwise unconvertible: reported as not 1-D below
    if arr.ndim != 1 or arr.dtype == object:
        raise InvalidParametersError(f"actuated_v must be a 1-D sequence of velocity indices, got {shown}",
                                     "actuated_v", actuated_v)
    if arr.size == 0:
        return np.zeros(0, dtype=int)
    has_bool = arr.dtype.kind == "b" or (
        isinstance(actuated_v, (list, tuple)) and any(isinstance(e, (bool, np.bool_)) for e in actuated_v))
    if has_bool or arr.dtype.kind not in "iu":
        raise InvalidParametersError(f"actuated_v must hold integer velocity indices, got {shown}", "actuated_v",
                                     actuated_v)
    outside = (arr < 0) | (arr >= nv)
    if np.any(outside):
        raise InvalidParametersError(
            f"actuated_v = {shown}: index {int(arr[np.argmax(outside)])} is outside 0 ≤ i < nv = {nv}",
            "actuated_v", actuated_v)
    values, counts = np.unique(arr, return_counts=True)
    if np.any(counts > 1):
        raise InvalidParametersError(
            f"actuated_v = {shown} lists velocity index {int(values[np.argmax(counts > 1)])} more than once",
            "actuated_v", actuated_v)
    return arr.astype(int)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _samples(x: object, name: str, width: int, width_name: str) -> np.ndarray:
    """``x`` as a finite (N, width) float array with N ≥ 1 (a single vector is one sample)."""
    try:
        arr = as_float_array(x, name)  # also refuses bools and numeric strings, which numpy would convert
    except InvalidParametersError as err:
        raise InvalidParametersError(f"{name} must be a numeric array, got {_show(x)} ({err})", name, x) from None
    given = arr.shape
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise InvalidParametersError(f"{name} must have shape ({width},) or (N, {width}) ({width_name} = {width}), "
                                     f"got {given}", name, x)
    if arr.shape[0] == 0:
        raise InvalidParametersError(f"{name} has no samples (shape {arr.shape})", name, x)
    finite = np.all(np.isfinite(arr), axis=1)
    if not np.all(finite):
        k = int(np.argmin(finite))
        raise InvalidParametersError(f"{name} has a non-finite value at sample {k}: {_show(arr[k])}", name, x)
    return arr


def solve_actuation(jc: np.ndarray, b: np.ndarray, actuated_v: ArrayLike, *, rank_tol: float = 1e-10,
                    cond_max: float = COND_MAX) -> ClosedLoopForces:
    """Solve ``Sᵀτ + J_cᵀλ = b`` for τ and λ at every sample (batched linear algebra).

    Args:
        jc: (N, m, nv) constraint Jacobians; b: (N, nv) generalized forces.
        actuated_v: distinct velocity indices 0 ≤ i < nv of the actuated joints (see
            :func:`actuated_indices`).
        rank_tol: singular values of J_c below ``rank_tol·σ_max`` count as zero: redundant constraint
            rows leave singular values of a few ε·σ_max, far below it, and a genuine one below it is
            refused anyway, by ``cond_max``.
        cond_max: largest acceptable condition number, of ``Nᵀ·Sᵀ`` and of J_c on its nonzero singular
            values (σ_max/σ_r): the solve loses about log10 κ digits, and the default, the package's
            ``COND_MAX`` = 1e6, keeps at least 9 (see :mod:`delta_pin.conditioning`).

    Raises:
        InvalidParametersError: malformed ``actuated_v``, or ``jc``/``b`` of mismatched shapes or
            not finite.
        SingularConfigurationError: the constraint rank drops at some sample (naming the first),
            the mobility differs from the number of actuators (over- or under-actuated), or ``Nᵀ·Sᵀ``
            is singular (naming the first singular sample).
    """
    jc, b = np.asarray(jc, dtype=float), np.asarray(b, dtype=float)
    if jc.ndim != 3 or b.shape != (jc.shape[0], jc.shape[2]) or jc.shape[0] == 0:
        raise InvalidParametersError(f"jc must be (N, m, nv) and b (N, nv) with N ≥ 1, got {jc.shape} and {b.shape}",
                                     "jc", jc.shape)
    for name, x in (("jc", jc), ("b", b)):
        finite = np.all(np.isfinite(x.reshape(x.shape[0], -1)), axis=1)
        if not np.all(finite):
            k = int(np.argmin(finite))
            raise InvalidParametersError(f"{name} has a non-finite value at sample {k}", name, k)
    n, m, nv = jc.shape
    actuated_v = actuated_indices(actuated_v, nv)
    na = actuated_v.size
    if m == 0:
        u_mat = np.zeros((n, 0, 0))
        sigma = np.zeros((n, 0))
        vt = np.broadcast_to(np.eye(nv), (n, nv, nv))
        rank = np.zeros(n, dtype=int)
    else:
        u_mat, sigma, vt = np.linalg.svd(jc, full_matrices=True)
        scale = np.maximum(sigma[:, :1], np.finfo(float).tiny)
        rank = np.sum(sigma > rank_tol * scale, axis=1)
    full = rank.max()  # the generic rank: samples below it sit on a constraint singularity
    if np.any(rank != full):
        k = int(np.argmax(rank != full))
        raise SingularConfigurationError(
            f"constraint Jacobian rank changes from {full} to {rank[k]} at sample {k}: the mechanism "
            "passes a constraint singularity", k, float(rank[k]))
    r = int(full)
    if r:  # the nonzero singular values: a ratio near cond_max is a constraint singularity to working precision
        check_conditioned(sigma[:, r - 1] / scale[:, 0], cond_max, lambda k, _, kappa: (
            f"the constraint Jacobian is nearly rank-deficient at sample {k}: the mechanism is at a constraint "
            f"singularity (condition number of its {r} nonzero singular values {kappa:.3g} ≥ {cond_max:.3g})"))
    mobility = nv - r
    if na > mobility:
        raise SingularConfigurationError(
            f"over-actuated: {_count(na, 'actuated joint')} on a mechanism of mobility {mobility} (the degrees of "
            "freedom its constraints leave); the torques are not unique: the actuators can load the constraints "
            "without moving it", None, float(mobility))
    if na < mobility:
        raise SingularConfigurationError(
            f"under-actuated: {_count(na, 'actuated joint')} on a mechanism of mobility {mobility} (the degrees of "
            f"freedom its constraints leave); no torques reproduce an arbitrary motion "
            f"({_count(mobility - na, 'degree')} of freedom without an actuator)", None, float(mobility))
    null = vt[:, r:, :]  # (N, mobility, nv), rows span ker J_c
    a_mat = null[:, :, actuated_v]  # Nᵀ·Sᵀ
    if na:
        sv = np.linalg.svd(a_mat, compute_uv=False)
        # The package's singularity test on the reciprocal condition number (0 when singular); the
        # error names the first singular sample, not the worst, with its condition number.
        with np.errstate(divide="ignore", invalid="ignore"):
            rcond = np.where(sv[:, 0] > 0.0, sv[:, -1] / sv[:, 0], 0.0)
        check_conditioned(rcond, cond_max, lambda k, _, value: (
            f"actuation singularity at sample {k}: the actuated joints cannot move the mechanism "
            f"(condition number {value:.3g} exceeds {cond_max:.3g})"))
    tau = np.linalg.solve(a_mat, np.einsum("nij,nj->ni", null, b)[..., None])[..., 0] if na else np.zeros((n, 0))
    rest = b.copy()
    rest[:, actuated_v] -= tau
    # λ = J_cᵀ⁺·rest through the SVD: J_cᵀ = Vᵀᵀ Σ Uᵀ restricted to the first r singular directions.
    lam = np.zeros((n, m))
    if r:
        coeff = np.einsum("nij,nj->ni", vt[:, :r, :], rest) / sigma[:, :r]
        lam = np.einsum("nij,nj->ni", u_mat[:, :, :r], coeff)
    return ClosedLoopForces(tau=tau, constraint_forces=lam, mobility=mobility)


def inverse_dynamics(model: pin.Model, data: pin.Data, constraint_models: pin.StdVec_RigidConstraintModel,
                     constraint_datas: pin.StdVec_RigidConstraintData, actuated_v: ArrayLike, q: ArrayLike,
                     v: ArrayLike, a: ArrayLike, fext: ExternalForces | None = None, *, num_threads: int = 1,
                     **solver_options: float) -> ClosedLoopForces:
    """Actuator torques and constraint forces of a constrained model at constraint-consistent q, v, a.

    Args:
        model, data: any Pinocchio model and its data.
        constraint_models, constraint_datas: ``StdVec_RigidConstraintModel`` / ``…Data`` (may be empty).
        actuated_v: distinct velocity indices 0 ≤ i < nv of the actuated joints (integers).
        q, v, a: (N, nq), (N, nv), (N, nv) or single vectors, finite; they must satisfy the constraints
            at position, velocity and acceleration level (this function does not project them).
        fext: optional external forces (see :func:`open_chain_forces`).
        num_threads: threads of the batched ``rnea`` (used without ``fext``).
        solver_options: ``rank_tol``, ``cond_max`` of :func:`solve_actuation`.

    Raises:
        InvalidParametersError: malformed ``actuated_v``, q, v or a (shape, sample count, non-finite).
        SingularConfigurationError: see :func:`solve_actuation`.
    """
    actuated_v = actuated_indices(actuated_v, model.nv)  # before any Pinocchio work
    q = _samples(q, "q", model.nq, "nq")
    v = _samples(v, "v", model.nv, "nv")
    a = _samples(a, "a", model.nv, "nv")
    if not q.shape[0] == v.shape[0] == a.shape[0]:
        raise InvalidParametersError(f"q, v, a must have the same number of samples, got {q.shape[0]}, "
                                     f"{v.shape[0]}, {a.shape[0]}", "q", (q.shape[0], v.shape[0], a.shape[0]))
    b = open_chain_forces(model, data, q, v, a, fext, num_threads=num_threads)
    jc = constraint_jacobians(model, data, constraint_models, constraint_datas, q)
    return solve_actuation(jc, b, actuated_v, **solver_options)
