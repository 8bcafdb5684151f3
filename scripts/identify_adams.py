"""The identification study on the thesis's ADAMS runs (the README's "Dynamic identification" numbers).

Identifies the lumped and the ADAMS layouts' masses m1, m2, mp and the motor friction on ADAMS trajectories
1–4, 6, 7 (smooth region: 10 ADAMS samples excluded around each acceleration switch), the rotor inertia
fixed at ADAMS's 0 (``rotor=False``, ``delta-pin identify --no-rotor``: the ADAMS model has no rotor), predicts
the held-out trajectories 5 and 8, and cross-validates (each of the six training trajectories left out in
turn); prints the held-out RMS per motor next to the hand-built mass models' and the identified base
parameters next to the ADAMS model's known values (the ``adams`` layout of the thesis robot). Last, what the
default identification (each motor's rotor free, m2 fixed) gives on the same data, per layout.

    python scripts/identify_adams.py [--figures docs/identify]

``--figures DIR`` also draws the study (the README's figures): ``adams.png``, ADAMS's torques on the held-out
trajectories 5 and 8 against the identified model's and the best hand-built model's (``lumped``), per motor, in
the smooth region, with their differences from ADAMS below each; ``adams_rms.png``, the held-out RMS of the
identified and the three hand-built models per trajectory, the cross-validation included.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from delta_pin import DeltaParams
from delta_pin.analysis.adams import AdamsRun, adams_run
from delta_pin.dynamics import delta_model, torques
from delta_pin.identify import Identification, identify, standard_parameters
from delta_pin.kinematics import JointMotion
from delta_pin.motion import take

MASS_MODELS = ("lumped", "distributed", "adams")
TRAIN, HELD_OUT = (1, 2, 3, 4, 6, 7), (5, 8)


def concat(motions: list[JointMotion]) -> JointMotion:
    return JointMotion(*[np.concatenate([getattr(m, f) for m in motions]) for f in ("p", "v", "a", "q", "qd", "qdd")])


def draw_held_out(runs: dict[int, AdamsRun], fit: Identification, robot: DeltaParams, path: Path) -> None:
    """``adams.png``: per held-out trajectory (columns) and motor (rows), ADAMS's torque, the identified model's and
    the hand-built lumped model's [N·m] over time, the samples near the acceleration switches left out (gaps), and
    below each the models' differences from ADAMS."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(6, len(HELD_OUT), figsize=(12, 11.5), sharex="col",
                             gridspec_kw={"height_ratios": (3, 1.3) * 3})
    for col, n in enumerate(HELD_OUT):
        run = runs[n]
        gap = np.where(run.smooth[:, None], 1.0, np.nan)  # NaN breaks the lines where the fit saw no samples
        adams = run.tau * gap
        models = {"identified (lumped layout)": (fit.predict(run.motion) * gap, "tab:blue", "-"),
                  "hand-built lumped": (torques(robot, run.motion, mass_model="lumped") * gap, "tab:orange", "--")}
        for k in range(3):
            ax, err = axes[2 * k, col], axes[2 * k + 1, col]
            ax.plot(run.t, adams[:, k], color="k", lw=2.2, alpha=0.45, label="ADAMS")
            for label, (tau, colour, style) in models.items():
                rms = float(np.sqrt(np.nanmean((tau[:, k] - adams[:, k]) ** 2)))
                ax.plot(run.t, tau[:, k], color=colour, ls=style, lw=1.0, label=f"{label} (RMS {rms:.3f} N·m)")
                err.plot(run.t, tau[:, k] - adams[:, k], color=colour, ls=style, lw=1.0)
            err.axhline(0.0, color="k", lw=0.6, alpha=0.45)
            ax.set_ylabel(f"τ{k + 1} [N·m]")
            err.set_ylabel("model − ADAMS\n[N·m]", fontsize=8)
            ax.legend(fontsize=7, loc="best")
            for a in (ax, err):
                a.grid(True, alpha=0.3)
            if k == 0:
                ax.set_title(f"held-out trajectory {n}", fontsize=10)
        axes[-1, col].set_xlabel("time t [s] (gaps: 10 ADAMS samples around each acceleration switch)")
    fig.suptitle("ADAMS vs the model identified on trajectories 1–4, 6, 7 vs the hand-built lumped model")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def draw_rms(bars: dict[str, dict[str, float]], path: Path) -> None:
    """``adams_rms.png``: pooled RMS against ADAMS [N·m] per trajectory (groups) of each model (bars)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(bars)
    models = list(next(iter(bars.values())))
    fig, ax = plt.subplots(figsize=(11, 4.5))
    width = 0.8 / len(models)
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
    for j, (model, colour) in enumerate(zip(models, colours, strict=True)):
        x = np.arange(len(groups)) + (j - (len(models) - 1) / 2) * width
        values = [bars[g][model] for g in groups]
        ax.bar(x, values, width, color=colour, label=model)
        for xi, v in zip(x, values, strict=True):
            ax.text(xi, v, f"{v:.2f}", ha="center", va="bottom", fontsize=6, rotation=90)
    ax.axvline(len(HELD_OUT) - 0.5, color="0.4", ls=":")
    ax.set_xticks(np.arange(len(groups)), groups)
    ax.set_ylabel("RMS against ADAMS, motors pooled [N·m]")
    ax.set_xlabel("trajectory (held out: identified on 1–4, 6, 7 | cross-validation: identified on the other five)")
    ax.set_title("held-out torque error: the identified model vs the hand-built mass models")
    ax.margins(y=0.12)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figures", type=Path, metavar="DIR", help="draw adams.png and adams_rms.png into DIR")
    args = parser.parse_args()
    robot = DeltaParams()
    runs = {n: adams_run(robot, n) for n in range(1, 9)}

    def smooth(ns: tuple[int, ...]) -> tuple[JointMotion, np.ndarray]:
        return (concat([take(runs[n].motion, np.flatnonzero(runs[n].smooth)) for n in ns]),
                np.concatenate([runs[n].tau[runs[n].smooth] for n in ns]))

    def rms(pred: np.ndarray, ref: np.ndarray) -> np.ndarray:
        return np.sqrt(np.mean((pred - ref) ** 2, axis=0))

    joints, tau = smooth(TRAIN)
    fits = {m: identify(robot, joints, tau, m, rotor=False) for m in ("lumped", "adams")}
    bars: dict[str, dict[str, float]] = {}

    def pooled(pred: np.ndarray, ref: np.ndarray) -> float:
        return float(np.sqrt(np.mean((pred - ref) ** 2)))
    print("held-out RMS against ADAMS [N·m], motors 1 / 2 / 3 (pooled)")
    for n in (*HELD_OUT, None):
        hj, ht = smooth(HELD_OUT) if n is None else smooth((n,))
        label = "5 and 8" if n is None else str(n)
        cells = {f"identified ({m})": fit.predict(hj) for m, fit in fits.items()}
        cells |= {f"hand-built {m}": torques(robot, hj, mass_model=m) for m in MASS_MODELS}
        if n is not None:
            bars[f"{n} (held out)"] = {"identified": pooled(cells["identified (lumped)"], ht),
                                       **{m: pooled(cells[f"hand-built {m}"], ht) for m in MASS_MODELS}}
        for name, pred in cells.items():
            r = rms(pred, ht)
            print(f"  trajectory {label:8s} {name:24s} {' / '.join(f'{v:.3f}' for v in r)}"
                  f"  ({np.sqrt(np.mean(r**2)):.3f})")
    print("cross-validation (lumped): each training trajectory left out, pooled RMS [N·m]")
    for n in TRAIN:
        rest = tuple(k for k in TRAIN if k != n)
        fit = identify(robot, *smooth(rest), "lumped", rotor=False)
        hj, ht = smooth((n,))
        bars[f"{n} (CV)"] = {"identified": pooled(fit.predict(hj), ht),
                             **{m: pooled(torques(robot, hj, mass_model=m), ht) for m in MASS_MODELS}}
        best = min(bars[f"{n} (CV)"][m] for m in MASS_MODELS)
        print(f"  left out {n}: identified {bars[f'{n} (CV)']['identified']:.3f}, best hand-built {best:.3f}")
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
    print("with each motor's rotor free (the default; m2 fixed at 0.6575 kg): held out 5 / 8, pooled RMS [N·m]")
    for m in ("lumped", "adams"):
        free = identify(robot, joints, tau, m)
        held = [pooled(free.predict(smooth((n,))[0]), smooth((n,))[1]) for n in HELD_OUT]
        rotors = " / ".join(f"{v:.4f}" for n, v in zip(free.names, free.values, strict=True) if n.startswith("rotor"))
        print(f"  {m:7s} {' / '.join(f'{v:.3f}' for v in held)}; rotors {rotors} kg·m²"
              f"{' (at the bound 0)' if all(free.at_bound[2:5]) else ''}; m1 {free.values[0]:.4f}, "
              f"mp {free.values[1]:.4f} kg")
    if args.figures is not None:
        args.figures.mkdir(parents=True, exist_ok=True)
        draw_held_out(runs, fits["lumped"], robot, args.figures / "adams.png")
        draw_rms(bars, args.figures / "adams_rms.png")
        print(f"wrote {args.figures / 'adams.png'} and {args.figures / 'adams_rms.png'}")


if __name__ == "__main__":
    main()
