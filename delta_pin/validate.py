"""The validation run: the thesis robot's dynamics checked every way the package can check them.

For each selected thesis trajectory (1–8), :func:`validate_trajectory` computes, building the
trajectory and its torques once and handing them to every section:

1. the three inverse-dynamics methods against each other (lumped model);
2. the thesis's stored Method A torques reproduced with its documented velocity/acceleration
   error, and the size of the correction;
3. a forward-dynamics replay of the computed torques per mass model (:mod:`delta_pin.replay`);
4. the mass-model study: peak and RMS torque per motor for each mass model;
5. against ADAMS, per mass model and for the thesis's own stored torques;
6. MuJoCo as a second engine (:mod:`delta_pin.mujoco_engine`), per mass model: its rigid inverse
   dynamics against Pinocchio's torques, and an open-loop forward replay of those torques (skipped,
   and said so in the report, when MuJoCo is not installed);
7. open-loop stability (:mod:`delta_pin.stability`): the growth rate of each replay's error
   against the linearized dynamics at the end state. Where the plant amplifies departures by more
   than :data:`EXPONENTIAL_AMPLIFICATION` over the run, the open-loop end error measures the
   plant's instability, not the torques; those runs are replayed with a PD loop around the same
   feed-forward torques instead.

:func:`run_validation` computes (trajectories in parallel worker processes), :func:`summary` is
``summary.json``, and :func:`write_outputs` writes the report and the plots
(:mod:`delta_pin.validation_report`).
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import lagrange
from .adams import SWITCH_MARGIN, AdamsComparison, adams_run, adams_series, compare_series, compare_to_adams
from .description import MASS_MODELS
from .dynamics import torques
from .params import DeltaParams
from .reference import ADAMS_TRAJECTORIES, THESIS_TRAJECTORIES, thesis_ros, thesis_trajectory
from .replay import DEFAULT_ARMATURE, Replay, replay
from .stability import fitted_growth_rate, linearize_at_rest
from .trajectory import Trajectory, builtin_trajectory

MUJOCO_END_ERROR_BOUND = 5e-6
"""Target [m] for the end error of the MuJoCo replays: open loop where the plant does not amplify
departures exponentially, with the PD loop where it does."""
PD_TORQUE_BOUND = 1e-3
"""Largest PD-loop torque allowed on a replay with the right torques, as a fraction of the run's peak."""
EXPONENTIAL_AMPLIFICATION = 1e3
"""exp(λ·T) above which a run's open-loop error counts as exponential growth (λ: the largest
real part of the linearized dynamics at the end state, T: the duration). The replays depart from
exact forward dynamics by ~1e-9 m (the fast runs end there); amplified 1e3-fold that reaches the
5e-6 m target, so beyond it the open-loop end error measures the plant, not the torques."""
DEFAULT_DT = 1e-3
"""Uniform time step [s] of the trajectories of the study."""


@dataclass(frozen=True)
class Stability:
    """Open-loop stability of one run (trajectory, mass model).

    Attributes:
        linearized_rate: largest real part of the linearized dynamics at the end state [1/s].
        amplification: exp(linearized_rate · duration) [1].
        fitted_rate: engine ("pinocchio", "mujoco") → log-slope of the open-loop error over the last
            second [1/s] (:func:`delta_pin.stability.fitted_growth_rate`).
    """

    linearized_rate: float
    amplification: float
    fitted_rate: dict[str, float]

    @property
    def exponential(self) -> bool:
        """True if the plant amplifies departures by more than :data:`EXPONENTIAL_AMPLIFICATION` over the run."""
        return self.amplification > EXPONENTIAL_AMPLIFICATION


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
    stability: dict[str, Stability] = field(default_factory=dict)  # per mass model
    adams: dict[str, AdamsComparison] = field(default_factory=dict)
    stored: dict[str, float] = field(default_factory=dict)  # thesis stored-torque checks
    mujoco_inverse: dict[str, dict[str, float]] = field(default_factory=dict)  # per mass model, inverse_agreement
    mujoco_replays: dict = field(default_factory=dict)  # per mass model, mujoco_engine.MujocoReplay
    mujoco_pd: dict = field(default_factory=dict)  # per mass model of the exponential runs, the PD replay

    @property
    def exponential(self) -> bool:
        """True if some run of this trajectory grows exponentially open loop."""
        return any(s.exponential for s in self.stability.values())


