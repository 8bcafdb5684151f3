"""Timing grids: arc lengths spaced evenly in a blend of arc length, the tangent's turning and time.

Sharp turns (a small lift's fillets turn within millimetres) and slow stretches (leaving and reaching
rest, the dips of the maximum-velocity curve) get short intervals.
"""

from __future__ import annotations

import numpy as np

from ...errors import as_count
from ..grid_laws import TimeLaw
from ..path import PlanarPath


def graded_grid(path: PlanarPath, n_points: int, weights: tuple[float, float, float], law: TimeLaw | None = None
                ) -> np.ndarray:
    """Arc lengths [m] of ``n_points`` spaced evenly in w_s·s/L + w_θ·θ(s)/Θ + w_t·t(s)/T.

    θ is the tangent's cumulative turning (:meth:`PlanarPath.turning`, Θ its total) and t(s) the
    time of ``law`` (its weight is ignored without one): points crowd where the path turns and
    where the motion is slow.
    """
    n_points = as_count(n_points, "n_points", 3)
    w_s, w_turn, w_t = weights
    fine = np.linspace(0.0, path.length, max(4 * n_points, 2000))
    xi = w_s * fine / path.length
    turn = path.turning(fine)
    xi = xi + (w_turn * turn / turn[-1] if turn[-1] > 1e-9 else w_turn * fine / path.length)
    if law is not None:
        t = np.interp(fine, law.s, law.t)
        xi = xi + w_t * t / law.duration
    else:
        xi = xi / (w_s + w_turn)
    s = np.interp(np.linspace(0.0, xi[-1], n_points), xi, fine)
    s[0], s[-1] = 0.0, path.length
    return s
