"""How accurate a calibration is away from its poses, and whether to believe it (``delta_pin.calibrate.accuracy``),
on synthetic robots whose truth is known (``delta_pin.calibrate.synthetic``): per-leg errors ±2 mm, ±0.5°.

"Held out" below is 500 random workspace poses the fit never saw: the **true** held-out error is
|p_model − p_true| there, the **measured** one |p_model − p_measured| against new measurements with the same
20 µm noise (what a user checking with the tracker would see).

Tolerances and why (10 seeds measured for each bound; the tests run 5):

================================================  ===========  =================================================
check                                             bound        observed, reason
================================================  ===========  =================================================
linearized leave-one-out vs refits, per pose      1e-3 rel.    2.7e-5 at 20 µm: the fit's nonlinearity, second
                                                               order in the change, scales with the noise
40 planned poses: leave-one-out / measured        [0.8, 1.25]  0.91–1.12: planned poses sit at the workspace's
                                                               edges, where a pose left out costs a little more
40 planned poses: expected / true held-out        [1/1.5, 1.5] 0.69–1.25: s from 105 degrees of freedom (±7 %)
                                                               and 15 random-direction errors averaged
6 planned poses: in-sample / measured held-out    < 0.5        0.21–0.36: 15 parameters absorb most of 18 numbers
6 planned poses: leave-one-out / measured         [1, 5]       1.76–3.71: never below (no overclaim), pessimistic
                                                               (each of 6 poses carries leverage ≈ 15/18)
6 planned poses: expected / true held-out         [1/3, 3]     0.56–2.7: s rests on 3 degrees of freedom (±41 %)
copies: estimate, errors                          1e-12 rel.   the same fit to rounding (the copies are dropped)
================================================  ===========  =================================================
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from delta_pin import DeltaParams
from delta_pin.calibrate import Measurements, calibrate_kinematics, plan_poses, position_errors
from delta_pin.calibrate.accuracy import MAX_ANGLE_CHANGE, MAX_LENGTH_CHANGE, MIN_DOF
from delta_pin.calibrate.kinematic_model import field_index, platform_positions
from delta_pin.calibrate.legs import parameter_vector
from delta_pin.calibrate.pose_plan import workspace_poses
from delta_pin.calibrate.synthetic import measure, perturbed_robot
from delta_pin.errors import InvalidParametersError

NOMINAL = DeltaParams()
NOISE = 2e-5  # [m] per coordinate


@cache
def plan(n: int):
    return plan_poses(NOMINAL, n).theta


@cache
def held_out() -> np.ndarray:
    return workspace_poses(NOMINAL, 500, np.random.default_rng(99))[1]


def case(n: int, seed: int, noise: float = NOISE, **options):
    """A synthetic robot measured at ``n`` planned poses, its calibration, and its true and measured held-out RMS."""
    rng = np.random.default_rng(100 + seed)
    truth = perturbed_robot(NOMINAL, rng)
    data, _ = measure(truth, plan(n), rng, noise=noise, sigma_column=True)
    cal = calibrate_kinematics(NOMINAL, data, **options)
    true_p, _ = platform_positions(parameter_vector(truth), held_out())
    true_rms = np.sqrt(np.mean(position_errors(cal.calibrated, true_p, held_out()) ** 2))
    new, _ = measure(truth, held_out(), rng, noise=noise)
    measured_rms = np.sqrt(np.mean(position_errors(cal.calibrated, new.position, held_out()) ** 2))
    return cal, data, true_rms, measured_rms


def test_the_linearized_leave_one_out_equals_refits_without_each_pose():
    """PRESS (one SVD) against real refits (12 of the 40 planned poses), with one pose measured twice (its two
    rows are left out together)."""
    rng = np.random.default_rng(3)
    truth = perturbed_robot(NOMINAL, rng)
    theta = np.vstack([plan(40)[:12], plan(40)[:1]])  # pose 0 measured again: the same angles, new noise
    data, _ = measure(truth, theta, rng, noise=NOISE, sigma_column=True)
    cal = calibrate_kinematics(NOMINAL, data)
    assert cal.poses == 12 and len(cal.pose) == 13 and cal.pose[12] == cal.pose[0] == 0
    for k in range(6):  # half of them keeps the test short; pose 0 is the repeated one
        keep = cal.pose != k
        refit = calibrate_kinematics(NOMINAL, data.subset(keep))
        p, _ = platform_positions(refit.estimate, data.theta[~keep])
        reference = p - data.position[~keep]
        assert np.linalg.norm(cal.residual_loo[~keep] - reference) <= 1e-3 * np.linalg.norm(reference), k
    # leaving out both rows of pose 0 is not leaving out one: the single-row PRESS differs
    assert not np.allclose(cal.residual_loo[0], calibrate_leave_row_out(data, 0), rtol=1e-2, atol=0)


def calibrate_leave_row_out(data: Measurements, row: int) -> np.ndarray:
    keep = np.arange(len(data)) != row
    refit = calibrate_kinematics(NOMINAL, data.subset(keep))
    p, _ = platform_positions(refit.estimate, data.theta[row:row + 1])
    return p[0] - data.position[row]


@pytest.mark.parametrize("seed", range(5))
def test_with_40_poses_the_honest_figures_predict_the_held_out_errors(seed):
    cal, _, true_rms, measured_rms = case(40, seed)
    e = cal.errors()
    assert 0.8 <= e["rms_error_leave_one_out_m"] / measured_rms <= 1.25, (e, measured_rms)
    assert 1 / 1.5 <= e["rms_error_expected_m"] / true_rms <= 1.5, (e, true_rms)
    assert e["rms_error_in_sample_m"] < e["rms_error_leave_one_out_m"]
    assert cal.warnings == () and cal.dof == 105


@pytest.mark.parametrize("seed", range(5))
def test_with_the_minimum_6_poses_the_in_sample_figure_overclaims_and_the_others_do_not(seed):
    """The issue's case: 15 parameters fitted to 18 numbers. The in-sample error is 3–5× below what new
    measurements show; leave-one-out is never below it; the fewness of the degrees of freedom is a warning."""
    cal, data, true_rms, measured_rms = case(6, seed)
    e = cal.errors()
    assert e["rms_error_in_sample_m"] < 0.5 * measured_rms
    assert 1.0 <= e["rms_error_leave_one_out_m"] / measured_rms <= 5.0
    assert 1 / 3 <= e["rms_error_expected_m"] / true_rms <= 3.0
    assert cal.dof == 3 < MIN_DOF
    assert len(cal.warnings) == 1 and "only 3 residual degrees of freedom" in cal.warnings[0]
    assert "±41 %" in cal.warnings[0] and "need 12 poses" in cal.warnings[0]
    with pytest.raises(InvalidParametersError, match=r"calibration refused \(strict\): only 3 residual degrees"):
        calibrate_kinematics(NOMINAL, data, strict=True)


def test_5_cm_noise_is_warned_about_and_refused_when_strict():
    """The issue's case: 40 poses with 5 cm noise move lengths by centimetres and an offset by degrees. Every
    change beyond the stated bound is found (the largest named first), the data are said not to determine the
    parameters, and the left-out poses are predicted no better than by the nominal model."""
    cal, data, _, _ = case(40, 0, noise=5e-2)
    change = cal.estimate - cal.nominal_vector
    l1 = NOMINAL.L1
    is_angle = np.array([name.split(".")[1] in ("azimuth", "encoder_offset") for name in cal.names])
    over = cal.free & (np.abs(change) > np.where(is_angle, MAX_ANGLE_CHANGE, MAX_LENGTH_CHANGE * l1))
    assert over.sum() >= 2 and np.any(over & is_angle)  # the truth moves nothing by more than 2 mm or 0.5°
    warning = next(w for w in cal.warnings if w.startswith("implausible change from nominal"))
    worst = int(np.argmax(np.where(over, np.abs(change) / np.where(is_angle, MAX_ANGLE_CHANGE, 0.05 * l1), 0)))
    assert warning.split(": ")[1].startswith(cal.names[worst]), warning
    assert "within 5 % of their leg's L1, angles within 5°" in warning
    assert any(w.startswith("the data do not determine") for w in cal.warnings)
    e = cal.errors()
    assert e["rms_error_leave_one_out_m"] >= e["rms_error_before_m"]
    assert any("no better than the nominal model" in w for w in cal.warnings)
    with pytest.raises(InvalidParametersError, match=r"refused \(strict\): implausible change"):
        calibrate_kinematics(NOMINAL, data, strict=True)
    # the bound is an option: a 100 % / 90° bound leaves only the noise's warnings
    loose = calibrate_kinematics(NOMINAL, data, max_length_change=1.0, max_angle_change=np.pi / 2)
    assert not any(w.startswith("implausible") for w in loose.warnings)


def test_a_real_change_beyond_the_bound_is_recovered_and_still_warned_about():
    """A robot whose leg-1 arm is 10 % longer than nominal (noise-free): the fit recovers it exactly, and says
    that it is implausible as a calibration (the nominal is another robot); a bound of 20 % accepts it."""
    truth = NOMINAL.with_legs([leg if i else leg.__class__(leg.L1 * 1.1, leg.L2, leg.RA, leg.RB, leg.azimuth,
                                                           leg.encoder_offset) for i, leg in enumerate(NOMINAL.legs)])
    data, _ = measure(truth, plan(40), np.random.default_rng(0), noise=0.0)
    cal = calibrate_kinematics(NOMINAL, data)
    k = field_index(1, "L1")
    assert abs(cal.estimate[k] - 1.1 * NOMINAL.L1) < 1e-9
    assert cal.warnings[0] == ("implausible change from nominal: leg1.L1 +62 mm (plausible: lengths within 5 % of "
                               "their leg's L1, angles within 5°; beyond that the nominal is another robot, the units "
                               "are wrong, or the fit follows noise)")
    assert calibrate_kinematics(NOMINAL, data, max_length_change=0.2).warnings == ()


def test_residuals_far_above_the_stated_sigma_are_warned_about():
    """sigma_m states 20 µm, the tracker has 60 µm: the reduced χ² (~9 on 105 degrees of freedom) is far above its
    99.9 % point (1.47); with the true σ stated, no warning."""
    rng = np.random.default_rng(5)
    truth = perturbed_robot(NOMINAL, rng)
    data, _ = measure(truth, plan(40), rng, noise=6e-5)
    understated = calibrate_kinematics(NOMINAL, Measurements(data.theta, data.position, np.full(40, NOISE)))
    assert len(understated.warnings) == 1 and "what the stated sigma_m explains" in understated.warnings[0]
    assert 2.5 < np.sqrt(understated.chi2_reduced) < 3.5
    assert calibrate_kinematics(NOMINAL, Measurements(data.theta, data.position, np.full(40, 6e-5))).warnings == ()


def test_copied_rows_count_once_and_repeated_measurements_are_one_pose():
    """The issue's case: the 40 rows given twice. Before, the copies counted as 40 more poses (the standard errors
    shrank by √2 and the noise estimate changed); now the fit is the 40 rows' own, with a warning."""
    rng = np.random.default_rng(7)
    truth = perturbed_robot(NOMINAL, rng)
    data, _ = measure(truth, plan(40), rng, noise=NOISE)
    once = calibrate_kinematics(NOMINAL, data)
    twice = calibrate_kinematics(NOMINAL, Measurements(np.vstack([data.theta] * 2), np.vstack([data.position] * 2)))
    for a, b in ((once.estimate, twice.estimate), (once.standard_errors, twice.standard_errors),
                 (once.sigma, twice.sigma), (once.residual_loo, twice.residual_loo)):
        assert np.allclose(a, b, rtol=1e-12, atol=0)
    assert twice.chi2_reduced == pytest.approx(once.chi2_reduced, rel=1e-12) and twice.dof == once.dof == 105
    assert twice.poses == 40 and twice.input_rows == 80 and list(twice.rows) == list(range(40))
    assert twice.warnings == ("40 of the 80 rows are exact copies of earlier rows (the first: data row 41 repeats "
                              "row 1) and count once: a copied row is not another measurement",)
    assert twice.summary()["copies_dropped"] == 40
    # five poses measured twice each are five poses, not ten
    again, _ = measure(truth, plan(40)[:5], rng, noise=NOISE)
    repeated = Measurements(np.vstack([data.theta[:5], again.theta]), np.vstack([data.position[:5], again.position]))
    with pytest.raises(InvalidParametersError, match=r"^5 distinct poses \(10 rows\) cannot .* at least 6 poses"):
        calibrate_kinematics(NOMINAL, repeated)


def test_a_pose_the_others_cannot_predict_has_no_leave_one_out_figure():
    """Twelve poses that never move motor 3 leave leg 3's azimuth and offset trading (rank 14); one planned pose
    adds the 15th direction alone: its leverage is 1, so no prediction of it exists, and the figure is refused
    rather than printed as a huge or infinite number."""
    rng = np.random.default_rng(0)
    theta = np.column_stack([rng.uniform(-0.2, 0.8, 12), rng.uniform(-0.2, 0.8, 12), np.full(12, 0.4)])
    theta = np.vstack([theta, plan(6)[:1]])
    p, _ = platform_positions(parameter_vector(NOMINAL), theta)
    cal = calibrate_kinematics(NOMINAL, Measurements(theta, p + rng.normal(0.0, NOISE, p.shape)))
    assert cal.residual_loo is None and cal.errors()["rms_error_leave_one_out_m"] is None
    assert cal.warnings == ("pose 12 cannot be predicted by the others (leverage 1: without it a parameter "
                            "combination is unseen): no leave-one-out error; measure more poses spread over the "
                            "workspace",)
    assert cal.summary()["rms_error_leave_one_out_m"] is None
