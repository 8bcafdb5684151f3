"""Each robot's winding temperatures along a line run, pick by pick: which robot would overheat.

A robot's run is a sequence of pieces: waiting at a place (holding the empty platform), the return leg to the pick,
the grip and the loaded leg to the next place (:class:`~delta_pin.line.results.PickRecord`: launch, pick, place),
and the wait after its last pick until the run ends. Each piece's copper loss at 20 °C, ∫I²·R20 dt per motor, comes
from the robot's duration table (planned with ``thermal=True``: :func:`~delta_pin.line.durations.direct_plan`
at the table's points, interpolated at the pick; a failed pick's legs counted loaded, the planned ones) and is held at
its mean over the piece; the winding model of :mod:`delta_pin.cycle.thermal` is then stepped exactly over the pieces
(:func:`~delta_pin.cycle.thermal.temperature_run`). Holding each leg's loss at its mean moves the temperature by at
most the leg's own ripple, of order p·R_th·h/τ_th for a leg of h ≪ τ_th (about 0.05 K for a 0.2 s leg at 200 W on
the example motor).

``start``: ``"ambient"`` (a cold robot) or ``"steady"``: the equilibrium the run's mean loss settles at
(:func:`~delta_pin.cycle.thermal.equilibrium_temperature`), which is where a line running this load for hours
sits; a run is much shorter than τ_th (the example motor: 20 min), so from a cold start it says little about the
shift's end. Either way the equilibrium is reported, and a robot **overheats** when a winding passes its limit
in the run or its equilibrium lies above the limit (or runs away).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..cycle.thermal import equilibrium_temperature, temperature_run
from ..errors import InvalidParametersError
from .description import Line
from .durations import DurationTable, station_motor
from .results import LineResult

#: Where the windings start: the ambient (cold) or the equilibrium of the run's mean loss.
STARTS = ("ambient", "steady")


@dataclass(frozen=True, eq=False)
class RobotWindings:
    """One robot's winding temperatures over a run, motors 1 / 2 / 3.

    Attributes:
        t: (N + 1,) [s] the boundaries of its pieces, 0 to the run's end; temp_c: (N + 1, 3) [°C] there (within a
            piece the temperature moves monotonically, so the extremes are at boundaries).
        peak_c, end_c: (3,) [°C] the run's highest and last temperatures; steady_c: (3,) [°C] the equilibrium at
            the run's mean loss (+inf: runaway); mean_loss_w: (3,) [W] that mean loss at 20 °C.
        max_temp_c: the winding limit [°C]; start: ``"ambient"`` or ``"steady"``; first_over_s: the first boundary
            [s] with a winding above its limit, or None.
    """

    t: np.ndarray = field(repr=False)
    temp_c: np.ndarray = field(repr=False)
    peak_c: np.ndarray
    end_c: np.ndarray
    steady_c: np.ndarray
    mean_loss_w: np.ndarray
    max_temp_c: float
    start: str
    first_over_s: float | None

    @property
    def overheats(self) -> bool:
        """A winding passes its limit in the run, or its equilibrium at the run's load lies above it."""
        return bool(np.any(self.peak_c > self.max_temp_c) or np.any(self.steady_c > self.max_temp_c))

    @property
    def binding_motor(self) -> int:
        """The motor (0-based) whose equilibrium is the hottest."""
        return int(np.argmax(self.steady_c))

    def as_dict(self) -> dict[str, Any]:
        """The JSON form (°C; an equilibrium that runs away is null)."""
        return {"start": self.start, "peak_temp_c": self.peak_c.tolist(), "end_temp_c": self.end_c.tolist(),
                "steady_temp_c": [float(v) if np.isfinite(v) else None for v in self.steady_c],
                "mean_loss_20_w": self.mean_loss_w.tolist(), "max_temp_c": self.max_temp_c,
                "binding_motor": self.binding_motor + 1, "overheats": self.overheats,
                "first_over_s": self.first_over_s}


def robot_pieces(result: LineResult, table: DurationTable, robot: int) -> tuple[np.ndarray, np.ndarray]:
    """(durations (N,) [s], losses I²·R20 (N, 3) [W]) of ``robot``'s (0-based) pieces over ``result`` (module
    doc), from its ``table`` (planned with losses).

    Raises:
        InvalidParametersError: a table without losses.
    """
    if not table.has_losses:
        raise InvalidParametersError("the winding temperatures need duration tables planned with the motors' "
                                     "losses (build_tables(line, thermal=True))", "thermal", False)
    assert table.hold_loss is not None
    h: list[float] = []
    p: list[np.ndarray] = []
    end, at = 0.0, 0
    for a in (x for x in result.attempts if x.robot == robot):
        back, ahead = table.losses(a.gripper_u, a.gripper_y, a.place_from, a.place_to)
        for start, stop, loss in ((end, a.launch, None), (a.launch, a.pick, back), (a.pick, a.place, ahead)):
            length = stop - start
            h.append(length)
            # a wait holds the place's static loss; a leg spreads its loss integral over its length
            p.append(table.hold_loss[a.place_from] if loss is None else loss / length)
        end, at = a.place, a.place_to
    h.append(max(result.horizon_s - end, 0.0))
    p.append(table.hold_loss[at])
    return np.array(h), np.array(p)


def winding_temperatures(line: Line, result: LineResult, tables: Sequence[DurationTable],
                         start: str = "ambient") -> tuple[RobotWindings, ...]:
    """Every robot's windings over ``result`` (module doc), with the tables the run used (planned with
    ``thermal=True``) and each robot's motor from ``line``.

    Raises:
        InvalidParametersError: an unknown ``start``; not one table per robot; a table without losses; a motor
            without thermal data.
    """
    if not isinstance(start, str) or start not in STARTS:
        raise InvalidParametersError(f"start must be one of {', '.join(STARTS)}, got {start!r}", "start", start)
    if not isinstance(line, Line):
        raise InvalidParametersError(f"line must be a Line, got {type(line).__name__}", "line", line)
    if not isinstance(result, LineResult):
        raise InvalidParametersError(f"result must be a LineResult (simulate_line), got {type(result).__name__}",
                                     "result", result)
    if not isinstance(tables, Sequence) or not all(isinstance(t, DurationTable) for t in tables) \
            or not len(tables) == len(result.robots) == len(line.robots):
        raise InvalidParametersError(f"winding_temperatures needs the run and one table per robot of the line: "
                                     f"{len(line.robots)} robots, {len(tables)} tables", "tables", len(tables))
    out = []
    for k, station in enumerate(line.robots):
        motor = station_motor(station)
        h, p = robot_pieces(result, tables[k], k)
        mean = (h @ p) / max(float(h.sum()), 1e-300)
        steady = equilibrium_temperature(motor, mean)
        assert motor.ambient_temp_c is not None and motor.max_winding_temp_c is not None  # thermal data
        first = np.full(3, motor.ambient_temp_c)
        if start == "steady" and np.all(np.isfinite(steady)):
            first = steady
        temp = temperature_run(motor, h, p, first)
        t = np.concatenate([[0.0], np.cumsum(h)])
        over = np.flatnonzero(np.any(temp > motor.max_winding_temp_c, axis=1))
        out.append(RobotWindings(t, temp, temp.max(axis=0), temp[-1], steady, mean, motor.max_winding_temp_c, start,
                                 float(t[over[0]]) if over.size else None))
    return tuple(out)
