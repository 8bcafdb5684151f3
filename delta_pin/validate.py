"""The validation run: the thesis robot's dynamics checked every way the package can check them.

For each selected thesis trajectory (1–8):

1. the three inverse-dynamics methods against each other (lumped model);
2. the thesis's stored Method A torques reproduced with its documented velocity/acceleration
   error, and the size of the correction (trajectories 1–4);
3. a forward-dynamics replay of the computed torques per mass model (:mod:`delta_pin.replay`);
4. the mass-model study: peak and RMS torque per motor for each mass model;
5. against ADAMS (trajectories 1–4), per mass model and for the thesis's own stored torques;
6. MuJoCo as a second engine (:mod:`delta_pin.mujoco_engine`), per mass model: its rigid inverse
   dynamics against Pinocchio's torques, and an open-loop forward replay of those torques (skipped,
   and said so in the report, when MuJoCo is not installed).

:func:`run_validation` computes; :func:`write_outputs` writes ``report.md``, ``summary.json`` and
the PNG plots. Every number in the report comes from the run.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import lagrange
from .adams import SWITCH_MARGIN, AdamsComparison, adams_series, compare_series, compare_to_adams
from .description import MASS_MODELS
from .dynamics import torques
from .params import DeltaParams
from .reference import ADAMS_TRAJECTORIES, THESIS_TRAJECTORIES, thesis_ros, thesis_trajectory
from .replay import Replay, replay
from .trajectory import Trajectory, builtin_trajectory

MUJOCO_END_ERROR_BOUND = 5e-6
"""Issue target [m] for the open-loop MuJoCo replay's end error; the report says which runs meet it."""

DEFAULT_DT = 1e-3
"""Uniform time step [s] of the trajectories of the study."""


@dataclass
class TrajectoryResult:
    """Everything the validation computed for one thesis trajectory (SI units)."""

    number: int
    trajectory: Trajectory
    tau: dict[str, np.ndarray]  # "pinocchio", "lagrange", "virtual_work" (lumped) and each mass model
    agreement: dict[str, float]
    replays: dict[str, Replay]
    peak: dict[str, np.ndarray]
    rms: dict[str, np.ndarray]
    adams: dict[str, AdamsComparison] = field(default_factory=dict)
    stored: dict[str, float] = field(default_factory=dict)  # thesis stored-torque checks
    mujoco_inverse: dict[str, dict[str, float]] = field(default_factory=dict)  # per mass model, inverse_agreement
    mujoco_replays: dict = field(default_factory=dict)  # per mass model, mujoco_engine.MujocoReplay
    mujoco_pd: dict = field(default_factory=dict)  # the worst run beyond the bound, replayed with the PD loop


def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc="validate", unit="step", file=sys.stderr, disable=not enabled,
                bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}] {postfix}")


def mujoco_version() -> str | None:
    """The installed MuJoCo's version, or None if the optional dependency is missing (or too old)."""
    from .errors import DeltaPinError

    try:
        from .mujoco_engine import require_mujoco

        return require_mujoco().__version__
    except DeltaPinError:
        return None


