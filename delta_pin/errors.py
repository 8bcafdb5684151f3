"""Exception hierarchy of delta_pin.

Every error the package raises on purpose derives from :class:`DeltaPinError`, so
callers (and the CLI, which turns them into exit code 2) can catch them in one place.
Exceptions carry the offending data as attributes, not only in their message.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike


class DeltaPinError(Exception):
    """Base class of all delta_pin errors."""


class InvalidParametersError(DeltaPinError, ValueError):
    """A parameter (robot, trajectory, grid, option) has a value outside its domain.

    Attributes:
        name: the parameter's name (``None`` when the problem involves several).
        value: the offending value.
    """

    def __init__(self, message: str, name: str | None = None, value: object = None):
        super().__init__(message)
        self.name = name
        self.value = value


class UnreachableError(DeltaPinError, ValueError):
    """A platform position (or motor-angle triple) the robot cannot reach.

    Attributes:
        point: the offending platform position [m] (or motor angles [rad] for FK), shape (3,).
        leg: the leg (1, 2 or 3) whose loop cannot close, or ``None`` when no single leg is to blame.
        index: the sample index in a batch, or ``None``.
        time: the trajectory time [s] of the sample, when known.
    """

    def __init__(
        self,
        message: str,
        point: np.ndarray | None = None,
        leg: int | None = None,
        index: int | None = None,
        time: float | None = None,
    ):
        super().__init__(message)
        self.point = None if point is None else np.asarray(point, dtype=float)
        self.leg = leg
        self.index = index
        self.time = time


class SingularConfigurationError(DeltaPinError, ArithmeticError):
    """A configuration at which a Jacobian or a linear system is singular (or ill-posed).

    Attributes:
        index: the sample index in a batch, or ``None``.
        value: a measure of the singularity (determinant, rank, condition number).
    """

    def __init__(self, message: str, index: int | None = None, value: float | None = None):
        super().__init__(message)
        self.index = index
        self.value = value


def format_point(p) -> str:
    """Format a 3-vector in metres with a fixed precision for error messages."""
    p = np.asarray(p, dtype=float).reshape(-1)
    return "(" + ", ".join(f"{c:.6g}" for c in p) + ")"


def check_point(x, name: str) -> np.ndarray:
    """``x`` as a finite (3,) point [m], or :class:`InvalidParametersError` naming ``name``."""
    x = np.asarray(x, dtype=float)
    if x.shape != (3,):
        raise InvalidParametersError(f"{name} must be a point (x, y, z) in m, got shape {x.shape}", name, x)
    if not np.all(np.isfinite(x)):
        raise InvalidParametersError(f"{name} must be finite, got {format_point(x)}", name, x)
    return x


# ---------------------------------------------------------------------------- the singularity test
def singular_mask(values: ArrayLike, tolerance: ArrayLike) -> np.ndarray:
    """The package's one singularity test: ``|values| ≤ tolerance``, and NaN counts as singular (bool array).

    Written as "not nonsingular" so that a NaN never passes. Each quantity's tolerance is documented
    where the quantity is defined (for the delta's Jacobians: :mod:`delta_pin.kinematics`).
    """
    return ~(np.abs(values) > tolerance)


def check_nonsingular(values: ArrayLike, tolerance: ArrayLike, message: Callable[[int, int | None, float], str],
                      *, measure: ArrayLike | None = None) -> None:
    """Raise :class:`SingularConfigurationError` at the first singular entry of ``values`` (:func:`singular_mask`).

    Args:
        values: (N,) one value per sample, or (N, L) one per sample and leg.
        tolerance: the limit, a scalar or broadcastable to ``values`` (same unit).
        message: ``message(sample, leg, value)`` → the error's text in the check's own words, naming
            the value and the limit (``leg`` is ``None`` for one value per sample).
        measure: what the error reports as its ``value`` and passes to ``message`` (same shape as
            ``values``; default ``values``), e.g. a condition number where ``values`` is its reciprocal.

    Raises:
        SingularConfigurationError: with ``index`` the first singular sample (and, in it, the first leg).
    """
    bad = singular_mask(values, tolerance)
    if not np.any(bad):
        return
    where = tuple(int(i) for i in np.argwhere(bad)[0])
    value = float(np.asarray(values if measure is None else measure)[where])
    raise SingularConfigurationError(message(where[0], where[1] if len(where) > 1 else None, value), where[0], value)
