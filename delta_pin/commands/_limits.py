"""The workspace-limit warning of every command that computes a pose, angles or a line it was given.

One rule, one wording: a command that computes what it was asked for even where it leaves the workspace
limits (``torques`` for a line, ``fk`` for angles, ``ik`` for positions, ``view`` for a pose or a line,
``record`` for a line) says so on stderr in one line, naming each limit left, the farthest value and where it
is first left, and ``--strict`` refuses instead (exit 2, nothing written)::

    delta-pin fk: warning: the point leaves the workspace limits: motor 1 reaches 97.4° (theta1_max 90°)
    (--strict refuses such a point)

Commands that plan a cycle inside the workspace (``cycle``, ``steps``, ``control --cycle``, ``record --cycle``)
refuse a path that leaves it: their planner needs it inside.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from ._usage import UsageError

if TYPE_CHECKING:  # NumPy and the library are imported when a command runs, so that --help stays fast
    import numpy as np

    from ..params import DeltaParams



def from_time(t: float) -> str:
    """Where a limit is first left along a motion: ``from t = 0.1 s``."""
    return f"from t = {t:.4g} s"


def from_row(row: float) -> str:
    """Where a limit is first left in a file of points: ``first at row 3`` (data rows counted from 1)."""
    return f"first at row {row:.0f}"


def nowhere(_: float) -> str:
    """One point: it is the only place."""
    return ""


class LimitWatch:
    """The workspace limits samples leave, accumulated chunk by chunk (for the warning).

    Checks the motor angles against [theta1_min, theta1_max] and the six constraints of
    :mod:`delta_pin.workspace_limits` (θ2, θ3, |det J_x|, |det J_θ|, σ_min/σ_max, the box), keeping for each the first
    place it is left and the farthest value beyond its limit. A value on a limit has not left it (the
    thesis's trajectories end on the box's floor, z = z_min).

    Args:
        params: the robot whose limits apply.
        at: how :meth:`report` says where a limit is first left, from the ``t`` given to :meth:`update`
            (:func:`from_time`, :func:`from_row` or :func:`nowhere`).
    """

    def __init__(self, params: DeltaParams, at: Callable[[float], str] = from_time) -> None:
        self.params = params
        import numpy as np

        self.at = at
        self.found: dict[str, tuple[float, float, str]] = {}  # key → (farthest excess, first place, its text)
        self.outside = 0
        """How many samples left at least one limit."""
        self._mask = np.zeros(0, dtype=bool)

    def _note(self, key: str, bad: np.ndarray, excess: np.ndarray, t: np.ndarray, shown: np.ndarray,
              template: str) -> None:
        """Record the samples ``bad`` (beyond the limit by ``excess``); the worst is described by
        ``template.format(shown[i])``."""
        import numpy as np

        self._mask |= bad
        index = np.flatnonzero(bad)
        if index.size == 0:
            return
        worst = int(index[np.argmax(excess[index])])
        previous = self.found.get(key)
        text = template.format(float(shown[worst]))
        if previous is None:
            self.found[key] = (float(excess[worst]), float(t[index[0]]), text)
        elif excess[worst] > previous[0]:
            self.found[key] = (float(excess[worst]), previous[1], text)

    def _angles(self, key: str, values: np.ndarray, lo: float, hi: float, t: np.ndarray, what: str) -> None:
        import numpy as np

        for k in range(3):
            v = values[:, k]
            for side, bad, excess, limit in (("min", v < lo, lo - v, lo), ("max", v > hi, v - hi, hi)):
                self._note(f"{key}{k}{side}", bad, excess, t, np.degrees(v),
                           f"{what.format(k + 1)} reaches {{:.1f}}° ({key}_{side} {math.degrees(limit):.4g}°)")

    def update(self, t: np.ndarray, p: np.ndarray, theta: np.ndarray) -> None:
        """Check samples at places t (N,) (times [s] or row numbers) with platform positions p and motor (arm)
        angles theta (N, 3) [m, rad] of closed configurations."""
        import numpy as np

        from ..kinematics import passive_angles
        from ..workspace_limits import singularity_margins

        t, p, theta = np.atleast_1d(t), np.atleast_2d(p), np.atleast_2d(theta)
        if len(t) == 0:
            return
        self._mask = np.zeros(len(t), dtype=bool)
        prm = self.params
        self._angles("theta1", theta, prm.theta1_min, prm.theta1_max, t, "motor {}")
        theta2, theta3 = passive_angles(prm, p, theta)
        self._angles("theta2", theta2, prm.theta2_min, prm.theta2_max, t, "leg {}'s θ2")
        self._angles("theta3", theta3, prm.theta3_min, prm.theta3_max, t, "leg {}'s θ3")
        det_jx, det_jtheta, dex = singularity_margins(prm, p, theta, theta2, theta3)
        for field, name, det, limit, unit in (("det_jx_min", "det J_x", det_jx, prm.det_jx_min, ""),
                                              ("det_jtheta_min", "det J_θ", det_jtheta, prm.det_jtheta_min, " m³"),
                                              ("dexterity_min", "σ_min/σ_max", dex, prm.dexterity_min, "")):
            size = np.abs(det)
            self._note(field, ~(size >= limit), limit - size, t, size,  # NaN counts as beyond
                       f"|{name}| falls to {{:.3g}}{unit} ({field} {limit:g}{unit})")
        for k, axis in enumerate("xyz"):
            v = p[:, k]
            for side in ("min", "max"):
                limit = getattr(prm, f"{axis}_{side}")
                excess = limit - v if side == "min" else v - limit
                self._note(f"{axis}{side}", excess > 0.0, excess, t, v,
                           f"the platform reaches {axis} = {{:.4g}} m ({axis}_{side} {limit:g} m)")
        self.outside += int(self._mask.sum())

    def report(self) -> str:
        """One phrase per limit left, in the order first left ("" if none)."""
        items = sorted(self.found.values(), key=lambda item: item[1])
        return "; ".join(" ".join(filter(None, (text, self.at(first)))) for _, first, text in items)


def add_strict_option(parser: argparse.ArgumentParser | argparse._ArgumentGroup, such: str) -> None:
    """``--strict``: refuse what leaves the workspace limits (``such``: ``"a line"``, ``"a point"``, …)."""
    parser.add_argument("--strict", action="store_true",
                        help=f"refuse {such} that leaves the workspace limits (default: warn on stderr and go on)")


def warn_or_refuse(prog: str, what: str, watch: LimitWatch, strict: bool, such: str, verb: str = "leaves") -> None:
    """The one line of a motion or points that leave the workspace limits: a warning on stderr, or with ``strict``
    a :class:`UsageError` (nothing written). Nothing when none is left.

    Args:
        prog: ``"delta-pin torques"``; what: the subject, ``"the thesis trajectory 3"``; such: what ``--strict``
            refuses, ``"such a line"``; verb: ``"leave"`` for a plural subject.
    """
    report = watch.report()
    if not report:
        return
    if strict:
        raise UsageError(f"{what} {verb} the workspace limits: {report}")
    print(f"{prog}: warning: {what} {verb} the workspace limits: {report} (--strict refuses {such})",
          file=sys.stderr)


def rows_subject(watch: LimitWatch, rows: int, option: str) -> tuple[str, str]:
    """The subject and verb of a file's warning: ``("2 of 1000 rows of --input F.csv", "leave")``."""
    return f"{watch.outside} of {rows} rows of {option}", "leaves" if watch.outside == 1 else "leave"


def check_turn(name: str, value: float) -> None:
    """A motor angle ``name`` [rad] within one turn (:data:`~delta_pin.tables.ONE_TURN`), else :class:`UsageError`."""
    from ..tables import ONE_TURN

    if not abs(value) <= ONE_TURN:
        raise UsageError(f"{name} must lie in [-6.28319, 6.28319] rad (one turn: no arm turns further; the angles "
                         f"are in radians), got {value:.6g} rad")
