"""Comparison with the thesis's ADAMS torques (all eight trajectories) in the smooth region.

ADAMS ran slightly past the end of trajectories 1–3 (samples with t > T are discarded) and shows
spikes a few samples long at each acceleration switch; the comparison excludes ``margin``
ADAMS samples on either side of every switch time (0, τ, T − τ, T).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics.dispatch import torques
from ..kinematics import JointMotion
from ..params import DeltaParams
from ..reference import thesis_adams
from ..straight_line import builtin_profile, sample_line

SWITCH_MARGIN = 10
"""ADAMS samples excluded on each side of an acceleration switch."""


@dataclass(frozen=True)
class AdamsComparison:
    """Model torques against ADAMS on ADAMS's own time samples.

    Attributes:
        t: (N,) ADAMS times within [0, T] [s]; smooth: (N,) mask of the compared samples.
        adams, model: (N, 3) torques [N·m].
        rms, max: (3,) RMS and max |model − ADAMS| over the smooth samples, per motor [N·m].
    """

    t: np.ndarray
    smooth: np.ndarray
    adams: np.ndarray
    model: np.ndarray
    rms: np.ndarray
    max: np.ndarray


def adams_series(number: int, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """ADAMS times (N,) [s] and torques (N, 3) [N·m] of trajectory ``number``, samples with t > T dropped."""
    data = thesis_adams(number)
    keep = data.t_s <= duration * (1.0 + 1e-12)
    tau = np.column_stack([data.tau1_Nm, data.tau2_Nm, data.tau3_Nm])
    return np.asarray(data.t_s[keep]), tau[keep]


def smooth_mask(t: np.ndarray, switch_times: np.ndarray, margin: int = SWITCH_MARGIN) -> np.ndarray:
    """True for samples more than ``margin`` samples away from the sample nearest each switch time."""
    mask = np.ones(t.size, dtype=bool)
    for ts in switch_times:
        k = int(np.argmin(np.abs(t - ts)))
        mask[max(0, k - margin): k + margin + 1] = False
    return mask


def compare_series(t: np.ndarray, smooth: np.ndarray, adams: np.ndarray, model: np.ndarray) -> AdamsComparison:
    """RMS and max difference of two (N, 3) torque series over the smooth samples."""
    diff = (model - adams)[smooth]
    return AdamsComparison(t=t, smooth=smooth, adams=adams, model=model,
                           rms=np.sqrt(np.mean(diff**2, axis=0)), max=np.max(np.abs(diff), axis=0))


@dataclass(frozen=True)
class AdamsRun:
    """ADAMS's samples of one thesis trajectory and the planned motion at those instants.

    Attributes:
        number: the thesis trajectory (1–8).
        t: (N,) ADAMS times within [0, T] [s]; tau: (N, 3) ADAMS torques [N·m].
        smooth: (N,) mask of the samples away from the acceleration switches.
        motion: the joint motion of the planned trajectory at ``t`` (shared by every model compared).
    """

    number: int
    t: np.ndarray
    tau: np.ndarray
    smooth: np.ndarray
    motion: JointMotion


def adams_run(params: DeltaParams, number: int) -> AdamsRun:
    """ADAMS's torques of thesis trajectory ``number`` and the planned motion at ADAMS's sample times."""
    start, end, profile = builtin_profile(number)
    t, tau_adams = adams_series(number, profile.duration)
    motion = sample_line(params, start, end, profile, t).joints
    return AdamsRun(number=number, t=t, tau=tau_adams, smooth=smooth_mask(t, profile.switch_times), motion=motion)


def compare_to_adams(params: DeltaParams, number: int, mass_model: str = "lumped", method: str = "pinocchio",
                     run: AdamsRun | None = None) -> AdamsComparison:
    """Torques of ``method``/``mass_model`` at ADAMS's samples of thesis trajectory ``number`` (1–8).

    Args:
        run: :func:`adams_run` of ``params`` and ``number`` to reuse (built if omitted).
    """
    run = adams_run(params, number) if run is None else run
    model = torques(params, run.motion, method, mass_model)
    return compare_series(run.t, run.smooth, run.tau, model)
