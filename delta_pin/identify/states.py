"""Joint motions from motor states: what a drive logs (θ, θ̇, θ̈) turned into every joint's motion.

The closed-form kinematics go from the platform to the joints (:func:`~delta_pin.kinematics.joint_motion`);
from the motors: p = FK(θ); the motor rates are linear in the platform velocity, θ̇ = M(p)·v with
M = ∂θ/∂v (the motor rows of ``joint_motion`` at unit velocities), so v = M⁻¹θ̇; and
θ̈ = M·a + c(p, v) with c the motor accelerations at a = 0, so a = M⁻¹(θ̈ − c).
"""

from __future__ import annotations

import numpy as np

from ..errors import check_batch
from ..kinematics import JointMotion, forward_kinematics, joint_motion
from ..params import DeltaParams


def motor_velocity_matrix(params: DeltaParams, p: np.ndarray) -> np.ndarray:
    """M = ∂θ/∂v (N, 3, 3) [rad/m] at platform positions p (N, 3) [m]: θ̇ = M·v."""
    n = len(p)
    jm = joint_motion(params, np.tile(p, (3, 1)), np.repeat(np.eye(3), n, axis=0))
    return jm.theta_dot.reshape(3, n, 3).transpose(1, 2, 0)  # (sample, motor, axis)


def motion_from_motors(params: DeltaParams, theta: np.ndarray, theta_dot: np.ndarray,
                       theta_ddot: np.ndarray) -> JointMotion:
    """The joint motion with motor angles θ [rad], rates θ̇ [rad/s] and accelerations θ̈ [rad/s²], each (N, 3).

    Raises:
        InvalidParametersError: not finite (N, 3) arrays of one N.
        UnreachableError: FK has no solution; SingularConfigurationError: a singular configuration.
    """
    theta = check_batch(theta, "motor angles")[0]
    theta_dot = check_batch(theta_dot, "motor rates", samples=len(theta))[0]
    theta_ddot = check_batch(theta_ddot, "motor accelerations", samples=len(theta))[0]
    p = np.atleast_2d(forward_kinematics(params, theta))
    m = motor_velocity_matrix(params, p)
    v = np.linalg.solve(m, theta_dot[..., None])[..., 0]
    drift = joint_motion(params, p, v).theta_ddot
    a = np.linalg.solve(m, (theta_ddot - drift)[..., None])[..., 0]
    return joint_motion(params, p, v, a)
