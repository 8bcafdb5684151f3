"""Exception hierarchy of delta_pin, and the input checks that raise it.

Every error the package raises on purpose derives from :class:`DeltaPinError`, so
callers (and the CLI, which turns them into exit code 2) can catch them in one place.
Exceptions carry the offending data as attributes, not only in their message.

What went wrong decides the class, so that a design study can tell "this call is wrong" from
"this design cannot" from "the solver gave up":

==============================  ==============================================================
:class:`InvalidParametersError` the input is malformed or outside its domain (fix the call)
:class:`UnreachableError`       a position or motor-angle triple outside the robot's reach
:class:`AssemblyBranchError`    an unreachable position: on the assembly branch FK does not return
:class:`SingularConfigurationError`  a Jacobian or a linear system is singular there
:class:`InfeasibleError`        a valid request the robot cannot carry out (fix the design)
:class:`ConvergenceError`       an iterative solver stopped without converging
:class:`MissingDependencyError` an optional extra (or a dependency) is not installed
==============================  ==============================================================

The checks at the end (:func:`as_real`, :func:`as_count`, :func:`as_float_array`,
:func:`check_batch`, :func:`check_point`) turn user input into floats and float arrays or raise
:class:`InvalidParametersError` naming the value, so that no builtin ``TypeError`` or
``ValueError`` from numpy's conversions reaches the caller: bools, strings, ``None``, mappings,
complex numbers and ragged nestings are not numbers here.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Mapping
from typing import cast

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


class AssemblyBranchError(UnreachableError):
    """A platform position on the assembly branch forward kinematics does not return.

    For given motor angles the platform centre is one of two mirror points (the intersections of
    the three forearm spheres); forward kinematics returns the lower one, and inverse kinematics
    refuses a point on the other (upper) branch, whose motor angles forward kinematics would map to
    its mirror. An :class:`UnreachableError`: the robot as this package models it cannot put the
    platform there.

    Attributes (besides :class:`UnreachableError`'s, with ``leg`` ``None``):
        height: the point's signed distance [m] from the plane of the three sphere centres (> 0: above
            it, on the upper branch; the lower branch has height < 0).
        mirror: (3,) the point [m] forward kinematics returns for the same motor angles.
    """

    def __init__(self, message: str, point: np.ndarray, index: int | None, time: float | None, height: float,
                 mirror: np.ndarray) -> None:
        super().__init__(message, point, None, index, time)
        self.height = float(height)
        self.mirror = np.asarray(mirror, dtype=float)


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


class InfeasibleError(DeltaPinError):
    """The request is valid but the robot (with its motors) cannot carry it out.

    A motor too weak to hold or to move the payload, no admissible motion along a path, a cycle
    time shorter than the fastest possible, a required workspace not inside the robot's: the
    design, not the call, has to change.

    Attributes:
        quantity: what falls short, e.g. ``"holding torque of motor 1"`` or ``"cycle time"``.
        required: the amount the request needs, in ``unit`` (``None`` when it has no single value).
        available: the amount the design offers, in ``unit`` (``None`` when it has no single value).
        unit: the SI unit of ``required`` and ``available`` (e.g. ``"N·m"``, ``"s"``; ``""`` if none).
        point: the platform position [m] (3,) where it fails, or ``None``.
    """

    def __init__(
        self,
        message: str,
        quantity: str,
        required: float | None = None,
        available: float | None = None,
        unit: str = "",
        point: np.ndarray | None = None,
    ) -> None:
        super().__init__(message)
        self.quantity = quantity
        self.required = None if required is None else float(required)
        self.available = None if available is None else float(available)
        self.unit = unit
        self.point = None if point is None else np.asarray(point, dtype=float)


class ConvergenceError(DeltaPinError, RuntimeError):
    """An iterative solver stopped without meeting its tolerance.

    The request may well be feasible; another grid, start or iteration budget may succeed.

    Attributes:
        solver: which iteration, e.g. ``"envelope margin check"``.
        iterations: the iterations (rounds, Newton steps, search steps) it ran.
        residual: how far from converged it stopped, in ``unit`` (``None`` if it has no measure).
        unit: the unit of ``residual`` (``""`` for a relative one).
    """

    def __init__(self, message: str, solver: str, iterations: int, residual: float | None = None,
                 unit: str = "") -> None:
        super().__init__(message)
        self.solver = solver
        self.iterations = int(iterations)
        self.residual = None if residual is None else float(residual)
        self.unit = unit


class MissingDependencyError(DeltaPinError, ImportError):
    """An optional extra (or a dependency) the call needs is not installed, or is too old.

    Also an :class:`ImportError`, so code that guards an optional feature with ``except ImportError``
    keeps working.

    Attributes:
        package: the module that failed to import (e.g. ``"mujoco"``).
        install: the command that installs it (e.g. ``"pip install delta_pin[mujoco]"``); the message
            contains it too.
        found_version: the version found when it is too old, else ``None``.
    """

    def __init__(self, message: str, package: str, install: str, found_version: str | None = None) -> None:
        super().__init__(message, name=package)
        self.package = package
        self.install = install
        self.found_version = found_version


def format_point(p: object) -> str:
    """Format a 3-vector in metres with a fixed precision for error messages."""
    coords = np.asarray(p, dtype=float).reshape(-1)
    return "(" + ", ".join(f"{c:.6g}" for c in coords) + ")"


# ---------------------------------------------------------------------------- input checks
def _shown(value: object) -> str:
    """A short repr of an offending value for a message (arrays and long containers abbreviated)."""
    text = repr(value) if not isinstance(value, np.ndarray) else f"array of shape {value.shape} ({value.dtype})"
    return text if len(text) <= 80 else text[:77] + "..."


def _is_real(value: object) -> bool:
    """A real number: a Python or numpy int or float (or a 0-d array of one), never a bool."""
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real)


def as_real(value: object, name: str, unit: str = "") -> float:
    """``value`` as a float, or :class:`InvalidParametersError` naming ``name`` (and its ``unit``).

    Only the type is checked (finite values and the domain are the caller's, with its own limits):
    bools, strings (even ``"1.0"``), ``None``, containers and complex numbers are refused.
    """
    if not _is_real(value):
        what = f" in {unit}" if unit else ""
        raise InvalidParametersError(f"{name} must be a number{what}, got {_shown(value)}", name, value)
    return float(cast("float", value))  # _is_real: a real number


def as_count(value: object, name: str, minimum: int | None = 1) -> int:
    """``value`` as an int ≥ ``minimum``, or :class:`InvalidParametersError` naming ``name``.

    Python and numpy integers only: a float (even 3.0) or a bool is refused rather than truncated.
    ``minimum=None`` checks the type only (for a caller with its own message about the limit).
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        limit = "" if minimum is None else f" ≥ {minimum}"
        raise InvalidParametersError(f"{name} must be an integer{limit}, got {_shown(value)}", name, value)
    if minimum is not None and int(value) < minimum:
        raise InvalidParametersError(f"{name} must be an integer ≥ {minimum}, got {int(value)}", name, value)
    return int(value)


def as_float_array(x: object, name: str) -> np.ndarray:
    """``x`` (nested sequences or an array of real numbers) as a float array, any shape.

    Raises:
        InvalidParametersError: naming ``name``, for ``None``, strings, mappings, ragged nestings and
            arrays of bools, strings, complex numbers or other objects (numpy would either fail with a
            builtin error or, for bools and numeric strings, convert them silently).
    """
    if x is None or isinstance(x, (str, bytes, Mapping, set, frozenset)):
        raise InvalidParametersError(f"{name} must be an array of numbers, got {_shown(x)}", name, x)
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError) as err:  # ragged nestings
        raise InvalidParametersError(f"{name} must be a rectangular array of numbers, got {_shown(x)} ({err})",
                                     name, x) from None
    kind = arr.dtype.kind
    if kind == "O" and all(_is_real(e) for e in arr.flat):
        kind = "f"  # e.g. a list mixing numpy and Python numbers
    if kind not in "iuf":
        raise InvalidParametersError(f"{name} must be an array of real numbers, got {_shown(x)}", name, x)
    return arr.astype(float, copy=False)  # no copy of a float array, as np.asarray(x, dtype=float)


