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
from helpers import THESIS, asymmetric_geometries, fk_jacobian_differences, geometries, motor_angles, well_conditioned
from hypothesis import assume, given, settings
from hypothesis import strategies as st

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
from delta_pin.conditioning import COND_MAX, SERIAL_COND_MAX
from delta_pin.errors import AssemblyBranchError, check_nonsingular, singular_mask
from delta_pin.kinematics import (
    arm_plane_vectors,
    assembly_branch,
    forward_kinematics_masked,
    inverse_kinematics_masked,
    inverse_kinematics_refusals,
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
    j_fd = fk_jacobian_differences(params, theta, h=1e-6)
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
    assert abs(j_theta[1]) <= 1e-12 * params.L1 < 1e-3 * np.abs(j_theta[[0, 2]]).min()
    with pytest.raises(SingularConfigurationError, match=r"J_θ is nearly singular at sample 0 \(leg 2: a serial "
                                                         r"singularity.*κ_θ = L1/\|J_θ\| = .* ≥ 1e\+03, the limit"):
        motor_velocity(params, p, theta, [0.1, 0.0, 0.0])


# ---------------------------------------------------------------------------- the assembly branch
def test_ik_refuses_a_point_of_the_upper_branch():
    """(0, 0, 0.3) m, above the base: its elbow-out angles (12.53°) close every loop, but the point lies above
    the plane of their sphere centres, and forward kinematics of them is its mirror, z = −0.569 m."""
    with pytest.raises(AssemblyBranchError, match=r"^platform position \(0, 0, 0\.3\) m is on the upper assembly "
                                                  r"branch: 0\.434547 m above the plane of the sphere centres.*"
                                                  r"returns its mirror \(.*, -0\.569093\) m$") as info:
        inverse_kinematics(THESIS, [0.0, 0.0, 0.3])
    err = info.value
    assert isinstance(err, UnreachableError) and err.index == 0 and err.leg is None
    assert err.height == pytest.approx(0.434547, abs=1e-6)
    theta, _ = inverse_kinematics_masked(THESIS, np.array([[0.0, 0.0, 0.3]]))
    np.testing.assert_allclose(np.degrees(theta[0]), 12.533526, atol=1e-6)
    np.testing.assert_allclose(forward_kinematics(THESIS, theta[0]), err.mirror, atol=1e-12)
    np.testing.assert_allclose(err.mirror, [0.0, 0.0, 0.3 - 2.0 * err.height], atol=1e-12)  # a horizontal plane here
    with pytest.raises(AssemblyBranchError, match=r"\(0, 0, 0\.3\) m \(sample 1\) is on the upper") as info:
        inverse_kinematics(THESIS, [[0.0, 0.0, -0.6], [0.0, 0.0, 0.3], [0.0, 0.0, -3.0]])  # the first refused row
    assert info.value.index == 1


def both_branches(params, theta):
    """The two sphere intersections of motor angles θ (N, 3) whose loops close: FK's (lower) and its mirror."""
    p, closes = forward_kinematics_masked(params, theta)
    return p[closes], assembly_branch(params, p[closes], theta[closes]).mirror


@settings(max_examples=200, deadline=None)
@given(params=st.one_of(geometries(), asymmetric_geometries()), seed=st.integers(0, 2**32 - 1))
def test_every_point_ik_accepts_comes_back_through_fk(params, seed):
    """Over the whole reachable set, both assembly branches and z > 0 included, 400 points per robot: the two
    sphere intersections (FK's point and its mirror) of 100 motor-angle triples uniform in (−π, π]³, and 200
    points uniform in the box of the robot's reach. Every point inverse kinematics accepts comes back through
    forward kinematics to 1e-9 m (bound κ_F(J_x)·ε·L2 ≤ 1e6 × 2.2e-16 × 2.5 m = 5.6e-10 m on these robots); each
    point refused for its branch is one whose forward kinematics is the mirror the refusal names."""
    rng = np.random.default_rng(seed)
    lower, upper = both_branches(params, rng.uniform(-np.pi, np.pi, (100, 3)))
    reach = max(leg.RA + leg.L1 + leg.L2 for leg in params.legs)
    box = rng.uniform(-1.0, 1.0, (200, 3)) * [reach, reach, params.L1 + params.L2]
    p = np.vstack([lower, upper, box])
    theta, closes = inverse_kinematics_masked(params, p)
    refused = inverse_kinematics_refusals(params, p, theta, closes)
    accepted = ~(refused.unreachable | refused.singular | refused.upper)
    np.testing.assert_array_equal(inverse_kinematics(params, p[accepted]), theta[accepted])  # the raising form agrees
    assert np.max(np.abs(forward_kinematics(params, theta[accepted]) - p[accepted]), initial=0.0) <= 1e-9
    up = refused.upper
    assert np.all(refused.branch.height[up] > 0.0)
    fk_up, _ = forward_kinematics_masked(params, theta[up])
    assert np.max(np.abs(fk_up - refused.branch.mirror[up]), initial=0.0) <= 1e-9
    assert np.all(np.linalg.norm(fk_up - p[up], axis=1) >= 1.9 * refused.branch.height[up])  # another point


def test_the_branch_is_not_the_sign_of_z():
    """On the thesis robot with its arms raised the platform works above the base plane (z > 0) on the
    lower branch: accepted, and returned by FK; and points below the base can be on the upper branch:
    refused. (Both sphere intersections of 20,000 motor-angle triples uniform in (−π, π]³.)"""
    rng = np.random.default_rng(3)
    p = np.vstack(both_branches(THESIS, rng.uniform(-np.pi, np.pi, (20000, 3))))
    theta, closes = inverse_kinematics_masked(THESIS, p)
    refused = inverse_kinematics_refusals(THESIS, p, theta, closes)
    high = ~(refused.unreachable | refused.singular | refused.upper) & (p[:, 2] > 0.0)
    assert np.count_nonzero(high) > 100 and np.count_nonzero(refused.upper & (p[:, 2] < 0.0)) > 100
    np.testing.assert_allclose(forward_kinematics(THESIS, inverse_kinematics(THESIS, p[high])), p[high], atol=1e-9)


def test_the_branch_boundary_is_refused_as_a_parallel_singularity():
    """Nearer the plane of the sphere centres than κ_F(J_x) = 1e6 allows, FK could not return the point
    (the branches meet there): IK refuses it as singular, naming κ and the limit."""
    params = THESIS.replace(L1=0.5, L2=0.4, RA=0.2, RB=0.05)  # forearms horizontal at θ = 60°
    for dz, kappa in ((1e-6, None), (1e-9, 1e6)):
        p = [0.0, 0.0, -0.5 * np.sin(np.pi / 3) - dz]
        if kappa is None:
            np.testing.assert_allclose(forward_kinematics(params, inverse_kinematics(params, p)), p, atol=1e-9)
            continue
        with pytest.raises(SingularConfigurationError, match=r"at a parallel singularity, where the two assembly "
                                                             r"branches meet.* ≥ 1e\+06, the limit") as info:
            inverse_kinematics(params, p)
        assert info.value.value >= COND_MAX


def stretched_points(params, gaps, directions=24, seed=5):
    """Platform positions a distance ``gaps`` (m) inside the reach boundary (where a leg stretches or folds:
    J_θ,i → 0), along random downward directions from (0, 0, −0.8 m), bisecting the masked IK to 1e-17 m; those
    inverse kinematics accepts (a boundary point may be on the upper branch of its elbow-out angles)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(directions, 3))
    d[:, 2] = -np.abs(d[:, 2])  # downwards and sideways: the working (lower) branch's outer shell
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    lo, hi = np.zeros(directions), np.full(directions, 4.0)
    for _ in range(70):
        mid = 0.5 * (lo + hi)
        inside = np.all(inverse_kinematics_masked(params, [0.0, 0.0, -0.8] + mid[:, None] * d)[1], axis=1)
        lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
    p = np.concatenate([[0.0, 0.0, -0.8] + (lo - g)[:, None] * d for g in gaps])
    refused = inverse_kinematics_refusals(params, p, *inverse_kinematics_masked(params, p))
    return p[~(refused.unreachable | refused.singular | refused.upper)]  # those inverse kinematics serves


def rates_reference(params, p, v):
    """Motor rates at p (N, 3) [m] for v (N, 3) [m/s], IK included, in numpy's long double (3 more digits)."""
    ld = np.longdouble
    l1, l2, ra, rb = (ld(x) for x in (params.L1, params.L2, params.RA, params.RB))
    phi = np.asarray(params.motor_azimuths, dtype=ld)
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3, ld)], axis=1)
    w = np.stack([-np.sin(phi), np.cos(phi), np.zeros(3, ld)], axis=1)
    p, v = np.asarray(p, dtype=ld), np.asarray(v, dtype=ld)
    c, y, z = p @ u.T + (rb - ra), p @ w.T, p[:, 2:3]
    a, b, rhs = -2 * l1 * c, 2 * l1 * z, l2**2 - l1**2 - c**2 - y**2 - z**2
    phi0, delta = np.arctan2(b, a), np.arctan2(np.sqrt(a * a + b * b - rhs * rhs), rhs)
    th = np.where(b <= 0, phi0 + delta, phi0 - delta)
    s = p[:, None, :] + rb * u - (ra + l1 * np.cos(th))[..., None] * u
    s[..., 2] += l1 * np.sin(th)
    e1 = (-l1 * np.sin(th))[..., None] * u
    e1[..., 2] = -l1 * np.cos(th)
    return np.einsum("nij,nj->ni", s, v) / np.einsum("nij,nij->ni", s, e1)