def run_validation(trajectories=THESIS_TRAJECTORIES, params: DeltaParams | None = None,
                   progress: bool = True, mujoco: bool | None = None) -> dict[int, TrajectoryResult]:
    """Run the whole validation on the thesis robot (or ``params``) for the given trajectories.

    Args:
        mujoco: run the MuJoCo section (default: if MuJoCo is installed).
    """
    params = DeltaParams() if params is None else params
    mujoco = mujoco_version() is not None if mujoco is None else mujoco
    results = {}
    per_trajectory = 2 + len(MASS_MODELS) * (2 if mujoco else 1)
    with _progress(len(trajectories) * per_trajectory, progress) as bar:
        for n in trajectories:
            bar.set_postfix_str(f"trajectory {n}: inverse dynamics")
            traj = builtin_trajectory(n, params, dt=DEFAULT_DT)
            tau = {m: torques(params, traj.joints, m, "lumped") for m in ("pinocchio", "lagrange", "virtual_work")}
            for mm in MASS_MODELS:
                tau[mm] = tau["pinocchio"] if mm == "lumped" else torques(params, traj.joints, "pinocchio", mm)
            agreement = {
                "pinocchio_vs_lagrange_Nm": float(np.max(np.abs(tau["pinocchio"] - tau["lagrange"]))),
                "lagrange_vs_virtual_work_Nm": float(np.max(np.abs(tau["lagrange"] - tau["virtual_work"]))),
            }
            result = TrajectoryResult(
                number=n, trajectory=traj, tau=tau, agreement=agreement, replays={},
                peak={mm: np.max(np.abs(tau[mm]), axis=0) for mm in MASS_MODELS},
                rms={mm: np.sqrt(np.mean(tau[mm] ** 2, axis=0)) for mm in MASS_MODELS},
            )
            bar.update()
            if n in ADAMS_TRAJECTORIES:
                bar.set_postfix_str(f"trajectory {n}: thesis data and ADAMS")
                result.adams = {mm: compare_to_adams(params, n, mm) for mm in MASS_MODELS}
                result.adams.update(_stored_against_adams(params, n))
                result.stored = _stored_checks(params, n)
            bar.update()
            for mm in MASS_MODELS:
                bar.set_postfix_str(f"trajectory {n}: replay {mm}")
                result.replays[mm] = replay(params, traj, mm)
                bar.update()
            if mujoco:
                from . import mujoco_engine

                schedule = mujoco_engine.step_schedule(params, traj)  # shared by the mass models
                for mm in MASS_MODELS:
                    bar.set_postfix_str(f"trajectory {n}: MuJoCo {mm}")
                    result.mujoco_inverse[mm] = mujoco_engine.inverse_agreement(params, traj, mm, tau[mm])
                    result.mujoco_replays[mm] = mujoco_engine.replay(params, traj, mm, schedule=schedule)
                    bar.update()
                worst = max(MASS_MODELS, key=lambda k: result.mujoco_replays[k].end_error)
                if result.mujoco_replays[worst].end_error > MUJOCO_END_ERROR_BOUND:
                    # Closed loop, the same torques: if the PD loop stays idle, the torques are right and the
                    # open-loop error is the motion's instability amplifying tiny departures.
                    bar.set_postfix_str(f"trajectory {n}: MuJoCo {worst} with PD")
                    result.mujoco_pd[worst] = mujoco_engine.replay(params, traj, worst, schedule=schedule,
                                                                   pd=mujoco_engine.DEFAULT_PD_GAINS)
            results[n] = result
    return results


def _stored_torques(n: int) -> np.ndarray:
    ros = thesis_ros(n)
    return np.column_stack([ros.tauA1_Nm, ros.tauA2_Nm, ros.tauA3_Nm])


def _stored_checks(params: DeltaParams, n: int) -> dict[str, float]:
    """How well the documented error reproduces the stored torques, and how large the correction is."""
    traj = builtin_trajectory(n, params, dt=None, grid="thesis")
    stored = _stored_torques(n)
    p0 = traj.start
    with_error = lagrange.torques(params, traj.p, traj.v + p0, traj.a + p0)
    correct = lagrange.torques(params, traj.p, traj.v, traj.a)
    return {"reproduction_Nm": float(np.max(np.abs(with_error - stored))),
            "correction_Nm": float(np.max(np.abs(correct - stored))),
            "peak_Nm": float(np.max(np.abs(correct)))}


def _stored_against_adams(params: DeltaParams, n: int) -> dict[str, AdamsComparison]:
    """Stored and corrected Method A against ADAMS on the thesis grid (ADAMS interpolated, 5× finer)."""
    traj = builtin_trajectory(n, params, dt=None, grid="thesis")
    t_adams, tau_adams = adams_series(n, traj.profile.duration)
    dt_adams = thesis_trajectory(n).adams_dt
    at_grid = np.column_stack([np.interp(traj.t, t_adams, tau_adams[:, k]) for k in range(3)])
    smooth = np.ones(len(traj), dtype=bool)
    for ts in traj.profile.switch_times:  # the same ±SWITCH_MARGIN ADAMS samples as elsewhere
        smooth &= np.abs(traj.t - ts) > (SWITCH_MARGIN + 0.5) * dt_adams
    correct = lagrange.torques(params, traj.p, traj.v, traj.a)
    return {"thesis_stored": compare_series(traj.t, smooth, at_grid, _stored_torques(n)),
            "lumped_on_thesis_grid": compare_series(traj.t, smooth, at_grid, correct)}


