"""How accurate a calibration is away from the poses it was fitted to, and whether to believe it.

The fit's own residuals (the **in-sample** error) say how well the model reproduces the poses it was fitted to,
not how accurate it is: with 6 poses, 15 parameters meet 18 numbers and absorb most of the noise (3 residual
degrees of freedom are left), so the in-sample error is small whatever the robot. Two figures that are not fitted:

* **leave-one-out** (:func:`leave_one_out`): each pose predicted by the fit of all the others, against its
  measurement, |p_model,−k(θ_k) − p_measured,k|: what a new measurement would show (the model's error plus the
  tracker's noise), and unmodelled errors (deflection, backlash) included. The linearized refit (the PRESS
  residual of least squares, r_−k = (I − H_kk)⁻¹·r_k with H the hat matrix of the weighted Jacobian and k a pose's
  rows): one SVD instead of a refit per pose; it equals the refits to a few per cent at the tested noise (the
  fit's nonlinearity is second order in the parameters' change). A pose of leverage 1 (the others alone cannot
  identify some combination) has no prediction: the figure is then ``None``, with a warning.
* **expected model error over the workspace** (:func:`expected_error`): √(mean_x tr(J(x)·Cov·J(x)ᵀ)) over random
  workspace poses x, Cov = s²(JᵀJ)⁻¹ the parameters' covariance: the RMS of |p_model − p_true| the parameters'
  uncertainty leaves, noise excluded, if the model is right (no unmodelled error). It rests on the noise estimate
  s, and so on enough residual degrees of freedom.

On synthetic robots (tests): the expected error predicts the true held-out error |p_model − p_true| on 500
workspace poses within a factor 1.5 with 40 planned poses, and the leave-one-out error the held-out error against
new noisy measurements within a factor 1.25; with 6 poses the in-sample figure is below the true held-out error
and the leave-one-out one above it (planned poses lie at the workspace's edges, where leaving one out costs most).

**Warnings** (:func:`plausibility_warnings`, :func:`prediction_warnings`, :func:`noise_warnings`): a parameter
that moves by more than a plausible amount, or whose standard error exceeds a third of it; a leave-one-out error
no smaller than the nominal model's; fewer residual degrees of freedom than :data:`MIN_DOF`; a reduced χ² above
its 99.9 % point for a given σ.
"""

from __future__ import annotations

import math

import numpy as np

MAX_LENGTH_CHANGE = 0.05
"""A length may move by this fraction of its leg's nominal L1 (31 mm on the thesis robot's 0.62 m arm): machining
and assembly leave millimetres (0.1–1 %); 5 % is a wrong robot file, wrong units or a fit that follows noise."""
MAX_ANGLE_CHANGE = math.radians(5.0)
"""An azimuth or encoder offset may move by this much [rad] (5°): a mounting or homing error is a degree or two;
a larger offset belongs in the nominal robot (``encoder_offsets``), not in a calibration's change."""
MIN_DOF = 20
"""Residual degrees of freedom (3·rows − parameters) below which the noise estimate s is not believed: its relative
standard deviation is about 1/√(2·dof), ±16 % at 20 (12 poses for 15 parameters), ±41 % at 3 (6 poses)."""
CHI2_QUANTILE = 0.999
"""With σ given, a reduced χ² above this quantile of χ²_dof/dof says the residuals exceed what σ explains."""
LEVERAGE_TOL = 1e-8
"""A pose whose I − H_kk has an eigenvalue below this (leverage 1 to rounding) cannot be predicted by the others."""
LISTED = 3
"""Parameters named in one warning at most (the largest first)."""


def leave_one_out(jacobian: np.ndarray, residual: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray | None, int]:
    """The weighted leave-one-pose-out residuals (N, 3) and −1, or None and the first row of a pose of leverage 1.

    Args:
        jacobian: (N, 3, n) the weighted Jacobian ∂r/∂x of the fit's N rows (per σ, scaled parameters);
        residual: (N, 3) the weighted residuals r at the estimate; pose: (N,) the pose of each row (rows of one
            pose are left out together).
    """
    n_rows, _, n = jacobian.shape
    u, _, _ = np.linalg.svd(jacobian.reshape(-1, n), full_matrices=False)
    basis = u.reshape(n_rows, 3, -1)
    sizes = np.bincount(pose)
    out = np.empty_like(residual)
    single = sizes[pose] == 1
    b = basis[single]
    rest = np.eye(3) - b @ b.transpose(0, 2, 1)  # I − H_kk, (k, 3, 3)
    lowest = np.linalg.eigvalsh(rest)[:, 0] if single.any() else np.ones(0)
    if np.any(lowest < LEVERAGE_TOL):
        return None, int(np.flatnonzero(single)[np.argmax(lowest < LEVERAGE_TOL)])
    out[single] = np.linalg.solve(rest, residual[single][:, :, None])[:, :, 0]
    for group in np.flatnonzero(sizes > 1):  # repeated measurements of one pose: few, left out together
        rows = np.flatnonzero(pose == group)
        bg = basis[rows].reshape(-1, basis.shape[2])
        rest_g = np.eye(len(bg)) - bg @ bg.T
        if np.linalg.eigvalsh(rest_g).min() < LEVERAGE_TOL:
            return None, int(rows[0])
        out[rows] = np.linalg.solve(rest_g, residual[rows].ravel()).reshape(-1, 3)
    return out, -1


