"""The closed form of one robot's missed fraction and the result's figures."""

from __future__ import annotations

import pytest

from delta_pin.line.results import one_robot_missed_fraction


def test_closed_form_cases() -> None:
    assert one_robot_missed_fraction(0.4, 1.0, 0.5) == 0.0  # gaps longer than the cycle
    assert one_robot_missed_fraction(0.5, 1.0, 0.2) == pytest.approx(1 - 0.2 / 0.5, abs=1e-15)  # never waits
    # τ = 0.1 < Δ = 0.3, C = 0.5: from φ = 0, φ' = 0.5 mod 0.3 = 0.2 > τ → wait 0.1: one pick per 0.6 s, 2 products
    assert one_robot_missed_fraction(0.5, 0.1, 0.3) == pytest.approx(0.5, abs=1e-12)
    # C = 0.63, Δ = 0.3, τ = 0.1: φ' = 0.03, 0.06, 0.09 ≤ τ (go at once), then 0.12 > τ → wait 0.18:
    # 4 picks in 4·0.63 + 0.18 = 2.7 s = 9 products
    assert one_robot_missed_fraction(0.63, 0.1, 0.3) == pytest.approx(1 - 4 / 9, abs=1e-12)
