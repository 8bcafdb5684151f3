"""Moving ends: timings that start or end at a path speed ṡ > 0 (a conveyor's pick or place).

The phase-plane passes take the boundary speeds (``ends``: β_{N−1} = ṡ_end² and x_0 = ṡ_start²,
:func:`~delta_pin.cycle.timing.phase_plane.phase_plane_passes`); a stretch that moves with a belt for the
grip time is timed at constant ṡ (:func:`constant_speed_law`).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import InvalidParametersError
from ..grid_laws import TimeLaw


def check_ends(ends: tuple[float, float]) -> tuple[float, float]:
    """The boundary path speeds (ṡ_start, ṡ_end) [m/s] checked: two finite numbers ≥ 0."""
    try:
        start, end = (float(v) for v in ends)
    except (TypeError, ValueError):
        raise InvalidParametersError(f"ends must be two path speeds ≥ 0 m/s, got {ends!r}", "ends", ends) from None
    if not (math.isfinite(start) and math.isfinite(end) and start >= 0.0 and end >= 0.0):
        raise InvalidParametersError(f"ends must be two finite path speeds ≥ 0 m/s, got {ends!r}", "ends", ends)
    return start, end


def constant_speed_law(length: float, speed: float) -> TimeLaw:
    """Constant path speed ``speed`` [m/s] along ``length`` [m]."""
    return TimeLaw(np.array([0.0, length]), np.array([speed**2, speed**2]), np.zeros(1), np.zeros(1))
