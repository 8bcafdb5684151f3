"""The validation run: the thesis robot's dynamics checked every way the package can check them.

For each selected thesis trajectory (1–8), :func:`validate_trajectory` computes, building the
trajectory and its torques once and handing them to every section:

1. the three inverse-dynamics methods against each other (lumped model);
2. the thesis's stored Method A torques reproduced with its documented velocity/acceleration
   error, and the size of the correction;
3. a forward-dynamics replay of the computed torques per mass model (:mod:`delta_pin.sim.replay`);
4. the mass-model study: peak and RMS torque per motor for each mass model;
5. against ADAMS, per mass model and for the thesis's own stored torques;
6. MuJoCo as a second engine (:mod:`delta_pin.sim.mujoco_engine`), per mass model: its rigid inverse
   dynamics against Pinocchio's torques, and an open-loop forward replay of those torques (skipped,
   and said so in the report, when MuJoCo is not installed);
7. open-loop stability (:mod:`delta_pin.sim.stability`): the growth rate of each replay's error
   against the linearized dynamics at the end state. Where the plant amplifies departures by more
   than :data:`EXPONENTIAL_AMPLIFICATION` over the run, the open-loop end error measures the
   plant's instability, not the torques; those runs are replayed with a PD loop around the same
   feed-forward torques instead;
8. closed-loop control (:mod:`delta_pin.analysis.control_validation`, with MuJoCo): four controllers
   on trajectories 1 and 5 (where selected) and the default cycle, nominal and with model mismatch,
   as tasks of their own in the same pool (:class:`ValidationResults` carries them).

Every section runs on the robot given (``params``: the thesis robot by default, or e.g. an identified
one), except section 2 and its ADAMS row, whose reference is the thesis robot itself: the thesis's stored
Method A torques were computed for its own robot, so they are reproduced (and corrected) with
:data:`THESIS_ROBOT` whatever the robot validated.

:func:`run_validation` computes (trajectories in parallel worker processes), :func:`summary` is
``summary.json``, :func:`delta_pin.analysis.report.report_markdown` the report; the figures and the
files are written by :mod:`delta_pin.viz.validation` (``delta-pin validate``).
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
from collections.abc import Iterable
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from ..description import MASS_MODELS
from ..dynamics import lagrange
from ..dynamics.dispatch import torques
from ..params import DeltaParams
from ..reference import ADAMS_TRAJECTORIES, THESIS_TRAJECTORIES, thesis_ros, thesis_trajectory
from ..sim.replay import Replay, replay
from ..sim.stability import fitted_growth_rate, linearize_at_rest
from ..straight_line import Trajectory, builtin_trajectory
from .adams import SWITCH_MARGIN, AdamsComparison, adams_run, adams_series, compare_series, compare_to_adams
from .control_validation import ControlCase, ControlSection, control_case, control_tasks

if TYPE_CHECKING:  # the MuJoCo engine is imported where it runs: it is optional
    from ..sim.mujoco_engine import MujocoReplay
    from ..sim.mujoco_loop import StepSchedule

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
THESIS_ROBOT = DeltaParams()
"""The robot of the thesis's stored torques (section 2), whatever robot the run validates."""
THESIS_ROBOT_LABEL = "the thesis robot"
"""How the report names the default robot."""