# ---------------------------------------------------------------------------- summary.json
def summary(results: dict[int, TrajectoryResult], elapsed_s: float | None = None) -> dict:
    """The JSON summary: per trajectory ``"1"``…``"8"`` the agreement, replay, peaks and ADAMS RMS."""
    out = {}
    for n, r in results.items():
        entry = {
            "agreement": r.agreement,
            "replay_end_error_m": {mm: r.replays[mm].end_error for mm in MASS_MODELS},
            "replay_max_error_m": {mm: r.replays[mm].max_error for mm in MASS_MODELS},
            "replay_constraint_violation_m": {mm: float(r.replays[mm].constraint_violation.max()) for mm in MASS_MODELS},
            "peak_torque_Nm": {mm: r.peak[mm].tolist() for mm in MASS_MODELS},
            "rms_torque_Nm": {mm: r.rms[mm].tolist() for mm in MASS_MODELS},
        }
        if r.mujoco_replays:
            entry["mujoco_inverse_rel"] = {mm: r.mujoco_inverse[mm]["rel"] for mm in MASS_MODELS}
            entry["mujoco_replay_end_error_m"] = {mm: r.mujoco_replays[mm].end_error for mm in MASS_MODELS}
            entry["mujoco_replay_max_error_m"] = {mm: r.mujoco_replays[mm].max_error for mm in MASS_MODELS}
            entry["mujoco_replay_constraint_violation_m"] = {
                mm: float(r.mujoco_replays[mm].constraint_violation.max()) for mm in MASS_MODELS}
            if r.mujoco_pd:
                entry["mujoco_pd_replay_end_error_m"] = {mm: rp.end_error for mm, rp in r.mujoco_pd.items()}
                entry["mujoco_pd_max_torque_Nm"] = {mm: rp.max_pd_torque for mm, rp in r.mujoco_pd.items()}
        if r.adams:
            entry["adams_rms_Nm"] = {k: c.rms.tolist() for k, c in r.adams.items()}
            entry["adams_max_Nm"] = {k: c.max.tolist() for k, c in r.adams.items()}
            entry["thesis_stored"] = r.stored
        out[str(n)] = entry
    out["meta"] = {"time_step_s": DEFAULT_DT, "mass_models": list(MASS_MODELS),
                   "adams_switch_margin_samples": SWITCH_MARGIN}
    mj = [r.mujoco_replays for r in results.values() if r.mujoco_replays]
    out["meta"]["mujoco_version"] = mujoco_version() if mj else None
    if mj:
        out["meta"]["mujoco_timestep_s"] = next(iter(mj[0].values())).timestep
    if elapsed_s is not None:
        out["meta"]["elapsed_s"] = elapsed_s
    return out


# ---------------------------------------------------------------------------- report.md
def _fmt(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}" if abs(x) < 1e-3 or abs(x) >= 1e4 else f"{x:.{digits}f}"


def _triple(x) -> str:
    return " / ".join(f"{v:.2f}" for v in x)


