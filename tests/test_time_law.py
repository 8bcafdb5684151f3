"""The time-law protocol: the three laws honour it, and their samples integrate what they should."""

import numpy as np
import pytest

from delta_pin.cycle.grid_laws import TimeLaw
from delta_pin.cycle.timing.moving_ends import constant_speed_law
from delta_pin.errors import InvalidParametersError
from delta_pin.straight_line import ACCELERATE, CRUISE, LSPBProfile
from delta_pin.time_law import LawSamples, PathTimeLaw, check_per_interval, simpson_weights


def test_every_law_is_a_path_time_law():
    grid = TimeLaw.constant([0.0, 0.1, 0.2], [0.0, 0.5, 0.0])
    for law in (LSPBProfile(0.3, 1.0, 10.0), grid, constant_speed_law(0.02, 0.5)):
        assert isinstance(law, PathTimeLaw)
        samples = law.sample(5)
        assert isinstance(samples, LawSamples) and isinstance(law.at([0.0, law.duration]), LawSamples)
        # Simpson weights per stretch add up to the duration (to rounding: a sum of 3·(k−1) terms a stretch)
        assert samples.weights is not None and samples.weights.sum() == pytest.approx(law.duration, rel=1e-14)


@pytest.mark.parametrize("profile", [LSPBProfile(0.8, 2.0, 40.0), LSPBProfile(0.02, 2.0, 40.0)],
                         ids=["trapezoid", "triangle"])
def test_an_lspb_profile_samples_its_phases(profile):
    """ṡ is piecewise linear in time, so Simpson per phase integrates it exactly: ∫ṡ dt = L (to rounding)."""
    q = profile.sample(7)
    assert q.weights is not None
    assert q.weights @ q.sd == pytest.approx(profile.length, rel=1e-13)
    assert q.t[0] == 0.0 and q.t[-1] == profile.duration and np.all(np.diff(q.t) >= 0.0)
    # every phase's end is sampled in its own formula: the blend's end keeps s̈ = a_max
    assert q.sdd[6] == profile.amax


def test_an_lspb_profile_takes_a_side_at_a_switch():
    profile = LSPBProfile(0.8, 2.0, 40.0)
    tau = np.array([profile.blend_time])
    left, right = profile.at(tau, "left"), profile.at(tau, "right")
    assert profile.phase(tau, "left")[0] == ACCELERATE and profile.phase(tau)[0] == CRUISE
    assert (left.sdd[0], right.sdd[0]) == (profile.amax, 0.0)
    assert left.s[0] == pytest.approx(right.s[0], abs=1e-15)  # s and ṡ continuous: one value to rounding
    assert (profile.start_speed, profile.end_speed) == (0.0, 0.0)


def test_a_moving_end_law_reports_its_end_speeds():
    """A grip stretch moves at the belt's speed all along: it starts and ends moving."""
    law = constant_speed_law(0.025, 0.5)
    assert (law.start_speed, law.end_speed, law.length) == (0.5, 0.5, 0.025)
    assert law.duration == pytest.approx(0.025 / 0.5, rel=1e-15)
    np.testing.assert_array_equal(law.at([0.0, 0.01, law.duration]).sd, 0.5)


def test_simpson_needs_an_odd_count_of_at_least_three():
    for bad in (1, 2, 4):
        with pytest.raises(InvalidParametersError, match="per_interval"):
            check_per_interval(bad)
    np.testing.assert_array_equal(simpson_weights(np.array([6.0]), 3), [1.0, 4.0, 1.0])
