"""The result every timing backend returns: the law, the margins it was planned with, the margin check's rounds.

Each backend (:mod:`~delta_pin.cycle.timing.phase_plane`, :mod:`~delta_pin.cycle.timing.energy`,
:mod:`~delta_pin.cycle.timing.jerk`, :mod:`~delta_pin.cycle.timing.lspb`) takes the path's coefficients and the
constraints, ``backend(dyn, limits, *, …)``, and returns a :class:`Timing` — its own subclass adds the by-products
of its method (the phase plane's controllable bound, the barrier's effort, IPOPT's status, the LSPB
profile's envelope usage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...time_law import PathTimeLaw
from ..coefficients import PathDynamics
from .constraints import Limits


@dataclass(frozen=True)
class Timing:
    """A timing of one leg.

    Attributes:
        law: the time law (on the grid of ``dyn`` for the grid laws).
        dyn: the coefficients it was planned on (its grid); limits: the constraints.
        margins: (N,) the relative envelope margins finally used at the grid points [1].
        rounds: solves run by the margin check (1 = the first plan passed).
    """

    law: PathTimeLaw
    dyn: PathDynamics
    limits: Limits
    margins: np.ndarray
    rounds: int

    @property
    def duration(self) -> float:
        """T [s] of the law."""
        return self.law.duration
