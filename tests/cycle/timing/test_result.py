"""Every timing backend returns a Timing: the law, the grid it was planned on, the limits, margins and rounds."""

import numpy as np
from helpers import THESIS

from delta_pin.cycle.coefficients import path_dynamics
from delta_pin.cycle.path import pick_place_path
from delta_pin.cycle.timing.constraints import Limits
from delta_pin.cycle.timing.energy import kappa_timing
from delta_pin.cycle.timing.phase_plane import minimum_time
from delta_pin.cycle.timing.result import Timing
from delta_pin.motor import MotorParams

MOTOR = MotorParams.example()


def test_the_backends_share_one_signature_and_result():
    robot = MOTOR.apply_to(THESIS)
    dyn = path_dynamics(robot, pick_place_path([-0.1, 0.0, -0.6], [0.1, 0.0, -0.6]), 80)
    limits = Limits.from_motor(MOTOR)
    fastest = minimum_time(dyn, limits)
    slower = kappa_timing(dyn, limits, 0.5)
    for res in (fastest, slower):
        assert isinstance(res, Timing)
        assert res.dyn is dyn and res.limits is limits and res.margins.shape == dyn.s.shape and res.rounds >= 1
        assert res.duration == res.law.duration
    # the trade-off is slower than the minimum time (its κ < 1 weighs effort too)
    assert slower.duration > fastest.duration * (1.0 + 1e-3)
    assert np.all(res.margins >= limits.margin)
