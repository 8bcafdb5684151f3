"""Motor friction at the arms: τ_f = b·θ̇ + c·sign(θ̇) per motor, added to every inverse-dynamics method.

``b`` is ``DeltaParams.viscous_friction`` [N·m·s/rad] and ``c`` ``DeltaParams.coulomb_friction`` [N·m],
one per motor; sign(0) = 0 (a motor at rest needs no torque against Coulomb friction in the inverse
model: at rest the friction force is whatever holds it, up to c).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParametersError, as_float_array
from ..params import DeltaParams


def friction_torques(params: DeltaParams, theta_dot: ArrayLike) -> np.ndarray:
    """Friction torques τ_f = b·θ̇ + c·sign(θ̇) [N·m] the motors overcome at rates θ̇ [rad/s], (..., 3) → (..., 3).

    Raises:
        InvalidParametersError: θ̇ not a finite array whose last axis has length 3.
    """
    rate = as_float_array(theta_dot, "theta_dot")
    if rate.ndim == 0 or rate.shape[-1] != 3:
        raise InvalidParametersError(f"theta_dot must have shape (..., 3), got {rate.shape}", "theta_dot", theta_dot)
    if not np.all(np.isfinite(rate)):
        raise InvalidParametersError("theta_dot must be finite", "theta_dot", theta_dot)
    return np.asarray(params.viscous_friction) * rate + np.asarray(params.coulomb_friction) * np.sign(rate)


def has_friction(params: DeltaParams) -> bool:
    """Whether any motor has friction (the frictionless path then adds nothing, keeping results bit for bit)."""
    return any(params.viscous_friction) or any(params.coulomb_friction)
