"""The discrete-event simulation of a picking line: one clock, a heap of events.

Events, each at its time (ties in the order they were made): a product is **known** (its camera frame's detections
reach the robots, :mod:`delta_pin.line.camera`); a robot leaves its place for its **intercept** (the return leg
place → pick, planned on the product's tracked position); the **pick** (the grip starts: it succeeds when the
gripper is within the tolerance of the product, else it **fails** and the product is released at the grip's end to
go on downstream, to the other robots); the **place** (the robot is back and idle); a **miss** (the product passed
the last robot it could still meet); a **wake** of an idle robot when the next known product comes in its reach.
After every event the idle robots choose (:mod:`.strategies`), each among the products it can leave for now, and
leaves at once. A robot whose pick failed does not try that product again (it would plan the same pick).

A robot's cycle comes from its :class:`~delta_pin.line.durations.DurationTable`: leaving place a at t_L with the
product tracked at y₀ of its line frame, it meets it at y_k (the table's intercept from a) at t_L + T_ret(a, û, y_k)
and is at its next place b T_after(b, û, y_k) later (b by the station's ``place_order``; with one place a = b = 0);
û is the measured lateral offset, clipped to the belt for the table (the gripper goes to û itself). What a robot can
reach (its earliest and latest launch for each product) is that of the place it leaves from next, so it changes when
the robot goes to another place; a product is missed at the last instant any robot could have left for it from any
place. The picks inside the pick window are the ones planned: the window is shrunk by the encoder's resolution at
each end so a count's rounding cannot push a pick out of it.
"""

from __future__ import annotations

import heapq
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidParametersError
from .camera import Detections, detect
from .description import Line
from .durations import DurationTable
from .results import EVENTS, LineResult, PickRecord
from .strategies import CHOOSERS
from .stream import Products, product_stream

_KNOWN, _LAUNCH, _PICK, _RELEASE, _PLACE, _MISS, _WAKE = range(7)


@dataclass
class _State:
    """The simulation's mutable state (what the strategies read: :class:`~delta_pin.line.strategies.LineState`)."""

    earliest: np.ndarray
    latest: np.ndarray
    owner: np.ndarray
    free_at: list[float]
    mean_cycle: list[float]
    idle: list[bool]
    cycle_now: Callable[[int, int, float], float]
    pending: list[int] = field(default_factory=list)


