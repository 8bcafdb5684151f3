"""What a line run gives: throughput, missed and failed fractions, per-robot picks, utilization and waiting, the
binding robot, every pick attempt and the event log; and the closed form the one-robot check holds it to.

Rates are over the run, from t = 0 to its last event [s]: throughput = 60·picks/horizon picks/min, the arrival rate
60·products/horizon. A robot's utilization is the time it moves (leaving its place to being back) over the horizon;
its idle time, the time it spent at its place without a product in reach; a product's wait, the time from when it is
known to its pick; its highest rate, 60/the shortest cycle of its table
(:attr:`~delta_pin.line.durations.DurationTable.min_cycle`). The **binding robot** is the most utilized one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .camera import Detections
    from .description import Line
    from .durations import DurationTable
    from .stream import Products

#: The event log's events, in the code order of :attr:`LineResult.events`.
EVENTS = ("arrive", "detect", "intercept", "pick", "fail", "place", "miss")


@dataclass(frozen=True)
class PickRecord:
    """One pick attempt: robot and product (0-based); the robot leaves its place at ``launch``, meets the product
    at ``pick`` and is back at a place at ``place`` [s]; where the gripper went (lateral û, y_k of the line frame)
    and where the product was (u, y) [m]; the position error |e| [m]; whether it picked; the robot's place points
    it left from and went to (0-based indices into its places)."""

    robot: int
    product: int
    launch: float
    pick: float
    place: float
    gripper_u: float
    gripper_y: float
    product_u: float
    product_y: float
    error: float
    success: bool
    place_from: int = 0
    place_to: int = 0


@dataclass(frozen=True)
class RobotSummary:
    """One robot's share of a run: picks and failed picks, utilization [1], idle time [s], highest rate [1/min],
    the products put at each of its place points."""

    picks: int
    failed: int
    utilization: float
    idle_s: float
    highest_rate_per_min: float
    placed: tuple[int, ...] = (0,)

    def as_dict(self) -> dict[str, Any]:
        return {"picks": self.picks, "failed": self.failed, "utilization": self.utilization,
                "idle_s": self.idle_s, "highest_rate_per_min": self.highest_rate_per_min,
                "placed": list(self.placed)}


@dataclass(frozen=True, eq=False)
class LineResult:
    """A line run (module doc).

    Attributes:
        strategy: the strategy; products: how many; picked, missed: products picked, and never picked; failed: failed
            pick attempts; horizon_s: the run's length [s]; robots: one :class:`RobotSummary` each;
            attempts: every pick attempt, in the order they were planned; events: the log (M, 5) of (time [s],
            product, robot (−1: none), event code (:data:`EVENTS`), the product's position along the line [m]);
            picked_by: the robot that picked each product (−1: missed), (N,); arrival, lateral: each product's
            arrival [s] and lateral offset [m], (N,); arrival_rate_per_min: over the run;
            mean_wait_s: a picked product's mean wait from known to picked [s]; elapsed_s: the simulation's wall time.
    """

    strategy: str
    products: int
    picked: int
    missed: int
    failed: int
    horizon_s: float
    robots: tuple[RobotSummary, ...]
    attempts: tuple[PickRecord, ...] = field(repr=False)
    events: np.ndarray = field(repr=False)
    picked_by: np.ndarray = field(repr=False)
    arrival: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    lateral: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    arrival_rate_per_min: float = 0.0
    mean_wait_s: float = 0.0
    elapsed_s: float = 0.0

    @classmethod
    def make(cls, line: Line, strategy: str, tables: Sequence[DurationTable], products: Products,
             detections: Detections, picks: Sequence[PickRecord], picked_by: np.ndarray,
             log: Sequence[tuple[float, int, int, int, float]], busy: np.ndarray, elapsed: float) -> LineResult:
        events = np.array(log, dtype=float).reshape(-1, 5)
        horizon = float(events[:, 0].max()) if len(events) else 0.0
        horizon = max(horizon, 1e-12)
        robots = []
        for k, table in enumerate(tables):
            mine = [p for p in picks if p.robot == k]
            placed = tuple(sum(p.success and p.place_to == b for p in mine) for b in range(table.places))
            robots.append(RobotSummary(sum(p.success for p in mine), sum(not p.success for p in mine),
                                       float(busy[k] / horizon), float(horizon - busy[k]), 60.0 / table.min_cycle,
                                       placed))
        n = len(products)
        picked = int(np.sum(picked_by >= 0))
        waits = [p.pick - float(detections.known_time[p.product]) for p in picks if p.success]
        return cls(strategy, n, picked, n - picked, sum(not p.success for p in picks), horizon, tuple(robots),
                   tuple(picks), events, np.asarray(picked_by), products.arrival, products.lateral,
                   60.0 * n / horizon,
                   float(np.mean(waits)) if waits else 0.0, elapsed)

    @property
    def throughput_per_min(self) -> float:
        """Picks per minute over the run."""
        return 60.0 * self.picked / self.horizon_s

    @property
    def missed_fraction(self) -> float:
        """Products never picked / products."""
        return self.missed / self.products

    @property
    def failed_fraction(self) -> float:
        """Failed pick attempts / products."""
        return self.failed / self.products

    @property
    def binding_robot(self) -> int:
        """The most utilized robot (0-based)."""
        return int(np.argmax([r.utilization for r in self.robots]))

    @property
    def products_per_second(self) -> float:
        """Simulated products per second of wall time (the simulation's speed)."""
        return self.products / self.elapsed_s if self.elapsed_s > 0 else math.inf

    def summary(self) -> dict[str, Any]:
        """The run as ``delta-pin line --json`` prints it (SI; robots 1-based as in messages)."""
        return {
            "strategy": self.strategy,
            "products": self.products,
            "picked": self.picked,
            "missed": self.missed,
            "failed_picks": self.failed,
            "horizon_s": self.horizon_s,
            "arrival_rate_per_min": self.arrival_rate_per_min,
            "throughput_per_min": self.throughput_per_min,
            "missed_fraction": self.missed_fraction,
            "failed_fraction": self.failed_fraction,
            "mean_wait_s": self.mean_wait_s,
            "binding_robot": self.binding_robot + 1,
            "robots": [dict(robot=k + 1, **r.as_dict()) for k, r in enumerate(self.robots)],
        }


def one_robot_missed_fraction(cycle_s: float, window_s: float, gap_s: float) -> float:
    """The long-run missed fraction of one robot with a fixed cycle C = ``cycle_s`` [s] taking, first-come, a
    regular stream ``gap_s`` [s] apart whose launch window (the time a product stays reachable) is τ = ``window_s``
    [s]: 0 when Δ ≥ C; else, while τ ≥ Δ (a product is always in reach when the robot is free), the robot never
    waits and picks one per cycle, 1 − Δ/C; with τ < Δ the robot launches at phases φ ∈ [0, τ] of the stream, the
    next φ' = (φ + C) mod Δ if it is ≤ τ (launch at once) else 0 (wait for the next product): the fraction missed is
    1 − (picks per period)/(products per period) of that map's cycle from φ = 0, found exactly by iterating it."""
    if gap_s >= cycle_s:
        return 0.0
    if window_s >= gap_s:
        return 1.0 - gap_s / cycle_s
    phase, t, picks = 0.0, 0.0, 0
    for _ in range(100_000):
        picks += 1
        nxt = (phase + cycle_s) % gap_s
        if nxt <= window_s + 1e-12:
            t += cycle_s
            phase = nxt
        else:
            t += cycle_s + (gap_s - nxt)
            phase = 0.0
            return 1.0 - picks * gap_s / t
    return 1.0 - picks * gap_s / t
