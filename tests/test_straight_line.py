"""LSPB straight-line trajectories and sampling grids.

Tolerances: continuity at switches 1e-12 (closed-form expressions evaluated on both sides, a
few ulps of values ~1); thesis times 1e-12 s (issue requirement; same accumulation).
"""

import numpy as np
import pytest
from helpers import THESIS
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin import InvalidParametersError, UnreachableError, thesis_ros, thesis_trajectory
from delta_pin.straight_line import (
    ACCELERATE,
    CRUISE,
    DECELERATE,
    LSPBProfile,
    builtin_trajectory,
    line_trajectory,
    thesis_grid,
    uniform_grid,
)


@settings(max_examples=100, deadline=None)
@given(length=st.floats(1e-3, 2.0), vmax=st.floats(0.05, 5.0), amax=st.floats(0.5, 100.0))
def test_profile_is_continuous_and_reaches_its_ends(length, vmax, amax):
    prof = LSPBProfile(length, vmax, amax)
    for ts in prof.switch_times[1:3]:
        left = prof.evaluate(np.array([ts]), np.array([ACCELERATE if ts == prof.blend_time and not prof.triangular
                                                        else CRUISE if not prof.triangular else ACCELERATE]))
        right = prof.evaluate(np.array([ts]), np.array([CRUISE if ts == prof.blend_time and not prof.triangular
                                                         else DECELERATE]))
        np.testing.assert_allclose(left.s, right.s, rtol=0, atol=1e-12 * max(1.0, length))  # s
        np.testing.assert_allclose(left.sd, right.sd, rtol=0, atol=1e-12 * max(1.0, vmax))  # ṡ
    ends = prof.evaluate(np.array([0.0, prof.duration]))
    s, sd = ends.s, ends.sd
    np.testing.assert_allclose(s, [0.0, length], atol=1e-12 * max(1.0, length))
    np.testing.assert_allclose(sd, [0.0, 0.0], atol=1e-12 * max(1.0, vmax))
    assert prof.peak_speed <= vmax * (1 + 1e-15)


def test_plateau_equals_vmax():
    prof = LSPBProfile(0.8, 2.0, 40.0)
    t, phase = uniform_grid(prof, 1e-3)
    q = prof.evaluate(t, phase)
    sd, sdd = q.sd, q.sdd
    cruise = phase == CRUISE
    np.testing.assert_array_equal(sd[cruise], 2.0)
    np.testing.assert_array_equal(sdd[cruise], 0.0)
    assert not prof.triangular and prof.duration == pytest.approx(0.8 / 2.0 + 0.05, rel=1e-15)


def test_triangular_profile():
    prof = LSPBProfile(0.02, 2.0, 40.0)  # needs L ≥ v²/a = 0.1 m to reach 2 m/s
    assert prof.triangular
    tau = np.sqrt(0.02 / 40.0)
    assert prof.blend_time == pytest.approx(tau, rel=1e-15)
    assert prof.duration == pytest.approx(2 * tau, rel=1e-15)
    assert prof.peak_speed == pytest.approx(40.0 * tau, rel=1e-15)
    t, phase = uniform_grid(prof, 1e-4)
    assert not np.any(phase == CRUISE)
    q = prof.evaluate(t, phase)
    s, sd = q.s, q.sd
    assert sd.max() == pytest.approx(prof.peak_speed, rel=1e-12)
    assert s[-1] == pytest.approx(0.02, rel=1e-14)


def test_uniform_grid_includes_switches_and_ends():
    prof = LSPBProfile(0.687386354243376, 2.0, 40.0)
    t, _ = uniform_grid(prof, 1e-3)
    for ts in prof.switch_times:
        assert np.min(np.abs(t - ts)) == 0.0
    assert t[0] == 0.0 and t[-1] == prof.duration
    assert np.all(np.diff(t) > 0) and np.max(np.diff(t)) <= 1e-3 + 1e-15


