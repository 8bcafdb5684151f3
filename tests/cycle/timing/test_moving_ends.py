"""Moving ends: the boundary speeds checked, and the constant-speed law of a grip stretch."""

import pytest

from delta_pin.cycle.timing.moving_ends import check_ends, constant_speed_law
from delta_pin.errors import InvalidParametersError


def test_ends_are_two_finite_speeds_at_least_zero():
    assert check_ends((0.0, 0.5)) == (0.0, 0.5)
    for bad in ((-0.1, 0.0), (0.0, float("inf")), (1.0,), "ab"):
        with pytest.raises(InvalidParametersError, match="ends"):
            check_ends(bad)


def test_a_constant_speed_law_covers_its_length_at_that_speed():
    law = constant_speed_law(0.03, 0.6)
    assert law.duration == pytest.approx(0.05, rel=1e-15)  # L/U: 2h/(√x₀ + √x₁) with x = U²
    q = law.at([0.0, 0.025, law.duration])
    assert q.s.tolist() == pytest.approx([0.0, 0.015, 0.03], abs=1e-15)
    assert q.sdd.tolist() == [0.0, 0.0, 0.0]
