"""Figures of a dynamic identification (matplotlib, Agg), and its report directory.

* ``torques.png``: each motor's measured torque against the identified model's prediction over the samples
  used by the fit (the others, where a motor turns slower than ``min_speed``, are gaps);
* ``residuals.png``: measured − predicted per motor over time and as a histogram, with the RMS;
* ``parameters.png``: the identified masses, rotor inertias and friction with ±3 standard errors, beside the given
  robot's values;
* ``summary.md`` and ``summary.json``: the numbers of ``delta-pin identify --json`` (the same object).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..identify import Identification
from ..identify.family import ROTORS, UNITS
from ..kinematics import JointMotion
from ..motion import take
from ..params import DeltaParams
from .figure_style import MOTOR_COLOURS as _COLOURS

REPORT_FILES = ("torques.png", "residuals.png", "parameters.png", "summary.md", "summary.json")
"""What :func:`write_report` writes into its directory."""



def _agg() -> None:
    import matplotlib

    matplotlib.use("Agg")


def _save(fig: Any, path: str | Path) -> None:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=100, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)


def fitted_torques(result: Identification, joints: JointMotion, tau: np.ndarray, used: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Measured and predicted torques [N·m], each (N, 3), NaN at the samples the fit left out (``used`` false),
    so that a drawn line breaks there."""
    measured = np.full(np.shape(tau), np.nan)
    predicted = np.full(np.shape(tau), np.nan)
    index = np.flatnonzero(used)
    measured[index] = np.asarray(tau)[index]
    predicted[index] = result.predict(take(joints, index))
    return measured, predicted


def plot_torques(t: np.ndarray, measured: np.ndarray, predicted: np.ndarray, path: str | Path,
                 title: str = "measured vs identified torques") -> None:
    """One panel per motor: measured torque (N, 3) [N·m] and the identified model's over time t (N,) [s]."""
    _agg()
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for k, ax in enumerate(axes):
        rms = float(np.sqrt(np.nanmean((predicted[:, k] - measured[:, k]) ** 2)))
        ax.plot(t, measured[:, k], color="0.35", lw=1.6, label="measured")
        ax.plot(t, predicted[:, k], color=_COLOURS[k], lw=1.0, ls="--", label=f"identified (RMS {rms:.3g} N·m)")
        ax.set_ylabel(f"τ{k + 1} [N·m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time t [s] (gaps: samples left out of the fit, a motor below --min-speed)")
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)


