"""The delta's closed-loop torque regressor: τ = Y_c(q, v, a)·π + Y_f(θ̇)·φ, linear in the inertial parameters.

**Standard parameters.** Every moving body of the open chains (per leg: the arm on the motor joint,
the elbow link between the two elbow revolutes, the forearm; and the platform) has Pinocchio's ten
dynamic parameters ``m, m·c_x, m·c_y, m·c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz`` [kg, kg·m, kg·m²],
the inertia about the body's joint frame origin in its axes (``pin.Inertia.toDynamicParameters``).
Masses on fixed child links (the elbow and platform point masses) are merged into their parent
body by Pinocchio, so the 10 bodies × 10 = 100 :data:`STANDARD` parameters describe every mass
model (the slides carrying the platform are massless links, left out). Then the open-chain forces
are ``rnea(q, v, a) = Y(q, v, a)·π`` (``pin.computeJointTorqueRegressor``, one call per sample).

**Closed loop.** The motors' torques follow from the open-chain forces by virtual work: with
``Q(q)`` the joint rates per unit platform velocity (closure-consistent, from
:func:`~delta_pin.kinematics.joint_motion`) and ``M = ∂θ/∂v`` its motor rows, ``τᵀ·θ̇ = bᵀ·q̇`` for
every admissible motion gives ``Mᵀτ = Qᵀb``, i.e. ``τ = M⁻ᵀQᵀ·rnea``: the same projection onto the
three actuated joints as the closed-loop solver's null space (its columns span ker J_c), applied
to each column of Y. So ``Y_c = M⁻ᵀQᵀY`` (N, 3, 100), and ``Y_c·π`` equals
:func:`~delta_pin.dynamics.torques` of the model π came from (a test checks 1e-12 relative).

**Friction.** ``Y_f`` (N, 3, 6): motor i's viscous coefficient [N·m·s/rad] multiplies θ̇_i and its
Coulomb coefficient [N·m] sign(θ̇_i) (sign 0 = 0), in row i only: φ = (b_1, b_2, b_3, c_1, c_2, c_3).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..kinematics import JointMotion, joint_motion
from ..pinocchio_model import DeltaModel

DYNAMIC = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
"""Pinocchio's ten dynamic parameters of a body, in its order (inertia about the joint frame origin)."""

BODIES = ("arm1", "elbow1", "forearm1", "arm2", "elbow2", "forearm2", "arm3", "elbow3", "forearm3", "platform")
"""The moving bodies with mass, named for what they are; ``arm<i>`` carries the elbow point mass of leg i."""

JOINT_OF_BODY = {**{f"{part}{i}": f"leg{i}_{joint}" for i in (1, 2, 3)
                    for part, joint in (("arm", "motor"), ("elbow", "elbow_a"), ("forearm", "elbow_b"))},
                 "platform": "platform_z"}
"""The joint whose body each of :data:`BODIES` is (Pinocchio's body index is the joint's)."""

STANDARD = tuple(f"{body}.{p}" for body in BODIES for p in DYNAMIC)
"""Names of the 100 standard inertial parameters, ``<body>.<parameter>``."""

FRICTION = ("viscous1", "viscous2", "viscous3", "coulomb1", "coulomb2", "coulomb3")
"""Names of the six friction parameters [N·m·s/rad ×3, N·m ×3]."""

UNITS = {"m": "kg", "mcx": "kg·m", "mcy": "kg·m", "mcz": "kg·m", **{k: "kg·m²" for k in DYNAMIC[4:]},
         "viscous": "N·m·s/rad", "coulomb": "N·m"}
"""Unit of each kind of parameter (the part of a name after the dot, or the friction name without its motor)."""


def unit_of(name: str) -> str:
    """The unit of a standard or friction parameter ``name``."""
    key = name.split(".")[-1].rstrip("123") if "." not in name else name.split(".")[-1]
    return UNITS[key]


