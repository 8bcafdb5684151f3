"""Closed-form kinematics: published numbers, round trips, Jacobians and joint rates.

Tolerances:

| check | tolerance | reason |
|---|---|---|
| worked examples, θ | 1e-6° | the reference README gives 6 decimals |
| FK(0, 0, 0) | 1e-10 m | the README gives 10 decimals |
| thesis θ columns | 1e-9 rad | issue requirement; same closed form, double precision |
| round trips | 1e-12 m / rad | a few ulps amplified by well-conditioned 3×3 maps |
| finite differences | see each test | O(h²) truncation plus O(ε/h²) rounding |
"""

import numpy as np
import pytest
from helpers import THESIS, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings

from delta_pin import (
    SingularConfigurationError,
    UnreachableError,
    elbow_positions,
    forward_kinematics,
    inverse_kinematics,
    jacobians,
    joint_motion,
    leg_axes,
    motor_velocity,
    passive_angles,
    thesis_ros,
)

WORKED = [
    ((0.0, 0.0, -0.600), (14.604011, 14.604011, 14.604011)),
    ((0.300, -0.150, -0.450), (51.707323, -8.777050, -14.354481)),
    ((-0.300, 0.0, -0.450), (-28.244415, 12.599801, 43.855798)),
]


@pytest.mark.parametrize("p, theta_deg", WORKED)
def test_worked_examples(p, theta_deg):
    theta = inverse_kinematics(THESIS, p)
    np.testing.assert_allclose(np.degrees(theta), theta_deg, atol=1e-6)
    np.testing.assert_allclose(forward_kinematics(THESIS, theta), p, atol=1e-12)


def test_fk_of_zero():
    np.testing.assert_allclose(forward_kinematics(THESIS, np.zeros(3)), (0.0, 0.0, -0.4074309757), atol=1e-10)


@pytest.mark.parametrize("n", range(1, 9))
def test_thesis_theta_columns(n):
    ros = thesis_ros(n)
    p = np.column_stack([ros.x_m, ros.y_m, ros.z_m])
    theta = inverse_kinematics(THESIS, p)
    expected = np.column_stack([ros.theta1_rad, ros.theta2_rad, ros.theta3_rad])
    assert np.max(np.abs(theta - expected)) <= 1e-9


def test_closure_holds_and_shapes():
    p = np.array([[0.1, 0.2, -0.7], [0.0, 0.0, -0.5]])
    theta = inverse_kinematics(THESIS, p)
    assert theta.shape == (2, 3)
    u, _ = leg_axes(THESIS)
    gaps = np.linalg.norm(p[:, None] + THESIS.RB * u - elbow_positions(THESIS, theta), axis=2)
    np.testing.assert_allclose(gaps, THESIS.L2, atol=1e-14)


