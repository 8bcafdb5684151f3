"""Forward-dynamics replay of computed torques.

Bounds: end error ≤ 1e-6 m (issue target; observed ~1e-11 m on the fast trajectories); closure
violation ≤ 1e-9 m (Baumgarte-stabilized, exact initial state, RK4 with 1 ms steps).
"""

import numpy as np
import pytest
from helpers import THESIS

from delta_pin import DeltaPinError, builtin_trajectory
from delta_pin.description import MASS_MODELS
from delta_pin.sim.replay import DEFAULT_ARMATURE, replay, step_grid


@pytest.fixture(scope="module")
def fast():
    return builtin_trajectory(1)


@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_replay_tracks_the_plan(fast, mass_model):
    rp = replay(THESIS, fast, mass_model)
    assert rp.end_error <= 1e-6 and rp.max_error <= 1e-6
    assert rp.constraint_violation.max() <= 1e-9
    assert rp.t[-1] == pytest.approx(fast.profile.duration, rel=1e-15)
    np.testing.assert_allclose(rp.theta, rp.theta_ref, atol=1e-6)
    # the regularization is only used where bodies are massless, and it is small
    assert rp.armature == (0.0 if mass_model == "distributed" else DEFAULT_ARMATURE)
    assert rp.armature_torque_effect <= 1e-3


def test_wrong_torques_are_detected(fast):
    """A replay is a real check: torques computed for a 10 g heavier payload drive the platform off the path."""
    off = replay(THESIS, fast, "distributed", torque_params=THESIS.replace(payload=0.01))
    assert off.end_error > 1e-5


def test_massless_bodies_without_armature_fail_loudly(fast):
    with pytest.raises(DeltaPinError, match="massless bodies need a positive armature"):
        replay(THESIS, fast, "lumped", armature=0.0)


def test_steps_are_aligned_to_the_switches(fast):
    grid = step_grid(fast, 1e-3)
    ends = np.concatenate([g[1] for g in grid])
    for ts in fast.profile.switch_times:
        assert np.min(np.abs(ends - ts)) == 0.0
    assert max(np.max(np.diff(g[1])) for g in grid) <= 1e-3 + 1e-15
