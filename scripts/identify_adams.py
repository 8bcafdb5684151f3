"""The identification study on the thesis's ADAMS runs (the README's "Dynamic identification" numbers).

Identifies the lumped and the ADAMS layouts' free masses and the motor friction on ADAMS trajectories
1–4, 6, 7 (smooth region: 10 ADAMS samples excluded around each acceleration switch), predicts the
held-out trajectories 5 and 8, and cross-validates (each of the six training trajectories left out in
turn); prints the held-out RMS per motor next to the hand-built mass models' and the identified base
parameters next to the ADAMS model's known values (the ``adams`` layout of the thesis robot).

    python scripts/identify_adams.py
"""

from __future__ import annotations

import numpy as np

from delta_pin import DeltaParams
from delta_pin.analysis.adams import adams_run
from delta_pin.dynamics import delta_model, torques
from delta_pin.identify import identify, standard_parameters
from delta_pin.kinematics import JointMotion
from delta_pin.motion import take

MASS_MODELS = ("lumped", "distributed", "adams")
TRAIN, HELD_OUT = (1, 2, 3, 4, 6, 7), (5, 8)


def concat(motions: list[JointMotion]) -> JointMotion:
    return JointMotion(*[np.concatenate([getattr(m, f) for m in motions]) for f in ("p", "v", "a", "q", "qd", "qdd")])


def main() -> None:
    robot = DeltaParams()
    runs = {n: adams_run(robot, n) for n in range(1, 9)}

    def smooth(ns: tuple[int, ...]) -> tuple[JointMotion, np.ndarray]:
        return (concat([take(runs[n].motion, np.flatnonzero(runs[n].smooth)) for n in ns]),
                np.concatenate([runs[n].tau[runs[n].smooth] for n in ns]))

    def rms(pred: np.ndarray, ref: np.ndarray) -> np.ndarray:
        return np.sqrt(np.mean((pred - ref) ** 2, axis=0))

    joints, tau = smooth(TRAIN)
    fits = {m: identify(robot, joints, tau, m) for m in ("lumped", "adams")}
    print("held-out RMS against ADAMS [N·m], motors 1 / 2 / 3 (pooled)")
    for n in (*HELD_OUT, None):
        hj, ht = smooth(HELD_OUT) if n is None else smooth((n,))
        label = "5 and 8" if n is None else str(n)
        cells = {f"identified ({m})": fit.predict(hj) for m, fit in fits.items()}
        cells |= {f"hand-built {m}": torques(robot, hj, mass_model=m) for m in MASS_MODELS}
        for name, pred in cells.items():
            r = rms(pred, ht)
            print(f"  trajectory {label:8s} {name:24s} {' / '.join(f'{v:.3f}' for v in r)}"
                  f"  ({np.sqrt(np.mean(r**2)):.3f})")
    print("cross-validation (lumped): each training trajectory left out, pooled RMS [N·m]")
    for n in TRAIN:
        rest = tuple(k for k in TRAIN if k != n)
        fit = identify(robot, *smooth(rest), "lumped")
        hj, ht = smooth((n,))
        best = min(float(np.sqrt(np.mean((torques(robot, hj, mass_model=m) - ht) ** 2))) for m in MASS_MODELS)
        print(f"  left out {n}: identified {np.sqrt(np.mean((fit.predict(hj) - ht) ** 2)):.3f}, best hand-built "
              f"{best:.3f}")
    fit = fits["lumped"]
    known = fit.base.values(standard_parameters(delta_model(robot, "adams")))
    print("identified parameters:")
    for name, v, s in zip(fit.names, fit.values, fit.se, strict=True):
        print(f"  {name:10s} {v:.4f} ± {s:.4f}")
    print(f"  condition number {fit.condition_number:.1f}; samples {fit.samples}; residual RMS "
          f"{' / '.join(f'{v:.3f}' for v in fit.rms)} N·m")
    print("base parameters: identified (lumped) / identified (adams) / the ADAMS model's known values")
    for j, lead in enumerate(fit.base_rows):
        print(f"  {fit.base.labels[lead]:12s} {fit.base_values[j]:.4f} / {fits['adams'].base_values[j]:.4f} / "
              f"{known[lead]:.4f} {fit.base.unit(lead)}")
    print("adams layout's masses identified:", dict(zip(fits["adams"].names[:3], fits["adams"].values[:3].round(4),
                                                       strict=True)))


if __name__ == "__main__":
    main()
