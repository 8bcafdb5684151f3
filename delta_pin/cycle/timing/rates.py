"""A timed leg's jerk and torque rate, measured: the motion resampled inside every grid interval and
differenced in time (independent of the collocation's formulas, :mod:`delta_pin.cycle.timing.jerk`), and
the figures of a cycle's legs for ``--json`` (:func:`rate_report`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from ...dynamics import lagrange
from ...dynamics.dispatch import torques
from ...dynamics.friction import has_friction
from ...kinematics import inverse_kinematics, joint_motion, motor_velocity
from ...params import DeltaParams
from ..grid_laws import GridLaw
from ..path import PlanarPath

#: Instants of every interval (fractions of its duration, both ends included) where the result is
#: checked: twelve, more than the ten per interval of the resampling a test applies.
CHECK_FRACTIONS = np.linspace(0.0, 1.0, 13)

#: Time step of the differences in time that measure the resampled jerk and torque rate, relative to
#: the interval's duration (second order; truncation ≈ 1e-6·|f‴|·Δt², rounding ≈ 1e-16·|f|/(1e-3·Δt)).
RATE_FD_FRACTION = 1e-3

#: Jumps at the grid points below which :func:`rate_report` calls the rates bounded [m/s², N·m].
JUMP_TOL_M_S2, JUMP_TOL_NM = 1e-6, 1e-6



def _stencil(law: GridLaw, fractions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sample instants of every interval and a three-point stencil inside it: interval (M,), times (M, 3)
    [s] and the difference weights (M, 3) [1/s] of d/dt at the middle column's instant."""
    n = len(law.s) - 1
    idx = np.repeat(np.arange(n), fractions.size)
    dt = law.dt[idx]
    tau = (np.tile(fractions, n)) * dt
    eps = RATE_FD_FRACTION * dt
    # central inside, one-sided (second order) at the ends: the stencil never leaves the interval
    start = tau < eps
    end = tau > dt - eps
    offsets = np.where(start[:, None], np.array([0.0, 1.0, 2.0]), np.where(end[:, None], np.array([-2.0, -1.0, 0.0]),
                                                                           np.array([-1.0, 0.0, 1.0])))
    coef = np.where(start[:, None], np.array([-1.5, 2.0, -0.5]), np.where(end[:, None], np.array([0.5, -2.0, 1.5]),
                                                                          np.array([-0.5, 0.0, 0.5])))
    times = np.clip(tau[:, None] + offsets * eps[:, None], 0.0, dt[:, None])
    at = np.where(start, 0, np.where(end, 2, 1))
    return idx, times, coef / eps[:, None], at


def resampled_rates(params: DeltaParams, path: PlanarPath, law: GridLaw, mass_model: str = "lumped",
                    fractions: np.ndarray = CHECK_FRACTIONS) -> dict[str, np.ndarray]:
    """The motion of ``law`` along ``path`` resampled at ``fractions`` of every interval's duration, with
    its jerk and torque rate measured by differences in time within the interval (smooth there).

    Returns:
        ``interval`` (M,), ``t_local`` (M,) [s], ``theta_dot`` (M, 3) [rad/s], ``tau`` (M, 3) [N·m],
        ``a`` (M, 3) [m/s²], ``jerk`` (M,) [m/s³] (|d³p/dt³|), ``torque_rate`` (M, 3) [N·m/s].
    """
    idx, times, coef, at = _stencil(law, np.asarray(fractions, dtype=float))
    m = len(idx)
    s, sd, sdd = law.local(np.repeat(idx, 3), times.ravel())
    p, dp, ddp = path.evaluate(s)
    vel = dp * sd[:, None]
    acc = dp * sdd[:, None] + ddp * (sd**2)[:, None]
    if mass_model == "lumped":  # Method A is the lumped model exactly (1e-15) and faster
        tau = lagrange.torques(params, p, vel, acc)
        theta_dot = motor_velocity(params, p, inverse_kinematics(params, p), vel)
    else:
        motion = joint_motion(params, p, vel, acc)
        tau, theta_dot = torques(params, motion, "pinocchio", mass_model), motion.theta_dot
    acc3, tau3, td3 = acc.reshape(m, 3, 3), tau.reshape(m, 3, 3), theta_dot.reshape(m, 3, 3)
    rows = np.arange(m)
    jerk = np.einsum("mj,mjc->mc", coef, acc3)
    if has_friction(params):
        # the torque rate of all but the Coulomb step c_f·sign θ̇ (a jump where a motor reverses, not a rate)
        smooth = tau3 - np.asarray(params.coulomb_friction) * np.sign(td3)
        rate = np.einsum("mj,mjk->mk", coef, smooth)
    else:
        rate = np.einsum("mj,mjk->mk", coef, tau3)
    return {"interval": idx, "t_local": times[rows, at], "theta_dot": td3[rows, at], "tau": tau3[rows, at],
            "a": acc3[rows, at], "jerk": np.linalg.norm(jerk, axis=1), "torque_rate": rate}