def expected_error(jacobian: np.ndarray, covariance: np.ndarray) -> float:
    """√(mean_x tr(J(x)·Cov·J(x)ᵀ)) [m]: the RMS position error the parameters' covariance leaves at the poses x.

    Args:
        jacobian: (M, 3, n) ∂p/∂x at M workspace poses [m per unit of x]; covariance: (n, n) of x.
    """
    return float(np.sqrt(np.mean(np.einsum("xin,nm,xim->x", jacobian, covariance, jacobian))))


def plausibility_warnings(names: tuple[str, ...], change: np.ndarray, standard_errors: np.ndarray,
                          bounds: np.ndarray, is_angle: np.ndarray, free: np.ndarray,
                          max_length_change: float, max_angle_change: float) -> list[str]:
    """Warnings for parameters that move by more than ``bounds`` (18,) [m, rad], or whose standard error exceeds a
    third of it (the data cannot tell a plausible robot from an implausible one)."""
    def shown(k: int, value: float, digits: int = 4) -> str:
        return f"{math.degrees(value):+.{digits}g}°" if is_angle[k] else f"{value * 1e3:+.{digits}g} mm"

    rule = (f"plausible: lengths within {100 * max_length_change:g} % of their leg's L1, angles within "
            f"{math.degrees(max_angle_change):g}°")
    out = []
    moved = [k for k in np.argsort(-np.abs(change) / bounds) if free[k] and abs(change[k]) > bounds[k]]
    if moved:
        listed = ", ".join(f"{names[k]} {shown(k, change[k])}" for k in moved[:LISTED])
        more = f" and {len(moved) - LISTED} more" if len(moved) > LISTED else ""
        out.append(f"implausible change from nominal: {listed}{more} ({rule}; beyond that the nominal is another "
                   "robot, the units are wrong, or the fit follows noise)")
    loose = [k for k in np.argsort(-standard_errors / bounds) if free[k] and 3.0 * standard_errors[k] > bounds[k]
             and k not in moved]
    if loose:
        listed = ", ".join(f"{names[k]} ±{shown(k, standard_errors[k], 3).lstrip('+')}" for k in loose[:LISTED])
        more = f" and {len(loose) - LISTED} more" if len(loose) > LISTED else ""
        out.append(f"the data do not determine {listed}{more} (standard error above a third of the plausible change; "
                   f"{rule})")
    return out


def prediction_warnings(nominal_rms: float, loo_rms: float | None) -> list[str]:
    """A warning when the calibrated model predicts left-out poses (leave-one-out RMS [m]) no better than the
    nominal model does the measured ones (RMS [m], not fitted either): the data do not support the change."""
    if loo_rms is None or loo_rms < nominal_rms:
        return []
    return [f"the calibrated model predicts the poses left out (leave-one-out RMS {loo_rms:.3g} m) no better than the "
            f"nominal model (RMS {nominal_rms:.3g} m at the measured poses): the data do not support a calibration"]


def noise_warnings(dof: int, chi2: float, sigma: float, sigma_given: bool, parameters: int) -> list[str]:
    """Warnings for a noise estimate not to be believed: too few residual degrees of freedom, or (σ given) a
    reduced χ² above its :data:`CHI2_QUANTILE` point. ``sigma``: the σ used per coordinate [m]."""
    from scipy.special import gammaincinv  # χ²_ν quantile q = 2·P⁻¹(ν/2, q); scipy.stats costs 0.2 s to import

    out = []
    s = math.sqrt(chi2) * sigma
    if dof < MIN_DOF:
        poses = -(-(parameters + MIN_DOF) // 3)
        out.append(f"only {dof} residual degree{'s' if dof != 1 else ''} of freedom ({dof + parameters} equations − "
                   f"{parameters} parameters): the noise estimate s = {s:.3g} m per coordinate, and the standard "
                   f"errors and the expected error that scale with it, are uncertain by about "
                   f"±{100.0 / math.sqrt(2.0 * dof):.0f} % (one standard deviation of s); {MIN_DOF} degrees of "
                   f"freedom need {poses} poses")
    if sigma_given and dof > 0:
        limit = 2.0 * float(gammaincinv(dof / 2.0, CHI2_QUANTILE)) / dof
        if chi2 > limit:
            out.append(f"the residuals are {math.sqrt(chi2):.3g}× what the stated sigma_m explains (reduced χ² "
                       f"{chi2:.3g} on {dof} degrees of freedom, above its {100 * CHI2_QUANTILE:g} % point "
                       f"{limit:.3g}): the model misses an error (deflection, backlash, another robot) or sigma_m "
                       f"understates the noise; the standard errors are scaled up by {math.sqrt(chi2):.3g}")
    return out