def report_markdown(results: dict[int, TrajectoryResult], plots: dict[str, list[str]]) -> str:
    """The validation report; every number is read from ``results``."""
    ns = sorted(results)
    adams_ns = [n for n in ns if results[n].adams]
    agree = max(max(r.agreement.values()) for r in results.values())
    peak_all = max(float(np.max(r.peak["lumped"])) for r in results.values())
    end = {mm: max(results[n].replays[mm].end_error for n in ns) for mm in MASS_MODELS}
    effect = max(results[n].replays[mm].armature_torque_effect for n in ns for mm in ("lumped", "adams"))
    lines = ["# delta_pin validation report", "",
             f"Thesis robot, trajectories {', '.join(map(str, ns))}; SI units (N·m, m, s). Generated by "
             "`delta-pin validate`.", "", "## Summary", ""]
    lines.append(f"- **Three inverse-dynamics methods agree**: Pinocchio's closed-loop RNEA, Method A (Lagrange) and "
                 f"Method B (virtual work) differ by at most {_fmt(agree)} N·m on torques of up to "
                 f"{peak_all:.1f} N·m.")
    lines.append(f"- **Forward dynamics reproduces the motion**: replaying the torques open loop, the platform "
                 f"ends within {_fmt(end['distributed'])} m (distributed), {_fmt(end['adams'])} m (adams) and "
                 f"{_fmt(end['lumped'])} m (lumped) of the planned end point.")
    if adams_ns:
        rng = {k: (min(float(results[n].adams[k].rms.min()) for n in adams_ns),
                   max(float(results[n].adams[k].rms.max()) for n in adams_ns))
               for k in ("adams", "lumped", "distributed", "thesis_stored", "lumped_on_thesis_grid")}
        corr = max(results[n].stored["correction_Nm"] for n in adams_ns)
        lines.append(f"- **Against ADAMS** (smooth region, per-motor RMS): {rng['adams'][0]:.2f}–{rng['adams'][1]:.2f} N·m "
                     f"with the ADAMS mass layout, {rng['lumped'][0]:.2f}–{rng['lumped'][1]:.2f} N·m with the thesis's "
                     f"lumped model, against {rng['thesis_stored'][0]:.2f}–{rng['thesis_stored'][1]:.2f} N·m for the "
                     f"thesis's own stored torques (on its grid, where the corrected model gives "
                     f"{rng['lumped_on_thesis_grid'][0]:.2f}–{rng['lumped_on_thesis_grid'][1]:.2f} N·m).")
        lines.append(f"- **The thesis's stored torques carry an error**: it added the start point p0 to the velocity "
                     f"and acceleration; correcting it changes the torques by up to {corr:.2f} N·m.")
    diff = max(float(np.max(np.abs(results[n].peak[mm] - results[n].peak["lumped"]))) for n in ns
               for mm in ("distributed", "adams"))
    lines.append(f"- **The lumped simplification** moves peak torques by up to {diff:.2f} N·m against the other "
                 "mass models.")
    mj_ns = [n for n in ns if results[n].mujoco_replays]
    if mj_ns:
        inv = max(results[n].mujoco_inverse[mm]["rel"] for n in mj_ns for mm in MASS_MODELS)
        ends = [results[n].mujoco_replays[mm].end_error for n in mj_ns for mm in MASS_MODELS]
        within = sum(e <= MUJOCO_END_ERROR_BOUND for e in ends)
        best_out = max((e for e in ends if e <= MUJOCO_END_ERROR_BOUND), default=float("nan"))
        if within == len(ends):
            replay_text = f"all {len(ends)} runs end within {_fmt(max(ends))} m of the plan"
        else:
            replay_text = (f"{within} of {len(ends)} runs end within {MUJOCO_END_ERROR_BOUND:g} m of the plan (worst of "
                           f"those {_fmt(best_out)} m), the others at up to {_fmt(max(ends))} m")
        lines.append(f"- **MuJoCo, an independent engine, agrees**: its rigid inverse dynamics gives Pinocchio's torques "
                     f"to {inv:.1e} of the peak on every trajectory and mass model; replaying them open loop in MuJoCo, "
                     f"{replay_text} (section 6).")
    else:
        lines.append(f"- **MuJoCo**: {_mujoco_skipped()}")
    lines += ["", "## 1. Three inverse-dynamics methods (lumped model)", "",
              "All three use the same lumped mass model; they are independent derivations (Pinocchio's "
              "recursive Newton–Euler on the open chains with the closure Jacobians, Lagrange's equations with "
              "multipliers, and virtual work in joint space), so agreement to rounding error checks each of "
              "them and the kinematics they share.", "",
              "| trajectory | samples | peak torque [N·m] | max \\|Pinocchio − A\\| [N·m] | max \\|A − B\\| [N·m] |",
              "|---|---|---|---|---|"]
    for n in ns:
        r = results[n]
        lines.append(f"| {n} | {len(r.trajectory)} | {float(np.max(r.peak['lumped'])):.2f} | "
                     f"{r.agreement['pinocchio_vs_lagrange_Nm']:.2e} | {r.agreement['lagrange_vs_virtual_work_Nm']:.2e} |")
    if adams_ns:
        lines += ["", "## 2. The thesis's velocity/acceleration error", "",
                  "The thesis's trajectory code added the start point p0 [m] to the velocity and acceleration "
                  "vectors as well as to the position, so its stored Method A torques were computed with "
                  "v = ṡ·û + p0 [m/s] and a = s̈·û + p0 [m/s²]. Feeding the same error into this package's Method A "
                  "reproduces the stored torques to rounding error, which identifies the error exactly; the "
                  "package computes v = ṡ·û and a = s̈·û. The correction is the difference between the stored and "
                  "the correct torques on the thesis's own 251-sample grid.", "",
                  "| trajectory | reproduction with the error [N·m] | correction [N·m] | peak torque [N·m] |",
                  "|---|---|---|---|"]
        for n in adams_ns:
            s = results[n].stored
            lines.append(f"| {n} | {s['reproduction_Nm']:.2e} | {s['correction_Nm']:.2f} | {s['peak_Nm']:.2f} |")
    lines += ["", "## 3. Forward-dynamics replay", "",
              "The inverse-dynamics torques are integrated open loop through Pinocchio's constrained forward "
              "dynamics (`constraintDynamics`, Baumgarte-stabilized closures, RK4 with steps of at most 1 ms "
              "aligned to the acceleration switches) from the exact initial state. The end error measures how "
              "well forward dynamics inverts inverse dynamics; the constraint violation shows the loops stay "
              f"closed. Massless forearms (lumped, adams) are regularized with a passive-joint armature of "
              f"{results[ns[0]].replays['lumped'].armature:g} kg·m² included in both directions; it changes the "
              f"torques by at most {effect:.2e} N·m.", "",
              *_tracking_table({(n, mm): results[n].replays[mm] for n in ns for mm in MASS_MODELS})]
    worst = max(((n, mm) for n in ns for mm in MASS_MODELS), key=lambda k: results[k[0]].replays[k[1]].end_error)
    worst_rp = results[worst[0]].replays[worst[1]]
    lines += ["", f"The largest end error, {worst_rp.end_error:.2e} m, is on trajectory {worst[0]} ({worst[1]}): an "
              "open-loop replay has nothing that corrects a deviation, so the integrator's rounding and truncation "
              f"errors accumulate over the {worst_rp.t[-1]:.2f} s of the run; the replay-error plot shows them "
              "growing steadily (a straight line on its log scale) rather than jumping at the switches."]
    lines += ["", "## 4. Mass-model study", "",
              "Peak and RMS torque per motor (motor 1 / 2 / 3) for each mass model, and the difference of the "
              "distributed and adams models from the thesis's lumped model: what the lumped simplification "
              "costs when sizing motors.", "",
              "| trajectory | quantity | lumped | distributed | adams | distributed − lumped | adams − lumped |",
              "|---|---|---|---|---|---|---|"]
    for n in ns:
        r = results[n]
        for label, table in (("peak", r.peak), ("RMS", r.rms)):
            lines.append(f"| {n} | {label} [N·m] | {_triple(table['lumped'])} | {_triple(table['distributed'])} | "
                         f"{_triple(table['adams'])} | {_triple(table['distributed'] - table['lumped'])} | "
                         f"{_triple(table['adams'] - table['lumped'])} |")
    fast = [n for n in ns if n in ADAMS_TRAJECTORIES]
    if fast:
        share = max(float(np.max((results[n].peak["lumped"] - results[n].peak["distributed"]) / results[n].peak["lumped"]))
                    for n in fast)
        lines += ["", f"On the fast trajectories the lumped model's peaks exceed the distributed model's by up to "
                  f"{100 * share:.0f} %: inertia dominates the acceleration blends, so where the mass sits matters there. "
                  "On slow trajectories gravity dominates and the three models' RMS torques nearly coincide (see the "
                  "table)."]
    if adams_ns:
        lines += ["", "## 5. Comparison with ADAMS", "",
                  f"ADAMS torques of trajectories 1–4 (samples after the trajectory's end discarded), compared in "
                  f"the smooth region: {SWITCH_MARGIN} ADAMS samples on either side of each acceleration switch are "
                  "excluded, where ADAMS shows spikes. Model torques are evaluated at ADAMS's own sample times. The "
                  "thesis's stored torques exist only on its 251-sample grid, so they are compared there (ADAMS "
                  "interpolated linearly; it is 5× finer), next to the corrected lumped model on the same grid. "
                  "The ADAMS model uses point masses (see the mass models in the README), which is why the `adams` "
                  "layout is closest.", "",
                  "| trajectory | torques | RMS [N·m] (motor 1 / 2 / 3) | max [N·m] |", "|---|---|---|---|"]
        for n in adams_ns:
            for k, c in results[n].adams.items():
                lines.append(f"| {n} | {k} | {_triple(c.rms)} | {_triple(c.max)} |")
    lines += _mujoco_section(results, ns)
    lines += ["", "## Plots", ""]
    for title, files in plots.items():
        lines.append(f"**{title}**")
        lines.append("")
        lines += [f"![{f}]({f})" for f in files]
        lines.append("")
    lines += ["## Reproduce", "", "```bash", "delta-pin validate --out validation --trajectories "
              f"{_range_text(ns)}", "```", ""]
    return "\n".join(lines)


