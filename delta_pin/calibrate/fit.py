"""Kinematic calibration: the per-leg parameters that make the model's positions match measured ones.

Nonlinear least squares (SciPy's ``least_squares``, trust-region reflective, with the analytic
Jacobian of :func:`~delta_pin.calibrate.kinematic_model.identification_jacobian`) over the identifiable
parameters (:mod:`delta_pin.calibrate.identifiability`; the others stay at nominal), on the residuals
r = (p_model(θ_enc; π) − p_measured)/σ of every pose and coordinate.

* **σ**: the file's ``sigma_m`` per pose, or, without it, one common σ. With the linear loss it does
  not change the fit; a robust loss needs its scale, so without ``sigma_m`` a first linear fit
  estimates σ robustly (1.4826 × the median absolute residual component) and the robust fit uses it.
* **Robust losses** (``soft_l1``, ``huber``, ``cauchy``, ``arctan``: SciPy's) with ``f_scale`` in
  units of σ: residuals beyond about f_scale·σ weigh less.
* **Outliers**: poses whose position error after the fit exceeds ``outlier_k``·σ (σ per coordinate, so
  for a clean pose the error's norm is σ·χ₃: 4σ is exceeded by 0.1 % of clean poses).
* With a robust loss the poses it finds beyond ``outlier_k``·σ are then left out and the others fitted
  again with the linear loss (from the robust estimate): soft_l1 and huber still let a gross outlier
  pull, by its linear growth, and a planned pose set gives every pose leverage.
* **Standard errors** from the Jacobian and the residual: cov = s²·(JᵀJ)⁻¹ with
  s² = Σr²/(m − n) (the reduced χ², m equations, n free parameters), on the poses of the final fit.
* **Rows and poses**: rows that are exact copies of an earlier row are dropped (a copied line is not another
  measurement; a warning says so); rows with equal encoder angles are one pose measured several times: they count
  once towards the poses needed and are left out together by the leave-one-out figure.
* **Accuracy and warnings** (:mod:`delta_pin.calibrate.accuracy`): beside the in-sample error, the leave-one-out
  error and the expected model error over the workspace; warnings for implausible changes and for a noise
  estimate not to be believed (``strict=True`` refuses them).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy.optimize import least_squares

from ..errors import (
    ConvergenceError,
    InvalidParametersError,
    UnreachableError,
    as_real,
    format_point,
)
from ..params import DeltaParams
from .accuracy import (
    MAX_ANGLE_CHANGE,
    MAX_LENGTH_CHANGE,
    expected_error,
    leave_one_out,
    noise_warnings,
    plausibility_warnings,
    prediction_warnings,
)
from .identifiability import RANK_RTOL, Identifiability, analyse
from .kinematic_model import LENGTH_FIELDS, N_PARAMS, identification_jacobian, parameter_names, platform_positions
from .legs import column_scales, parameter_vector, with_parameter_vector
from .measurements import Measurements, distinct_rows, pose_index
from .pose_plan import scaled_jacobian, workspace_poses

LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
"""SciPy's losses ``least_squares`` accepts."""
STRUCTURE_POSES = 200
"""Random workspace poses on which the structural identifiability (what any rich set can see) is found."""
MAD_TO_SIGMA = 1.4826
"""σ of a normal distribution per unit of its median absolute deviation."""
SIGMA_FLOOR = 1e-12
"""The smallest σ estimated from residuals [m] (1 pm): noise-free data leave rounding residuals of ~1e-16 m."""
TOLERANCE = 1e-15
"""``least_squares``' ftol, xtol and gtol: converged to rounding (a noise-free fit must recover the
parameters to ≤ 1e-9, and does to ~1e-13)."""


