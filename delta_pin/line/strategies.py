"""The assignment strategies: which known product an idle robot takes.

Whenever something changes (a product becomes known, a robot is back at its place, a failed pick releases a
product), each idle robot in turn, upstream first, may take one of the products it can still reach: those whose
latest launch D (the last instant it may leave its place and still meet the product inside its pick window) is
not past, launching at max(now, E), E the earliest launch (the product known and far enough downstream). A product
nobody takes before its last robot's D passes is **missed**.

* ``first-come`` — the first robot that can reach a product in time takes it: the idle robot takes, of those it
  can reach, the one with the earliest D (the most downstream). Upstream robots are offered first, so at low load
  the first robot does most of the work.
* ``share`` — each robot takes a given fraction (``share``), as cell controllers configure: each product is given
  an owner when it becomes known, by smooth weighted round robin over the fractions (credits += shares; the
  largest credit owns it and pays 1). A robot takes, earliest D first, its own products and those of an upstream
  owner that cannot reach them any more (busy past their D, or they are past it): what an owner lets pass goes on
  downstream, never back.
* ``look-ahead`` — the idle robot first plays first-come forward over every known product (each robot from when it
  is free, one mean cycle of its table per product it would take). While that loses none, it follows the share
  rule (spreading the load keeps upstream robots free for what comes next); when some would be lost — the line is
  overloaded and products will be missed whatever it does — it takes, of those it can reach, the one with the
  shortest cycle from the duration table (where the pick falls nearest its place: the most picks per second). Share
  misses less at moderate load, the shortest cycle more at overload; this takes each where it is better.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np


class LineState(Protocol):
    """What a strategy reads of the simulation (:mod:`delta_pin.line.simulate`)."""

    earliest: np.ndarray  # E [s], (products, robots)
    latest: np.ndarray    # D [s], (products, robots)
    owner: np.ndarray     # the share owner of each product, (products,)
    free_at: list[float]  # when each robot is back at its place [s] (≤ now: idle)
    mean_cycle: list[float]  # each robot's mean table cycle [s]

    def cycle_now(self, robot: int, product: int, now: float) -> float:
        """The cycle [s] ``robot`` would have leaving now for ``product``."""


def _by_latest(state: LineState, candidates: Sequence[int], robot: int) -> list[int]:
    return sorted(candidates, key=lambda p: (state.latest[p, robot], p))


def first_come(state: LineState, robot: int, now: float, candidates: Sequence[int],
               pending: Sequence[int]) -> int | None:
    """The candidate with the earliest D."""
    return _by_latest(state, candidates, robot)[0] if candidates else None


def share(state: LineState, robot: int, now: float, candidates: Sequence[int], pending: Sequence[int]) -> int | None:
    """The earliest-D candidate that is the robot's own or let pass by an upstream owner (module doc)."""
    for p in _by_latest(state, candidates, robot):
        owner = int(state.owner[p])
        if owner == robot:
            return p
        if owner < robot and max(now, state.free_at[owner], state.earliest[p, owner]) > state.latest[p, owner]:
            return p
    return None


def _predicted_losses(state: LineState, now: float, pending: Sequence[int]) -> int:
    """How many pending products first-come played forward would lose: every robot from when it is free, one mean
    cycle per product it takes, the products in order of their last robot's D."""
    m = state.latest.shape[1]
    avail = [max(now, state.free_at[k]) for k in range(m)]
    lost = 0
    for q in sorted(pending, key=lambda q: (state.latest[q, -1], q)):
        for k in range(m):
            start = max(avail[k], state.earliest[q, k])
            if start <= state.latest[q, k]:
                avail[k] = start + state.mean_cycle[k]
                break
        else:
            lost += 1
    return lost


def look_ahead(state: LineState, robot: int, now: float, candidates: Sequence[int],
               pending: Sequence[int]) -> int | None:
    """The share rule while first-come played forward loses no known product, else the shortest cycle (module
    doc)."""
    if not candidates:
        return None
    if _predicted_losses(state, now, pending) == 0:
        return share(state, robot, now, candidates, pending)
    return min(candidates, key=lambda p: (state.cycle_now(robot, p, now), p))


#: Strategy name → the function an idle robot asks (robot, now, reachable candidates, every pending product).
CHOOSERS = {"first-come": first_come, "share": share, "look-ahead": look_ahead}

