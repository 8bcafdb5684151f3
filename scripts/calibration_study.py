"""The calibration study behind the README's numbers (issue 17): synthetic robots, planned poses, held-out errors.

    python scripts/calibration_study.py [--seeds 50] [--report DIR] [--figures docs/calibration]

For each seed: a robot with per-leg errors (±2 mm on L1, L2, RA, RB; ±0.5° on the azimuths and encoder offsets)
measured at 40 planned poses with 20 µm noise per coordinate, calibrated, judged on 500 held-out poses; the
z-scores of the identified parameters against the truth (RA carrying RA − RB, RB at nominal); the noise-free
recovery; and the deflection example (arms sagging under their holding torque, 120 random poses) with the GP
and MLP residuals. ``--report DIR`` writes the calibration report of seed 0. ``--figures DIR`` draws the README's
figures: ``heldout.png`` (seed 0's 500 held-out errors before and after, every seed's held-out RMS, the z-scores
of every seed's parameters), ``parameters.png`` (seed 0's estimates with ±3 standard errors against the truth,
the calibration report's figure) and ``deflection.png`` (the deflection example's held-out errors: geometry alone,
with the GP and with the MLP residual).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from delta_pin import DeltaParams, calibrate_kinematics, fit_residual, plan_poses
from delta_pin.calibrate import position_errors
from delta_pin.calibrate.kinematic_model import field_index, platform_positions
from delta_pin.calibrate.legs import parameter_vector
from delta_pin.calibrate.pose_plan import workspace_poses
from delta_pin.calibrate.synthetic import measure, perturbed_robot

NOISE = 2e-5
NOMINAL = DeltaParams()


def identifiable(truth: DeltaParams) -> np.ndarray:
    t, n = parameter_vector(truth), parameter_vector(NOMINAL)
    for leg in (1, 2, 3):
        ra, rb = field_index(leg, "RA"), field_index(leg, "RB")
        t[ra], t[rb] = t[ra] - t[rb] + n[rb], n[rb]
    return t


def _agg() -> None:
    import matplotlib

    matplotlib.use("Agg")


def _log_bins(*samples: np.ndarray, per_decade: int = 12) -> list[float]:
    """Histogram bins equal in log spacing over every sample [same unit]."""
    values = np.concatenate(samples)
    lo, hi = np.log10(values.min()), np.log10(values.max())
    return list(np.logspace(lo, hi, max(int((hi - lo) * per_decade), 10) + 1).tolist())


def draw_held_out(before0: np.ndarray, after0: np.ndarray, before: list[float], after: list[float], z: np.ndarray,
                  path: Path) -> None:
    """``heldout.png``: seed 0's per-pose held-out errors [µm] before and after, every seed's held-out RMS [µm], and
    the z-scores (estimate − truth)/SE of every identified parameter of every seed against N(0, 1)."""
    _agg()
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.3))
    um = (before0 * 1e6, after0 * 1e6)
    bins = _log_bins(*um)
    ax = axes[0]
    for values, label, colour in zip(um, ("nominal model", "calibrated"), ("tab:red", "tab:blue"), strict=True):
        ax.hist(values, bins=bins, color=colour, alpha=0.7,
                label=f"{label}: RMS {np.sqrt(np.mean(values**2)):.4g} µm, max {values.max():.4g} µm")
    ax.axvline(NOISE * 1e6, color="k", ls=":", label=f"measurement noise σ = {NOISE * 1e6:g} µm per coordinate")
    ax.set_xscale("log")
    ax.set_xlabel("held-out position error |p_model − p_true| [µm]")
    ax.set_ylabel("poses")
    ax.set_title(f"seed 0: {len(before0)} held-out poses (40 measured)", fontsize=10)
    ax.legend(fontsize=7, loc="upper center")
    ax = axes[1]
    seeds = np.arange(len(before))
    ax.semilogy(seeds, np.array(before) * 1e6, "o", ms=4, color="tab:red", label="nominal model")
    ax.semilogy(seeds, np.array(after) * 1e6, "s", ms=4, color="tab:blue", label="calibrated")
    ax.axhline(3 * NOISE * 1e6, color="tab:blue", ls="--", lw=0.8, label=f"bound 3 × {NOISE * 1e6:g} µm")
    ax.set_xlabel("seed (a robot with its own per-leg errors)")
    ax.set_ylabel("held-out RMS error [µm]")
    ax.set_title(f"{len(before)} robots: held-out RMS before and after", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax = axes[2]
    ax.hist(z, bins=np.linspace(-4, 4, 33).tolist(), density=True, color="tab:green", alpha=0.7,
            label=f"{len(z)} parameters: {np.count_nonzero(np.abs(z) < 3)} within ±3, RMS {np.sqrt(np.mean(z**2)):.3f}")
    grid = np.linspace(-4, 4, 200)
    ax.plot(grid, np.exp(-grid**2 / 2) / np.sqrt(2 * np.pi), "k", lw=1, label="N(0, 1)")
    for level in (-3, 3):
        ax.axvline(level, color="r", ls="--", lw=0.8)
    ax.set_xlabel("(estimate − truth) / standard error")
    ax.set_ylabel("density")
    ax.set_title("are the standard errors honest? (±3 dashed)", fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("synthetic calibration study: ±2 mm, ±0.5° per-leg errors, 20 µm tracker noise")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def draw_deflection(errors: dict[str, np.ndarray], path: Path) -> None:
    """``deflection.png``: per-pose held-out error [µm] of the deflection example, per model (histogram, log x)."""
    _agg()
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.3))
    um = {label: e * 1e6 for label, e in errors.items()}
    bins = _log_bins(*um.values())
    colours = ("0.5", "tab:red", "tab:blue", "tab:green")
    for (label, values), colour in zip(um.items(), colours, strict=True):
        ax.hist(values, bins=bins, histtype="step", lw=1.8, color=colour,
                label=f"{label}: RMS {np.sqrt(np.mean(values**2)):.3g} µm")
    ax.set_xscale("log")
    ax.set_xlabel("held-out position error against the deflected robot [µm]")
    ax.set_ylabel("poses")
    ax.set_title("arms sagging by 3e-5 rad/(N·m) × their holding torque: 120 measured poses, 500 held out", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--report", default=None)
    parser.add_argument("--figures", type=Path, default=None, metavar="DIR",
                        help="draw heldout.png, parameters.png and deflection.png into DIR")
    args = parser.parse_args()
    started = time.perf_counter()
    plan = plan_poses(NOMINAL, 40)
    held = workspace_poses(NOMINAL, 500, np.random.default_rng(99))[1]
    before, after, z, zero = [], [], [], []
    for seed in range(args.seeds):
        rng = np.random.default_rng(seed)
        truth = perturbed_robot(NOMINAL, rng)
        data, _ = measure(truth, plan.theta, rng, noise=NOISE, sigma_column=True)
        cal = calibrate_kinematics(NOMINAL, data)
        p_true, _ = platform_positions(parameter_vector(truth), held)
        errors = (position_errors(NOMINAL, p_true, held), position_errors(cal.calibrated, p_true, held))
        before.append(np.sqrt(np.mean(errors[0] ** 2)))
        after.append(np.sqrt(np.mean(errors[1] ** 2)))
        if seed == 0:
            errors0 = errors
            if args.figures:
                from delta_pin.viz.calibration_plots import plot_parameters

                args.figures.mkdir(parents=True, exist_ok=True)
                plot_parameters(cal, args.figures / "parameters.png", identifiable(truth))
        z += list((cal.estimate - identifiable(truth))[cal.free] / cal.standard_errors[cal.free])
        clean, _ = measure(truth, plan.theta, rng, noise=0.0)
        zero.append(np.abs(calibrate_kinematics(NOMINAL, clean).estimate - identifiable(truth)).max())
        if seed == 0 and args.report:
            from delta_pin.viz.calibration_plots import write_report

            Path(args.report).mkdir(parents=True, exist_ok=True)
            write_report(cal, args.report, identifiable(truth))
    z_arr = np.abs(np.array(z))
    rng = np.random.default_rng(1)
    truth = perturbed_robot(NOMINAL, rng)
    theta = workspace_poses(NOMINAL, 120, rng)[1]
    data, _ = measure(truth, theta, rng, noise=NOISE, compliance=3e-5)
    cal = calibrate_kinematics(NOMINAL, data)
    _, exact = measure(truth, held, rng, noise=0.0, compliance=3e-5)
    rigid, _ = platform_positions(parameter_vector(truth), held)
    geometry, _ = platform_positions(parameter_vector(cal.calibrated), held)

    def rms(p: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum((p - exact) ** 2, axis=1))))

    def error(p: np.ndarray) -> np.ndarray:
        return np.asarray(np.linalg.norm(p - exact, axis=1))

    deflection = {"deflection_rms_m": rms(rigid), "geometry_rms_m": rms(geometry)}
    per_pose = {"the true geometry, rigid (the deflection itself)": error(rigid),
                "calibrated geometry alone": error(geometry)}
    for kind in ("gp", "mlp"):
        model = fit_residual(kind, data.theta, -cal.residual_after, cal.calibrated)
        deflection[f"{kind}_rms_m"] = rms(geometry + model.predict(held))
        per_pose[f"geometry + the {kind.upper()} residual"] = error(geometry + model.predict(held))
    if args.figures:
        draw_held_out(*errors0, before, after, np.array(z), args.figures / "heldout.png")
        draw_deflection(per_pose, args.figures / "deflection.png")
    print(json.dumps({
        "seeds": args.seeds, "plan_o1": plan.o1, "plan_o1_random_median": plan.o1_random, "plan_gain": plan.gain,
        "held_out_before_rms_m": {"seed0": before[0], "median": float(np.median(before)), "min": min(before),
                                  "max": max(before)},
        "held_out_after_rms_m": {"seed0": after[0], "median": float(np.median(after)), "max": max(after)},
        "z_within_3": int(np.sum(z_arr < 3.0)), "z_count": len(z_arr), "z_rms": float(np.sqrt(np.mean(z_arr**2))),
        "zero_noise_max_error": max(zero), "deflection": deflection, "elapsed_s": time.perf_counter() - started,
    }, indent=1))


if __name__ == "__main__":
    main()