@dataclass(frozen=True)
class Calibration:
    """The result of :func:`calibrate_kinematics`.

    Attributes:
        nominal, calibrated: the robots before and after (``calibrated`` = nominal with the fitted legs).
        names: the 18 parameter names; nominal_vector, estimate: (18,) [m, rad].
        standard_errors: (18,) [m, rad]; 0 for a fixed parameter (see ``identifiability.free``).
        identifiability: at the data's poses (rank, free parameters, the fixed ones in words).
        residual_before, residual_after: (N, 3) model − measured position at every pose [m].
        outliers: indices of the poses whose error after the fit exceeds ``outlier_k``·σ.
        sigma: (N,) the σ used per pose [m]; sigma_given: whether the file gave it.
        chi2_reduced: Σr²/(m − n) on the poses the standard errors used; loss, f_scale, outlier_k: the options.
        iterations: function evaluations of the final fit.
        data: the rows fitted (the input without its exact copies); rows: (N,) their indices in the input;
        input_rows: the rows given;
        pose: (N,) each row's pose (equal encoder angles, one pose); fitted: (N,) bool, the rows of the final fit
            (a robust loss's outliers left out); dof: m − n of the final fit.
        residual_loo: (N, 3) each row's leave-one-out error, model without its pose − measured [m] (an outlier left
            out of the final fit: its residual), or None when a pose cannot be predicted by the others.
        expected_error: the RMS model error over random workspace poses from the parameters' covariance [m], or
            None when the calibrated model closes at none of them.
        warnings: sentences on what not to believe (implausible changes, the noise estimate, copies, leverage).
    """

    nominal: DeltaParams
    calibrated: DeltaParams
    names: tuple[str, ...]
    nominal_vector: np.ndarray
    estimate: np.ndarray
    standard_errors: np.ndarray
    identifiability: Identifiability
    residual_before: np.ndarray
    residual_after: np.ndarray
    outliers: np.ndarray
    sigma: np.ndarray
    sigma_given: bool
    chi2_reduced: float
    loss: str
    f_scale: float
    outlier_k: float
    iterations: int
    data: Measurements
    rows: np.ndarray
    input_rows: int
    pose: np.ndarray
    fitted: np.ndarray
    dof: int
    residual_loo: np.ndarray | None
    expected_error: float | None
    warnings: tuple[str, ...] = field(default=())
    notes: tuple[str, ...] = field(default=())

    @property
    def free(self) -> np.ndarray:
        """(18,) bool: the fitted parameters."""
        return self.identifiability.free

    @property
    def poses(self) -> int:
        """The distinct poses (encoder-angle triples) fitted."""
        return int(self.pose.max()) + 1

    def errors(self) -> dict[str, float | None]:
        """The RMS and largest position errors [m], labelled by what they measure (see
        :mod:`~delta_pin.calibrate.accuracy`): the nominal model at the measured poses, the calibrated one there
        (in-sample: fitted to them), each pose predicted without it (leave-one-out, over the final fit's poses),
        and the expected model error over the workspace."""
        out: dict[str, float | None] = {}
        loo = None if self.residual_loo is None else self.residual_loo[self.fitted]
        for key, r in (("before", self.residual_before), ("in_sample", self.residual_after), ("leave_one_out", loo)):
            norm = None if r is None else np.linalg.norm(r, axis=1)
            out[f"rms_error_{key}_m"] = None if norm is None else float(np.sqrt(np.mean(norm**2)))
            out[f"max_error_{key}_m"] = None if norm is None else float(norm.max())
        out["rms_error_expected_m"] = self.expected_error
        return out

    def summary(self) -> dict[str, object]:
        """JSON-ready figures: the labelled errors [m] (:meth:`errors`), the parameters, what was fixed, the
        outliers (``pose``: the row's index in the input), the rows and poses counted, the warnings."""
        parameters = {name: {"nominal": float(self.nominal_vector[k]), "estimate": float(self.estimate[k]),
                             "change": float(self.estimate[k] - self.nominal_vector[k]),
                             "standard_error": float(self.standard_errors[k]) if self.free[k] else None,
                             "fixed": not bool(self.free[k])}
                      for k, name in enumerate(self.names)}
        after = np.linalg.norm(self.residual_after, axis=1)
        return {
            "poses": self.poses, "rows": len(self.pose), "copies_dropped": self.input_rows - len(self.pose),
            **self.errors(),
            "residual_dof": self.dof,
            "sigma_m": float(np.median(self.sigma)), "sigma_given": self.sigma_given,
            "chi2_reduced": self.chi2_reduced, "loss": self.loss, "f_scale": self.f_scale,
            "identifiable": int(np.sum(self.free)), "fixed": list(self.identifiability.fixed),
            "unidentifiable_directions": list(self.identifiability.directions),
            "condition_number": self.identifiability.condition,
            "singular_values": [float(s) for s in self.identifiability.singular_values],
            "outlier_k": self.outlier_k,
            "outliers": [{"pose": int(self.rows[k]), "error_m": float(after[k])} for k in self.outliers],
            "parameters": parameters, "iterations": self.iterations, "warnings": list(self.warnings),
            "notes": list(self.notes),
        }