def body_joints(model: DeltaModel) -> np.ndarray:
    """Pinocchio joint ids of :data:`BODIES`, (10,)."""
    return np.array([model.model.getJointId(JOINT_OF_BODY[b]) for b in BODIES])


def standard_parameters(model: DeltaModel) -> np.ndarray:
    """The model's 100 standard parameters π (:data:`STANDARD` order) from its Pinocchio inertias."""
    return np.concatenate([model.model.inertias[int(j)].toDynamicParameters() for j in body_joints(model)])


def _columns(model: DeltaModel) -> np.ndarray:
    """Column indices of :data:`STANDARD` in Pinocchio's full regressor (10 per joint, joint order)."""
    return np.concatenate([10 * (int(j) - 1) + np.arange(10) for j in body_joints(model)])


def open_chain_regressor(model: DeltaModel, joints: JointMotion) -> np.ndarray:
    """Y with ``rnea(q, v, a) = Y·π`` for every sample, (N, nv, 100) [:data:`STANDARD` columns]."""
    q, v, a = model.to_generalized(joints)
    nv = model.model.nv
    full = np.empty((len(joints), nv, 10 * (model.model.njoints - 1)))
    data = model.data
    for k in range(len(joints)):  # Pinocchio has no batched regressor; one C++ call per sample
        full[k] = pin.computeJointTorqueRegressor(model.model, data, q[k], v[k], a[k])
    return full[:, :, _columns(model)]


def velocity_map(model: DeltaModel, joints: JointMotion) -> tuple[np.ndarray, np.ndarray]:
    """Q (N, nv, 3), the joint rates per unit platform velocity [rad/m, 1], and M = ∂θ/∂v (N, 3, 3) [rad/m].

    Closure-consistent (from :func:`~delta_pin.kinematics.joint_motion` at unit velocities, which is
    linear in v), in the Pinocchio model's velocity order.
    """
    n = len(joints)
    p = np.tile(joints.p, (3, 1))
    unit = np.repeat(np.eye(3), n, axis=0)  # sample k of block j moves along axis j
    jm = joint_motion(model.params, p, unit)
    qd = np.empty((3 * n, model.model.nv))
    qd[:, model.leg_q] = jm.qd
    qd[:, model.platform_q] = unit
    big_q = qd.reshape(3, n, model.model.nv).transpose(1, 2, 0)
    return big_q, big_q[:, model.actuated_v, :]


def project(model: DeltaModel, joints: JointMotion, open_chain: np.ndarray) -> np.ndarray:
    """Open-chain generalized forces (N, nv, …) → the motor torques they need, (N, 3, …): ``M⁻ᵀQᵀ·b``.

    Raises:
        SingularConfigurationError: see :func:`~delta_pin.kinematics.joint_motion` (a serial singularity).
    """
    big_q, m = velocity_map(model, joints)
    n, nv = open_chain.shape[:2]
    cart = np.transpose(big_q, (0, 2, 1)) @ open_chain.reshape(n, nv, -1)  # Qᵀb: the force on the platform [N]
    return np.linalg.solve(np.transpose(m, (0, 2, 1)), cart).reshape((n, 3, *open_chain.shape[2:]))


def closed_loop_regressor(model: DeltaModel, joints: JointMotion) -> np.ndarray:
    """Y_c with ``τ = Y_c·π`` (frictionless motor torques), (N, 3, 100) [:data:`STANDARD` columns]."""
    return project(model, joints, open_chain_regressor(model, joints))


def friction_regressor(theta_dot: np.ndarray) -> np.ndarray:
    """Y_f (N, 3, 6) with τ_f = Y_f·φ, φ = (viscous 1–3 [N·m·s/rad], Coulomb 1–3 [N·m]); θ̇ (N, 3) [rad/s]."""
    theta_dot = np.asarray(theta_dot, dtype=float)
    n = theta_dot.shape[0]
    out = np.zeros((n, 3, 6))
    idx = np.arange(3)
    out[:, idx, idx] = theta_dot
    out[:, idx, idx + 3] = np.sign(theta_dot)
    return out
