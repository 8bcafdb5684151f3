"""The LSPB baseline behind the backends' signature: the fastest trapezoidal profile of a straight segment.

| check | tolerance | reason |
|---|---|---|
| the fastest profile sits on the envelope | usage in [1 − 2e-2, 1] | 12 halvings of log a over 1–2000 m/s²: ~0.2 % |
| 10 % more acceleration leaves the envelope | usage > 1 | far above the bisection's resolution |
"""

import numpy as np
import pytest
from helpers import HELD_OUT_ROBOTS, sized_motor

from delta_pin import InvalidParametersError
from delta_pin.cycle.coefficients import path_dynamics
from delta_pin.cycle.path import cycle_legs, pick_place_path
from delta_pin.cycle.timing.constraints import Limits
from delta_pin.cycle.timing.lspb import LSPBTiming, fastest_lspb, lspb_usage
from delta_pin.cycle.timing.result import Timing
from delta_pin.straight_line import LSPBProfile

HELD = HELD_OUT_ROBOTS[0]  # not the thesis's: the IRB 360-sized robot, its cycle and a motor sized for it
MOTOR = sized_motor(HELD)
TASK = HELD.task()


@pytest.fixture(scope="module")
def robot():
    return MOTOR.apply_to(HELD.params)


def corner_across():
    legs, _ = cycle_legs(TASK.pick, TASK.place, TASK.height, "corner")
    return legs[1][1]  # the straight move across


def test_a_segment_is_timed_like_every_backend(robot):
    limits = Limits.from_motor(MOTOR, margin=0.0)
    dyn = path_dynamics(robot, corner_across(), 5)
    res = fastest_lspb(dyn, limits, speeds=6, bisections=12, refinements=3)
    assert isinstance(res, LSPBTiming) and isinstance(res, Timing)
    assert res.dyn is dyn and res.limits is limits and res.rounds == 1 and np.all(res.margins == 0.0)
    assert isinstance(res.law, LSPBProfile) and res.duration == res.law.duration
    assert res.law.length == pytest.approx(dyn.path.length, rel=1e-12)
    np.testing.assert_array_equal(res.start, dyn.path.start)
    np.testing.assert_array_equal(res.end, dyn.path.end)
    # on the envelope, and past it with a little more acceleration
    assert 1.0 - 2e-2 <= res.usage <= 1.0
    assert res.usage == lspb_usage(robot, limits, res.start, res.end, res.law.vmax, res.law.amax, dyn.mass_model)
    assert lspb_usage(robot, limits, res.start, res.end, res.law.vmax, 1.1 * res.law.amax, dyn.mass_model) > 1.0


def test_a_curved_path_is_refused(robot):
    dyn = path_dynamics(robot, pick_place_path(TASK.pick, TASK.place, TASK.height), 5)
    with pytest.raises(InvalidParametersError, match="straight segment"):
        fastest_lspb(dyn, Limits.from_motor(MOTOR))