def mujoco_version() -> str | None:
    """The installed MuJoCo's version, or None if the optional dependency is missing (or too old)."""
    from .errors import DeltaPinError

    try:
        from .mujoco_engine import require_mujoco

        return require_mujoco().__version__
    except DeltaPinError:
        return None


# ---------------------------------------------------------------------------- one trajectory
def validate_trajectory(number: int, params: DeltaParams | None = None, mujoco: bool = True) -> TrajectoryResult:
    """Every section of the validation for thesis trajectory ``number`` (1–8).

    Runs in a worker process under :func:`run_validation`, so it takes and returns only picklable data.
    """
    params = DeltaParams() if params is None else params
    traj = builtin_trajectory(number, params, dt=DEFAULT_DT)
    tau = {m: torques(params, traj.joints, m, "lumped") for m in ("pinocchio", "lagrange", "virtual_work")}
    for mm in MASS_MODELS:
        tau[mm] = tau["pinocchio"] if mm == "lumped" else torques(params, traj.joints, "pinocchio", mm)
    result = TrajectoryResult(
        number=number, trajectory=traj, tau=tau, replays={},
        agreement={"pinocchio_vs_lagrange_Nm": float(np.max(np.abs(tau["pinocchio"] - tau["lagrange"]))),
                   "lagrange_vs_virtual_work_Nm": float(np.max(np.abs(tau["lagrange"] - tau["virtual_work"])))},
        peak={mm: np.max(np.abs(tau[mm]), axis=0) for mm in MASS_MODELS},
        rms={mm: np.sqrt(np.mean(tau[mm] ** 2, axis=0)) for mm in MASS_MODELS},
    )
    if number in ADAMS_TRAJECTORIES:
        run = adams_run(params, number)
        result.adams = {mm: compare_to_adams(params, number, mm, run=run) for mm in MASS_MODELS}
        thesis_grid = builtin_trajectory(number, params, dt=None, grid="thesis")
        result.adams.update(_stored_against_adams(params, number, thesis_grid))
        result.stored = _stored_checks(params, number, thesis_grid)
    for mm in MASS_MODELS:
        result.replays[mm] = replay(params, traj, mm)
    rates = {mm: linearize_at_rest(params, mm, traj.end, armature=result.replays[mm].armature).growth_rate
             for mm in MASS_MODELS}
    fitted = {mm: {"pinocchio": fitted_growth_rate(result.replays[mm].t, result.replays[mm].error)}
              for mm in MASS_MODELS}
    if mujoco:
        _mujoco_sections(params, result, fitted, rates)
    duration = traj.profile.duration
    result.stability = {mm: Stability(linearized_rate=rates[mm], amplification=math.exp(rates[mm] * duration),
                                      fitted_rate=fitted[mm]) for mm in MASS_MODELS}
    return result


def _mujoco_sections(params: DeltaParams, result: TrajectoryResult, fitted: dict, rates: dict) -> None:
    """MuJoCo's inverse cross-check and open-loop replays; the PD replays of the exponential runs."""
    from . import mujoco_engine

    traj = result.trajectory
    schedule = mujoco_engine.step_schedule(params, traj)  # shared by the mass models
    for mm in MASS_MODELS:
        result.mujoco_inverse[mm] = mujoco_engine.inverse_agreement(params, traj, mm, result.tau[mm])
        rp = mujoco_engine.replay(params, traj, mm, schedule=schedule)
        result.mujoco_replays[mm] = rp
        fitted[mm]["mujoco"] = fitted_growth_rate(rp.t, rp.error)
        if math.exp(rates[mm] * traj.profile.duration) > EXPONENTIAL_AMPLIFICATION:
            # Closed loop, the same feed-forward: if the loop stays idle the torques are right, and the
            # open-loop drift was the unstable plant amplifying tiny departures.
            result.mujoco_pd[mm] = mujoco_engine.replay(params, traj, mm, schedule=schedule, feed=rp.feed_torque,
                                                        pd=mujoco_engine.DEFAULT_PD_GAINS)


def _stored_torques(n: int) -> np.ndarray:
    ros = thesis_ros(n)
    return np.column_stack([ros.tauA1_Nm, ros.tauA2_Nm, ros.tauA3_Nm])


