"""The calibration study behind the README's numbers (issue 17): synthetic robots, planned poses, held-out errors.

    python scripts/calibration_study.py [--seeds 50] [--report DIR]

For each seed: a robot with per-leg errors (±2 mm on L1, L2, RA, RB; ±0.5° on the azimuths and encoder offsets)
measured at 40 planned poses with 20 µm noise per coordinate, calibrated, judged on 500 held-out poses; the
z-scores of the identified parameters against the truth (RA carrying RA − RB, RB at nominal); the noise-free
recovery; and the deflection example (arms sagging under their holding torque, 120 random poses) with the GP
and MLP residuals. ``--report DIR`` writes the calibration report of seed 0 (the figures the README shows).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from delta_pin import DeltaParams, calibrate_kinematics, fit_residual, plan_poses
from delta_pin.calibrate import position_errors
from delta_pin.calibrate.legs import parameter_vector
from delta_pin.calibrate.model import field_index, platform_positions
from delta_pin.calibrate.plan import workspace_poses
from delta_pin.calibrate.synthetic import measure, perturbed_robot

NOISE = 2e-5
NOMINAL = DeltaParams()


def identifiable(truth: DeltaParams) -> np.ndarray:
    t, n = parameter_vector(truth), parameter_vector(NOMINAL)
    for leg in (1, 2, 3):
        ra, rb = field_index(leg, "RA"), field_index(leg, "RB")
        t[ra], t[rb] = t[ra] - t[rb] + n[rb], n[rb]
    return t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--report", default=None)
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
        before.append(np.sqrt(np.mean(position_errors(NOMINAL, p_true, held) ** 2)))
        after.append(np.sqrt(np.mean(position_errors(cal.calibrated, p_true, held) ** 2)))
        z += list((cal.estimate - identifiable(truth))[cal.free] / cal.standard_errors[cal.free])
        clean, _ = measure(truth, plan.theta, rng, noise=0.0)
        zero.append(np.abs(calibrate_kinematics(NOMINAL, clean).estimate - identifiable(truth)).max())
        if seed == 0 and args.report:
            from pathlib import Path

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

    deflection = {"deflection_rms_m": rms(rigid), "geometry_rms_m": rms(geometry)}
    for kind in ("gp", "mlp"):
        model = fit_residual(kind, data.theta, -cal.residual_after, cal.calibrated)
        deflection[f"{kind}_rms_m"] = rms(geometry + model.predict(held))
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
