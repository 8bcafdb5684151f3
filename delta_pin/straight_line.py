"""Straight-line platform trajectories with a trapezoidal (LSPB) speed profile.

A path ``p(s) = start + s·û`` (û the unit direction, s the arc length [m]) is timed by a
linear-segment-with-parabolic-blends profile: constant acceleration ``amax`` for the blend time
τ = vmax/amax, cruise at ``vmax``, constant deceleration; when the path is too short to reach
``vmax`` the profile is a triangle (τ = √(L/amax), peak speed amax·τ).

Acceleration jumps at the switch times 0, τ, T − τ, T. A sample exactly on a switch is given the
phase that *starts* there (the command applied from that instant), except that t = T belongs to
the deceleration. Compare quantities on either side of a switch, never across it.

A :class:`Trajectory` is a :class:`~delta_pin.motion.Motion`: it keeps the robot it was built for,
and :meth:`Trajectory.evaluate` gives the line at any time, on either side of a switch
(``side="right"``: the phase that starts there, as above; ``"left"``: the one that ends there, the
thesis grid's rule). One segment: the same robot all along.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidParametersError, as_count, as_float_array, as_real, check_point, format_point
from .kinematics import JointMotion, joint_motion
from .motion import Segment, check_side, check_step, uniform_count, uniform_times
from .params import DeltaParams
from .reference import thesis_trajectory
from .time_law import LawSamples, check_per_interval, simpson_weights

ACCELERATE, CRUISE, DECELERATE = 0, 1, 2
"""Phase indices of an LSPB profile."""


@dataclass(frozen=True)
class LSPBProfile:
    """Trapezoidal (or triangular) time law of the arc length s(t) ∈ [0, length], from rest to rest; a
    :class:`~delta_pin.time_law.PathTimeLaw` whose stretches are its phases.

    Attributes:
        length: path length L [m].
        vmax: requested cruise speed [m/s].
        amax: acceleration and deceleration magnitude [m/s²].
        blend_time: τ [s], the duration of each parabolic blend.
        duration: T [s].
        peak_speed: the speed reached [m/s] (vmax, or amax·τ if triangular).
        triangular: True when vmax is not reached.
    """

    length: float
    vmax: float
    amax: float
    blend_time: float = field(init=False)
    duration: float = field(init=False)
    peak_speed: float = field(init=False)
    triangular: bool = field(init=False)

    def __post_init__(self) -> None:
        for name, unit in (("length", "m"), ("vmax", "m/s"), ("amax", "m/s²")):
            value = as_real(getattr(self, name), name, unit)
            if not math.isfinite(value):
                raise InvalidParametersError(f"{name} must be finite, got {value}", name, value)
            object.__setattr__(self, name, value)
        if self.length <= 0.0:
            raise InvalidParametersError(f"path length must be > 0 m, got {self.length} (start = end?)",
                                         "length", self.length)
        if self.vmax <= 0.0:
            raise InvalidParametersError(f"vmax must be > 0 m/s, got {self.vmax}", "vmax", self.vmax)
        if self.amax <= 0.0:
            raise InvalidParametersError(f"amax must be > 0 m/s², got {self.amax}", "amax", self.amax)
        triangular = self.length < self.vmax**2 / self.amax
        tau = math.sqrt(self.length / self.amax) if triangular else self.vmax / self.amax
        peak = self.amax * tau
        duration = 2.0 * tau if triangular else self.length / self.vmax + tau
        for name, value in (("blend_time", tau), ("duration", duration), ("peak_speed", peak),
                            ("triangular", triangular)):
            object.__setattr__(self, name, value)

    @property
    def switch_times(self) -> np.ndarray:
        """The instants [s] where the acceleration jumps: 0, τ, T − τ, T (τ = T − τ if triangular)."""
        return np.array([0.0, self.blend_time, self.duration - self.blend_time, self.duration])

    @property
    def distinct_switch_times(self) -> np.ndarray:
        """The switch times without the empty cruise of a triangular profile (or one shorter than 1e-12·T)."""
        s = self.switch_times
        keep = [s[0]]
        for x in s[1:-1]:
            if x - keep[-1] > 1e-12 * self.duration:
                keep.append(x)
        if s[-1] - keep[-1] <= 1e-12 * self.duration:
            keep.pop()
        keep.append(s[-1])
        return np.array(keep)

    def phase(self, t: ArrayLike, side: str = "right") -> np.ndarray:
        """Phase of each time: a switch belongs to the phase it starts (``side="right"``, T to the
        deceleration) or to the phase it ends (``side="left"``, 0 to the acceleration)."""
        t = np.asarray(t, dtype=float)
        tau, t2 = self.blend_time, self.duration - self.blend_time
        if check_side(side) == "left":
            return np.where(t <= tau, ACCELERATE, np.where(t <= t2, CRUISE, DECELERATE))
        return np.where(t < tau, ACCELERATE, np.where(t < t2, CRUISE, DECELERATE))

    def evaluate(self, t: ArrayLike, phase: ArrayLike | None = None) -> LawSamples:
        """Arc length s [m], speed ṡ [m/s] and acceleration s̈ [m/s²] at times t [s], each (N,).

        ``phase`` (N,) picks the formula for each sample (default :meth:`phase`); each formula is
        exact on its own phase and continuous in s and ṡ at the switches.
        """
        t = np.asarray(t, dtype=float)
        if np.any((t < 0.0) | (t > self.duration)) or not np.all(np.isfinite(t)):
            bad = t[(t < 0.0) | (t > self.duration) | ~np.isfinite(t)][0]
            raise InvalidParametersError(f"time {bad} s lies outside the profile [0, {self.duration:.6g}] s", "t", bad)
        ph = self.phase(t) if phase is None else np.asarray(phase)
        a, tau, T, L, v = self.amax, self.blend_time, self.duration, self.length, self.peak_speed
        rest = T - t
        s = np.select([ph == ACCELERATE, ph == CRUISE], [0.5 * a * t**2, 0.5 * a * tau**2 + v * (t - tau)],
                      L - 0.5 * a * rest**2)
        sd = np.select([ph == ACCELERATE, ph == CRUISE], [a * t, np.full_like(t, v)], a * rest)
        sdd = np.select([ph == ACCELERATE, ph == CRUISE], [np.full_like(t, a), np.zeros_like(t)], np.full_like(t, -a))
        return LawSamples(t, s, sd, sdd)

    # -------------------------------------------------------------- the PathTimeLaw protocol
    @property
    def start_speed(self) -> float:
        """ṡ(0) = 0 [m/s]: a profile starts at rest."""
        return 0.0

    @property
    def end_speed(self) -> float:
        """ṡ(T) = 0 [m/s]: and ends at rest."""
        return 0.0

    def at(self, t: ArrayLike, side: str = "right") -> LawSamples:
        """s, ṡ, s̈ at times t (N,) [s]; at a switch the phase that starts (``"right"``) or ends (``"left"``) there."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        return self.evaluate(times, self.phase(times, side))

    def sample(self, per_interval: int = 5) -> LawSamples:
        """``per_interval`` (odd, ≥ 3) equally spaced instants in every phase (:attr:`distinct_switch_times`), both
        ends included, each in its own phase's formula, with Simpson weights [s] per phase."""
        k = check_per_interval(per_interval)
        switches = self.distinct_switch_times
        lo, hi = switches[:-1], switches[1:]
        t = (lo[:, None] + np.linspace(0.0, 1.0, k)[None, :] * (hi - lo)[:, None])
        t[:, 0], t[:, -1] = lo, hi  # the ends exactly: a phase's end never rounds past the duration
        phase = np.repeat(self.phase(0.5 * (lo + hi)), k)
        return dataclasses.replace(self.evaluate(t.ravel(), phase), weights=simpson_weights(hi - lo, k))


