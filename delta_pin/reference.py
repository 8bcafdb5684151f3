"""The thesis's reference data shipped with the package (Fernández Gracia 2021, CC0 1.0).

See ``delta_pin/data/thesis/README.md`` for provenance, units and known errors. All columns SI.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np

from .errors import InvalidParametersError

THESIS_TRAJECTORIES = tuple(range(1, 9))
"""Numbers of the thesis's eight test trajectories."""
ADAMS_TRAJECTORIES = THESIS_TRAJECTORIES
"""Trajectories with stored ROS and ADAMS results (all eight)."""


@dataclass(frozen=True)
class ThesisTrajectory:
    """One row of the thesis's trajectory table [SI]."""

    number: int
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    vmax: float
    amax: float
    length: float
    blend_time: float
    duration: float
    pas1: int
    pas2: int
    adams_duration: float
    adams_dt: float


def _table(name: str) -> np.recarray:
    text = resources.files("delta_pin").joinpath("data").joinpath("thesis").joinpath(name).read_text("utf-8")
    lines = text.strip().splitlines()
    header = lines[0].split(",")
    values = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    # every column is float64; spelt out as a dtype because numpy's stubs accept names only with formats
    return np.rec.fromarrays(values.T, dtype=[(column, np.float64) for column in header])


def thesis_trajectory(number: int) -> ThesisTrajectory:
    """The thesis's trajectory ``number`` (1–8)."""
    _check(number, THESIS_TRAJECTORIES)  # before the cache: an unhashable number must not reach it
    return _thesis_trajectory(int(number))


@cache
def _thesis_trajectory(number: int) -> ThesisTrajectory:
    row = _table("trajectories.csv")[number - 1]
    return ThesisTrajectory(
        number=int(row.n),
        start=(float(row.x0_m), float(row.y0_m), float(row.z0_m)),
        end=(float(row.x1_m), float(row.y1_m), float(row.z1_m)),
        vmax=float(row.vmax_m_s), amax=float(row.amax_m_s2), length=float(row.L_m),
        blend_time=float(row.tau_s), duration=float(row.T_s), pas1=int(row.pas1), pas2=int(row.pas2),
        adams_duration=float(row.T_adams_s), adams_dt=float(row.dt_adams_s),
    )


def thesis_ros(number: int) -> np.recarray:
    """The thesis's ROS output for trajectory 1–8: ``t_s, x_m, y_m, z_m, theta{1,2,3}_rad, tauA{1,2,3}_Nm``.

    The ``tauA`` columns are the thesis's stored Method A torques, which carry its documented
    velocity/acceleration error (see the data README).
    """
    _check(number, ADAMS_TRAJECTORIES)
    return _table(f"t{number}_ros.csv")


def thesis_adams(number: int) -> np.recarray:
    """ADAMS motor torques for trajectory 1–8: ``t_s, tau{1,2,3}_Nm`` (project sign convention)."""
    _check(number, ADAMS_TRAJECTORIES)
    return _table(f"t{number}_adams.csv")


def _check(number: object, allowed: tuple[int, ...]) -> None:
    # an integer, not a bool (True == 1) nor a float (1.0 == 1) that would pass the membership test
    if isinstance(number, bool) or not isinstance(number, numbers.Integral) or number not in allowed:
        raise InvalidParametersError(
            f"no thesis data for trajectory {number!r}; available: {', '.join(map(str, allowed))}", "trajectory", number
        )
