"""The identification study on the MuJoCo plant (the README's "On the MuJoCo plant" numbers).

The plant is the thesis robot with the example motor, the ``adams`` mass layout and motor friction (viscous
0.5 N·m·s/rad, Coulomb 2 N·m on every motor), run closed loop under computed torque. Its applied torques plus
0.2 N·m of Gaussian noise on an optimized excitation identify the ``lumped`` model's free masses and the
friction; the identified model then predicts the plant's noisy torques on every thesis trajectory (held out).

    python scripts/identify_mujoco.py [--write docs/identify/mujoco.json]

Prints the identified friction and the held-out RMS per motor and trajectory; ``--write`` stores them (the
file a fast test checks against its bounds, and re-runs one held-out trajectory of). Each run's noise has its
own seed (the trajectory's number; 0 for the excitation), so one trajectory can be re-run alone and give the
stored numbers.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

NOISE_NM = 0.2  # the plant's torque-measurement noise, standard deviation per motor [N·m]
VISCOUS, COULOMB = 0.5, 2.0  # the plant's motor friction [N·m·s/rad], [N·m]
EXCITATION_SEED = 3  # the optimized excitation's start
TRAJECTORIES = tuple(range(1, 9))


def plant_run(motion, seed: int):
    """One closed-loop computed-torque run of ``motion`` on the frictional ``adams`` plant: the measured joint
    motion and the applied torques (N, 3) [N·m] plus noise drawn with ``seed``."""
    from delta_pin import ControlOptions, MotorParams, PlantSpec, run_control
    from delta_pin.kinematics import joint_motion

    motor = MotorParams.example()
    options = ControlOptions(plant=PlantSpec(mass_model="adams", viscous=VISCOUS, coulomb=COULOMB), hold=0.0)
    run = run_control(motion, "computed-torque", motor, options)["computed-torque"]
    noise = np.random.default_rng(seed).normal(0.0, NOISE_NM, run.tau.shape)
    return joint_motion(plant_robot(), run.p[:-1], run.v, run.a), run.tau + noise


def plant_robot():
    """The thesis robot with the example motor's reflected rotor inertia (what the controller models)."""
    from delta_pin import DeltaParams, MotorParams

    return MotorParams.example().apply_to(DeltaParams())


def identified():
    """The lumped model identified from the plant's excitation run (an ``Identification``)."""
    from delta_pin import MotorParams
    from delta_pin.identify import identify, optimize_excitation

    exc = optimize_excitation(plant_robot(), motor=MotorParams.example(), iterations=0, seed=EXCITATION_SEED).excitation
    return identify(plant_robot(), *plant_run(exc, seed=0), "lumped")


def held_out_rms(fit, n: int) -> list[float]:
    """RMS per motor [N·m] of the identified model's torques against the plant's noisy ones on trajectory ``n``."""
    from delta_pin.straight_line import builtin_trajectory

    joints, measured = plant_run(builtin_trajectory(n, plant_robot()), seed=n)
    return np.sqrt(np.mean((fit.predict(joints) - measured) ** 2, axis=0)).tolist()


ADAMS_ARM_SHAFT_INERTIA = 0.468  # the ADAMS arm's inertia about its shaft [kg·m²] (the plant's layout)


def identified_values(fit) -> dict:
    """The friction per motor (viscous [N·m·s/rad], Coulomb [N·m]) and each arm's inertia about its shaft, rotor
    included [kg·m²] (the base parameter ``arm{i}.Iyy``), of an identification."""
    value = dict(zip(fit.names, fit.values, strict=True))
    labels = [fit.base.labels[j] for j in fit.base_rows]
    return {"viscous": [float(value[f"viscous{i}"]) for i in (1, 2, 3)],
            "coulomb": [float(value[f"coulomb{i}"]) for i in (1, 2, 3)],
            "arm_shaft_inertia_kg_m2": [float(fit.base_values[labels.index(f"arm{i}.Iyy")]) for i in (1, 2, 3)]}


def study(trajectories: tuple[int, ...] = TRAJECTORIES) -> dict:
    """The identified friction and arms' shaft inertia (per motor) and the held-out RMS per trajectory."""
    from delta_pin import MotorParams

    fit = identified()
    out = {"noise_Nm": NOISE_NM, "plant_viscous": VISCOUS, "plant_coulomb": COULOMB,
           "plant_arm_shaft_inertia_kg_m2": ADAMS_ARM_SHAFT_INERTIA + MotorParams.example().reflected_inertia,
           **identified_values(fit), "held_out_rms_Nm": {}}
    for n in tqdm(trajectories, desc="held-out trajectories", file=sys.stderr, disable=not sys.stderr.isatty()):
        out["held_out_rms_Nm"][str(n)] = held_out_rms(fit, n)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", type=Path, metavar="JSON", help="store the study's numbers in this file")
    args = parser.parse_args(argv)
    result = study()
    print(f"friction: viscous {np.round(result['viscous'], 3)} (plant {VISCOUS}), "
          f"Coulomb {np.round(result['coulomb'], 3)} (plant {COULOMB}); arms' shaft inertia "
          f"{np.round(result['arm_shaft_inertia_kg_m2'], 4)} kg·m² "
          f"(plant {result['plant_arm_shaft_inertia_kg_m2']:.4f})")
    for n, rms in result["held_out_rms_Nm"].items():
        print(f"trajectory {n}: held-out RMS {' / '.join(f'{v:.3f}' for v in rms)} N·m (noise {NOISE_NM})")
    if args.write is not None:
        args.write.parent.mkdir(parents=True, exist_ok=True)
        args.write.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
