"""Kinematic calibration (``delta_pin.calibrate``): the model, its Jacobian, identifiability, the fit, the
plan and the learned residual, on synthetic robots whose truth is known.

Tolerances and why:

=============================  ===========  ====================================================================
check                          tolerance    reason
=============================  ===========  ====================================================================
per-leg FK vs the library's    1e-12 m      two closed forms of one intersection, each Newton-polished (~1e-16)
closures at the per-leg FK     1e-12 m      Newton to rounding on lengths of ~1 m
IFT Jacobian vs central FD     1e-7         step 1e-6: truncation ~h²·p''' ≈ 1e-12, rounding ε/h ≈ 2e-10
Σ azimuth columns = ẑ × p      1e-12 m      an identity of the model (a rigid rotation of all legs), to rounding
zero-noise recovery            1e-9         the issue's bound (observed ~1e-15)
held-out error after           3 × 20 µm    the issue's bound: 3 × the noise's σ per coordinate
3 standard errors              all 75       5 seeds × 15 parameters; P(|z| > 3) = 0.27 %: ≈ 0.2 expected
RMS of the z-scores            [0.6, 1.5]   75 z-scores of unit variance: their RMS is 1 ± 0.08 (1σ); the band
                                            fails standard errors off by ≥ 1.5× either way (a test that can fail)
residual model                 ≤ ½          the issue's bound: it halves the error geometry leaves
=============================  ===========  ====================================================================
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin import DeltaParams, forward_kinematics, in_effective_workspace, inverse_kinematics
from delta_pin.calibrate import (
    Measurements,
    calibrate_kinematics,
    fit_residual,
    load_residual,
    plan_poses,
    position_errors,
    structural_identifiability,
)
from delta_pin.calibrate.kinematic_model import field_index, identification_jacobian, platform_positions
from delta_pin.calibrate.legs import column_scales, parameter_vector
from delta_pin.calibrate.pose_plan import o1_index, scaled_jacobian, workspace_poses
from delta_pin.calibrate.synthetic import measure, perturbed_robot
from delta_pin.errors import InvalidParametersError

NOMINAL = DeltaParams()
NOISE = 2e-5  # [m] σ per coordinate, the 20 µm


@cache
def plan40():
    return plan_poses(NOMINAL, 40)


@cache
def held_out(n: int = 500, seed: int = 99) -> np.ndarray:
    return workspace_poses(NOMINAL, n, np.random.default_rng(seed))[1]


def identifiable_truth(truth: DeltaParams, nominal: DeltaParams = NOMINAL) -> np.ndarray:
    """The truth in the identified parameterization: RB at nominal, RA carrying RA − RB."""
    t, n = parameter_vector(truth), parameter_vector(nominal)
    for leg in (1, 2, 3):
        ra, rb = field_index(leg, "RA"), field_index(leg, "RB")
        t[ra] = t[ra] - t[rb] + n[rb]
        t[rb] = n[rb]
    return t


# ---------------------------------------------------------------------------- the model
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31))
def test_per_leg_fk_agrees_with_the_library_and_closes_the_loops(seed):
    rng = np.random.default_rng(seed)
    robot = perturbed_robot(NOMINAL, rng, length_error=5e-3, angle_error=np.radians(1.0))
    theta = rng.uniform(-0.3, 0.9, (50, 3))
    p, ok = platform_positions(parameter_vector(robot), theta)
    assert ok.all()
    assert np.abs(p - forward_kinematics(robot, robot.arm_angles(theta))).max() < 1e-12
    # the closures |P_i − E_i| = L2_i of each leg, from the LegGeometry fields directly
    arm = robot.arm_angles(theta)
    for i, leg in enumerate(robot.legs):
        u = np.array([np.cos(leg.azimuth), np.sin(leg.azimuth), 0.0])
        elbow = (leg.RA + leg.L1 * np.cos(arm[:, i]))[:, None] * u - (leg.L1 * np.sin(arm[:, i]))[:, None] * [0, 0, 1]
        gap = np.linalg.norm(p + leg.RB * u - elbow, axis=1) - leg.L2
        assert np.abs(gap).max() < 1e-12
    # and the library's IK of those positions gives the encoder angles back
    assert np.abs(robot.encoder_angles(inverse_kinematics(robot, p)) - theta).max() < 1e-12


def test_the_identification_jacobian_matches_finite_differences_and_the_model_identities():
    rng = np.random.default_rng(1)
    robot = perturbed_robot(NOMINAL, rng)
    pi, theta = parameter_vector(robot), plan40().theta[:15]
    jac = identification_jacobian(pi, theta)
    h = 1e-6
    fd = np.empty_like(jac)
    for k in range(len(pi)):
        e = np.zeros_like(pi)
        e[k] = h
        fd[:, :, k] = (platform_positions(pi + e, theta)[0] - platform_positions(pi - e, theta)[0]) / (2 * h)
    assert np.abs(jac - fd).max() < 1e-7
    p, _ = platform_positions(pi, theta)
    azimuths = [field_index(leg, "azimuth") for leg in (1, 2, 3)]
    # turning every leg by α turns the robot, so p by α about z: Σ ∂p/∂φ_i = ẑ × p — seen in the base frame
    assert np.abs(jac[:, :, azimuths].sum(axis=2) - np.cross([0.0, 0.0, 1.0], p)).max() < 1e-12
    # every length × (1 + ε) scales p by (1 + ε): Σ_lengths π_k ∂p/∂π_k = p
    lengths = [field_index(leg, f) for leg in (1, 2, 3) for f in ("L1", "L2", "RA", "RB")]
    assert np.abs(np.einsum("nxk,k->nx", jac[:, :, lengths], pi[lengths]) - p).max() < 1e-12
    # RA and RB enter only through RA − RB
    for leg in (1, 2, 3):
        assert np.array_equal(jac[:, :, field_index(leg, "RA")], -jac[:, :, field_index(leg, "RB")])


def test_exactly_ra_plus_rb_is_unidentifiable_with_base_frame_measurements():
    for robot in (NOMINAL, perturbed_robot(NOMINAL, np.random.default_rng(5))):
        ident = structural_identifiability(robot)
        assert ident.rank == 15
        assert ident.fixed == ("leg1.RB", "leg2.RB", "leg3.RB")
        assert all("RA − RB" in text for text in ident.directions)
        sv = ident.singular_values
        assert sv[14] > 1e-3 * sv[0] and sv[15] < 1e-13 * sv[0]  # a clear gap: 3 structural zeros, 15 real
    # the null space is spanned by e(RA_i) + e(RB_i): J·n = 0 for each
    jac = scaled_jacobian(NOMINAL, plan40().theta).reshape(-1, 18) / column_scales(NOMINAL)
    for leg in (1, 2, 3):
        n = np.zeros(18)
        n[[field_index(leg, "RA"), field_index(leg, "RB")]] = 1.0
        assert np.abs(jac @ n).max() == 0.0


# ---------------------------------------------------------------------------- the synthetic calibration
def calibrated(seed: int, noise: float = NOISE):
    rng = np.random.default_rng(seed)
    truth = perturbed_robot(NOMINAL, rng)  # ±2 mm on the lengths, ±0.5° on the azimuths and offsets
    data, _ = measure(truth, plan40().theta, rng, noise=noise, sigma_column=noise > 0)
    return truth, calibrate_kinematics(NOMINAL, data)


def test_calibration_on_40_planned_poses_brings_the_held_out_error_to_the_noise_level():
    truth, cal = calibrated(0)
    theta = held_out()
    true_p, _ = platform_positions(parameter_vector(truth), theta)
    before = np.sqrt(np.mean(position_errors(NOMINAL, true_p, theta) ** 2))
    after = np.sqrt(np.mean(position_errors(cal.calibrated, true_p, theta) ** 2))
    assert before > 2e-3  # the README states it: 5.4 mm RMS on seed 0
    assert after <= 3 * NOISE, f"{after * 1e6:.1f} µm"
    assert cal.calibrated == DeltaParams.from_toml_text(cal.calibrated.to_toml())  # a parameter file


def test_without_noise_the_identifiable_parameters_are_recovered_exactly():
    truth, cal = calibrated(2, noise=0.0)
    assert np.abs(cal.estimate - identifiable_truth(truth)).max() <= 1e-9


def test_every_parameter_is_within_three_standard_errors_and_they_are_not_inflated():
    z = []
    for seed in range(5):
        truth, cal = calibrated(10 + seed)
        z += list(((cal.estimate - identifiable_truth(truth)) / np.where(cal.free, cal.standard_errors, 1.0))[cal.free])
    z = np.array(z)
    assert len(z) == 75 and np.all(np.abs(z) < 3.0), np.round(z, 2)
    assert 0.6 < np.sqrt(np.mean(z**2)) < 1.5


def test_a_robust_loss_ignores_gross_outliers_and_lists_them():
    rng = np.random.default_rng(7)
    truth = perturbed_robot(NOMINAL, rng)
    data, _ = measure(truth, plan40().theta, rng, noise=NOISE)
    bad = np.array([3, 17, 30])
    position = data.position.copy()
    position[bad] += [2e-3, -1.5e-3, 1e-3]  # a tracker's lost beams: millimetres off
    dirty = Measurements(data.theta, position)
    theta = held_out()
    true_p, _ = platform_positions(parameter_vector(truth), theta)
    linear = calibrate_kinematics(NOMINAL, dirty)
    robust = calibrate_kinematics(NOMINAL, dirty, loss="soft_l1")
    rms = {name: np.sqrt(np.mean(position_errors(c.calibrated, true_p, theta) ** 2))
           for name, c in (("linear", linear), ("robust", robust))}
    assert rms["linear"] > 3 * NOISE  # the outliers pull the linear fit off
    assert rms["robust"] <= 3 * NOISE, rms
    assert list(robust.outliers) == list(bad)
    # left out of the final fit, the outliers' residuals are already predictions; the figure is the others'
    assert np.array_equal(robust.residual_loo[bad], robust.residual_after[bad]) and robust.fitted.sum() == 37
    assert robust.errors()["rms_error_leave_one_out_m"] < 3 * np.sqrt(3) * NOISE < linear.errors()[
        "rms_error_leave_one_out_m"]


def test_too_few_or_too_alike_poses_are_refused_saying_what_is_needed():
    rng = np.random.default_rng(0)
    data, _ = measure(NOMINAL, plan40().theta[:5], rng, noise=NOISE)
    with pytest.raises(InvalidParametersError, match="at least 6 poses"):
        calibrate_kinematics(NOMINAL, data)
    # ten poses that move motor 1 only: legs 2 and 3 keep their elbows, whose azimuth and offset then trade
    theta = np.column_stack([np.linspace(-0.2, 0.8, 10), np.full(10, 0.3), np.full(10, 0.4)])
    alike = Measurements(theta, platform_positions(parameter_vector(NOMINAL), theta)[0])
    with pytest.raises(InvalidParametersError, match=r"the 10 distinct poses cannot separate leg2\.azimuth"):
        calibrate_kinematics(NOMINAL, alike)
    # one pose measured ten times is one pose
    same = Measurements(np.repeat(plan40().theta[:1], 10, axis=0), data.position[:1] + rng.normal(0, NOISE, (10, 3)))
    with pytest.raises(InvalidParametersError, match=r"1 distinct pose \(10 rows\) cannot .* at least 6 poses"):
        calibrate_kinematics(NOMINAL, same)


# ---------------------------------------------------------------------------- the plan
def test_planned_poses_are_inside_the_workspace_and_far_more_observable_than_random_ones():
    plan = plan40()
    assert np.all(in_effective_workspace(NOMINAL, plan.positions))
    assert np.abs(NOMINAL.encoder_angles(inverse_kinematics(NOMINAL, plan.positions)) - plan.theta).max() < 1e-12
    assert plan.o1 == pytest.approx(o1_index(scaled_jacobian(NOMINAL, plan.theta), plan.identifiability.free),
                                    rel=1e-12)
    assert plan.gain > 10.0  # measured: 181× the median of 21 random sets of 40 (README)
    assert len({tuple(t) for t in plan.theta}) == 40


# ---------------------------------------------------------------------------- the learned residual
@cache
def deflection_example():
    """A robot whose arms sag under their holding torque (0.34 mm RMS): 120 calibration poses, 500 held out."""
    rng = np.random.default_rng(1)
    truth = perturbed_robot(NOMINAL, rng)
    theta = workspace_poses(NOMINAL, 120, rng)[1]
    data, _ = measure(truth, theta, rng, noise=NOISE, compliance=3e-5)
    cal = calibrate_kinematics(NOMINAL, data)
    _, exact = measure(truth, held_out(), rng, noise=0.0, compliance=3e-5)
    return data, cal, exact


@pytest.mark.parametrize("kind", ["gp", "mlp"])
@pytest.mark.slow
def test_the_residual_model_at_least_halves_what_geometry_leaves_on_held_out_poses(kind, tmp_path):
    data, cal, exact = deflection_example()
    model = fit_residual(kind, data.theta, -cal.residual_after, cal.calibrated)
    geometry, _ = platform_positions(parameter_vector(cal.calibrated), held_out())
    rms_geometry = np.sqrt(np.mean(np.sum((geometry - exact) ** 2, axis=1)))
    rms_residual = np.sqrt(np.mean(np.sum((geometry + model.predict(held_out()) - exact) ** 2, axis=1)))
    assert rms_geometry > 5e-5  # the deflection is not geometry: ~100 µm are left
    assert rms_residual <= 0.5 * rms_geometry, (rms_geometry, rms_residual)
    model.save(tmp_path / "r.npz")
    again = load_residual(tmp_path / "r.npz")
    assert np.array_equal(again.predict(held_out()), model.predict(held_out()))
    again.check_robot(cal.calibrated)
    with pytest.raises(InvalidParametersError, match="another robot"):
        again.check_robot(NOMINAL)


def test_the_residual_files_predictions_equal_scikit_learns():
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel
    from sklearn.neural_network import MLPRegressor

    from delta_pin.calibrate import residual

    data, cal, _ = deflection_example()
    y_raw = -cal.residual_after
    x = (data.theta - data.theta.mean(axis=0)) / data.theta.std(axis=0)
    y = (y_raw - y_raw.mean(axis=0)) / y_raw.std(axis=0)
    xs = (held_out() - data.theta.mean(axis=0)) / data.theta.std(axis=0)
    gp = fit_residual("gp", data.theta, y_raw, cal.calibrated)
    a = gp.arrays
    # scikit-learn's own prediction with the saved hyperparameters (the white noise only enters α)
    ref = GaussianProcessRegressor(ConstantKernel(float(a["amplitude"])) * RBF(a["length_scale"]), optimizer=None)
    ref.fit(x, y)
    ref.alpha_ = a["alpha"]
    expected = a["y_mean"] + a["y_scale"] * ref.predict(xs)
    assert np.abs(gp.predict(held_out()) - expected).max() < 1e-12
    net = MLPRegressor(hidden_layer_sizes=residual.MLP_LAYERS, activation="tanh", solver="lbfgs",
                       alpha=residual.MLP_ALPHA, max_iter=residual.MLP_ITERATIONS, random_state=0)
    with residual._quiet():
        net.fit(x, y)
    mlp = fit_residual("mlp", data.theta, y_raw, cal.calibrated)
    assert np.abs(mlp.predict(held_out()) - (a["y_mean"] + a["y_scale"] * net.predict(xs))).max() < 1e-12
