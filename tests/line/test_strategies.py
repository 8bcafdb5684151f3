"""The strategies on hand-made states: who takes what."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from delta_pin.line.strategies import first_come, look_ahead, share


@dataclass
class _State:
    earliest: np.ndarray
    latest: np.ndarray
    owner: np.ndarray
    free_at: list[float]
    mean_cycle: list[float]
    cycles: dict[tuple[int, int], float] = field(default_factory=dict)

    def cycle_now(self, robot: int, product: int, now: float) -> float:
        return self.cycles.get((robot, product), 0.5)


def _state(latest: list[list[float]], owner: list[int], free_at: list[float]) -> _State:
    d = np.array(latest, dtype=float)
    return _State(d - 1.0, d, np.array(owner), free_at, [0.5] * d.shape[1])


def test_first_come_takes_the_earliest_deadline() -> None:
    s = _state([[3.0, 5.0], [2.0, 4.0], [4.0, 6.0]], [0, 1, 0], [0.0, 0.0])
    assert first_come(s, 0, 1.5, [0, 1, 2], [0, 1, 2]) == 1
    assert first_come(s, 0, 1.5, [], [0]) is None


def test_share_takes_own_and_let_pass_products_only() -> None:
    s = _state([[3.0, 5.0], [2.0, 4.0]], [1, 0], [0.0, 9.0])
    assert share(s, 0, 1.5, [0, 1], [0, 1]) == 1  # its own
    assert share(s, 0, 1.5, [0], [0, 1]) is None  # robot 1 owns product 0 and can still reach it
    s = _state([[3.0, 5.0], [2.0, 4.0]], [0, 0], [9.0, 0.0])
    assert share(s, 1, 1.5, [0, 1], [0, 1]) == 1  # robot 0 busy past their deadlines: let pass, earliest first


def test_look_ahead_shares_until_overloaded_then_shortest_cycle() -> None:
    # two products, both robots free: first-come played forward loses none → the share rule (its own product)
    s = _state([[3.0, 5.0], [3.1, 5.1]], [1, 0], [0.0, 0.0])
    s.cycles = {(0, 0): 0.3, (0, 1): 0.6}
    assert look_ahead(s, 0, 2.5, [0, 1], [0, 1]) == 1
    # robot 1 busy for long and three products due within one cycle of robot 0: some will be lost → shortest cycle
    s = _state([[3.0, 3.2], [3.05, 3.25], [3.1, 3.3]], [1, 0, 1], [0.0, 50.0])
    s.cycles = {(0, 0): 0.6, (0, 1): 0.5, (0, 2): 0.3}
    assert look_ahead(s, 0, 2.5, [0, 1, 2], [0, 1, 2]) == 2
