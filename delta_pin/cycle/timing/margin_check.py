"""The margin check of a timing: solve with the planning margins, then raise them where the torque
bulges between grid points.

The envelope is planned with a relative margin δ (per grid point, default
:data:`~delta_pin.cycle.timing.constraints.DEFAULT_MARGIN`; it scales the caps too). After a solve, the
torques at seven instants inside every interval are computed by inverse dynamics; where one uses more
than 1 − δ/2 of the full envelope the margins at that interval's ends are raised and the problem
re-solved (two or three rounds typically; a :class:`~delta_pin.errors.ConvergenceError` if it does not
settle). The phase-plane and the barrier timings share it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

from ...dynamics import lagrange
from ...dynamics.dispatch import torques
from ...errors import ConvergenceError
from ...kinematics import inverse_kinematics, joint_motion, motor_velocity
from ..coefficients import PathDynamics
from ..grid_laws import TimeLaw
from .constraints import Limits

#: Instants of every interval (fractions of its duration) where the margin check evaluates the
#: torques. Seven: where s̈ changes much within an interval (a switch) the bulge can peak close to
#: an end, between the quarter points.
CHECK_FRACTIONS = np.arange(1, 8) / 8.0

#: Most re-solves of the margin check.
MAX_MARGIN_ROUNDS = 8

#: What a solve of :func:`with_margin_check` hands back besides its law.
Result = TypeVar("Result")


def with_margin_check(dyn: PathDynamics, limits: Limits, solve: Callable[[np.ndarray], tuple[TimeLaw, Result]],
                      check: bool = True) -> tuple[Result, np.ndarray, int]:
    """Solve with the planning margins, then raise them where the torque bulges between grid points.

    Args:
        solve: ``margins -> (law, result)``; it is called again after each raise.
        check: run the mid-interval check at all (else one solve with the default margins).

    Returns:
        (result, margins, rounds) of the last solve.
    """
    margins = np.full(len(dyn.s), limits.margin)
    for rounds in range(1, MAX_MARGIN_ROUNDS + 1):
        law, result = solve(margins)
        if not check:
            break
        bad, bump = margin_bumps(dyn, law, limits)
        if bad.size == 0:
            break
        if rounds >= MAX_MARGIN_ROUNDS or np.any(margins[bad] + bump >= 0.5):
            raise_unconverged(dyn, rounds, float(np.max(bump) - 0.5 * limits.margin) / 2.0,
                              binding_constraint(dyn, law, limits, bad))
        margins[bad] += bump
        margins[bad + 1] += bump
    return result, margins, rounds


def margin_bumps(dyn: PathDynamics, law: TimeLaw, limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Intervals whose checked torques use more than 1 − δ/2 of the full envelope, and the margin
    increase for both of their ends (twice the excess plus δ/2: the bulge's own size, with room)."""
    over = midpoint_usage(dyn, law, limits) - (1.0 - 0.5 * limits.margin)
    bad = np.flatnonzero(over > 0.0)
    return bad, 2.0 * over[bad] + 0.5 * limits.margin


def raise_unconverged(dyn: PathDynamics, rounds: int = MAX_MARGIN_ROUNDS, excess: float | None = None,
                      binding: str = "torque") -> None:
    """Raise the :class:`ConvergenceError` of a margin check that did not settle.

    Args:
        rounds: the solves run; excess: the largest checked usage's excess over 1 − δ/2 of its limit
            in the last round [1] (its residual).
        binding: which limit the worst checked sample exceeded (:func:`binding_constraint`): the motors'
            envelope (``"torque"``), or a platform cap (``"max_accel"``, ``"max_speed"``), named in the message.
    """
    caps = {"max_accel": "the platform acceleration cap max_accel",
            "max_speed": "the platform speed cap max_speed",
            "motor_speed": "the motors' highest speed",
            "grip": "the grip-force limit"}
    if binding in caps:
        why = (f"{caps[binding]} is what binds between them: the motion along the curved path varies too fast "
               "for it; raise the cap, or use more points")
    else:
        why = "the torque varies too fast between them; use more points"
    raise ConvergenceError(
        f"the envelope check between grid points did not settle in {MAX_MARGIN_ROUNDS} rounds on a grid of "
        f"{len(dyn.s)} points ({why})", "envelope margin check", rounds, excess)


def binding_constraint(dyn: PathDynamics, law: TimeLaw, limits: Limits, bad: np.ndarray) -> str:
    """Which limit the checked samples of the intervals ``bad`` exceed most: ``"torque"`` (the envelope),
    ``"max_accel"`` or ``"max_speed"`` (the caps)."""
    usages = midpoint_usages(dyn, law, limits)
    worst = {name: float(np.max(use[bad], initial=-np.inf)) for name, use in usages.items()}
    return max(worst, key=lambda name: worst[name])


def midpoint_usage(dyn: PathDynamics, law: TimeLaw, limits: Limits) -> np.ndarray:
    """Largest |τ_k|/τ_avail,k over the motors at :data:`CHECK_FRACTIONS` of every interval's
    duration, (N − 1,) [1] (also the caps' usage, when given).

    The torques come from inverse dynamics of the actual motion (not from a, b, c) — Method A for the
    lumped model, else the planning method — against the unmargined envelope.
    """
    return np.max(np.stack(list(midpoint_usages(dyn, law, limits).values())), axis=0)


def midpoint_usages(dyn: PathDynamics, law: TimeLaw, limits: Limits) -> dict[str, np.ndarray]:
    """The usages of :func:`midpoint_usage` by limit: ``"torque"`` (the envelope, every motor),
    ``"max_accel"`` and ``"max_speed"`` (the caps that are set), ``"motor_speed"`` (|θ̇_k|/Ω_k, a shaped
    envelope's highest speed), ``"grip"`` (|a − g|/A_grip, the grip limit), each (N − 1,) [1]."""
    n = len(law.s) - 1
    frac = CHECK_FRACTIONS
    idx = np.repeat(np.arange(n), frac.size)
    s, sd, sdd = law.local(idx, (frac[None, :] * law.dt[:, None]).ravel())
    p, dp, ddp = dyn.path.evaluate(s)
    v, a = dp * sd[:, None], dp * sdd[:, None] + ddp * (sd**2)[:, None]
    if dyn.mass_model == "lumped":
        # Method A is the lumped model exactly (it agrees with Pinocchio to ~1e-15) and ~20× faster
        tau = lagrange.torques(dyn.params, p, v, a)
        theta_dot = motor_velocity(dyn.params, p, inverse_kinematics(dyn.params, p), v)
    else:
        motion = joint_motion(dyn.params, p, v, a)
        tau, theta_dot = torques(dyn.params, motion, dyn.method, dyn.mass_model), motion.theta_dot
    avail = limits.available_within(theta_dot)
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(avail > 0.0, np.abs(tau) / np.where(avail > 0.0, avail, 1.0), np.inf)
    out = {"torque": use.max(axis=1)}
    if limits.shape is not None:
        out["motor_speed"] = (np.abs(theta_dot) / np.asarray(limits.speed)).max(axis=1)
    if limits.max_accel is not None:
        out["max_accel"] = np.linalg.norm(a, axis=1) / limits.max_accel
    if limits.max_speed is not None:
        out["max_speed"] = sd / limits.max_speed
    if limits.grip_accel is not None:
        out["grip"] = np.linalg.norm(a + np.array([0.0, 0.0, limits.gravity]), axis=1) / limits.grip_accel
    return {name: u.reshape(n, frac.size).max(axis=1) for name, u in out.items()}
