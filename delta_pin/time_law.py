"""One protocol for every time law of the package: the arc length s(t) along a path, its speed ṡ and
acceleration s̈, and the one type their samples come in.

DESIGN. A straight line's trapezoidal profile (:class:`~delta_pin.straight_line.LSPBProfile`), a cycle
leg's law on an arc-length grid (:class:`~delta_pin.cycle.grid_laws.TimeLaw`, s̈ piecewise linear in s) and
a jerk-limited one (:class:`~delta_pin.cycle.grid_laws.JerkLaw`, s̈ piecewise linear in time) all say the
same thing: s(t) ∈ [0, length] over [0, duration], smooth between its switches (a grid point, a blend's
end: s̈ may jump there, s and ṡ are continuous). A :class:`PathTimeLaw` is any of them.

* **Moving ends.** A law need not start or end at rest: ``start_speed`` and ``end_speed`` are ṡ at 0 and
  at ``duration`` (a conveyor's leg meets the belt at its speed; a grip stretch moves at constant ṡ).
* **Sides.** At a switch, ``at(t, side)`` takes the stretch that starts there (``"right"``, the default;
  t = duration the last) or the one that ends there (``"left"``; t = 0 the first), as
  :meth:`~delta_pin.motion.Motion.evaluate` does.
* **Samples.** Every evaluation returns a :class:`LawSamples` (times, s, ṡ, s̈, and with :meth:`sample`
  the quadrature weights), never a bare tuple. :meth:`sample` takes ``per_interval`` (odd, ≥ 3) equally
  spaced instants in every stretch, both ends included, with Simpson weights per stretch: ``weights @ f``
  integrates f over time with each smooth piece integrated separately.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidParametersError, as_count


@dataclass(frozen=True)
class LawSamples:
    """A time law at M instants.

    Attributes:
        t: (M,) times [s]; s: (M,) arc lengths [m]; sd: (M,) path speeds ṡ [m/s]; sdd: (M,) path
            accelerations s̈ [m/s²].
        weights: (M,) quadrature weights [s] whose sum is the duration (:meth:`PathTimeLaw.sample`), or
            None for samples at given times.
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    weights: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t.size)


@runtime_checkable
class PathTimeLaw(Protocol):
    """A time law s(t) along a path over [0, duration] (see the module docstring for the contract)."""

    @property
    def duration(self) -> float:
        """T [s]."""
        ...

    @property
    def length(self) -> float:
        """s(T) [m], the path length covered."""
        ...

    @property
    def start_speed(self) -> float:
        """ṡ(0) [m/s] (0 from rest)."""
        ...

    @property
    def end_speed(self) -> float:
        """ṡ(T) [m/s] (0 into rest)."""
        ...

    def at(self, t: ArrayLike, side: str = "right") -> LawSamples:
        """s, ṡ, s̈ at times t (M,) [s] ⊂ [0, duration]; ``side`` settles a t on a switch."""
        ...

    def sample(self, per_interval: int = 5) -> LawSamples:
        """``per_interval`` instants in every stretch between switches, both ends, with Simpson weights [s]."""
        ...


def check_per_interval(per_interval: int) -> int:
    """``per_interval`` as an int if odd and ≥ 3 (Simpson's rule on each stretch), else InvalidParametersError."""
    k = as_count(per_interval, "per_interval", None)
    if k < 3 or k % 2 == 0:
        raise InvalidParametersError(f"per_interval must be odd and ≥ 3, got {per_interval}", "per_interval",
                                     per_interval)
    return k


def simpson_weights(durations: np.ndarray, k: int) -> np.ndarray:
    """Simpson weights [s] of ``k`` (odd) equally spaced samples in each of the stretches of ``durations`` (n,) [s],
    (n·k,) in stretch order: each stretch integrated on its own (a jump at its ends is never straddled)."""
    simpson = np.ones(k)
    simpson[1:-1:2], simpson[2:-1:2] = 4.0, 2.0
    return (durations[:, None] * simpson[None, :] / (3.0 * (k - 1))).ravel()