@settings(max_examples=200, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_round_trips(params, theta):
    assume(well_conditioned(params, theta))
    p = forward_kinematics(params, theta)
    theta_out = inverse_kinematics(params, p)  # the elbow-out solution at p
    assert np.max(np.abs(forward_kinematics(params, theta_out) - p)) <= 1e-12  # FK∘IK
    assert np.max(np.abs(inverse_kinematics(params, forward_kinematics(params, theta_out)) - theta_out)) <= 1e-12


def test_elbow_out_branch():
    """Of the two IK solutions the elbow is the farther one from the central axis."""
    p = np.array([0.1, -0.1, -0.6])
    theta = inverse_kinematics(THESIS, p)
    u, _ = leg_axes(THESIS)
    c = p @ u.T + THESIS.RB - THESIS.RA
    # Other root of A cos θ + B sin θ = C: reflect θ about atan2(B, A).
    phi0 = np.arctan2(2 * THESIS.L1 * p[2], -2 * THESIS.L1 * c)
    other = 2 * phi0 - theta
    for t in (theta, other):  # both close the loop …
        gaps = np.linalg.norm(p + THESIS.RB * u - elbow_positions(THESIS, t), axis=1)
        np.testing.assert_allclose(gaps, THESIS.L2, atol=1e-12)
    assert np.all(np.cos(theta) > np.cos(other))  # … and ours puts the elbow farther out


def test_unreachable_names_point_and_leg():
    with pytest.raises(UnreachableError, match=r"\(0, 0, -2\) m .* leg 1") as info:
        inverse_kinematics(THESIS, [[0.0, 0.0, -0.6], [0.0, 0.0, -2.0]])
    assert info.value.index == 1 and info.value.leg == 1
    np.testing.assert_array_equal(info.value.point, [0.0, 0.0, -2.0])
    with pytest.raises(UnreachableError, match="t = 0.5 s"):
        inverse_kinematics(THESIS, [[0.0, 0.0, -0.6], [0.0, 0.0, -2.0]], times=[0.0, 0.5])
    with pytest.raises(UnreachableError, match="non-finite"):
        inverse_kinematics(THESIS, [0.0, np.nan, -0.6])
    with pytest.raises(UnreachableError, match="do not meet"):
        # forearms shorter than half the distance between two sphere centres (1.35 m apart)
        forward_kinematics(THESIS.replace(L2=0.5), np.zeros(3))


def test_fk_singular_when_centres_collinear():
    # With two motors at the same azimuth-opposite pair and equal angles the centres can align;
    # simplest: a geometry with RB = RA and all arms vertical puts all centres on the axis.
    params = THESIS.replace(RB=THESIS.RA)
    with pytest.raises(SingularConfigurationError, match="on a line"):
        forward_kinematics(params, np.full(3, np.pi / 2) * 1.0)


def test_passive_angles_reconstruct_the_forearm():
    """f_i = sin θ3·g(θ1 + θ2) + cos θ3·w: the definition the Jacobian rows rest on."""
    p = np.array([[0.2, -0.1, -0.55], [-0.3, 0.0, -0.45]])
    theta = inverse_kinematics(THESIS, p)
    t2, t3 = passive_angles(THESIS, p, theta)
    u, w = leg_axes(THESIS)
    psi = (theta + t2)[..., None]
    g = np.cos(psi) * u + np.sin(psi) * np.array([0.0, 0.0, -1.0])
    f = np.sin(t3)[..., None] * g + np.cos(t3)[..., None] * w
    s = p[:, None] + THESIS.RB * u - elbow_positions(THESIS, theta)
    np.testing.assert_allclose(f * THESIS.L2, s, atol=1e-14)
    # At the home position of a symmetric robot the forearms lie in the arm planes.
    t2c, t3c = passive_angles(THESIS, [0, 0, -0.6], inverse_kinematics(THESIS, [0, 0, -0.6]))
    np.testing.assert_allclose(t3c, np.pi / 2, atol=1e-14)
    assert np.all((t2c > 0) & (t2c < np.pi))


def test_jacobian_rows_match_the_seed_formula():
    """J_x rows are the seed's (cos(θ1+θ2) sin θ3 cos φ − cos θ3 sin φ, …) in the z-up frame."""
    p = np.array([0.15, 0.1, -0.65])
    theta = inverse_kinematics(THESIS, p)
    t2, t3 = passive_angles(THESIS, p, theta)
    j_x, j_theta = jacobians(THESIS, p, theta)
    phi = np.asarray(THESIS.motor_azimuths)
    psi = theta + t2
    seed = np.column_stack([
        np.cos(psi) * np.sin(t3) * np.cos(phi) - np.cos(t3) * np.sin(phi),
        np.cos(psi) * np.sin(t3) * np.sin(phi) + np.cos(t3) * np.cos(phi),
        -np.sin(psi) * np.sin(t3),  # the seed's z points down; ours up
    ])
    np.testing.assert_allclose(j_x, seed, atol=1e-15)
    np.testing.assert_allclose(j_theta, THESIS.L1 * np.sin(t2) * np.sin(t3), atol=1e-15)


@settings(max_examples=50, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_jacobians_against_fk_differences(params, theta):
    """J_x·v = J_θ·θ̇ with v from central differences of FK (h = 1e-6 rad: error ~1e-10)."""
    assume(well_conditioned(params, theta))
    p = forward_kinematics(params, theta)
    h = 1e-6
    j_fd = np.column_stack([(forward_kinematics(params, theta + h * e) - forward_kinematics(params, theta - h * e)) / (2 * h)
                            for e in np.eye(3)])
    j_x, j_theta = jacobians(params, p, theta)
    np.testing.assert_allclose(j_x @ j_fd, np.diag(j_theta), atol=1e-8 * params.L1)
    thetadot = motor_velocity(params, p, theta, j_fd @ np.array([0.3, -0.2, 0.5]))
    np.testing.assert_allclose(thetadot, [0.3, -0.2, 0.5], atol=1e-7)


@settings(max_examples=50, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_joint_rates_against_position_differences(params, theta):
    """q̇ and q̈ of every joint equal central differences of q along p(t) = p + v t + a t²/2.

    Speeds scale with the robot (≈ 1 arm length per second). h = 1e-4 s: truncation
    O(h²·|q⃛|) ≈ 1e-7 relative, rounding O(ε/h²) ≈ 1e-8 rad/s² for q̈.
    """
    assume(well_conditioned(params, theta))
    rng = np.random.default_rng(0)
    p = forward_kinematics(params, theta)
    v, a = rng.normal(size=3) * params.L1, rng.normal(size=3) * 10.0 * params.L1
    h = 1e-4
    ts = np.array([-h, 0.0, h])
    path = p + np.outer(ts, v) + 0.5 * np.outer(ts**2, a)
    q = joint_motion(params, path).q
    m = joint_motion(params, p, v, a)
    np.testing.assert_allclose(m.qd[0], (q[2] - q[0]) / (2 * h), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(m.qdd[0], (q[2] - 2 * q[1] + q[0]) / h**2, rtol=1e-5, atol=1e-4)
    np.testing.assert_allclose(m.theta_dot[0], motor_velocity(params, p, m.theta[0], v), atol=1e-12)


def test_joint_motion_rejects_singular_legs():
    # A leg whose forearm is aligned with its arm (fully stretched) is at a serial singularity.
    theta = np.zeros(3)
    params = THESIS
    p = forward_kinematics(params, theta)
    m = joint_motion(params, p)
    assert m.q.shape == (1, 3, 3)
    u, _ = leg_axes(params)
    # stretch leg 1: put the platform joint on the line through the shaft and elbow at L1 + L2
    reach = params.RA + params.L1 + params.L2
    point = reach * u[0] - params.RB * u[0]
    with pytest.raises((SingularConfigurationError, UnreachableError)):
        joint_motion(params, point)
