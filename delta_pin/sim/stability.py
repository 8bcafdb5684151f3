"""Open-loop stability of the delta: the linearized constrained forward dynamics, and growth fits.

A trajectory's open-loop replay error grows exponentially when the plant itself is unstable
where the motion ends: there, the motors hold constant torques, the arms rest, and a small
departure from the rest state grows like ``exp(λ·t)`` with λ the largest real part of the
eigenvalues of the linearized dynamics. :func:`linearize_at_rest` computes those eigenvalues in
the three independent coordinates (the motor angles θ) and their rates, by central differences
of Pinocchio's closed-loop forward dynamics (``constraintDynamics``) with the hold torques;
:func:`fitted_growth_rate` measures the same rate on a replay's error history. The two agree when
the replay's end error is the plant's instability amplifying tiny integration departures rather
than a torque error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ..description import check_mass_model
from ..dynamics import leg_solver
from ..errors import InvalidParametersError, as_float_array, as_real, check_point
from ..kinematics import forward_kinematics, jacobians, joint_motion
from ..params import DeltaParams
from ..pinocchio_model import DeltaModel

FD_STEP = 1e-6
"""Central-difference step [rad, rad/s]: truncation ~h² of a smooth map, rounding ~1e-16/h."""
GROWTH_WINDOW = 1.0
"""Length [s] of the end window over which :func:`fitted_growth_rate` fits the error's log-slope."""


@dataclass(frozen=True)
class RestLinearization:
    """The constrained forward dynamics linearized about a rest state, x = (θ, θ̇) ∈ R⁶.

    Attributes:
        point: (3,) platform position [m]; theta: (3,) motor angles there [rad].
        hold_torque: (3,) the constant motor torques that hold the rest state [N·m].
        matrix: (6, 6) ∂ẋ/∂x [1/s, 1/s²].
        eigenvalues: (6,) of ``matrix`` [1/s], sorted by decreasing real part.
        rest_acceleration: max |θ̈| at the rest state [rad/s²] (≈ 0: the hold torques hold it).
    """

    point: np.ndarray
    theta: np.ndarray
    hold_torque: np.ndarray
    matrix: np.ndarray
    eigenvalues: np.ndarray
    rest_acceleration: float

    @property
    def growth_rate(self) -> float:
        """The largest real part of the eigenvalues [1/s]; > 0: the rest state is unstable."""
        return float(self.eigenvalues[0].real)


def linearize_at_rest(params: DeltaParams, mass_model: str, point: npt.ArrayLike, *, armature: float = 0.0,
                      step: float = FD_STEP) -> RestLinearization:
    """Linearize the closed-loop forward dynamics about the platform at rest at ``point`` [m].

    The motors hold the static torques of ``point`` (the structured inverse dynamics at zero
    velocity and acceleration); ``ẋ = f(x)`` maps (θ, θ̇) through forward kinematics and the
    closure-consistent joint rates to Pinocchio's ``constraintDynamics``, and the motor rows of its
    acceleration give θ̈. Central differences in each of the six coordinates give ∂f/∂x.

    Args:
        armature: passive-joint armature [kg·m²], as in the replay (massless forearms need > 0).
        step: central-difference step [rad, rad/s].

    Raises:
        InvalidParametersError: a non-positive step or negative armature.
        UnreachableError, SingularConfigurationError: from the kinematics at ``point``.
    """
    check_mass_model(mass_model)
    at = check_point(point, "point")
    if not (math.isfinite(as_real(step, "step")) and step > 0.0):
        raise InvalidParametersError(f"step must be > 0, got {step}", "step", step)
    if not (math.isfinite(as_real(armature, "armature", "kg·m²")) and armature >= 0.0):
        raise InvalidParametersError(f"armature must be ≥ 0 kg·m², got {armature}", "armature", armature)
    dm = DeltaModel(params, mass_model)
    model, data = dm.model, dm.data
    passive = np.setdiff1d(np.arange(model.nv), dm.actuated_v)
    model.armature = np.zeros(model.nv)
    model.armature[passive] = armature
    rest = joint_motion(params, at[None])
    hold = leg_solver.forces(dm, rest)[0][0]
    generalized = np.zeros(model.nv)
    generalized[dm.actuated_v] = hold
    pin.initConstraintDynamics(model, data, dm.constraint_models, dm.constraint_datas)
    prox = pin.ProximalSettings(1e-12, 0.0, 1)

    def rate(x: np.ndarray) -> np.ndarray:
        theta, theta_dot = x[:3], x[3:]
        p = forward_kinematics(params, theta)
        j_x, j_theta = jacobians(params, p, theta)
        v = np.linalg.solve(j_x, j_theta * theta_dot)  # J_x·v = J_θ·θ̇
        q, qd, _ = dm.to_generalized(joint_motion(params, p[None], v[None]))
        acc = pin.constraintDynamics(model, data, q[0], qd[0], generalized, dm.constraint_models,
                                     dm.constraint_datas, prox)
        return np.concatenate([theta_dot, acc[dm.actuated_v]])

    x0 = np.concatenate([rest.theta[0], np.zeros(3)])
    matrix = np.column_stack([(rate(x0 + step * e) - rate(x0 - step * e)) / (2.0 * step) for e in np.eye(6)])
    eig = np.linalg.eigvals(matrix)
    eig = eig[np.argsort(-eig.real, kind="stable")]
    return RestLinearization(point=rest.p[0], theta=rest.theta[0], hold_torque=hold, matrix=matrix, eigenvalues=eig,
                             rest_acceleration=float(np.max(np.abs(rate(x0)[3:]))))


def fitted_growth_rate(t: np.ndarray, error: np.ndarray, window: float = GROWTH_WINDOW) -> float:
    """Least-squares slope [1/s] of ln(error) over the last ``window`` seconds of a run.

    On an exponentially growing error ``e(t) ≈ e0·exp(λt)`` this is λ; on a run shorter than the
    window the whole run is fitted. Samples with zero error (the exact initial state) are left out.

    Args:
        t: (M,) times [s]; error: (M,) tracking error [m].

    Raises:
        InvalidParametersError: fewer than two positive error samples in the window.
    """
    t, error = as_float_array(t, "t"), as_float_array(error, "error")
    if t.ndim != 1 or t.shape != error.shape or t.size == 0 or not np.all(np.isfinite(t) & np.isfinite(error)):
        raise InvalidParametersError(f"t and error must be finite (M,) arrays of one length, got shapes {t.shape} "
                                     f"and {error.shape}", "t", t.shape)
    keep = (t >= t[-1] - as_real(window, "window", "s")) & (error > 0.0)
    if np.count_nonzero(keep) < 2:
        raise InvalidParametersError("a growth rate needs at least two positive error samples in the window",
                                     "error", int(np.count_nonzero(keep)))
    return float(np.polyfit(t[keep], np.log(error[keep]), 1)[0])