def _stored_checks(params: DeltaParams, n: int, traj: Trajectory) -> dict[str, float]:
    """How well the documented error reproduces trajectory ``n``'s stored torques (on its thesis grid
    ``traj``), and how large the correction is."""
    stored = _stored_torques(n)
    p0 = traj.start
    with_error = lagrange.torques(params, traj.p, traj.v + p0, traj.a + p0)
    correct = lagrange.torques(params, traj.p, traj.v, traj.a)
    return {"reproduction_Nm": float(np.max(np.abs(with_error - stored))),
            "correction_Nm": float(np.max(np.abs(correct - stored))),
            "peak_Nm": float(np.max(np.abs(correct)))}


def _stored_against_adams(params: DeltaParams, n: int, traj: Trajectory) -> dict[str, AdamsComparison]:
    """Stored and corrected Method A against ADAMS on trajectory ``n``'s thesis grid ``traj`` (ADAMS
    interpolated, 5× finer)."""
    t_adams, tau_adams = adams_series(n, traj.profile.duration)
    dt_adams = thesis_trajectory(n).adams_dt
    at_grid = np.column_stack([np.interp(traj.t, t_adams, tau_adams[:, k]) for k in range(3)])
    smooth = np.ones(len(traj), dtype=bool)
    for ts in traj.profile.switch_times:  # the same ±SWITCH_MARGIN ADAMS samples as elsewhere
        smooth &= np.abs(traj.t - ts) > (SWITCH_MARGIN + 0.5) * dt_adams
    correct = lagrange.torques(params, traj.p, traj.v, traj.a)
    return {"thesis_stored": compare_series(traj.t, smooth, at_grid, _stored_torques(n)),
            "lumped_on_thesis_grid": compare_series(traj.t, smooth, at_grid, correct)}


