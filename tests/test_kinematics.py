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

import re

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
from delta_pin.errors import check_nonsingular, singular_mask
from delta_pin.kinematics import (
    DET_JX_TOL,
    J_THETA_TOL,
    arm_plane_vectors,
    check_det_jx,
    check_j_theta,
    closure_terms,
    forearm_vectors,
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
    with pytest.raises(UnreachableError, match=r"t = 0\.5 s"):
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
    j_fd = np.column_stack([(forward_kinematics(params, theta + h * e) - forward_kinematics(params, theta - h * e))
                            / (2 * h)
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


# ---------------------------------------------------------------------------- shared building blocks
@settings(max_examples=30, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_arm_plane_direction_and_its_derivative(params, theta):
    """g(θ) is the unit arm direction (E = RA·u + L1·g(θ)); g′ is its θ-derivative, in the arm plane.

    Central differences with h = 1e-6 rad: truncation O(h²) ≈ 1e-12, rounding O(ε/h) ≈ 2e-10.
    """
    u, w = leg_axes(params)
    g, gp = arm_plane_vectors(params, theta[None])
    np.testing.assert_allclose(elbow_positions(params, theta[None]), params.RA * u + params.L1 * g, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(g, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(np.einsum("nlx,lx->nl", gp, w), 0.0, atol=1e-15)  # no shaft component
    h = 1e-6
    g_fd = (arm_plane_vectors(params, theta[None] + h)[0] - arm_plane_vectors(params, theta[None] - h)[0]) / (2 * h)
    np.testing.assert_allclose(gp, g_fd, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(params=geometries(), theta=motor_angles)
def test_closure_terms_are_the_forearm_vectors_and_elbow_derivatives(params, theta):
    """Methods A and B's s = P − E, E′ and E″ against their definitions (E″ by a second difference,
    h = 1e-4 rad: truncation O(h²·L1) ≈ 1e-8·L1, rounding O(ε·L1/h²) ≈ 2e-8·L1)."""
    assume(well_conditioned(params, theta))
    p = forward_kinematics(params, theta)[None]
    terms = closure_terms(params, p, theta[None])
    s, e1, e2 = terms.vectors()
    np.testing.assert_allclose(s, forearm_vectors(params, p, theta[None]), atol=1e-15 * params.L2)
    np.testing.assert_allclose(np.linalg.norm(s, axis=-1), params.L2, rtol=1e-13)  # a closed loop
    for k, component in enumerate(terms.s):  # the component arrays are the stacks' columns
        assert np.array_equal(component, s[..., k])
    np.testing.assert_array_equal(terms.cos, np.cos(theta[None]))
    # E_i depends on θ_i only: perturb all three angles at once and read each leg's own column.
    h1, h2 = 1e-6, 1e-4
    e_fd = (elbow_positions(params, theta[None] + h1) - elbow_positions(params, theta[None] - h1)) / (2 * h1)
    np.testing.assert_allclose(e1, e_fd, atol=1e-9 * params.L1)
    e_dd = (elbow_positions(params, theta[None] + h2) - 2 * elbow_positions(params, theta[None])
            + elbow_positions(params, theta[None] - h2)) / h2**2
    np.testing.assert_allclose(e2, e_dd, atol=1e-7 * params.L1)


# ---------------------------------------------------------------------------- the singularity test
def test_singular_mask_counts_nan_and_the_limit_itself_as_singular():
    values = np.array([1.0, -1e-13, 1e-12, 1.0000001e-12, np.nan, -np.inf])
    np.testing.assert_array_equal(singular_mask(values, 1e-12), [False, True, True, False, True, False])


def test_check_nonsingular_names_the_first_sample_and_leg():
    values = np.ones((4, 3))
    values[2, 1] = 1e-14  # the first singular entry …
    values[3, 0] = 0.0  # … not the worst
    with pytest.raises(SingularConfigurationError, match=r"^sample 2 leg 1 value 1e-14$") as info:
        check_nonsingular(values, 1e-12, lambda k, leg, value: f"sample {k} leg {leg} value {value:.3g}")
    assert info.value.index == 2 and info.value.value == 1e-14
    check_nonsingular(values[:2], 1e-12, lambda *_: "unreachable")  # nonsingular samples pass
    with pytest.raises(SingularConfigurationError, match=r"^sample 1 leg None value 1e\+12$") as info:
        check_nonsingular(np.array([1.0, 1e-12]), 1e-10,
                          lambda k, leg, value: f"sample {k} leg {leg} value {value:.3g}",
                          measure=np.array([1.0, 1e12]))  # e.g. a condition number whose reciprocal is tested
    assert info.value.value == 1e12


def test_j_theta_and_det_jx_checks_use_their_documented_tolerances():
    """J_θ is singular at |J_θ| ≤ J_THETA_TOL·L1 [m] whichever multiple of it a method holds; det J_x at DET_JX_TOL."""
    params = THESIS
    limit = J_THETA_TOL * params.L1
    j_theta = np.full((2, 3), 0.3)
    j_theta[1, 2] = limit * (1 + 1e-9)  # just nonsingular
    check_j_theta(params, j_theta)
    check_j_theta(params, params.L2 * j_theta, per_metre=params.L2)  # Methods A and B hold s·E′ = L2·J_θ
    j_theta[1, 2] = -limit
    with pytest.raises(SingularConfigurationError, match=re.escape(f"J2 is singular at sample 1 (leg 3: |J_θ| = "
                                                                   f"{limit:.3g} m ≤ {limit:.3g} m)")):
        check_j_theta(params, params.L2 * j_theta, "J2", per_metre=params.L2)
    det = np.array([0.7, DET_JX_TOL * (1 + 1e-9)])
    check_det_jx(det)
    with pytest.raises(SingularConfigurationError, match=re.escape("J_x is singular at sample 1 (det J_x = 1e-12, "
                                                                   "|det J_x| ≤ 1e-12)")):
        check_det_jx(params.L2**3 * np.array([0.7, DET_JX_TOL]), per_unit=params.L2**3)


def test_a_stretched_leg_has_a_singular_j_theta():
    """Leg 2's forearm continuing its arm (θ2 = 0): J_θ,2 = L1 sin θ2 sin θ3 is rounding noise, and
    :func:`motor_velocity` refuses that leg rather than dividing by it (the other legs' angles are
    arbitrary: J_θ is per leg)."""
    params = THESIS
    theta = np.array([0.3, 1.1, -0.2])
    u, _ = leg_axes(params)
    g, _ = arm_plane_vectors(params, theta[None])
    p = (params.RA - params.RB) * u[1] + (params.L1 + params.L2) * g[0, 1]  # leg 2's socket on its arm's line
    j_theta = jacobians(params, p, theta)[1]
    assert abs(j_theta[1]) <= J_THETA_TOL * params.L1 < 1e-3 * np.abs(j_theta[[0, 2]]).min()
    with pytest.raises(SingularConfigurationError, match=r"J_θ is singular at sample 0 \(leg 2: \|J_θ\| = .* m ≤ "):
        motor_velocity(params, p, theta, [0.1, 0.0, 0.0])