class _LegLike(Protocol):
    """What :func:`rate_report` needs of a leg."""

    @property
    def path(self) -> PlanarPath: ...

    @property
    def params(self) -> DeltaParams: ...

    @property
    def law(self) -> GridLaw: ...


def rate_report(legs: Sequence[_LegLike], mass_model: str = "lumped",
                progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """The jerk and torque-rate figures of a cycle's legs, for ``--json``.

    ``max_jerk_m_s3`` and ``max_torque_rate_Nm_s`` (3) are the largest values **within the grid intervals**
    (the smooth pieces; :data:`CHECK_FRACTIONS` of each, by differences in time). At a grid point a
    :class:`~delta_pin.cycle.grid_laws.TimeLaw` lets s̈ jump, and so the platform acceleration and the torques:
    there the jerk and torque rate are unbounded. ``accel_jump_m_s2`` and ``torque_jump_Nm`` (3) give the largest
    jumps at the grid points and where one leg meets the next (≈ 0 for a :class:`~delta_pin.cycle.grid_laws.JerkLaw`),
    and ``rates_bounded`` whether they vanish (then
    the maxima hold everywhere).
    """
    jerk, rate = 0.0, np.zeros(3)
    a_jump, t_jump = 0.0, np.zeros(3)

    def state(leg: _LegLike, params: DeltaParams, i: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Platform accelerations and torques (M, 3) of ``leg``'s law at (interval, local time), moved by ``params``."""
        s, sd, sdd = leg.law.local(i, tau)
        p, dp, ddp = leg.path.evaluate(s)
        vel, acc = dp * sd[:, None], dp * sdd[:, None] + ddp * (sd**2)[:, None]
        tau_ = lagrange.torques(params, p, vel, acc) if mass_model == "lumped" else \
            torques(params, joint_motion(params, p, vel, acc), "pinocchio", mass_model)
        return acc, tau_

    for k, leg in enumerate(legs):
        r = resampled_rates(leg.params, leg.path, leg.law, mass_model)
        jerk = max(jerk, float(r["jerk"].max()))
        rate = np.maximum(rate, np.abs(r["torque_rate"]).max(axis=0))
        law = leg.law
        n = len(law.s) - 1
        inner = np.arange(1, n)
        (a0, t0), (a1, t1) = state(leg, leg.params, inner - 1, law.dt[inner - 1]), \
            state(leg, leg.params, inner, np.zeros(n - 1))
        # where this leg meets the next (the cycle repeats: the last meets the first), both at rest, with one
        # robot on both sides: the jump of the motion, not the load change of a pick or a place
        nxt = legs[(k + 1) % len(legs)]
        if np.linalg.norm(nxt.path.start - leg.path.end) <= 1e-9:  # legs that are not a closed cycle do not meet
            a2, t2 = state(leg, leg.params, np.array([n - 1]), law.dt[-1:])
            a3, t3 = state(nxt, leg.params, np.array([0]), np.zeros(1))
            a0, a1, t0, t1 = np.vstack([a0, a2]), np.vstack([a1, a3]), np.vstack([t0, t2]), np.vstack([t1, t3])
        if len(a0):
            a_jump = max(a_jump, float(np.linalg.norm(a1 - a0, axis=1).max()))
            t_jump = np.maximum(t_jump, np.abs(t1 - t0).max(axis=0))
    # a JerkLaw's knots differ only by the optimizer's residual (≈ 1e-12 m/s², 1e-10 N·m): far below these
    bounded = a_jump <= JUMP_TOL_M_S2 and bool(np.all(t_jump <= JUMP_TOL_NM))
    out: dict[str, Any] = {"max_jerk_m_s3": jerk, "max_torque_rate_Nm_s": rate.tolist(),
                           "accel_jump_m_s2": a_jump, "torque_jump_Nm": t_jump.tolist(), "rates_bounded": bounded}
    if not bounded:
        out["rates_note"] = (f"bang-bang timing: the platform acceleration jumps by up to {a_jump:.4g} m/s² and the "
                             f"torques by up to {float(t_jump.max()):.4g} N·m at its switches, where jerk and torque "
                             "rate are unbounded; max_jerk_m_s3 and max_torque_rate_Nm_s are the maxima between "
                             "the switches (the smooth pieces)")
    return out