@pytest.mark.skipif(np.finfo(np.longdouble).eps > 1e-18, reason="needs numpy's extended-precision long double (x86)")
def test_motor_rates_keep_nine_digits_up_to_the_serial_limit():
    """The serial limit's reason, measured on the thesis robot near its reach boundary: the motor rates err by
    about 2.5·κ_θ²·ε against an extended-precision reference (IK's angles carry κ_θ·ε, and J_θ divides by
    them again), so κ_θ ≤ SERIAL_COND_MAX = 1e3 keeps them within 1e-9; nearer the boundary (κ_θ from 1e3
    to 5e6, rates up to 1e7 rad/s, digits lost 6 to 13) motor_velocity refuses."""
    near = stretched_points(THESIS, [1e-2, 1e-4, 1e-6])  # κ_θ ≈ 5 to 1e3
    v = np.random.default_rng(6).normal(size=near.shape)
    theta = inverse_kinematics(THESIS, near)
    kappa = 1.0 / np.min(np.abs(jacobians(THESIS, near, theta)[1]) / THESIS.L1, axis=1)
    ok = kappa < SERIAL_COND_MAX
    assert np.count_nonzero(ok) >= 30 and np.max(kappa[ok]) > 300  # up to near the limit
    rates = motor_velocity(THESIS, near[ok], theta[ok], v[ok])
    reference = rates_reference(THESIS, near[ok], v[ok])
    assert np.max(np.abs((rates - reference) / reference)) <= 1e-9
    far = stretched_points(THESIS, [1e-8, 1e-10, 1e-14])  # κ_θ ≈ 5e3 to 5e6
    for p in far:
        with pytest.raises(SingularConfigurationError, match=r"J_θ is nearly singular at sample 0 .* ≥ 1e\+03"):
            motor_velocity(THESIS, p[None], inverse_kinematics(THESIS, p), [[0.3, -0.2, 0.5]])