# ---------------------------------------------------------------------------- sampling grids
def uniform_grid(profile: LSPBProfile, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Times at a uniform step ``dt`` [s] with the switch times and both ends always included
    (:func:`~delta_pin.motion.uniform_times`, the rule every uniformly sampled output follows).

    Returns:
        t (N,) [s] and the phase (N,) of each sample.
    """
    t = uniform_times(profile.duration, dt, profile.switch_times, "trajectory")
    return t, profile.phase(t)


def grid_size(profile: LSPBProfile, dt: float | None = 1e-3, grid: str = "uniform", pas1: int = 50,
              pas2: int = 150) -> float:
    """How many samples :func:`uniform_grid` (or, with ``grid="thesis"``, :func:`thesis_grid`) gives for
    ``profile``, without making them (a float: an absurd step gives an astronomical count, never an
    allocation). Checks ``dt`` as the grid does.

    Raises:
        InvalidParametersError: a bad dt (:func:`~delta_pin.motion.check_step`) or grid.
    """
    if grid == "thesis":
        return float(2 * pas1 + pas2 + 1)
    if grid != "uniform":
        raise InvalidParametersError(f"unknown grid {grid!r}; expected 'uniform' or 'thesis'", "grid", grid)
    step = check_step(1e-3 if dt is None else dt, profile.duration, "trajectory")
    return uniform_count(profile.duration, step, include=len(profile.switch_times))


def thesis_grid(profile: LSPBProfile, pas1: int = 50, pas2: int = 150) -> tuple[np.ndarray, np.ndarray]:
    """The thesis's sampling: ``pas1 + 1`` samples over [0, τ], ``pas2`` up to T − τ, ``pas1 − 1``, then T.

    Times are accumulated step by step as the thesis did, so they match its stored ``t_s`` column
    to the last digits. Phases follow the thesis's own rule, not :meth:`LSPBProfile.phase`: its
    time law is piecewise with inclusive upper ends (accelerate for t ≤ τ, cruise for
    τ < t ≤ T − τ, decelerate after), so a sample that lands exactly on a switch takes the phase
    that *ends* there. That is what reproduces its stored torques at the switch samples (on the
    slow trajectories 5–8 the accumulated time of sample 50 is exactly τ).

    Returns:
        t (pas1 + pas2 + pas1 + 1,) [s] and the phase of each sample.
    """
    pas1, pas2 = as_count(pas1, "pas1", None), as_count(pas2, "pas2", None)  # the limit: below
    if pas1 < 1 or pas2 < 1:
        raise InvalidParametersError(f"pas1 and pas2 must be ≥ 1, got {pas1}, {pas2}", "pas", (pas1, pas2))
    tau, T = profile.blend_time, profile.duration
    steps = np.concatenate([np.full(pas1, tau / pas1), np.full(pas2, (T - 2.0 * tau) / pas2),
                            np.full(pas1 - 1, tau / pas1)])
    t = np.empty(steps.size + 2)
    t[0] = 0.0
    acc = 0.0
    for k, step in enumerate(steps, start=1):  # sequential sums: the thesis's rounding, not cumsum's
        acc += step
        t[k] = acc
    t[-1] = T
    return t, profile.phase(t, side="left")


# ---------------------------------------------------------------------------- trajectories
@dataclass(frozen=True)
class Trajectory:
    """A sampled straight-line platform trajectory and the joint motion that realises it; a
    :class:`~delta_pin.motion.Motion` (it can be evaluated at any time, not only at its samples).

    Attributes:
        t: (N,) sample times [s].
        phase: (N,) LSPB phase of each sample (0 accelerate, 1 cruise, 2 decelerate).
        p, v, a: (N, 3) platform position [m], velocity [m/s], acceleration [m/s²].
        joints: every joint's q, q̇, q̈ (motors: ``joints.theta`` etc.).
        start, end: (3,) end points [m]; profile: the time law.
        params: the robot it was built for (its one segment's robot).
    """

    t: np.ndarray
    phase: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    joints: JointMotion
    start: np.ndarray
    end: np.ndarray
    profile: LSPBProfile
    params: DeltaParams

    @property
    def theta(self) -> np.ndarray:
        """Motor angles [rad], (N, 3)."""
        return self.joints.theta

    def __len__(self) -> int:
        return int(self.t.size)

    # -------------------------------------------------------------- the Motion protocol
    @property
    def duration(self) -> float:
        """T [s]."""
        return self.profile.duration

    @property
    def switch_times(self) -> np.ndarray:
        """0, τ, T − τ, T [s] (0, τ, T if triangular): where the acceleration jumps."""
        return self.profile.distinct_switch_times

    @property
    def segments(self) -> tuple[Segment, ...]:
        """One segment: the robot the trajectory was built for, from 0 to T."""
        return (Segment(0.0, self.profile.duration, self.params),)

    def evaluate(self, t: ArrayLike, side: str = "right") -> JointMotion:
        """The line's joint motion at times t (N,) [s]; at a switch the phase that starts (``"right"``)
        or ends (``"left"``) there.

        Raises:
            InvalidParametersError: a time outside [0, T].
            UnreachableError, SingularConfigurationError: see :func:`~delta_pin.kinematics.joint_motion`.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return _line_motion(self.params, self.start, self.end, self.profile, t, self.profile.phase(t, side))[3]


def line_trajectory(params: DeltaParams, start: ArrayLike, end: ArrayLike, vmax: float, amax: float, *,
                    dt: float | None = 1e-3,
                    grid: str = "uniform", pas1: int = 50, pas2: int = 150) -> Trajectory:
    """A straight line from ``start`` to ``end`` [m] with an LSPB profile.

    Args:
        vmax [m/s], amax [m/s²]: cruise speed and acceleration (triangular if vmax is not reached).
        dt: uniform time step [s] for ``grid="uniform"`` (switch times and ends always included).
        grid: ``"uniform"`` or ``"thesis"`` (the thesis's 251-sample grid with pas1, pas2).

    Raises:
        InvalidParametersError: zero-length path, vmax ≤ 0, amax ≤ 0, non-finite input, bad dt.
        UnreachableError: naming the first time and point that leave the reachable space.
    """
    if not isinstance(grid, str) or grid not in ("uniform", "thesis"):
        raise InvalidParametersError(f"unknown grid {grid!r}; expected 'uniform' or 'thesis'", "grid", grid)
    start, end, profile = line_profile(start, end, vmax, amax)
    if grid == "uniform":
        t, phase = uniform_grid(profile, 1e-3 if dt is None else dt)
    else:
        t, phase = thesis_grid(profile, pas1, pas2)
    return sample_line(params, start, end, profile, t, phase)


def line_profile(start: ArrayLike, end: ArrayLike, vmax: float, amax: float
                 ) -> tuple[np.ndarray, np.ndarray, LSPBProfile]:
    """The checked end points (3,) [m] and the LSPB profile of a straight line from ``start`` to ``end``.

    Raises:
        InvalidParametersError: non-finite or coincident end points, vmax ≤ 0 or amax ≤ 0.
    """
    start, end = check_point(start, "start"), check_point(end, "end")
    length = float(np.linalg.norm(end - start))
    if length == 0.0:
        raise InvalidParametersError(f"start and end coincide at {format_point(start)} m: zero-length path",
                                     "end", end)
    return start, end, LSPBProfile(length, as_real(vmax, "vmax", "m/s"), as_real(amax, "amax", "m/s²"))


def builtin_profile(number: int) -> tuple[np.ndarray, np.ndarray, LSPBProfile]:
    """Start, end [m] and LSPB profile of thesis trajectory ``number`` (1–8), as :func:`builtin_trajectory` has them."""
    spec = thesis_trajectory(number)
    return line_profile(spec.start, spec.end, spec.vmax, spec.amax)


def sample_line(params: DeltaParams, start: ArrayLike, end: ArrayLike, profile: LSPBProfile, t: ArrayLike,
                phase: ArrayLike | None = None) -> Trajectory:
    """Evaluate a line trajectory at arbitrary times ``t`` [s] (optionally with explicit phases)."""
    start, end = check_point(start, "start"), check_point(end, "end")
    t = as_float_array(t, "t")
    if t.ndim != 1 or t.size == 0:
        raise InvalidParametersError(f"t must be a 1-D array of at least one time [s], got shape {t.shape}", "t", t)
    phase = profile.phase(t) if phase is None else np.asarray(phase)
    p, v, a, joints = _line_motion(params, start, end, profile, t, phase)
    return Trajectory(t=t, phase=phase, p=p, v=v, a=a, joints=joints, start=start, end=end, profile=profile,
                      params=params)


def _line_motion(params: DeltaParams, start: np.ndarray, end: np.ndarray, profile: LSPBProfile, t: np.ndarray,
                 phase: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, JointMotion]:
    """p, v, a (N, 3) and the joint motion of the line at times t (N,) [s] in the given phases (N,)."""
    direction = (end - start) / profile.length
    q = profile.evaluate(t, phase)
    s, sd, sdd = q.s, q.sd, q.sdd
    p = start + s[:, None] * direction
    v = sd[:, None] * direction
    a = sdd[:, None] * direction
    return p, v, a, joint_motion(params, p, v, a, times=t)


def builtin_trajectory(number: int, params: DeltaParams | None = None, *, dt: float | None = 1e-3,
                       grid: str = "uniform") -> Trajectory:
    """One of the thesis's eight test trajectories (1–8), on the thesis robot by default."""
    spec = thesis_trajectory(number)
    return line_trajectory(DeltaParams() if params is None else params, spec.start, spec.end, spec.vmax,
                           spec.amax, dt=dt, grid=grid, pas1=spec.pas1, pas2=spec.pas2)