@dataclass(frozen=True)
class Stability:
    """Open-loop stability of one run (trajectory, mass model).

    Attributes:
        linearized_rate: largest real part of the linearized dynamics at the end state [1/s].
        amplification: exp(linearized_rate · duration) [1].
        fitted_rate: engine ("pinocchio", "mujoco") → log-slope of the open-loop error over the last
            second [1/s] (:func:`delta_pin.sim.stability.fitted_growth_rate`).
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
    mujoco_replays: dict[str, MujocoReplay] = field(default_factory=dict)  # per mass model
    mujoco_pd: dict[str, MujocoReplay] = field(default_factory=dict)  # PD replays, per mass model of exponential runs

    @property
    def exponential(self) -> bool:
        """True if some run of this trajectory grows exponentially open loop."""
        return any(s.exponential for s in self.stability.values())

    def add(self, run: Run) -> None:
        """Record one mass model's :class:`Run`."""
        mm = run.mass_model
        self.replays[mm], self.stability[mm] = run.replay, run.stability
        if run.mujoco_inverse is not None and run.mujoco_replay is not None:  # set together by trajectory_run
            self.mujoco_inverse[mm], self.mujoco_replays[mm] = run.mujoco_inverse, run.mujoco_replay
        if run.mujoco_pd is not None:
            self.mujoco_pd[mm] = run.mujoco_pd


def mujoco_version() -> str | None:
    """The installed MuJoCo's version, or None if the optional dependency is missing (or too old)."""
    from ..errors import DeltaPinError

    try:
        from ..sim.mujoco_engine import require_mujoco

        return require_mujoco().__version__
    except DeltaPinError:
        return None


# ---------------------------------------------------------------------------- one trajectory
@dataclass
class Run:
    """One (trajectory, mass model) run of the validation: replays and open-loop stability."""

    mass_model: str
    replay: Replay
    stability: Stability
    mujoco_inverse: dict[str, float] | None = None
    mujoco_replay: MujocoReplay | None = None
    mujoco_pd: MujocoReplay | None = None  # its PD replay, for exponentially growing runs


def validate_trajectory(number: int, params: DeltaParams | None = None, mujoco: bool = True) -> TrajectoryResult:
    """Every section of the validation for thesis trajectory ``number`` (1–8), in this process."""
    params = DeltaParams() if params is None else params
    result = trajectory_torques(number, params)
    schedule = None
    if mujoco:
        from ..sim.mujoco_engine import step_schedule

        schedule = step_schedule(result.trajectory)  # shared by the mass models
    for mm in MASS_MODELS:
        result.add(trajectory_run(number, mm, params, mujoco, tau=result.tau[mm], schedule=schedule))
    return result


def trajectory_torques(number: int, params: DeltaParams) -> TrajectoryResult:
    """Sections 1, 2, 4 and 5 of trajectory ``number``: torques by every method and mass model, their
    agreement, peaks and RMS, the thesis's stored torques and ADAMS (no replays yet)."""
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
        # the stored torques are the thesis robot's: reproduced and corrected with it, whatever robot is validated
        thesis_grid = builtin_trajectory(number, THESIS_ROBOT, dt=None, grid="thesis")
        result.adams.update(_stored_against_adams(THESIS_ROBOT, number, thesis_grid))
        result.stored = _stored_checks(THESIS_ROBOT, number, thesis_grid)
    return result


def trajectory_run(number: int, mass_model: str, params: DeltaParams, mujoco: bool = True, *,
                   tau: np.ndarray | None = None, schedule: StepSchedule | None = None) -> Run:
    """Sections 3, 6 and 7 of one mass model on trajectory ``number``: the Pinocchio replay, the
    linearized stability and, with ``mujoco``, MuJoCo's inverse check, open-loop replay and (for an
    exponentially growing run) the PD replay.

    Args:
        tau: the run's Pinocchio torques on the trajectory's 1 ms grid (computed if omitted).
        schedule: a MuJoCo step schedule of the trajectory to reuse (built if omitted).
    """
    traj = builtin_trajectory(number, params, dt=DEFAULT_DT)
    rp = replay(params, traj, mass_model)
    rate = linearize_at_rest(params, mass_model, traj.end, armature=rp.armature).growth_rate
    amplification = math.exp(rate * traj.profile.duration)
    fitted = {"pinocchio": fitted_growth_rate(rp.t, rp.error)}
    run = Run(mass_model=mass_model, replay=rp, stability=Stability(rate, amplification, fitted))
    if mujoco:
        from ..sim import mujoco_engine

        tau = torques(params, traj.joints, "pinocchio", mass_model) if tau is None else tau
        schedule = _mujoco_schedule(number, params) if schedule is None else schedule
        run.mujoco_inverse = mujoco_engine.inverse_agreement(params, traj, mass_model, tau)
        run.mujoco_replay = mujoco_engine.replay(params, traj, mass_model, schedule=schedule)
        fitted["mujoco"] = fitted_growth_rate(run.mujoco_replay.t, run.mujoco_replay.error)
        if run.stability.exponential:
            # Closed loop, the same feed-forward: if the loop stays idle the torques are right, and the
            # open-loop drift was the unstable plant amplifying tiny departures.
            run.mujoco_pd = mujoco_engine.replay(params, traj, mass_model, schedule=schedule,
                                                 feed=run.mujoco_replay.feed_torque, pd=mujoco_engine.DEFAULT_PD_GAINS)
    return run