# ---------------------------------------------------------------------------- all trajectories
def default_workers(count: int) -> int:
    """Worker processes for ``count`` trajectories: one per core, at most one per trajectory."""
    return max(1, min(count, os.cpu_count() or 1))


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of fresh worker processes (forkserver where available, else spawn: never a fork of a
    process whose libraries may already run threads)."""
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=context)


def run_validation(trajectories=THESIS_TRAJECTORIES, params: DeltaParams | None = None,
                   progress: bool = True, mujoco: bool | None = None, *, workers: int | None = None,
                   executor: Executor | None = None) -> dict[int, TrajectoryResult]:
    """Run the whole validation on the thesis robot (or ``params``) for the given trajectories.

    Args:
        mujoco: run the MuJoCo section (default: if MuJoCo is installed).
        workers: worker processes (default :func:`default_workers`; 1 runs in this process).
        executor: an executor to run the trajectories on instead (``workers`` is then ignored).

    Returns:
        trajectory number → its :class:`TrajectoryResult`, in the order given.
    """
    from tqdm import tqdm

    params = DeltaParams() if params is None else params
    mujoco = mujoco_version() is not None if mujoco is None else mujoco
    numbers = list(trajectories)
    # Longest first, so that the last to finish is a short one.
    order = sorted(numbers, key=lambda n: -thesis_trajectory(n).duration)
    workers = default_workers(len(numbers)) if workers is None else workers
    bar = tqdm(total=len(numbers), desc="validate", unit="trajectory", file=sys.stderr,
               disable=not (progress and sys.stderr.isatty()))
    results = {}
    with bar:
        if executor is None and workers <= 1:
            for n in order:
                bar.set_postfix_str(f"trajectory {n}")
                results[n] = validate_trajectory(n, params, mujoco)
                bar.update()
        else:
            own = executor is None
            pool = process_pool(workers) if own else executor
            try:
                futures = {pool.submit(validate_trajectory, n, params, mujoco): n for n in order}
                for future in as_completed(futures):
                    results[futures[future]] = future.result()
                    bar.set_postfix_str(f"trajectory {futures[future]} done")
                    bar.update()
            finally:
                if own:
                    pool.shutdown(cancel_futures=True)
    return {n: results[n] for n in numbers}


# ---------------------------------------------------------------------------- summary.json
def summary(results: dict[int, TrajectoryResult], elapsed_s: float | None = None) -> dict:
    """The JSON summary: per trajectory ``"1"``…``"8"`` the agreement, replays, stability, peaks and ADAMS RMS."""
    out = {}
    for n, r in results.items():
        entry = {
            "agreement": r.agreement,
            "replay_end_error_m": {mm: r.replays[mm].end_error for mm in MASS_MODELS},
            "replay_max_error_m": {mm: r.replays[mm].max_error for mm in MASS_MODELS},
            "replay_constraint_violation_m": {mm: float(r.replays[mm].constraint_violation.max()) for mm in MASS_MODELS},
            "peak_torque_Nm": {mm: r.peak[mm].tolist() for mm in MASS_MODELS},
            "rms_torque_Nm": {mm: r.rms[mm].tolist() for mm in MASS_MODELS},
            "linearized_growth_rate_1_s": {mm: r.stability[mm].linearized_rate for mm in MASS_MODELS},
            "linearized_amplification": {mm: r.stability[mm].amplification for mm in MASS_MODELS},
            "open_loop_growth_rate_1_s": {
                engine: {mm: r.stability[mm].fitted_rate[engine] for mm in MASS_MODELS}
                for engine in r.stability[MASS_MODELS[0]].fitted_rate},
            "exponential_growth": r.exponential,
        }
        if r.mujoco_replays:
            entry["mujoco_inverse_rel"] = {mm: r.mujoco_inverse[mm]["rel"] for mm in MASS_MODELS}
            entry["mujoco_replay_end_error_m"] = {mm: r.mujoco_replays[mm].end_error for mm in MASS_MODELS}
            entry["mujoco_replay_max_error_m"] = {mm: r.mujoco_replays[mm].max_error for mm in MASS_MODELS}
            entry["mujoco_replay_constraint_violation_m"] = {
                mm: float(r.mujoco_replays[mm].constraint_violation.max()) for mm in MASS_MODELS}
            if r.mujoco_pd:
                entry["mujoco_pd_end_error_m"] = {mm: rp.end_error for mm, rp in r.mujoco_pd.items()}
                entry["mujoco_pd_max_torque_Nm"] = {mm: rp.max_pd_torque for mm, rp in r.mujoco_pd.items()}
        if r.adams:
            entry["adams_rms_Nm"] = {k: c.rms.tolist() for k, c in r.adams.items()}
            entry["adams_max_Nm"] = {k: c.max.tolist() for k, c in r.adams.items()}
            entry["thesis_stored"] = r.stored
        out[str(n)] = entry
    out["meta"] = {"time_step_s": DEFAULT_DT, "mass_models": list(MASS_MODELS),
                   "adams_switch_margin_samples": SWITCH_MARGIN,
                   "mujoco_end_error_bound_m": MUJOCO_END_ERROR_BOUND, "pd_torque_bound_rel": PD_TORQUE_BOUND,
                   "exponential_amplification": EXPONENTIAL_AMPLIFICATION}
    mj = [r.mujoco_replays for r in results.values() if r.mujoco_replays]
    out["meta"]["mujoco_version"] = mujoco_version() if mj else None
    if mj:
        out["meta"]["mujoco_timestep_s"] = next(iter(mj[0].values())).timestep
    if elapsed_s is not None:
        out["meta"]["elapsed_s"] = elapsed_s
    return out


# ---------------------------------------------------------------------------- files
def write_outputs(results: dict[int, TrajectoryResult], out: str | Path, *, started: float | None = None,
                  executor: Executor | None = None) -> Path:
    """Write the plots, ``report.md`` and ``summary.json`` into ``out``; returns the report path.

    Args:
        started: ``time.perf_counter()`` at the start of the run; ``meta.elapsed_s`` of the summary
            is then the wall time up to the last file.
        executor: draws the per-trajectory figures in parallel (default: in this process).
    """
    from .validation_report import report_markdown, write_plots

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plots = write_plots(results, out, executor=executor)
    report = out / "report.md"
    report.write_text(report_markdown(results, plots), encoding="utf-8")
    elapsed = None if started is None else time.perf_counter() - started
    (out / "summary.json").write_text(json.dumps(summary(results, elapsed), indent=2) + "\n", encoding="utf-8")
    return report


def validate(out: str | Path, trajectories=THESIS_TRAJECTORIES, progress: bool = True,
             workers: int | None = None) -> dict:
    """Run the validation and write its outputs; returns the summary dictionary (as written).

    Args:
        workers: worker processes shared by the computation and the figures (default one per core,
            at most one per trajectory; 1 runs everything in this process).
    """
    started = time.perf_counter()
    numbers = list(trajectories)
    workers = default_workers(len(numbers)) if workers is None else workers
    pool = process_pool(workers) if workers > 1 else None
    try:
        results = run_validation(numbers, progress=progress, workers=workers, executor=pool)
        report = write_outputs(results, out, started=started, executor=pool)
    finally:
        if pool is not None:
            pool.shutdown()
    return json.loads((report.parent / "summary.json").read_text(encoding="utf-8"))
