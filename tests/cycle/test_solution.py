"""A planned cycle's samples: the uniform ones every motion gives, with each leg's torques, and its quadrature."""

import numpy as np
import pytest
from helpers import THESIS

from delta_pin.cycle.planner import plan_cycle
from delta_pin.cycle.solution import QuadratureSamples
from delta_pin.cycle.task import CycleTask, SolverOptions
from delta_pin.dynamics.dispatch import torques
from delta_pin.motion import MotionSamples, sample
from delta_pin.motor import MotorParams

MOTOR = MotorParams.example()


@pytest.fixture(scope="module")
def cycle():
    return plan_cycle(THESIS, MOTOR, CycleTask([-0.1, 0.0, -0.6], [0.1, 0.0, -0.6], payload=0.5),
                      options=SolverOptions(n_points=80))


def test_a_cycle_samples_like_every_motion_with_its_torques(cycle):
    data = cycle.sample(2e-3)
    assert isinstance(data, MotionSamples) and data.tau is not None and data.tau.shape == (len(data), 3)
    # the leg starts are samples, each the next leg's (its robot: the segment)
    assert np.all(np.isin(cycle.starts, data.t)) and data.t[-1] == cycle.cycle_time
    np.testing.assert_array_equal(data.segment[np.isin(data.t, cycle.starts)], np.arange(len(cycle.legs)))
    # the same motion as motion.sample at those times (the legs' formulas from the right: equal to rounding)
    ref = sample(cycle, data.t)
    np.testing.assert_array_equal(ref.segment, data.segment)
    np.testing.assert_allclose(data.p, ref.p, rtol=0, atol=1e-12)
    # each sample's torque is its leg's robot's inverse dynamics (the payload rides the loaded leg only)
    for k, leg in enumerate(cycle.legs):
        on = data.segment == k
        motion = leg.motion(np.clip(data.t[on] - cycle.starts[k], 0.0, leg.duration))
        np.testing.assert_array_equal(data.tau[on], torques(leg.params, motion, "pinocchio", cycle.mass_model))


def test_the_quadrature_integrates_each_leg_on_its_own(cycle):
    """The metrics' samples: Σ weights is the cycle time (Simpson per interval, rounding only), the legs come in
    order, and a leg's weights sum to its duration, so a torque jump between legs is never straddled."""
    q = cycle.quadrature
    assert isinstance(q, QuadratureSamples) and q.tau.shape == q.theta_dot.shape == (len(q), 3)
    assert q.weights.sum() == pytest.approx(cycle.cycle_time, rel=1e-12)  # a sum of ~10³ positive terms
    assert np.all(np.diff(q.leg) >= 0) and set(q.leg.tolist()) == set(range(len(cycle.legs)))
    for k, leg in enumerate(cycle.legs):
        on = q.leg == k
        assert q.weights[on].sum() == pytest.approx(leg.duration, rel=1e-12)
        assert q.t[on][0] == pytest.approx(cycle.starts[k], abs=1e-15) and np.all(np.diff(q.t[on]) >= 0)
    # the metrics are these samples' figures
    np.testing.assert_array_equal(cycle.metrics.peak_torque_Nm, np.abs(q.tau).max(axis=0))
