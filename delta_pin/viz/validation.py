"""The validation run's figures and output files: ``report.md``, ``summary.json`` and the PNG plots.

:func:`validate` is the whole ``delta-pin validate``: the computation of
:mod:`delta_pin.analysis.validate` on a pool of worker processes that then draws the figures.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable
from concurrent.futures import Executor
from pathlib import Path
from typing import TypedDict

import numpy as np

from ..analysis.adams import AdamsComparison
from ..analysis.control_validation import CYCLE, ControlSection
from ..analysis.report import report_markdown
from ..analysis.validate import (
    TrajectoryResult,
    ValidationResults,
    default_workers,
    process_pool,
    run_validation,
    summary,
)
from ..description import MASS_MODELS
from ..params import DeltaParams
from ..reference import THESIS_TRAJECTORIES


# ---------------------------------------------------------------------------- figures
class FigureInputs(TypedDict):
    """What the per-trajectory figures need, small enough to send to a worker process (SI units)."""

    number: int
    t: np.ndarray  # (N,) sample times [s]
    tau: dict[str, np.ndarray]  # method or mass model → (N, 3) torques [N·m]
    adams: dict[str, AdamsComparison]


def _figure_inputs(r: TrajectoryResult) -> FigureInputs:
    """The :class:`FigureInputs` of one trajectory's results."""
    return {"number": r.number, "t": r.trajectory.t, "tau": r.tau, "adams": r.adams}


def trajectory_figures(inputs: FigureInputs, out: Path) -> dict[str, list[str]]:
    """The figures of one trajectory (methods, mass models, ADAMS overlay); section title → file names."""
    from .plots import torque_figure

    n, t, tau, adams = inputs["number"], inputs["t"], inputs["tau"], inputs["adams"]
    files = {}
    name = f"torques_methods_{n}.png"
    torque_figure(t, {"Pinocchio": tau["pinocchio"], "Method A": tau["lagrange"], "Method B": tau["virtual_work"]},
                  out / name, title=f"Trajectory {n}: three methods (lumped)",
                  styles={"Method A": {"linestyle": "--"}, "Method B": {"linestyle": ":", "linewidth": 2}})
    files["Torques by method"] = [name]
    name = f"torques_mass_models_{n}.png"
    torque_figure(t, {mm: tau[mm] for mm in MASS_MODELS}, out / name, title=f"Trajectory {n}: mass models")
    files["Torques by mass model"] = [name]
    if adams:
        name = f"adams_{n}.png"
        c = adams["adams"]
        times = {"ADAMS": c.t, "adams layout": c.t, "lumped": adams["lumped"].t,
                 "thesis stored": adams["thesis_stored"].t}
        torque_figure(times, {"ADAMS": c.adams, "adams layout": c.model, "lumped": adams["lumped"].model,
                              "thesis stored": adams["thesis_stored"].model}, out / name,
                      title=f"Trajectory {n}: against ADAMS",
                      styles={"ADAMS": {"color": "black", "linewidth": 2.2, "alpha": 0.5},
                              "thesis stored": {"linestyle": ":"}})
        files["ADAMS overlay"] = [name]
    return files


def write_plots(results: dict[int, TrajectoryResult], out: Path, *,
                executor: Executor | None = None) -> dict[str, list[str]]:
    """PNG figures; returns section title → file names (relative to ``out``), in trajectory order.

    The per-trajectory figures go to ``executor`` when given, while this process draws the
    figures that span all trajectories.
    """
    from .plots import growth_figure, replay_error_figure

    ns = sorted(results)
    if executor is None:
        per = [trajectory_figures(_figure_inputs(results[n]), out) for n in ns]
    else:
        futures = [executor.submit(trajectory_figures, _figure_inputs(results[n]), out) for n in ns]
    files: dict[str, list[str]] = {"Torques by method": [], "Torques by mass model": [], "ADAMS overlay": []}
    shared = {}
    replay_error_figure({n: results[n].replays for n in ns}, out / "replay_error.png",
                        title="Pinocchio: open-loop forward-dynamics replay of the computed torques")
    shared["Replay error (Pinocchio)"] = ["replay_error.png"]
    if all(results[n].mujoco_replays for n in ns):
        replay_error_figure({n: results[n].mujoco_replays for n in ns}, out / "mujoco_replay_error.png",
                            title="MuJoCo: open-loop replay of Pinocchio's torques")
        shared["Replay error (MuJoCo)"] = ["mujoco_replay_error.png"]
    unstable = [n for n in ns if results[n].exponential]
    if unstable:
        growth_figure({n: results[n] for n in unstable}, out / "open_loop_growth.png")
        shared["Open-loop growth against the linearized rate"] = ["open_loop_growth.png"]
    control = results.control if isinstance(results, ValidationResults) else None
    if control is not None and control.cases:
        shared["Closed-loop control"] = control_figures(control, out)
    if executor is not None:
        per = [f.result() for f in futures]
    for fig_files in per:
        for title, names in fig_files.items():
            files[title] += names
    files.update(shared)
    return {k: v for k, v in files.items() if v}


def control_figures(control: ControlSection, out: Path) -> list[str]:
    """The control section's figures: every case's errors, and the cycle with the mismatch (torques, clipping)."""
    from .control_plots import control_error_grid, control_figure

    cases = [(f"{c.label}, {'mismatched plant' if c.mismatch else 'nominal plant'}", c.traces)
             for c in control.ordered()]
    control_error_grid(cases, out / "control_errors.png")
    files = ["control_errors.png"]
    cycle = control.case(CYCLE, True)
    if cycle is not None:
        control_figure(cycle.traces, out / "control_cycle.png",
                       title=f"Closed loop, {cycle.label}, mismatched plant: errors and applied torques")
        files.append("control_cycle.png")
    return files


# ---------------------------------------------------------------------------- files
def write_outputs(results: dict[int, TrajectoryResult], out: str | Path, *, started: float | None = None,
                  executor: Executor | None = None) -> Path:
    """Write the plots, ``report.md`` and ``summary.json`` into ``out``; returns the report path.

    Args:
        started: ``time.perf_counter()`` at the start of the run; ``meta.elapsed_s`` of the summary
            is then the wall time up to the last file.
        executor: draws the per-trajectory figures in parallel (default: in this process).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plots = write_plots(results, out, executor=executor)
    report = out / "report.md"
    report.write_text(report_markdown(results, plots), encoding="utf-8")
    elapsed = None if started is None else time.perf_counter() - started
    (out / "summary.json").write_text(json.dumps(summary(results, elapsed), indent=2) + "\n", encoding="utf-8")
    return report


def validate(out: str | Path, trajectories: Iterable[int] = THESIS_TRAJECTORIES, progress: bool = True,
             workers: int | None = None, *, params: DeltaParams | None = None, robot: str | None = None) -> dict:
    """Run the validation and write its outputs; returns the summary dictionary (as written).

    Args:
        workers: worker processes shared by the computation and the figures (default one per core,
            at most one per trajectory; 1 runs everything in this process).
        params: the robot to validate (default the thesis robot); robot: how the report names it (default
            as :func:`~delta_pin.analysis.validate.run_validation`).
    """
    started = time.perf_counter()
    numbers = list(trajectories)
    workers = default_workers(len(numbers)) if workers is None else workers
    pool = process_pool(workers) if workers > 1 else None
    try:
        results = run_validation(numbers, params, progress=progress, workers=workers, executor=pool, robot=robot)
        report = write_outputs(results, out, started=started, executor=pool)
    finally:
        if pool is not None:
            pool.shutdown()
    return json.loads((report.parent / "summary.json").read_text(encoding="utf-8"))