def simulate_line(line: Line, tables: Sequence[DurationTable], products: Products | None = None,
             detections: Detections | None = None, strategy: str | None = None,
             progress: Callable[[int, int], None] | None = None) -> LineResult:
    """Run ``line`` with one duration table per robot (``tables``), on ``products`` (default: the line's seeded
    stream) seen as ``detections`` (default: the line's camera, noise from the same seed), with ``strategy``
    (default the line's).

    Raises:
        InvalidParametersError: not one table per robot, a table for another belt speed, an unknown strategy.
    """
    if not isinstance(line, Line):
        raise InvalidParametersError(f"line must be a Line, got {type(line).__name__}", "line", line)
    if not isinstance(tables, Sequence) or not all(isinstance(t, DurationTable) for t in tables):
        raise InvalidParametersError(f"tables must be a sequence of DurationTable (build_tables), got {tables!r}",
                                     "tables", tables)
    if len(tables) != len(line.robots):
        raise InvalidParametersError(f"simulate needs one duration table per robot: {len(line.robots)} robots, "
                                     f"{len(tables)} tables", "tables", len(tables))
    u_belt = line.belt.speed
    for t in tables:
        if abs(t.speed - u_belt) > 1e-12:
            raise InvalidParametersError(f"a duration table for {t.speed:g} m/s on a {u_belt:g} m/s belt", "tables",
                                         t.speed)
    strategy = line.simulation.strategy if strategy is None else strategy
    if strategy not in CHOOSERS:
        raise InvalidParametersError(f"strategy must be one of {', '.join(CHOOSERS)}, got {strategy!r}", "strategy",
                                     strategy)
    choose = CHOOSERS[strategy]
    rng = np.random.default_rng(line.stream.seed)
    if products is None:
        products = product_stream(line.stream, line.belt.width, rng)
    if detections is None:
        detections = detect(line.camera, products, u_belt, rng)
    started = _time.perf_counter()
    n, m = len(products), len(line.robots)
    cam, grip = line.camera, line.gripper
    res = cam.encoder_resolution
    s_rob = np.array([r.position for r in line.robots])
    half = line.belt.width / 2
    u_hat = np.clip(detections.lateral, -half, half)

    # E and D of every product, robot and place point, from the tracked (unrounded) position:
    # y(t) = ŝ_f + U·(t − t_f) − s_k; a robot's columns of E and D are those of the place it leaves from
    e_base = [np.empty((t.places, n)) for t in tables]
    d_base = [np.empty((t.places, n)) for t in tables]
    groups: dict[int, list[int]] = {}
    for k, t in enumerate(tables):
        groups.setdefault(id(t), []).append(k)
    for ks in groups.values():
        table = tables[ks[0]]
        for b in range(table.places):
            bounds = np.array([table.launch_range(float(u), res, b) for u in u_hat])
            for k in ks:
                base = detections.frame_time + (s_rob[k] - detections.position) / u_belt
                e_base[k][b] = np.maximum(base + bounds[:, 0] / u_belt, detections.known_time)
                d_base[k][b] = base + bounds[:, 1] / u_belt
    at = [0] * m  # the place point each robot leaves from next (each starts at its first)
    placed = [0] * m
    earliest = np.column_stack([e[0] for e in e_base])
    latest = np.column_stack([d[0] for d in d_base])
    reach_end = np.max([d.max(axis=0) for d in d_base], axis=0)  # the last launch any robot has from any place
    released = np.full(n, -np.inf)
    barred = np.zeros((n, m), dtype=bool)

    def move(k: int, b: int) -> None:
        """Robot k will leave from place point b next: its columns of E and D become that place's."""
        if b != at[k]:
            at[k] = b
            earliest[:, k] = np.where(barred[:, k], np.inf, np.maximum(e_base[k][b], released))
            latest[:, k] = d_base[k][b]

    def plan(k: int, p: int, now: float) -> tuple[float, float, int, float]:
        """(pick y [m], T_ret [s], the place point it goes to, T_after [s]) of robot k leaving now for p."""
        table, u = tables[k], float(u_hat[p])
        y_pick, t_ret = table.intercept(u, detections.tracked(p, now, u_belt, res) - s_rob[k], at[k])
        if table.places == 1:
            to = 0
        elif line.robots[k].place_order == "nearest":
            to = table.nearest_place(u, y_pick)
        else:
            to = placed[k] % table.places
        return y_pick, t_ret, to, table.after_time(u, y_pick, to)

    def cycle_now(k: int, p: int, now: float) -> float:
        """The cycle [s] robot k would have leaving now for product p (its table at the tracked intercept)."""
        _, t_ret, _, t_after = plan(k, p, now)
        return t_ret + t_after

    state = _State(earliest, latest, np.full(n, -1), [0.0] * m, [t.mean_cycle for t in tables], [True] * m,
                   cycle_now)
    shares = np.array(line.shares)
    credit = np.zeros(m)

    status = np.zeros(n, dtype=np.int8)  # 0 unknown, 1 pending, 2 assigned, 3 picked, 4 missed
    picked_by = np.full(n, -1)
    attempts = np.zeros(n, dtype=int)
    log: list[tuple[float, int, int, int, float]] = []
    picks: list[PickRecord] = []
    busy = np.zeros(m)
    heap: list[tuple[float, int, int, int, int]] = []
    seq = 0

    def push(t: float, kind: int, product: int, robot: int = -1) -> None:
        nonlocal seq
        heapq.heappush(heap, (t, seq, kind, product, robot))
        seq += 1

    def where(p: int, t: float) -> float:
        return float(u_belt * (t - products.arrival[p]))

    def record(t: float, p: int, robot: int, event: str) -> None:
        log.append((t, p, robot, EVENTS.index(event), where(p, t)))

    for p in range(n):
        record(float(products.arrival[p]), p, -1, "arrive")
        push(float(detections.known_time[p]), _KNOWN, p)

    def commit(k: int, p: int, now: float) -> None:
        t_launch = now  # a robot leaves as soon as it takes a product (it takes only those in reach now)
        y_pick, t_ret, to, t_after = plan(k, p, now)
        t_pick = t_launch + t_ret
        t_place = t_pick + t_after
        status[p] = 2
        state.idle[k] = False
        state.free_at[k] = t_place
        busy[k] += t_place - t_launch
        attempts[p] += 1
        true_y = where(p, t_pick) - s_rob[k]
        error = float(np.hypot(detections.lateral[p] - products.lateral[p], y_pick - true_y))
        picks.append(PickRecord(k, p, t_launch, t_pick, t_place, float(u_hat[p]), y_pick,
                                float(products.lateral[p]), true_y, error, error <= grip.tolerance, at[k], to))
        placed[k] += picks[-1].success  # a failed pick leaves its tray's slot for the next product
        move(k, to)
        push(t_launch, _LAUNCH, p, k)
        push(t_pick, _PICK, p, len(picks) - 1)
        push(t_place, _PLACE, p, k)

    wake = [np.inf] * m

    def dispatch(now: float) -> None:
        live = [p for p in state.pending if status[p] == 1 and np.max(latest[p]) >= now]
        for k in range(m):
            if not state.idle[k] or not live:
                continue
            candidates = [p for p in live if earliest[p, k] <= now <= latest[p, k]]
            p = choose(state, k, now, candidates, live)
            if p is not None:
                commit(k, p, now)
                live = [q for q in live if q != p]
        state.pending = live
        for k in range(m):  # an idle robot is woken when the next product comes in its reach
            if state.idle[k]:
                later = [earliest[p, k] for p in live if now < earliest[p, k] <= latest[p, k]]
                if later and min(later) < wake[k]:
                    wake[k] = min(later)
                    push(wake[k], _WAKE, -1, k)

    done = 0
    while heap:
        now, _, kind, p, who = heapq.heappop(heap)
        if kind == _KNOWN:
            record(now, p, -1, "detect")
            status[p] = 1
            credit += shares
            owner = int(np.argmax(credit))
            credit[owner] -= 1.0
            state.owner[p] = owner
            state.pending.append(p)
            push(float(reach_end[p]), _MISS, p)
            dispatch(now)
        elif kind == _LAUNCH:
            record(now, p, who, "intercept")
        elif kind == _PICK:
            rec = picks[who]
            if rec.success:
                status[p] = 3
                picked_by[p] = rec.robot
                record(now, p, rec.robot, "pick")
            else:
                record(now, p, rec.robot, "fail")
                push(now + grip.grip_time, _RELEASE, p, rec.robot)
        elif kind == _RELEASE:
            status[p] = 1
            released[p] = now
            barred[p, who] = True  # the robot that failed does not try again: it would plan the same pick
            earliest[p] = np.where(barred[p], np.inf, np.maximum(earliest[p], now))
            state.pending.append(p)
            push(max(now, float(reach_end[p])), _MISS, p)
            dispatch(now)
        elif kind == _PLACE:
            record(now, p, who, "place")
            state.idle[who] = True
            state.free_at[who] = now
            done += 1
            if progress is not None:
                progress(done, n)
            dispatch(now)
        elif kind == _WAKE:
            if wake[who] <= now:
                wake[who] = np.inf
            dispatch(now)
        elif kind == _MISS and status[p] == 1:
            status[p] = 4
            record(now, p, -1, "miss")
    elapsed = _time.perf_counter() - started
    missed = status != 3
    if np.any(status[missed] != 4):  # every product ends picked or counted missed
        raise AssertionError("a product neither picked nor missed at the end of the simulation")
    log.sort(key=lambda e: e[0])
    return LineResult.make(line, strategy, tables, products, detections, picks, picked_by, log, busy, elapsed)
