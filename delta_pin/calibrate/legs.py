"""Between :class:`~delta_pin.params.DeltaParams` and the calibration's parameter vector π (18,).

π holds each leg's ``L1, L2, RA, RB`` [m], ``azimuth`` and ``encoder_offset`` [rad] (the
:class:`~delta_pin.params.LegGeometry` fields, in :data:`~delta_pin.calibrate.kinematic_model.LEG_FIELDS` order);
a symmetric robot gives every leg the scalar fields, its motor azimuth and offset 0.
"""

from __future__ import annotations

import numpy as np

from ..params import DeltaParams, LegGeometry
from .kinematic_model import LEG_FIELDS, LENGTH_FIELDS, N_PARAMS, unpack


def parameter_vector(params: DeltaParams) -> np.ndarray:
    """π (18,) of ``params``' legs [m, rad]."""
    return np.array([float(getattr(leg, name)) for leg in params.legs for name in LEG_FIELDS])


def with_parameter_vector(params: DeltaParams, pi: np.ndarray) -> DeltaParams:
    """``params`` with its legs replaced by π (validated: :meth:`DeltaParams.with_legs`)."""
    f = unpack(np.asarray(pi, dtype=float).reshape(N_PARAMS))
    legs = [LegGeometry(**{name: float(f[name][i]) for name in LEG_FIELDS}) for i in range(3)]
    return params.with_legs(legs)


def column_scales(params: DeltaParams) -> np.ndarray:
    """The nominal scale of each parameter (18,): 1 m for a length, the leg's L1 [m/rad] for an angle.

    Dividing π by it makes every scaled parameter a length: an angle's unit step moves the arm tip by
    about one unit. The identification Jacobian's columns multiplied by it are comparable, which is
    what the SVD, the rank decisions and the O1 index need.
    """
    l1 = np.array([leg.L1 for leg in params.legs])
    return np.array([1.0 if name in LENGTH_FIELDS else float(l1[i]) for i in range(3) for name in LEG_FIELDS])