@lru_cache(maxsize=1)
def _mujoco_schedule(number: int, params: DeltaParams) -> StepSchedule:
    """The MuJoCo step schedule of thesis trajectory ``number``, kept for the next run in this process.

    The three mass models' runs of a trajectory are separate tasks (so that the slow ones spread over
    the workers) but share this schedule; a worker that gets two of them builds it once. The schedule
    is immutable (frozen, its arrays only read), and a worker process runs one task at a time.
    """
    from ..sim.mujoco_engine import step_schedule

    return step_schedule(builtin_trajectory(number, params, dt=DEFAULT_DT))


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
    """Worker processes for ``count`` trajectories: one per CPU this process may use, at most one per trajectory."""
    affinity = getattr(os, "sched_getaffinity", None)  # a container or taskset may allow fewer than the machine has
    cpus = len(affinity(0)) if affinity is not None else (os.cpu_count() or 1)
    return max(1, min(count, cpus))


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of fresh worker processes (forkserver where available, else spawn: never a fork of a
    process whose libraries may already run threads)."""
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=context)


class ValidationResults(dict[int, TrajectoryResult]):
    """trajectory number → its :class:`TrajectoryResult` (a dict), the closed-loop control section and the robot.

    Attributes:
        control: the :class:`~delta_pin.analysis.control_validation.ControlSection`, or None when it did not run.
        robot: how the report names the robot validated (:data:`THESIS_ROBOT_LABEL`, or e.g. its file).
        params: that robot.
    """

    control: ControlSection | None = None
    robot: str = THESIS_ROBOT_LABEL
    params: DeltaParams = THESIS_ROBOT


def run_validation(trajectories: Iterable[int] = THESIS_TRAJECTORIES, params: DeltaParams | None = None,
                   progress: bool = True, mujoco: bool | None = None, *, workers: int | None = None,
                   executor: Executor | None = None, control: bool | None = None,
                   robot: str | None = None) -> ValidationResults:
    """Run the whole validation on the thesis robot (or ``params``) for the given trajectories.

    In parallel, each trajectory's torques, each (trajectory, mass model) run and each control case are
    separate tasks, the longest runs first, so that no single slow trajectory holds up the end.

    Args:
        mujoco: run the MuJoCo section (default: if MuJoCo is installed).
        workers: worker processes (default :func:`default_workers`; 1 runs in this process).
        executor: an executor to run the tasks on instead (``workers`` is then ignored).
        control: run the closed-loop control section (default: with MuJoCo; it needs it).
        robot: how the report names the robot (default :data:`THESIS_ROBOT_LABEL` for the thesis robot, else
            "a robot of its own").

    Returns:
        trajectory number → its :class:`TrajectoryResult`, in the order given, with ``control`` set.
    """
    from tqdm import tqdm

    params = DeltaParams() if params is None else params
    if robot is None:
        robot = THESIS_ROBOT_LABEL if params == THESIS_ROBOT else "a robot of its own"
    mujoco = mujoco_version() is not None if mujoco is None else mujoco
    control = mujoco if control is None else control and mujoco
    numbers = list(trajectories)
    order = sorted(numbers, key=lambda n: -thesis_trajectory(n).duration)
    cases = control_tasks(numbers) if control else []
    workers = default_workers(len(numbers)) if workers is None else workers
    serial = executor is None and workers <= 1
    bar = tqdm(total=len(numbers) * (1 if serial else 1 + len(MASS_MODELS)) + len(cases), desc="validate",
               file=sys.stderr, unit="trajectory" if serial else "task", disable=not (progress and sys.stderr.isatty()))
    section = ControlSection()
    with bar:
        if serial:
            results = {}
            for n in order:
                bar.set_postfix_str(f"trajectory {n}")
                results[n] = validate_trajectory(n, params, mujoco)
                bar.update()
            for case in cases:
                bar.set_postfix_str(f"control: {case[0]}")
                section.add(control_case(case[0], case[1], params, case[2]))
                bar.update()
            return _ordered(results, numbers, section if control else None, robot, params)
        pool = process_pool(workers) if executor is None else executor
        try:
            runs = {pool.submit(trajectory_run, n, mm, params, mujoco): (n, mm) for n in order for mm in MASS_MODELS}
            # the control cases after the longest replays and before the short ones, so that they fill the middle
            controls = {pool.submit(control_case, ref, mismatch, params, step): (ref, mismatch)
                        for ref, mismatch, step in cases}
            bases = {pool.submit(trajectory_torques, n, params): n for n in order}
            # keyed by futures of every kind: as_completed hands them back as Future[object]
            labels: dict[object, str] = {**{f: f"trajectory {n}: {mm} replays" for f, (n, mm) in runs.items()},
                                         **{f: f"control: {ref}" for f, (ref, _) in controls.items()},
                                         **{f: f"trajectory {n}: torques" for f, n in bases.items()}}
            pending: list[Future[Run] | Future[TrajectoryResult] | Future[ControlCase]] = [*runs, *controls, *bases]
            for future in as_completed(pending):
                bar.set_postfix_str(labels[future])
                bar.update()
            results = {bases[f]: f.result() for f in bases}
            # each trajectory's runs in mass-model order, whatever order they finished in
            for run_future in sorted(runs, key=lambda f: MASS_MODELS.index(runs[f][1])):
                results[runs[run_future][0]].add(run_future.result())
            for control_future in controls:
                section.add(control_future.result())
        finally:
            if executor is None:
                pool.shutdown(cancel_futures=True)
    return _ordered(results, numbers, section if control else None, robot, params)


def _ordered(results: dict[int, TrajectoryResult], numbers: list[int], section: ControlSection | None,
             robot: str, params: DeltaParams) -> ValidationResults:
    out = ValidationResults((n, results[n]) for n in numbers)
    out.control, out.robot, out.params = section, robot, params
    return out


# ---------------------------------------------------------------------------- summary.json
def summary(results: dict[int, TrajectoryResult], elapsed_s: float | None = None) -> dict:
    """The JSON summary: per trajectory ``"1"``…``"8"`` the agreement, replays, stability, peaks and ADAMS RMS."""
    out = {}
    for n, r in results.items():
        entry = {
            "agreement": r.agreement,
            "replay_end_error_m": {mm: r.replays[mm].end_error for mm in MASS_MODELS},
            "replay_max_error_m": {mm: r.replays[mm].max_error for mm in MASS_MODELS},
            "replay_constraint_violation_m": {
                mm: float(r.replays[mm].constraint_violation.max()) for mm in MASS_MODELS},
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
    if isinstance(results, ValidationResults):
        out["meta"]["robot"] = results.robot
        if results.params != THESIS_ROBOT:  # the robot validated in full, as a parameter file
            out["meta"]["robot_toml"] = results.params.to_toml()
    control = results.control if isinstance(results, ValidationResults) else None
    if control is not None:
        out["control"] = control.summary()
    return out