def structure_poses(params: DeltaParams, poses: int = STRUCTURE_POSES, seed: int = 0) -> np.ndarray:
    """Encoder angles (poses, 3) [rad] of random effective-workspace poses of ``params``: where the structural
    identifiability and the expected model error are evaluated."""
    return workspace_poses(params, poses, np.random.default_rng(seed))[1]


def structural_identifiability(params: DeltaParams, poses: int = STRUCTURE_POSES, seed: int = 0) -> Identifiability:
    """What any rich pose set can identify for ``params``: the identifiability on random workspace poses."""
    return analyse(scaled_jacobian(params, structure_poses(params, poses, seed)).reshape(-1, N_PARAMS))


def minimum_poses(identifiable: int) -> int:
    """Poses needed for ``identifiable`` parameters: 3 equations each and one more equation than
    parameters, so that the residual leaves a σ for the standard errors."""
    return -(-(identifiable + 1) // 3)


def calibrate_kinematics(nominal: DeltaParams, data: Measurements, *, loss: str = "linear", f_scale: float = 3.0,
                         outlier_k: float = 4.0, max_length_change: float = MAX_LENGTH_CHANGE,
                         max_angle_change: float = MAX_ANGLE_CHANGE, strict: bool = False) -> Calibration:
    """Fit the identifiable per-leg parameters of ``nominal`` to measured positions.

    Args:
        nominal: the robot the fit starts from (its legs, or the symmetric values).
        data: encoder angles and measured positions (and optionally σ) of N rows (exact copies are dropped; rows
            with equal encoder angles are one pose).
        loss: one of :data:`LOSSES`; f_scale: the robust loss's scale in units of σ (> 0);
        outlier_k: a pose is an outlier when its error exceeds this × σ (> 0).
        max_length_change: the plausible change of a length, a fraction of its leg's nominal L1 (> 0);
        max_angle_change: of an azimuth or offset [rad] (> 0) (:mod:`~delta_pin.calibrate.accuracy`).
        strict: refuse a calibration with warnings instead of returning them.

    Raises:
        InvalidParametersError: an unknown loss, a non-positive f_scale, outlier_k or plausible change, fewer
            distinct poses than the identifiable parameters need (the message says how many), poses that leave an
            identifiable parameter unseen (naming it), or with ``strict`` any warning (the first, and how many).
        UnreachableError: a pose's encoder angles do not close the nominal robot's loops.
        ConvergenceError: the fit did not converge or ended at parameters that are not a robot.
    """
    if not isinstance(loss, str) or loss not in LOSSES:
        raise InvalidParametersError(f"loss must be one of {', '.join(LOSSES)}, got {loss!r}", "loss", loss)
    f_scale, outlier_k = as_real(f_scale, "f_scale"), as_real(outlier_k, "outlier_k")
    max_length_change = as_real(max_length_change, "max_length_change")
    max_angle_change = as_real(max_angle_change, "max_angle_change", "rad")
    for name, value in (("f_scale", f_scale), ("outlier_k", outlier_k), ("max_length_change", max_length_change),
                        ("max_angle_change", max_angle_change)):
        if not (np.isfinite(value) and value > 0.0):
            raise InvalidParametersError(f"{name} must be a finite number > 0, got {value:g}", name, value)
    if not isinstance(data, Measurements):
        raise InvalidParametersError(f"data must be Measurements, got {type(data).__name__}", "data", data)
    input_rows = len(data)
    data, rows, original = distinct_rows(data)
    pose = pose_index(data.theta)
    poses = int(pose.max()) + 1
    warnings = []
    if len(data) < input_rows:
        copy = int(np.argmax(original != np.arange(input_rows)))  # rows counted from 1 below, as the CSV reader does
        warnings.append(f"{input_rows - len(data)} of the {input_rows} rows are exact copies of earlier rows (the "
                        f"first: data row {copy + 1} repeats row {original[copy] + 1}) and count once: a copied row "
                        "is not another measurement")
    counted = f"{poses} distinct pose{'s' if poses != 1 else ''}" + (
        f" ({input_rows} rows)" if input_rows != poses else "")
    ws_theta = structure_poses(nominal)
    structure = analyse(scaled_jacobian(nominal, ws_theta).reshape(-1, N_PARAMS))
    needed = minimum_poses(structure.rank)
    if poses < needed:
        raise InvalidParametersError(
            f"{counted} cannot calibrate the {structure.rank} identifiable parameters: at least {needed} poses are "
            "needed (3 equations each, one more equation than parameters for the standard errors; rows with equal "
            "encoder angles are one pose)", "poses", poses)
    pi0, scales = parameter_vector(nominal), column_scales(nominal)
    theta, measured = data.theta, data.position
    p0, closes = platform_positions(pi0, theta)
    if not np.all(closes):
        i = int(np.argmax(~closes))
        k = int(rows[i])  # the input's row, as the summary's outliers count them
        raise UnreachableError(f"pose {k}: encoder angles {format_point(theta[i])} rad do not close the nominal "
                               "robot's loops (are they encoder angles in rad, of this robot?)", theta[i], None, k)
    sigma_given = data.sigma is not None
    sigma = data.sigma if data.sigma is not None else np.ones(len(data))
    free = structure.free
    seen = analyse((identification_jacobian(pi0, theta, p0) * scales / sigma[:, None, None]).reshape(-1, N_PARAMS))
    lost = _unseen(seen, free)
    if lost:
        raise InvalidParametersError(
            f"the {counted} cannot separate {', '.join(lost)} (the poses are too alike: their Jacobian has "
            f"rank {seen.rank} of the {structure.rank} identifiable parameters); measure poses spread over the "
            "workspace, e.g. from delta-pin calibrate --plan N", "poses", poses)

    def run(sig: np.ndarray, fit_loss: str, start: np.ndarray, poses: np.ndarray | None = None
            ) -> tuple[np.ndarray, int]:
        th, meas = (theta, measured) if poses is None else (theta[poses], measured[poses])

        def residual(x: np.ndarray) -> np.ndarray:
            p, ok = platform_positions(_full(pi0, free, x * scales[free]), th)
            if not np.all(ok):
                raise ConvergenceError("the calibration left the robots whose loops close at the measured angles",
                                       "least_squares", 0)
            return ((p - meas) / sig[:, None]).ravel()

        def jacobian(x: np.ndarray) -> np.ndarray:
            jac = identification_jacobian(_full(pi0, free, x * scales[free]), th)[:, :, free]
            return (jac * scales[free] / sig[:, None, None]).reshape(-1, int(np.sum(free)))

        out = least_squares(residual, start, jac=jacobian, method="trf", loss=fit_loss, f_scale=f_scale,
                            ftol=TOLERANCE, xtol=TOLERANCE, gtol=TOLERANCE, x_scale=1.0, max_nfev=200)
        if out.status <= 0:
            raise ConvergenceError(f"the calibration's least squares stopped: {out.message}", "least_squares",
                                   int(out.nfev), float(out.optimality))
        return np.asarray(out.x), int(out.nfev)

    x0 = pi0[free] / scales[free]
    notes = []
    x, nfev = run(sigma, "linear", x0)
    if not sigma_given:  # one common σ, robust to outliers: what the robust loss and the outlier test scale by
        r = platform_positions(_full(pi0, free, x * scales[free]), theta)[0] - measured
        sigma = np.full(len(data), max(MAD_TO_SIGMA * float(np.median(np.abs(r))), SIGMA_FLOOR))
        notes.append(f"σ estimated from the linear fit's residuals (1.4826 × their median absolute value): "
                     f"{sigma[0]:.3g} m")
    used = np.ones(len(data), dtype=bool)
    if loss != "linear":
        x, nfev = run(sigma, loss, x)
        r = platform_positions(_full(pi0, free, x * scales[free]), theta)[0] - measured
        used = ~(np.linalg.norm(r, axis=1) > outlier_k * sigma)
        if minimum_poses(int(np.sum(free))) > len(np.unique(pose[used])):
            used[:] = True
            notes.append("too few poses are left without the outliers: the estimate is the robust fit's")
        elif not np.all(used):
            # a robust loss still lets an outlier pull (soft_l1 grows linearly): the final estimate is the linear
            # fit of the other poses, started from the robust one
            x, nfev = run(sigma[used], "linear", x, used)
    estimate_pi = _full(pi0, free, x * scales[free])
    p_after, _ = platform_positions(estimate_pi, theta)
    residual_after = p_after - measured
    errors = np.linalg.norm(residual_after, axis=1)
    outliers = np.flatnonzero(errors > outlier_k * sigma)
    fit = _standard_errors(estimate_pi, theta[used], residual_after[used], sigma[used], free, scales)
    try:
        calibrated = with_parameter_vector(nominal, estimate_pi)
    except InvalidParametersError as exc:
        raise ConvergenceError(f"the calibration ended at parameters that are not a robot: {exc}",
                               "least_squares", nfev) from None
    jac_after = identification_jacobian(estimate_pi, theta) * scales / sigma[:, None, None]
    ident = analyse(jac_after.reshape(-1, N_PARAMS))
    ident = Identifiability(ident.singular_values, ident.rank, free, structure.directions, seen.condition)
    loo, alone = leave_one_out(jac_after[used][:, :, free], residual_after[used] / sigma[used, None],
                               pose_index(theta[used]))
    residual_loo = None
    if loo is None:
        warnings.append(f"pose {int(rows[np.flatnonzero(used)[alone]])} cannot be predicted by the others (leverage 1: "
                        "without it a parameter combination is unseen): no leave-one-out error; measure more poses "
                        "spread over the workspace")
    else:
        residual_loo = residual_after.copy()  # an outlier left out of the final fit is already a prediction
        residual_loo[used] = loo * sigma[used, None]
    names = parameter_names()
    is_angle = np.array([name.split(".")[1] not in LENGTH_FIELDS for name in names])
    leg_l1 = np.repeat([leg.L1 for leg in nominal.legs], len(names) // 3)
    bounds = np.where(is_angle, max_angle_change, max_length_change * leg_l1)
    warnings += plausibility_warnings(names, estimate_pi - pi0, fit.standard_errors, bounds, is_angle, free,
                                      max_length_change, max_angle_change)
    if residual_loo is not None:
        rms = [float(np.sqrt(np.mean(np.sum(r[used] ** 2, axis=1)))) for r in (p0 - measured, residual_loo)]
        warnings += prediction_warnings(*rms)
    warnings += noise_warnings(fit.dof, fit.chi2, float(np.median(sigma)), sigma_given, int(np.sum(free)))
    if strict and warnings:
        more = f" (and {len(warnings) - 1} more warning{'s' if len(warnings) > 2 else ''})" if len(warnings) > 1 else ""
        raise InvalidParametersError(f"calibration refused (strict): {warnings[0]}{more}", "measurements", None)
    return Calibration(nominal, calibrated, names, pi0, estimate_pi, fit.standard_errors, ident, p0 - measured,
                       residual_after, outliers, sigma, sigma_given, fit.chi2, loss, f_scale, outlier_k, nfev,
                       data=data, rows=rows, input_rows=input_rows, pose=pose, fitted=used, dof=fit.dof,
                       residual_loo=residual_loo,
                       expected_error=_expected_error(estimate_pi, ws_theta, free, scales, fit.covariance),
                       warnings=tuple(warnings), notes=tuple(notes))


def _full(pi0: np.ndarray, free: np.ndarray, values: np.ndarray) -> np.ndarray:
    out = pi0.copy()
    out[free] = values
    return out


def _unseen(seen: Identifiability, free: np.ndarray) -> list[str]:
    """The structurally free parameters whose columns the data's Jacobian cannot separate."""
    if seen.rank >= int(np.sum(free)) and np.all(seen.free == free):
        return []
    names = parameter_names()
    lost = [names[k] for k in np.flatnonzero(free & ~seen.free)]
    return lost or [f"{int(np.sum(free)) - seen.rank} combination(s) of the free parameters"]


class _Fit(NamedTuple):
    """The final fit's statistics: standard_errors (18,) [m, rad] (0 where fixed), chi2 the reduced χ², dof, and
    covariance (n, n) of the free parameters in scaled units (:func:`~delta_pin.calibrate.legs.column_scales`)."""

    standard_errors: np.ndarray
    chi2: float
    dof: int
    covariance: np.ndarray


def _standard_errors(pi: np.ndarray, theta: np.ndarray, residual: np.ndarray, sigma: np.ndarray, free: np.ndarray,
                     scales: np.ndarray) -> _Fit:
    """Standard errors, reduced χ² and covariance of the weighted fit (see :class:`_Fit`)."""
    n = int(np.sum(free))
    jac = (identification_jacobian(pi, theta)[:, :, free] * scales[free] / sigma[:, None, None]).reshape(-1, n)
    r = (residual / sigma[:, None]).ravel()
    dof = len(r) - n
    chi2 = float(np.sum(r**2) / dof)
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    if not s[-1] > RANK_RTOL * s[0]:
        raise ConvergenceError("the Jacobian at the calibrated parameters is rank-deficient", "standard errors", 0)
    cov = (vt.T / s**2) @ vt * chi2
    se = np.zeros(N_PARAMS)
    se[free] = np.sqrt(np.diag(cov)) * scales[free]
    return _Fit(se, chi2, dof, cov)


def _expected_error(pi: np.ndarray, theta: np.ndarray, free: np.ndarray, scales: np.ndarray,
                    covariance: np.ndarray) -> float | None:
    """The expected RMS model error [m] over the workspace poses ``theta`` where the calibrated model closes."""
    p, ok = platform_positions(pi, theta)
    if not np.any(ok):
        return None
    jac = identification_jacobian(pi, theta[ok], p[ok])[:, :, free] * scales[free]
    return expected_error(jac, covariance)


def position_errors(model: DeltaParams, truth_positions: np.ndarray, theta_enc: np.ndarray) -> np.ndarray:
    """|p_model(θ_enc) − p_true| [m] (N,) of a robot's per-leg model at encoder angles (N, 3)."""
    p, ok = platform_positions(parameter_vector(model), np.asarray(theta_enc, dtype=float))
    if not np.all(ok):
        k = int(np.argmax(~ok))
        raise UnreachableError(f"pose {k}: the model's loops do not close at {format_point(theta_enc[k])} rad",
                               theta_enc[k], None, k)
    return np.asarray(np.linalg.norm(p - truth_positions, axis=1))