def check_batch(x: object, name: str, width: int = 3, *, samples: int | None = None,
                finite: bool = True) -> tuple[np.ndarray, bool]:
    """``x`` of shape (width,) or (N, width) as an (N, width) float array, and whether it was a single row.

    Args:
        samples: the N the caller needs (e.g. that of another argument), or ``None`` for any N ≥ 0.
        finite: also refuse NaN and ±inf (naming the first offending sample).

    Raises:
        InvalidParametersError: a non-numeric input, another shape or N, or a non-finite value.
    """
    arr = as_float_array(x, name)
    if arr.ndim not in (1, 2) or arr.shape[-1] != width:
        raise InvalidParametersError(f"{name} must have shape ({width},) or (N, {width}), got {arr.shape}", name, x)
    single = arr.ndim == 1
    arr = np.atleast_2d(arr)
    if samples is not None and len(arr) != samples:
        raise InvalidParametersError(f"{name} has {len(arr)} samples where {samples} are needed "
                                     f"(shape {arr.shape})", name, x)
    if finite and not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise InvalidParametersError(f"{name} has a non-finite value at sample {bad}: {arr[bad]}", name, x)
    return arr, single


def check_point(x: object, name: str) -> np.ndarray:
    """``x`` as a finite (3,) point [m], or :class:`InvalidParametersError` naming ``name``."""
    point = as_float_array(x, name)
    if point.shape != (3,):
        raise InvalidParametersError(f"{name} must be a point (x, y, z) in m, got shape {point.shape}", name, point)
    if not np.all(np.isfinite(point)):
        raise InvalidParametersError(f"{name} must be finite, got {format_point(point)}", name, point)
    return point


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


def check_conditioned(inverse_condition: ArrayLike, limit: float,
                      message: Callable[[int, int | None, float], str]) -> None:
    """Raise :class:`SingularConfigurationError` where a condition number reaches ``limit``.

    The conditioning form of :func:`check_nonsingular`: it tests the reciprocal ``1/κ`` (in [0, 1],
    0 when singular, so that no division is needed and a NaN counts as singular) against ``1/limit``,
    and reports κ itself (``inf`` for an exactly singular matrix) as the error's ``value`` and to
    ``message(sample, leg, κ)``.

    Args:
        inverse_condition: (N,) or (N, L) reciprocal condition numbers 1/κ.
        limit: the largest accepted κ (κ ≥ limit is refused), e.g. ``kinematics.COND_MAX``.
    """
    rcond = np.asarray(inverse_condition, dtype=float)
    with np.errstate(divide="ignore"):
        cond = 1.0 / rcond
    check_nonsingular(rcond, 1.0 / limit, message, measure=cond)