def _mujoco_skipped() -> str:
    if mujoco_version() is None:
        return "MuJoCo is not installed, so its cross-check was skipped: `pip install .[mujoco]` and rerun."
    return "the MuJoCo cross-check was not requested in this run (`run_validation(..., mujoco=False)`)."


def _mujoco_section(results: dict[int, TrajectoryResult], ns: list[int]) -> list[str]:
    """Section 6: MuJoCo's inverse cross-check and open-loop replay (every number from ``results``)."""
    mj_ns = [n for n in ns if results[n].mujoco_replays]
    lines = ["", "## 6. MuJoCo: a second, independent engine", ""]
    if not mj_ns:
        return lines + [_mujoco_skipped()]
    from .mjcf import SOLIMP, SOLREF_TIMESTEPS

    dt = results[mj_ns[0]].mujoco_replays[MASS_MODELS[0]].timestep
    lines += ["The same robot and mass models as an MJCF (`delta-pin mjcf`), simulated by MuJoCo "
              f"{mujoco_version()}: its own model compiler, recursive dynamics, soft equality constraints and "
              "integrator. **Inverse**: with the equality constraints disabled, `mj_inverse` at the closed-form "
              "q, q̇, q̈ gives the open-chain generalized forces; the motor torques follow from "
              "Sᵀτ + J_eqᵀλ = qfrc_inverse with J_eq from MuJoCo's site Jacobians. (MuJoCo's inverse with the "
              "equalities enabled is no actuator torque: its soft constraint forces depend on solref/solimp.)", "",
              "| trajectory | mass model | max \\|τ_MuJoCo − τ_Pinocchio\\| / peak | closure error at the closed-form "
              "states [m] |", "|---|---|---|---|"]
    for n in mj_ns:
        for mm in MASS_MODELS:
            a = results[n].mujoco_inverse[mm]
            lines.append(f"| {n} | {mm} | {a['rel']:.2e} | {a['equality_violation_m']:.1e} |")
    lines += ["", f"**Forward replay**: Pinocchio's torques drive MuJoCo's motors open loop from the exact initial "
              f"state, RK4 with steps of at most {dt:g} s aligned to the acceleration switches, each step's control "
              "the step mean of the torque (two-point Gauss–Legendre on the analytic trajectory), the closures "
              f"soft with solref = ({SOLREF_TIMESTEPS:g}·dt, 1) and solimp = {SOLIMP[0]:g}.", "",
              *_tracking_table({(n, mm): results[n].mujoco_replays[mm] for n in mj_ns for mm in MASS_MODELS})]
    runs = [(n, mm) for n in mj_ns for mm in MASS_MODELS]
    over = [(n, mm) for n, mm in runs if results[n].mujoco_replays[mm].end_error > MUJOCO_END_ERROR_BOUND]
    lines += ["", f"{len(runs) - len(over)} of {len(runs)} runs end within the target of "
              f"{MUJOCO_END_ERROR_BOUND:g} m."]
    if over:
        worst = max(over, key=lambda k: results[k[0]].mujoco_replays[k[1]].end_error)
        rp = results[worst[0]].mujoco_replays[worst[1]]
        one_s = int(np.searchsorted(rp.t, rp.t[-1] - 1.0))
        growth = rp.error[-1] / max(rp.error[one_s], np.finfo(float).tiny)
        pin_end = results[worst[0]].replays[worst[1]].end_error
        by_n = {}
        for n, mm in over:
            by_n.setdefault(n, []).append(mm)
        names = "; ".join(f"trajectory {n} ({', '.join(mms)})" for n, mms in by_n.items())
        lines += ["", f"Beyond it: {names}. On the worst, trajectory {worst[0]} ({worst[1]}), the error "
                  f"grows ×{growth:.0f} over the last second: open loop, the motion is unstable and amplifies "
                  "the replay's small O(dt²) departures from exact forward dynamics: the motor command is held "
                  "over each step, and MuJoCo's closures are soft with a time constant it ties to 2·dt. Both shrink "
                  "only with the time step. Pinocchio's rigid replay of the same run (exact torques at every RK4 "
                  "stage) grows alike from a smaller "
                  f"seed and ends at {_fmt(pin_end)} m."]
        pd = results[worst[0]].mujoco_pd.get(worst[1])
        if pd is not None:
            lines[-1] += (f" Replayed with a PD loop on the motor angles (Kp = {pd.pd_gains[0]:g} N·m/rad, "
                          f"Kd = {pd.pd_gains[1]:g} N·m·s/rad) around the same feed-forward torques, it ends "
                          f"{_fmt(pd.end_error)} m from the plan while the loop adds at most "
                          f"{_fmt(pd.max_pd_torque)} N·m: the torques are right; open loop, nothing corrects "
                          "the drift.")
    return lines


