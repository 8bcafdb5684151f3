"""The frames an animation of the delta draws: their times at a frame rate, a motion sampled at them, and
the robot's configuration for each platform position.

A :class:`~delta_pin.motion.Motion` (a line, a pick-and-place cycle, …) is evaluated at uniform frame
times and at its segment boundaries (a cycle's place instant), so the animation passes through the pose
where the payload is released. Every configuration comes from the closed-form kinematics
(:func:`~delta_pin.kinematics.joint_motion` → :meth:`DeltaModel.to_generalized`), so each forearm tip
coincides with its platform socket in every frame: the open chains look closed.

Units: SI (m, s); frame rates in frames per second [1/s]. No meshcat here: the scene
(:mod:`delta_pin.viz.scene`) draws the frames, and the command line sizes its budget with
:func:`frame_count`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParametersError, as_real
from ..kinematics import joint_motion
from ..motion import GEOMETRY, Motion, MotionSamples, check_motion, same_geometry, sample, segment_starts
from ..pinocchio_model import DeltaModel

DEFAULT_FPS = 30.0
"""Default animation frame rate [1/s]."""


def configurations(model: DeltaModel, p: ArrayLike) -> np.ndarray:
    """Generalized configurations q (N, nq) of ``model`` for platform positions ``p`` (N, 3) or (3,) [m].

    From the closed-form kinematics, so the three closures hold to rounding in every row.

    Raises:
        UnreachableError: a position is out of reach (naming it and the leg).
    """
    q, _, _ = model.to_generalized(joint_motion(model.params, p))  # it checks p's shape and type
    return q


def frame_count(duration: float, fps: float = DEFAULT_FPS) -> float:
    """How many frames :func:`frame_times` gives, without making them (a float: it may be huge)."""
    check_fps(fps)
    count = duration * fps
    return (max(1, math.ceil(count - 1e-9)) + 1.0) if count < 1e18 else count


def frame_times(duration: float, fps: float = DEFAULT_FPS) -> np.ndarray:
    """Uniform frame times over [0, duration] [s], both ends included, step ≤ 1/fps (up to rounding).

    The step is ``duration / ceil(duration·fps)``, so the last frame is exactly the end of the motion.
    """
    check_fps(fps)
    count = max(1, math.ceil(duration * fps - 1e-9))  # 1e-9: T·fps an integer up to rounding
    return np.linspace(0.0, duration, count + 1)


def animation_samples(model: DeltaModel, motion: Motion, fps: float = DEFAULT_FPS) -> MotionSamples:
    """``motion`` evaluated at the frame times :func:`frame_times` and at its segment boundaries (its own
    time law, exactly).

    Raises:
        InvalidParametersError: a malformed motion, a bad fps, or a motion of a robot with another
            geometry than ``model``'s (its forearms would not reach the drawn platform).
    """
    motion = check_motion(motion)
    robot = motion.segments[0].params
    if not same_geometry(robot, model.params):
        raise InvalidParametersError(
            f"the motion's robot differs from the model's in its geometry ({', '.join(GEOMETRY)})", "motion", robot)
    t = np.union1d(frame_times(motion.duration, fps), segment_starts(motion))
    return sample(motion, t)


def check_fps(fps: float) -> None:
    """Raise :class:`InvalidParametersError` unless ``fps`` [1/s] is finite and > 0."""
    if not (math.isfinite(as_real(fps, "fps", "frames/s")) and fps > 0.0):
        raise InvalidParametersError(f"frame rate must be > 0 frames/s, got {fps}", "fps", fps)
