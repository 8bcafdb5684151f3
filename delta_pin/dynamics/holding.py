"""Can the motors hold the platform at rest? The static (gravity) torques against the envelope at standstill.

One check for every place that needs it: the cycle planner (along each leg's path, with its planning
margin) and the closed-loop runs (at every reference position of the plant, with none). At rest friction
can only help, so the torque is gravity's alone, by Pinocchio with the given mass model.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ..errors import InfeasibleError, format_point
from ..kinematics import joint_motion
from ..params import DeltaParams
from .dispatch import torques


def check_holding(params: DeltaParams, positions: npt.ArrayLike, standstill_torque: npt.ArrayLike, mass_model: str,
                  *, margin: float = 0.0, what: str = "", where: Callable[[int], str] | None = None) -> None:
    """Raise unless every motor can hold the platform at rest at every one of ``positions`` (N, 3) [m].

    Args:
        standstill_torque: each motor's envelope at standstill T_k at the arm [N·m], (3,) (G·τ_peak of
            :class:`~delta_pin.motor.MotorParams`);
        margin: the relative planning margin δ: the static torque must stay below (1 − δ)·T_k;
        what: inserted after "the platform" (e.g. " with a 2 kg payload");
        where: point index → where that point is, in words (shown in parentheses after it).

    Raises:
        InfeasibleError: naming the first point that fails, the motor, the torque needed and the envelope's.
    """
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    zero = np.zeros_like(p)
    c = torques(params, joint_motion(params, p, zero, zero), "pinocchio", mass_model)
    torque = np.broadcast_to(np.asarray(standstill_torque, dtype=float), (3,))
    limit = (1.0 - margin) * torque
    over = np.abs(c) >= limit
    if np.any(over):
        i = int(np.argmax(over.any(axis=1)))
        k = int(np.argmax(over[i]))
        place = f" ({where(i)})" if where is not None else ""
        raise InfeasibleError(
            f"motor {k + 1} is too weak to hold the platform{what} against gravity at {format_point(p[i])} m{place}: "
            f"it needs {abs(c[i, k]):.4g} N·m at the arm, the envelope gives {torque[k]:.4g} N·m at "
            f"standstill", f"holding torque of motor {k + 1}", abs(c[i, k]), torque[k], "N·m", p[i])
