"""The thesis-style timing of the corner path: each straight segment an LSPB profile, rest at corners.

For every segment the fastest trapezoidal (LSPB) profile whose torques stay inside the motor
envelope is searched: for each cruise speed v_max of a geometric grid, the largest feasible
acceleration a_max by bisection (torques by inverse dynamics on samples of the profile), then
the (v_max, a_max) pair with the shortest duration. This gives the corner path its best LSPB
chance — the baseline the minimum-time PH cycle must beat.

Like every backend, :func:`fastest_lspb` takes the segment's coefficients and the constraints,
``fastest_lspb(dyn, limits, *, …)``, and returns a :class:`~delta_pin.cycle.timing.result.Timing`
(:class:`LSPBTiming`). Of ``dyn`` it uses the path (a straight line), the robot and the mass model: the
profile is checked on samples of its own, not on the grid, since an LSPB profile's acceleration jumps at
its blends wherever they fall. The margins are zero (the full envelope: the baseline's best chance).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ...dynamics.dispatch import torques
from ...errors import InfeasibleError, InvalidParametersError
from ...params import DeltaParams
from ...straight_line import LSPBProfile, line_trajectory
from ..coefficients import PathDynamics, path_dynamics
from ..path import PlanarPath, cycle_legs
from .constraints import Limits
from .result import Timing

#: Samples per LSPB segment for the envelope check.
SAMPLES = 300

#: Grid points of a segment's coefficients: the backends' shared input; the profile is checked on its own samples.
DYN_POINTS = 3


@dataclass(frozen=True)
class LSPBTiming(Timing):
    """The fastest feasible LSPB timing of one straight segment (a :class:`~delta_pin.cycle.timing.result.Timing`).

    Attributes:
        law: its profile (v_max, a_max, the duration; a :class:`~delta_pin.time_law.PathTimeLaw`).
        usage: max |τ|/τ_avail [1] on the profile's samples (≤ 1: inside the full envelope).
    """

    law: LSPBProfile
    usage: float

    @property
    def start(self) -> np.ndarray:
        """(3,) the segment's start [m]."""
        return self.dyn.path.start

    @property
    def end(self) -> np.ndarray:
        """(3,) the segment's end [m]."""
        return self.dyn.path.end


def lspb_usage(params: DeltaParams, limits: Limits, start: npt.ArrayLike, end: npt.ArrayLike, vmax: float,
               amax: float, mass_model: str = "lumped") -> float:
    """Largest |τ_k|/τ_avail,k [1] (full envelope) along the LSPB line from ``start`` to ``end`` (3,) [m]."""
    length = float(np.linalg.norm(np.asarray(end, dtype=float) - np.asarray(start, dtype=float)))
    duration = LSPBProfile(length, vmax, amax).duration
    traj = line_trajectory(params, start, end, vmax, amax, dt=duration / SAMPLES)
    method = "lagrange" if mass_model == "lumped" else "pinocchio"  # Method A is the lumped model, faster
    tau = torques(params, traj.joints, method, mass_model)
    avail = limits.available(traj.joints.theta_dot)
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.max(np.where(avail > 0.0, np.abs(tau) / np.where(avail > 0.0, avail, 1.0), np.inf)))