def plot_residuals(t: np.ndarray, measured: np.ndarray, predicted: np.ndarray, path: str | Path) -> None:
    """Per motor, measured − predicted [N·m] over time t [s] and its histogram, NaN rows (left out) skipped."""
    _agg()
    import matplotlib.pyplot as plt

    residual = measured - predicted
    fig, axes = plt.subplots(3, 2, figsize=(10, 7), gridspec_kw={"width_ratios": (3, 1)})
    for k in range(3):
        r = residual[:, k]
        live = r[np.isfinite(r)]
        rms = float(np.sqrt(np.mean(live**2)))
        ax, hist = axes[k]
        ax.plot(t, r, color=_COLOURS[k], lw=0.8)
        for level in (-rms, rms):
            ax.axhline(level, color="0.3", ls=":", lw=0.8)
        ax.set_ylabel(f"τ{k + 1} residual [N·m]")
        ax.set_title(f"motor {k + 1}: RMS {rms:.3g} N·m (dotted: ±RMS)", fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
        hist.hist(live, bins=40, color=_COLOURS[k], orientation="horizontal")
        hist.set_xlabel("samples")
        hist.sharey(ax)
        hist.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time t [s]")
    fig.suptitle("residuals: measured − identified")
    fig.tight_layout()
    _save(fig, path)


def plot_parameters(result: Identification, path: str | Path, given: DeltaParams | None = None) -> None:
    """The identified parameters with ±3 standard errors, one panel per unit (masses [kg], rotor inertias [kg·m²],
    viscous friction [N·m·s/rad], Coulomb friction [N·m]); the ``given`` robot's values (the nominal of ``--params``)
    beside them."""
    _agg()
    import matplotlib.pyplot as plt

    groups = [(unit, [k for k, n in enumerate(result.names) if UNITS[n] == unit])
              for unit in ("kg", "kg·m²", "N·m·s/rad", "N·m")]
    groups = [(unit, index) for unit, index in groups if index]
    titles = {"kg": "masses", "kg·m²": "rotor inertias", "N·m·s/rad": "viscous friction", "N·m": "Coulomb friction"}
    fig, axes = plt.subplots(1, len(groups), figsize=(4 * len(groups) + 1, 4), squeeze=False)
    for ax, (unit, index) in zip(axes[0], groups, strict=True):
        x = np.arange(len(index))
        values, se = result.values[index], result.se[index]
        ax.errorbar(x, values, yerr=3 * se, fmt="o", capsize=5, label="identified ± 3 SE")
        for xi, v, s in zip(x, values, se, strict=True):  # the numbers: a mass's ±3 SE is a few pixels tall
            ax.annotate(f"{v:.4g} ± {3 * s:.2g}", (xi, v + 3 * s), textcoords="offset points", xytext=(0, 4),
                        ha="center", fontsize=7)
        if given is not None:
            before = _given_values(given, [result.names[k] for k in index])
            ax.plot(x, before, "k_", ms=16, mew=2, label="given robot (--params)")
        bound = np.asarray(result.at_bound)[index]
        if bound.any():
            ax.plot(x[bound], values[bound], "rx", ms=10, mew=2, label="at the bound 0")
        ax.axhline(0.0, color="grey", lw=0.8)
        ax.set_xticks(x, [result.names[k] for k in index])
        ax.set_xlim(-0.5, len(index) - 0.5)
        ax.margins(y=0.15)
        ax.set_ylabel(f"[{unit}]")
        ax.set_title(titles[unit], fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"identified parameters ({result.mass_model} layout, {result.samples} samples, condition number "
                 f"{result.condition_number:.3g})", fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def _given_values(params: DeltaParams, names: list[str]) -> np.ndarray:
    out = []
    for name in names:
        if name.startswith("viscous"):
            out.append(params.viscous_friction[int(name[-1]) - 1])
        elif name.startswith("coulomb"):
            out.append(params.coulomb_friction[int(name[-1]) - 1])
        elif name in ROTORS:
            out.append(params.motor_inertias[ROTORS.index(name)])
        else:
            out.append(getattr(params, name))
    return np.asarray(out, dtype=float)


def summary_markdown(summary: dict[str, Any]) -> str:
    """The report's text from the summary of ``delta-pin identify --json``."""
    rms = " / ".join(f"{v:.4g}" for v in summary["residual_rms_Nm"])
    lines = ["# Dynamic identification", "",
             f"{summary['samples']} samples used ({summary.get('layout', '?')} layout), mass model "
             f"`{summary['mass_model']}`; condition number {summary['condition_number']:.4g}; residual RMS per motor "
             f"{rms} N·m.", "",
             "| parameter | value | standard error | unit | meaning | at bound |", "|---|---|---|---|---|---|"]
    for name, p in summary["parameters"].items():
        lines.append(f"| {name} | {p['value']:.6g} | {p['se']:.3g} | {p['unit']} | {p['meaning']} | "
                     f"{'yes' if p['at_bound'] else ''} |")
    lines += ["", "Base parameters of the identified model:", "", "| base parameter | value | unit | formula |",
              "|---|---|---|---|"]
    lines += [f"| {b['name']} | {b['value']:.6g} | {b['unit']} | {b['description']} |"
              for b in summary["base_parameters"]]
    lines += ["", "Fixed by choice: " + ", ".join(summary["fixed_by_choice"]), ""]
    return "\n".join(lines)


def write_report(result: Identification, t: np.ndarray, joints: JointMotion, tau: np.ndarray, used: np.ndarray,
                 summary_json: str, directory: str | Path, given: DeltaParams | None = None) -> None:
    """Write :data:`REPORT_FILES` into an existing ``directory``.

    Args:
        result: the identification; t (N,) [s], joints, tau (N, 3) [N·m]: the data it was fitted to;
        used: (N,) bool, the samples the fit used (:func:`~delta_pin.identify.estimate.moving_mask`);
        summary_json: the JSON text ``delta-pin identify --json`` prints, written as ``summary.json`` byte for
            byte and rendered as ``summary.md``;
        given: the robot the identification started from (its masses and friction drawn beside).
    """
    directory = Path(directory)
    measured, predicted = fitted_torques(result, joints, tau, used)
    plot_torques(t, measured, predicted, directory / "torques.png")
    plot_residuals(t, measured, predicted, directory / "residuals.png")
    plot_parameters(result, directory / "parameters.png", given)
    (directory / "summary.md").write_text(summary_markdown(json.loads(summary_json)), encoding="utf-8")
    (directory / "summary.json").write_text(summary_json, encoding="utf-8")
