"""One protocol for every motion the package plays: straight lines, pick-and-place cycles, and later
excitation trajectories or recordings.

DESIGN. A :class:`Motion` is a platform motion over ``[0, duration]`` [s] that any consumer can
evaluate at any time, closure-consistent in every joint (:class:`~delta_pin.kinematics.JointMotion`:
p, v, a and every joint's q, q̇, q̈, hence θ, θ̇, θ̈). Consumers never rebuild it from its parts
(end points and a time law, legs and paths): the replays, the torques and the viewer only call
:meth:`Motion.evaluate`, so anything that implements the protocol can be replayed, simulated in
MuJoCo, timed and shown. Like toppra's consumers taking an abstract geometric path, nothing here
knows what kind of motion it is.

* **Switch times.** The motion is smooth between consecutive ``switch_times`` (sorted, strictly
  increasing, the first 0 and the last ``duration``); at a switch the acceleration may jump (the
  LSPB line's blends, every grid point of a cycle's time laws) and p, v stay continuous. The
  interval between two consecutive switches is a *stretch* (stretch k = [s_k, s_{k+1}]).
  Every consumer aligns its steps and samples to them: no integration step or quadrature node
  straddles a jump.
* **Sides.** At a time exactly on a switch, ``evaluate(t, side)`` takes the stretch that starts
  there (``"right"``, the default: the command applied from that instant; t = duration takes the
  last stretch) or the one that ends there (``"left"``; t = 0 takes the first). Between switches
  both sides agree.
* **Segments: which robot moves it.** ``segments`` are contiguous (start, end, params) stretches
  of time whose union is [0, duration]; ``params`` is the robot that moves the motion there,
  including the payload then carried (a cycle carries its object from pick to place only, so its
  robot changes at the place instant, where the platform is at rest). Segment boundaries are switch
  times, so a stretch lies in one segment. The torques of a motion use each segment's robot, and a
  replay's plant is that robot over its segment (the platform mass changes at the boundary); the
  kinematics (p and the joint angles) depend only on the geometry, which all segments share.

:func:`sample` evaluates a motion with the stretch and segment of every sample;
:func:`sample_within` evaluates samples that each belong to a given stretch (its start from the
right, its end from the left: what an integrator needs at the ends of its steps).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidParametersError, as_float_array, as_real
from .kinematics import JointMotion
from .params import DeltaParams

Side = Literal["right", "left"]
SIDES: tuple[Side, Side] = ("right", "left")
"""``"right"``: at a switch, the stretch that starts there; ``"left"``: the one that ends there."""

GEOMETRY = ("L1", "L2", "RA", "RB", "motor_azimuths", "dL1", "dL2", "dRA", "dRB")
"""The parameters the kinematics depend on: every segment of a motion shares them."""


@dataclass(frozen=True)
class Segment:
    """A stretch of time [start, end] [s] of a motion and the robot moving it there.

    Attributes:
        start, end: [s], switch times of the motion.
        params: the robot, with the payload carried over this segment in ``params.payload`` [kg].
    """

    start: float
    end: float
    params: DeltaParams


@runtime_checkable
class Motion(Protocol):
    """A platform motion over [0, duration] (see the module docstring for the contract)."""

    @property
    def duration(self) -> float:
        """T [s]."""
        ...

    @property
    def switch_times(self) -> np.ndarray:
        """(K + 1,) [s], strictly increasing, 0 first and ``duration`` last: where the acceleration may jump."""
        ...

    @property
    def segments(self) -> tuple[Segment, ...]:
        """The robot of each stretch of time, contiguous from 0 to ``duration``."""
        ...

    def evaluate(self, t: ArrayLike, side: str = "right") -> JointMotion:
        """The joint motion at times t (N,) [s] ⊂ [0, duration]; ``side`` settles a t on a switch."""
        ...


def check_side(side: str) -> Side:
    """``side`` if it is one of :data:`SIDES`, else :class:`InvalidParametersError`."""
    if not isinstance(side, str) or side not in SIDES:
        raise InvalidParametersError(f"side must be 'right' or 'left', got {side!r}", "side", side)
    return "left" if side == "left" else "right"


# ---------------------------------------------------------------------------- uniform sampling
def check_step(dt: float, duration: float, what: str = "motion") -> float:
    """``dt`` [s] as a float if it is a usable uniform step for a motion of ``duration`` [s]: finite,
    > 0 and at most the duration (the one rule of every uniformly sampled output: a line's torques,
    a cycle's CSV).

    Raises:
        InvalidParametersError: naming dt and the limit.
    """
    dt = as_real(dt, "dt", "s")
    if not (math.isfinite(dt) and dt > 0.0):
        raise InvalidParametersError(f"time step dt must be > 0 s, got {dt}", "dt", dt)
    if dt > duration:
        raise InvalidParametersError(f"time step dt = {dt:.6g} s exceeds the {what} duration {duration:.6g} s",
                                     "dt", dt)
    return dt


def uniform_count(duration: float, dt: float, include: int = 0) -> float:
    """How many samples :func:`uniform_times` gives, at most, without making them (a float: it may be
    astronomically large for an absurd step; nothing is allocated). ``include``: the extra times."""
    return math.floor(duration / dt + 1e-9) + 1.0 + include if duration / dt < 1e18 else duration / dt


def uniform_times(duration: float, dt: float, include: ArrayLike = (), what: str = "motion") -> np.ndarray:
    """Times 0, dt, 2·dt, … [s] (the step exact; the last step, up to ``duration``, shorter), plus the
    duration and the ``include`` times (switches, segment starts) [s], sorted. Of two times closer
    than a rounding error (1e-12·max(1, duration)) the earlier is kept.

    Raises:
        InvalidParametersError: as :func:`check_step`.
    """
    dt = check_step(dt, duration, what)
    n = math.floor(duration / dt + 1e-9)
    t = np.concatenate([np.arange(n + 1) * dt, np.asarray(include, dtype=float).ravel(), [duration]])
    t = np.unique(np.clip(t, 0.0, duration))
    keep = np.concatenate([[True], np.diff(t) > 1e-12 * max(1.0, duration)])
    return t[keep]


def check_motion(motion: object) -> Motion:
    """``motion`` if it honours the :class:`Motion` contract, else :class:`InvalidParametersError` saying where not.

    Checks: the protocol's members, a finite duration > 0, switch times strictly increasing from 0 to
    the duration, segments contiguous from 0 to the duration with their boundaries on switch times,
    and one geometry (:data:`GEOMETRY`) for all segments.
    """
    if not isinstance(motion, Motion):
        raise InvalidParametersError(f"{type(motion).__name__} is not a Motion (duration, switch_times, segments, "
                                     "evaluate)", "motion", type(motion).__name__)
    duration = float(motion.duration)
    if not (np.isfinite(duration) and duration > 0.0):
        raise InvalidParametersError(f"a motion's duration must be > 0 s, got {duration}", "duration", duration)
    switches = np.asarray(motion.switch_times, dtype=float)
    if switches.ndim != 1 or switches.size < 2 or switches[0] != 0.0 or switches[-1] != duration:
        raise InvalidParametersError(
            f"switch times must run from 0 to the duration {duration:.9g} s, got {switches[:1]}…{switches[-1:]}",
            "switch_times", switches)
    if np.any(np.diff(switches) <= 0.0):
        k = int(np.argmax(np.diff(switches) <= 0.0))
        raise InvalidParametersError(f"switch times must increase strictly; {switches[k + 1]!r} s follows "
                                     f"{switches[k]!r} s", "switch_times", switches[k + 1])
    segments = motion.segments
    if not segments:
        raise InvalidParametersError("a motion needs at least one segment", "segments", segments)
    bounds = [segments[0].start] + [s.end for s in segments]
    if bounds[0] != 0.0 or bounds[-1] != duration or any(s.start != prev.end for prev, s in pairwise(segments)):
        raise InvalidParametersError(f"segments must be contiguous from 0 to {duration:.9g} s, got "
                                     f"{[(s.start, s.end) for s in segments]}", "segments", bounds)
    off = [b for b in bounds if not np.any(switches == b)]
    if off:
        raise InvalidParametersError(f"segment boundary {off[0]!r} s is not a switch time", "segments", off[0])
    for s in segments[1:]:
        if not same_geometry(s.params, segments[0].params):
            raise InvalidParametersError(f"the segment from {s.start:.9g} s changes the robot's geometry "
                                         f"({', '.join(GEOMETRY)} must be the same)", "segments", s.start)
    return motion


def same_geometry(a: DeltaParams, b: DeltaParams) -> bool:
    """True if two robots have the same kinematics (:data:`GEOMETRY`)."""
    return all(getattr(a, name) == getattr(b, name) for name in GEOMETRY)


def stretch_of(switch_times: np.ndarray, t: np.ndarray, side: str = "right") -> np.ndarray:
    """Index k (N,) of the stretch [s_k, s_{k+1}] each time t (N,) [s] belongs to, on ``side`` at a switch."""
    k = np.searchsorted(switch_times, t, side=check_side(side)) - 1
    return np.clip(k, 0, len(switch_times) - 2)


def segment_starts(motion: Motion) -> np.ndarray:
    """Start times (M,) [s] of the motion's segments."""
    return np.array([s.start for s in motion.segments])


def segment_of_stretch(motion: Motion, switch_times: np.ndarray | None = None) -> np.ndarray:
    """Segment index (K,) of each stretch (a stretch lies in one segment: boundaries are switch times)."""
    switches = motion.switch_times if switch_times is None else switch_times
    return np.searchsorted(segment_starts(motion), switches[:-1], side="right") - 1


# ---------------------------------------------------------------------------- samples
@dataclass(frozen=True)
class MotionSamples:
    """A motion evaluated at N times, with the stretch and the segment (robot) of each sample.

    Attributes:
        t: (N,) times [s]; joints: the joint motion there.
        stretch: (N,) index of the stretch each sample was evaluated in.
        segment: (N,) index into the motion's ``segments``: the robot moving it at the sample.
        tau: (N, 3) motor torques at the arms [N·m] where the sampler computed them (a cycle's
            :meth:`~delta_pin.cycle.solution.Cycle.sample`, each segment's robot), else None.
    """

    t: np.ndarray
    joints: JointMotion
    stretch: np.ndarray
    segment: np.ndarray
    tau: np.ndarray | None = None

    @property
    def p(self) -> np.ndarray:
        """(N, 3) platform positions [m]."""
        return self.joints.p

    @property
    def v(self) -> np.ndarray:
        """(N, 3) platform velocities [m/s]."""
        return self.joints.v

    @property
    def a(self) -> np.ndarray:
        """(N, 3) platform accelerations [m/s²]."""
        return self.joints.a

    @property
    def theta(self) -> np.ndarray:
        """(N, 3) motor angles [rad]."""
        return self.joints.theta

    @property
    def theta_dot(self) -> np.ndarray:
        """(N, 3) motor rates [rad/s]."""
        return self.joints.theta_dot

    @property
    def theta_ddot(self) -> np.ndarray:
        """(N, 3) motor accelerations [rad/s²]."""
        return self.joints.theta_ddot

    def __len__(self) -> int:
        return int(self.t.size)


def sample(motion: Motion, t: ArrayLike, side: str = "right") -> MotionSamples:
    """``motion`` at times t (N,) [s] on ``side`` at a switch, with each sample's stretch and segment.

    Raises:
        InvalidParametersError: t not a (N,) array of numbers (a scalar is one sample).
    """
    t = np.atleast_1d(as_float_array(t, "t"))
    if t.ndim != 1:
        raise InvalidParametersError(f"t must be a 1-D array of times (N,) [s], got shape {t.shape}", "t", t.shape)
    switches = motion.switch_times
    stretch = stretch_of(switches, t, side)
    return MotionSamples(t=t, joints=motion.evaluate(t, side), stretch=stretch,
                         segment=segment_of_stretch(motion, switches)[stretch])


def sample_within(motion: Motion, t: ArrayLike, stretch: ArrayLike) -> MotionSamples:
    """``motion`` at times t (N,) [s], each evaluated in its given stretch (N,) (index into the stretches).

    A time on the stretch's start is taken from the right, on its end from the left, so the samples
    of a step that ends on a switch all follow the formula of the step's own stretch.

    Raises:
        InvalidParametersError: a time outside its stretch (beyond 1e-12 of the duration).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    stretch = np.asarray(stretch, dtype=int)
    switches = motion.switch_times
    lo, hi = switches[stretch], switches[stretch + 1]
    slack = 1e-12 * motion.duration
    outside = (t < lo - slack) | (t > hi + slack)
    if np.any(outside):
        k = int(np.argmax(outside))
        raise InvalidParametersError(f"time {t[k]!r} s lies outside its stretch [{lo[k]!r}, {hi[k]!r}] s",
                                     "t", t[k])
    left = t == hi
    if not np.any(left):
        joints = motion.evaluate(t, "right")
    elif np.all(left):
        joints = motion.evaluate(t, "left")
    else:
        right = np.flatnonzero(~left)
        ends = np.flatnonzero(left)
        joints = assemble(len(t), [(right, motion.evaluate(t[right], "right")),
                                   (ends, motion.evaluate(t[ends], "left"))])
    return MotionSamples(t=t, joints=joints, stretch=stretch, segment=segment_of_stretch(motion, switches)[stretch])


# ---------------------------------------------------------------------------- joint-motion pieces
_FIELDS = ("p", "v", "a", "q", "qd", "qdd")


def take(joints: JointMotion, index: np.ndarray) -> JointMotion:
    """The samples ``index`` of a joint motion."""
    return JointMotion(*(getattr(joints, name)[index] for name in _FIELDS))


def assemble(n: int, parts: Sequence[tuple[np.ndarray, JointMotion]]) -> JointMotion:
    """One joint motion of n samples from pieces (index (n_k,), joint motion of n_k samples) covering 0 … n − 1."""
    out = {}
    for name in _FIELDS:
        first = getattr(parts[0][1], name)
        arr = np.empty((n, *first.shape[1:]))
        for index, piece in parts:
            arr[index] = getattr(piece, name)
        out[name] = arr
    return JointMotion(**out)


def per_segment(samples: MotionSamples) -> list[tuple[int, np.ndarray]]:
    """(segment index, sample indices) of each segment present in ``samples``, in segment order."""
    return [(int(k), np.flatnonzero(samples.segment == k)) for k in np.unique(samples.segment)]


def segment_robots(motion: Motion, params: DeltaParams | None = None) -> list[DeltaParams]:
    """The robot of each segment of ``motion``; with ``params``, checked to be every segment's robot.

    Consumers that took one robot before motions carried their own keep their ``params`` argument
    this way: the robot a motion was planned for cannot be swapped silently.

    Raises:
        InvalidParametersError: ``params`` differs from a segment's robot (naming the segment's start).
    """
    robots = [s.params for s in motion.segments]
    if params is not None:
        for seg in motion.segments:
            if seg.params != params:
                raise InvalidParametersError(
                    f"the robot given differs from the one moving the motion from t = {seg.start:.6g} s "
                    f"(payload {seg.params.payload:g} kg there, {params.payload:g} kg given): pass None to use the "
                    "motion's own robots", "params", params)
    return robots