def fastest_lspb(dyn: PathDynamics, limits: Limits, *, speeds: int = 10, bisections: int = 16,
                 refinements: int = 8) -> LSPBTiming:
    """The (v_max, a_max) LSPB profile of shortest duration inside the envelope along the straight path of ``dyn``,
    for its robot and mass model (see the module doc).

    A geometric grid of ``speeds`` cruise speeds (0.1–10 m/s), each with its largest feasible a_max
    (``bisections`` halvings in log a over 1–2000 m/s²), then a golden-section refinement of
    log v_max around the best grid speed.

    Raises:
        InvalidParametersError: a path that is not one straight segment.
        InfeasibleError: no profile of the segment stays inside the envelope.
    """
    if not all(piece.is_line() for piece in dyn.path.pieces):
        raise InvalidParametersError(f"an LSPB profile times a straight segment; the {dyn.path.name} path "
                                     f"has curved pieces", "path", dyn.path.name)
    params, mass_model = dyn.params, dyn.mass_model
    start, end = dyn.path.start, dyn.path.end
    length = float(np.linalg.norm(end - start))

    def largest_accel(vmax: float) -> float | None:
        lo, hi = 1.0, 2000.0  # lo feasible, hi not (both checked)
        if lspb_usage(params, limits, start, end, vmax, lo, mass_model) > 1.0:
            return None  # even a gentle acceleration at this speed leaves the envelope
        if lspb_usage(params, limits, start, end, vmax, hi, mass_model) <= 1.0:
            return hi
        for _ in range(bisections):
            mid = math.sqrt(lo * hi)
            if lspb_usage(params, limits, start, end, vmax, mid, mass_model) <= 1.0:
                lo = mid
            else:
                hi = mid
        return lo

    def duration(log_v: float) -> tuple[float, float | None]:
        amax = largest_accel(math.exp(log_v))
        return (math.inf, None) if amax is None else (LSPBProfile(length, math.exp(log_v), amax).duration, amax)

    grid = np.log(np.geomspace(0.1, 10.0, speeds))
    values = [duration(g) for g in grid]
    k = int(np.argmin([v[0] for v in values]))
    if not math.isfinite(values[k][0]):
        raise InfeasibleError("no LSPB profile of this segment stays inside the envelope",
                              "LSPB profile inside the envelope", point=start)
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    best_v, (best_t, best_a) = grid[k], values[k]
    ratio = 0.5 * (math.sqrt(5.0) - 1.0)
    m1, m2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    f1, f2 = duration(m1), duration(m2)
    for _ in range(refinements):
        for m, f in ((m1, f1), (m2, f2)):
            if f[0] < best_t:
                best_v, (best_t, best_a) = m, f
        if f1[0] <= f2[0]:
            hi, m2, f2 = m2, m1, f1
            m1 = hi - ratio * (hi - lo)
            f1 = duration(m1)
        else:
            lo, m1, f1 = m1, m2, f2
            m2 = lo + ratio * (hi - lo)
            f2 = duration(m2)
    # the best duration is finite (grid point k is, and only shorter ones replace it), so its a_max exists
    assert best_a is not None
    vmax = math.exp(best_v)
    law = LSPBProfile(length, vmax, best_a)  # the profile whose duration best_t is
    return LSPBTiming(law, dyn, limits, np.zeros(len(dyn.s)), 1,
                      lspb_usage(params, limits, start, end, vmax, best_a, mass_model))


def corner_lspb_cycle(params: DeltaParams, limits: Limits, pick: npt.ArrayLike, place: npt.ArrayLike,
                      height: float = 0.025, *, payload: float = 0.0, mass_model: str = "lumped") -> list[LSPBTiming]:
    """The six LSPB segments of the corner cycle (up, across, down with the payload; back empty).

    Args:
        params: the robot with the reflected rotor inertia (:meth:`MotorParams.apply_to`).
        pick, place: (3,) platform positions [m]; height: lift above them [m]; payload [kg].
    """
    legs, _ = cycle_legs(pick, place, height, "corner")
    loaded = params.replace(payload=params.payload + payload)

    def fastest(robot: DeltaParams, path: PlanarPath) -> LSPBTiming:
        return fastest_lspb(path_dynamics(robot, path, DYN_POINTS, mass_model=mass_model), limits)

    out = [fastest(loaded, leg) for _, leg, is_loaded in legs if is_loaded]
    if payload == 0.0:
        # time reversal: the empty return segments take the outward ones' times (in reverse order)
        returns = [leg for _, leg, is_loaded in legs if not is_loaded]
        back = [dataclasses.replace(s, dyn=path_dynamics(params, leg, DYN_POINTS, mass_model=mass_model))
                for s, leg in zip(reversed(out), returns, strict=True)]
    else:
        back = [fastest(params, leg) for _, leg, is_loaded in legs if not is_loaded]
    return out + back
