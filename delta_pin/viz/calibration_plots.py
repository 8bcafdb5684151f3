"""Figures of a kinematic calibration (matplotlib, Agg), and its report directory.

* ``residuals.png``: every pose's position error before, after (in-sample) and predicted without it
  (leave-one-out), the outliers marked;
* ``parameters.png``: each parameter's change from nominal with ±1 and ±3 standard errors (and, for a
  synthetic robot, the truth's identifiable value);
* ``singular_values.png``: the scaled identification Jacobian's singular values, the lost directions;
* ``summary.md`` and ``summary.json``: the numbers of :meth:`~delta_pin.calibrate.fit.Calibration.summary`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..calibrate.fit import Calibration
from ..calibrate.identifiability import RANK_RTOL
from ..calibrate.kinematic_model import LENGTH_FIELDS

REPORT_FILES = ("residuals.png", "parameters.png", "singular_values.png", "summary.md", "summary.json")
"""What :func:`write_report` writes into its directory."""


def _agg() -> None:
    import matplotlib

    matplotlib.use("Agg")


def plot_residuals(cal: Calibration, path: str | Path) -> None:
    """Per-pose position error [µm] before and after the calibration (in-sample) and left out (leave-one-out),
    outliers marked."""
    _agg()
    import matplotlib.pyplot as plt

    before, after = (np.linalg.norm(r, axis=1) * 1e6 for r in (cal.residual_before, cal.residual_after))
    fig, ax = plt.subplots(figsize=(9, 4))
    poses = np.arange(len(before))
    ax.semilogy(poses, before, "o-", ms=3, label=f"nominal (RMS {np.sqrt(np.mean(before**2)):.1f} µm)")
    ax.semilogy(poses, after, "s-", ms=3, label=f"calibrated, in-sample (RMS {np.sqrt(np.mean(after**2)):.1f} µm)")
    if cal.residual_loo is not None:
        loo = np.linalg.norm(cal.residual_loo, axis=1) * 1e6
        ax.semilogy(poses, loo, "^-", ms=3, label=f"calibrated, leave-one-out (RMS {np.sqrt(np.mean(loo**2)):.1f} µm)")
    if len(cal.outliers):
        ax.semilogy(cal.outliers, after[cal.outliers], "rx", ms=10, mew=2,
                    label=f"outliers (> {cal.outlier_k:g}σ)")
    ax.axhline(float(np.median(cal.sigma)) * 1e6, color="grey", ls=":", label="σ per coordinate")
    ax.set_xlabel("pose")
    ax.set_ylabel("|p_model − p_measured| [µm]")
    ax.set_title("position error at the measured poses")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)


def plot_parameters(cal: Calibration, path: str | Path, truth: np.ndarray | None = None) -> None:
    """Each free parameter's change from nominal with ±3 standard errors: lengths [mm] and angles [millidegree] in
    panels of their own; with the truth (a synthetic robot, in the identified parameterization) a third panel of
    (estimate − truth)/standard error, which a correct fit keeps within ±3."""
    _agg()
    import matplotlib.pyplot as plt

    free = np.flatnonzero(cal.free)
    is_length = np.array([cal.names[k].split(".")[1] in LENGTH_FIELDS for k in free])
    panels = [("lengths: change from nominal [mm]", free[is_length], 1e3),
              ("angles: change from nominal [millidegree]", free[~is_length], 180e3 / np.pi)]
    fig, axes = plt.subplots(1, 3 if truth is not None else 2, figsize=(14 if truth is not None else 10, 4.5))
    for ax, (title, index, unit) in zip(axes, panels, strict=False):
        x = np.arange(len(index))
        change = (cal.estimate - cal.nominal_vector)[index] * unit
        ax.errorbar(x, change, yerr=3 * cal.standard_errors[index] * unit, fmt="o", capsize=4,
                    label="estimate ± 3 SE")
        if truth is not None:
            ax.plot(x, (truth - cal.nominal_vector)[index] * unit, "r_", ms=14, mew=2, label="truth")
        ax.axhline(0.0, color="grey", lw=0.8)
        ax.set_xticks(x, [cal.names[k] for k in index], rotation=60, ha="right", fontsize=8)
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8)
    if truth is not None:
        ax = axes[2]
        z = (cal.estimate - truth)[free] / cal.standard_errors[free]
        ax.bar(np.arange(len(free)), z)
        for level in (-3.0, 3.0):
            ax.axhline(level, color="r", ls="--")
        ax.set_xticks(np.arange(len(free)), [cal.names[k] for k in free], rotation=60, ha="right", fontsize=7)
        ax.set_title("(estimate − truth) / standard error", fontsize=10)
    fig.suptitle(f"identified parameters ({', '.join(cal.identifiability.fixed) or 'none'} fixed at nominal)")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)


def plot_singular_values(cal: Calibration, path: str | Path) -> None:
    """The singular values of the scaled, weighted identification Jacobian (log scale) and the rank threshold."""
    _agg()
    import matplotlib.pyplot as plt

    sv = np.maximum(cal.identifiability.singular_values, 1e-300)
    fig, ax = plt.subplots(figsize=(7, 4))
    k = np.arange(1, len(sv) + 1)
    ax.semilogy(k, sv, "o-")
    ax.axhline(RANK_RTOL * sv[0], color="r", ls="--", label=f"rank threshold ({RANK_RTOL:g} × largest)")
    ax.set_xlabel("index")
    ax.set_ylabel("singular value (scaled, per σ)")
    ax.set_title(f"identifiability: rank {cal.identifiability.rank} of {len(sv)}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)


def summary_markdown(cal: Calibration) -> str:
    """The report's text: the labelled errors, parameters with standard errors, fixed ones, outliers, warnings."""
    e = cal.errors()

    def shown(value: float | None) -> str:
        if value is None:
            return "—"
        return f"{value * 1e3:.4f} mm" if value >= 1e-3 else f"{value * 1e6:.2f} µm"

    copies = cal.input_rows - len(cal.pose)
    given = "given" if cal.sigma_given else "estimated"
    sigma = f"σ {float(np.median(cal.sigma)) * 1e6:.3g} µm per coordinate ({given})"
    lines = ["# Kinematic calibration", "",
             f"{cal.poses} poses in {len(cal.pose)} rows"
             + (f" ({copies} exact copies of other rows dropped: a copy is not another measurement)" if copies else "")
             + f"; {cal.dof} residual degrees of freedom; loss {cal.loss}; {sigma}; reduced χ² {cal.chi2_reduced:.3g}.",
             "", "| position error | RMS | max |", "|---|---|---|"]
    for label, key in (("nominal, at the measured poses", "before"),
                       ("calibrated, in-sample (the poses it was fitted to: not a test)", "in_sample"),
                       ("calibrated, leave-one-out (each pose predicted without it, against its measurement)",
                        "leave_one_out")):
        lines.append(f"| {label} | {shown(e[f'rms_error_{key}_m'])} | {shown(e[f'max_error_{key}_m'])} |")
    lines += [f"| calibrated, expected model error over the workspace (against the true robot, from the standard "
              f"errors) | {shown(e['rms_error_expected_m'])} | |", "",
              "| parameter | nominal | estimate | change | standard error |", "|---|---|---|---|---|"]
    for k, name in enumerate(cal.names):
        scale, unit = (1e3, "mm") if name.split(".")[1] in LENGTH_FIELDS else (180.0 / np.pi, "°")
        se = f"{cal.standard_errors[k] * scale:.3g} {unit}" if cal.free[k] else "fixed"
        lines.append(f"| {name} | {cal.nominal_vector[k] * scale:.6f} {unit} | {cal.estimate[k] * scale:.6f} {unit} | "
                     f"{(cal.estimate[k] - cal.nominal_vector[k]) * scale:+.4f} {unit} | {se} |")
    lines += ["", "Fixed at nominal (not identifiable):", ""]
    lines += [f"- {d}" for d in cal.identifiability.directions] or ["- none"]
    after = np.linalg.norm(cal.residual_after, axis=1)
    outliers = ", ".join(f"pose {cal.rows[k]} ({after[k] * 1e6:.1f} µm)" for k in cal.outliers) or "none"
    lines += ["", f"Outliers (error > {cal.outlier_k:g}σ): {outliers}", "", "Warnings:", ""]
    lines += [f"- {w}" for w in cal.warnings] or ["- none"]
    lines.append("")
    return "\n".join(lines)


def write_report(cal: Calibration, directory: str | Path, truth: np.ndarray | None = None) -> None:
    """Write :data:`REPORT_FILES` into an existing ``directory``."""
    directory = Path(directory)
    plot_residuals(cal, directory / "residuals.png")
    plot_parameters(cal, directory / "parameters.png", truth)
    plot_singular_values(cal, directory / "singular_values.png")
    (directory / "summary.md").write_text(summary_markdown(cal), encoding="utf-8")
    (directory / "summary.json").write_text(json.dumps(cal.summary(), indent=1) + "\n", encoding="utf-8")
