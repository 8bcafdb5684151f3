"""The product stream: when each product is put on the belt and where across it, drawn from a seeded NumPy
``Generator`` (the same seed, the same stream).

Poisson arrivals have independent exponential gaps of mean 60/rate [s]; regular ones are 60/rate apart, the first
at 0. Lateral offsets are uniform over the belt's width or the given ones in turn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .description import Stream


@dataclass(frozen=True, eq=False)
class Products:
    """A stream of products (read-only arrays, one entry per product, in arrival order).

    Attributes:
        arrival: the time each is put on the belt at s = 0 [s], (N,), non-decreasing.
        lateral: its offset from the belt's centre line [m], (N,).
    """

    arrival: np.ndarray
    lateral: np.ndarray

    def __post_init__(self) -> None:
        for name in ("arrival", "lateral"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return len(self.arrival)

    def position(self, index: int | np.ndarray, t: float | np.ndarray, speed: float) -> np.ndarray:
        """Where product(s) ``index`` are along the line at time ``t`` [s] on a belt at ``speed`` [m/s]: s [m]."""
        return np.asarray(speed * (np.asarray(t, dtype=float) - self.arrival[index]))


def product_stream(stream: Stream, width: float, rng: np.random.Generator | None = None) -> Products:
    """The products of ``stream`` on a belt ``width`` [m] wide (``rng``: default one seeded with the stream's seed).

    The first Poisson arrival is one exponential gap after 0, so the mean rate holds from t = 0.
    """
    rng = np.random.default_rng(stream.seed) if rng is None else rng
    n, gap = stream.count, 60.0 / stream.rate_per_min
    regular = stream.arrivals == "regular"
    arrival = gap * np.arange(n, dtype=float) if regular else np.cumsum(rng.exponential(gap, n))
    if stream.lateral == "uniform":
        lateral = rng.uniform(-width / 2, width / 2, n)
    else:
        given = np.asarray(stream.lateral_positions, dtype=float)
        lateral = given[np.arange(n) % len(given)]
    return Products(arrival, lateral)