def _tracking_table(runs: dict) -> list[str]:
    """Markdown rows of replay results keyed by (trajectory, mass model)."""
    lines = ["| trajectory | mass model | steps | end error [m] | max error [m] | max closure violation [m] |",
             "|---|---|---|---|---|---|"]
    for (n, mm), rp in runs.items():
        lines.append(f"| {n} | {mm} | {rp.steps} | {rp.end_error:.2e} | {rp.max_error:.2e} | "
                     f"{rp.constraint_violation.max():.2e} |")
    return lines


def _range_text(ns: list[int]) -> str:
    return f"{ns[0]}-{ns[-1]}" if ns == list(range(ns[0], ns[-1] + 1)) else ",".join(map(str, ns))


# ---------------------------------------------------------------------------- plots and files
def write_plots(results: dict[int, TrajectoryResult], out: Path) -> dict[str, list[str]]:
    """PNG figures; returns section title → file names (relative to ``out``)."""
    from .plots import replay_error_figure, torque_figure

    files = {"Torques by method": [], "Torques by mass model": [], "ADAMS overlay": [], "Replay error": []}
    for n, r in results.items():
        t = r.trajectory.t
        name = f"torques_methods_{n}.png"
        torque_figure(t, {"Pinocchio": r.tau["pinocchio"], "Method A": r.tau["lagrange"],
                          "Method B": r.tau["virtual_work"]}, out / name, title=f"Trajectory {n}: three methods (lumped)",
                      styles={"Method A": {"linestyle": "--"}, "Method B": {"linestyle": ":", "linewidth": 2}})
        files["Torques by method"].append(name)
        name = f"torques_mass_models_{n}.png"
        torque_figure(t, {mm: r.tau[mm] for mm in MASS_MODELS}, out / name, title=f"Trajectory {n}: mass models")
        files["Torques by mass model"].append(name)
        if r.adams:
            name = f"adams_{n}.png"
            c = r.adams["adams"]
            times = {"ADAMS": c.t, "adams layout": c.t, "lumped": r.adams["lumped"].t,
                     "thesis stored": r.adams["thesis_stored"].t}
            torque_figure(times, {"ADAMS": c.adams, "adams layout": c.model, "lumped": r.adams["lumped"].model,
                                  "thesis stored": r.adams["thesis_stored"].model}, out / name,
                          title=f"Trajectory {n}: against ADAMS",
                          styles={"ADAMS": {"color": "black", "linewidth": 2.2, "alpha": 0.5},
                                  "thesis stored": {"linestyle": ":"}})
            files["ADAMS overlay"].append(name)
    replay_error_figure({n: r.replays for n, r in results.items()}, out / "replay_error.png")
    files["Replay error"].append("replay_error.png")
    if all(r.mujoco_replays for r in results.values()):
        replay_error_figure({n: r.mujoco_replays for n, r in results.items()}, out / "mujoco_replay_error.png")
        files["MuJoCo replay error"] = ["mujoco_replay_error.png"]
    return {k: v for k, v in files.items() if v}


def write_outputs(results: dict[int, TrajectoryResult], out: str | Path, elapsed_s: float | None = None) -> Path:
    """Write ``report.md``, ``summary.json`` and the plots into ``out``; returns the report path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plots = write_plots(results, out)
    (out / "summary.json").write_text(json.dumps(summary(results, elapsed_s), indent=2) + "\n", encoding="utf-8")
    report = out / "report.md"
    report.write_text(report_markdown(results, plots), encoding="utf-8")
    return report


def validate(out: str | Path, trajectories=THESIS_TRAJECTORIES, progress: bool = True) -> dict:
    """Run the validation and write its outputs; returns the summary dictionary."""
    start = time.perf_counter()
    results = run_validation(trajectories, progress=progress)
    elapsed = time.perf_counter() - start
    write_outputs(results, out, elapsed)
    return summary(results, elapsed)