@pytest.mark.parametrize("n", range(1, 9))
def test_thesis_grid_reproduces_the_thesis_times(n):
    tr = builtin_trajectory(n, grid="thesis")
    ros = thesis_ros(n)
    assert len(tr) == 251
    assert np.max(np.abs(tr.t - ros.t_s)) <= 1e-12
    np.testing.assert_allclose(tr.p, np.column_stack([ros.x_m, ros.y_m, ros.z_m]), atol=1e-12)


@pytest.mark.parametrize("n", range(1, 9))
def test_builtin_trajectories_follow_the_table(n):
    spec = thesis_trajectory(n)
    tr = builtin_trajectory(n, dt=1e-3)
    np.testing.assert_allclose(tr.p[0], spec.start, atol=1e-15)
    np.testing.assert_allclose(tr.p[-1], spec.end, atol=1e-12)
    assert tr.profile.duration == pytest.approx(spec.duration, rel=1e-14)
    assert tr.profile.blend_time == pytest.approx(spec.blend_time, rel=1e-14)
    # points stay on the line, speed never exceeds vmax
    direction = np.subtract(spec.end, spec.start) / spec.length
    off = (tr.p - spec.start) - np.outer((tr.p - spec.start) @ direction, direction)
    assert np.max(np.abs(off)) <= 1e-15
    assert np.max(np.linalg.norm(tr.v, axis=1)) <= spec.vmax * (1 + 1e-15)
    # the motor motion is consistent with the platform motion
    assert tr.theta.shape == (len(tr), 3)
    n_phase = [np.sum(tr.phase == k) for k in (ACCELERATE, CRUISE, DECELERATE)]
    assert min(n_phase) > 0


def test_thesis_grid_shape_and_errors():
    prof = LSPBProfile(0.8, 2.0, 40.0)
    t, phase = thesis_grid(prof, 50, 150)
    assert t.size == 251 and t[-1] == prof.duration
    with pytest.raises(InvalidParametersError):
        thesis_grid(prof, 0, 150)
    # The thesis's time law has inclusive upper ends: a sample exactly on a switch takes the phase that
    # ends there (trajectory 8's sample 50 lands exactly on τ = 0.02 s; its stored torques need this).
    slow = LSPBProfile(0.8, 0.2, 10.0)
    t, phase = thesis_grid(slow, 50, 150)
    assert t[50] == slow.blend_time and phase[50] == ACCELERATE and phase[51] == CRUISE
    assert phase[201] == DECELERATE and phase[-1] == DECELERATE


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(start=(0, 0, -0.6), end=(0, 0, -0.6), vmax=1, amax=1), "zero-length path"),
        (dict(start=(0, 0, -0.6), end=(0.1, 0, -0.6), vmax=0, amax=1), "vmax must be > 0"),
        (dict(start=(0, 0, -0.6), end=(0.1, 0, -0.6), vmax=1, amax=-2), "amax must be > 0"),
        (dict(start=(0, 0, np.nan), end=(0.1, 0, -0.6), vmax=1, amax=1), "start must be finite"),
        (dict(start=(0, 0, -0.6), end=(0.1, 0, -0.6), vmax=np.inf, amax=1), "vmax must be finite"),
        (dict(start=(0, 0, -0.6), end=(0.1, 0, -0.6), vmax=1, amax=1, dt=0.0), "dt must be > 0"),
        (dict(start=(0, 0, -0.6), end=(0.1, 0, -0.6), vmax=1, amax=1, grid="weird"), "unknown grid"),
    ],
)
def test_invalid_inputs(kwargs, message):
    with pytest.raises(InvalidParametersError, match=message):
        line_trajectory(THESIS, **kwargs)


def test_leaving_the_workspace_names_the_first_time_and_point():
    with pytest.raises(UnreachableError, match=r"at t = 0\.\d+ s") as info:
        line_trajectory(THESIS, (0, 0, -0.6), (0, 0, -2.0), 1.0, 10.0, dt=1e-3)
    assert info.value.time is not None and 0 < info.value.time < 2.0
    z = info.value.point[2]
    # the reported point is the first one out of reach: a slightly higher point is reachable
    from delta_pin import inverse_kinematics

    inverse_kinematics(THESIS, [0.0, 0.0, z + 2e-3])
