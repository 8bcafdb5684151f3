"""Least copper losses in a fixed cycle time: the joint Newton solve against the root search on the time weight.

The reference (:func:`secant_fixed_time`, below) is the search the planner used before: a safeguarded secant
(Illinois) search on the common time weight w, each step solving every leg's weighted barrier problem
(:func:`~delta_pin.cycle.timing.energy.weighted_timing`) until the legs add up to S. Both solve one discrete
problem on the same grids, so they must give the same optimum.

The reference first tries the bracket [w − δ, w + δ] around the joint solve's w, δ the test's tolerance on w
(ΣT − S is decreasing in w): where ΣT − S changes sign across it, its root is within the tolerance and the
secant steps pin it down from there; where it does not, the reference searches from scratch (decades in w),
so a wrong joint w still fails the test. The search from scratch spent most of its solves bracketing and,
near the minimum, wandering in the barrier's noise on ΣT (~7e-10 of S) below its former stop at 1e-10.

| check | tolerance | reason |
|---|---|---|
| ∫u² dt summed over the legs (copper losses / 3·P_peak), joint vs reference | 1e-6 relative | issue requirement; the reference searches to ΣT = S within 1e-9 relative (just above the ~7e-10 noise of ΣT; a mismatch ΔS moves the effort by w·ΔS, ≤ 5e-9 of it here, and w by ≤ 4e-8 of it), both barriers stop at a gap of 1e-9 of the cost; observed ≤ 4e-9 |
| w, joint vs reference | 1e-5 relative, 1e-7 absolute | the multiplier moves with the barrier's last parameter, which differs (each leg's own in the reference, one for all legs here); observed ≤ 2e-6; at the minimum-energy time the reference stops at w = 0 exactly (observed 7e-9 here, against w ~ 0.01–3 elsewhere) |
| ΣT = S | 1e-9 relative | the joint solve holds the constraint to Newton accuracy (observed ~1e-15) |
"""  # noqa: E501 - Markdown table rows cannot wrap

import math

import numpy as np
import pytest
from helpers import HELD_OUT_ROBOTS, THESIS, asymmetric_robot, sized_motor

from delta_pin import ConvergenceError
from delta_pin.cycle.coefficients import path_dynamics
from delta_pin.cycle.planner import plan_cycle
from delta_pin.cycle.task import CycleTask, SolverOptions
from delta_pin.cycle.timing.energy import kappa_timing, weighted_timing
from delta_pin.cycle.timing.fixed_time import fixed_time_timing, holding_rate
from delta_pin.cycle.timing.grid import graded_grid
from delta_pin.motor import MotorParams

MOTOR = MotorParams.example()
TASK = CycleTask([-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6])
OPTIONS = SolverOptions(n_points=120, n_energy=60)  # the design study's grids
IRB = HELD_OUT_ROBOTS[0]
W_REL, W_ABS = 1e-5, 1e-7  # the tolerance on w (module doc)


def _bracket_at(total, guess, width):
    """(lo, f_lo, hi, f_hi) of w = ``guess`` ± ``width`` where ΣT − S changes sign across them, else None."""
    lo, hi = guess - width, guess + width
    f_lo = total(lo)[0]
    if f_lo <= 0.0:  # ΣT − S decreases with w: the root is below lo
        return None
    f_hi = total(hi)[0]
    return (lo, f_lo, hi, f_hi) if f_hi <= 0.0 else None


def secant_fixed_time(dyns, limits, cycle_time, guess=None, rtol=1e-9):
    """(Σ ∫u² dt [s], w) by the safeguarded secant search on w (the reference; module doc).

    Args:
        guess: a w [1] to bracket first (± the test's tolerance on w); None or no sign change: from scratch.
    """
    starts = [None] * len(dyns)

    def total(w):
        res = [weighted_timing(d, limits, w, 1.0, start=x0) for d, x0 in zip(dyns, starts, strict=True)]
        starts[:] = [r.law.x for r in res]
        return sum(r.duration for r in res) - cycle_time, sum(r.effort for r in res)

    f0, e0 = total(0.0)
    if abs(f0) <= rtol * cycle_time:
        return e0, 0.0
    near = None if guess is None else _bracket_at(total, guess, max(W_REL * abs(guess), W_ABS))
    if near is not None:
        to_w = lambda phi: phi  # noqa: E731
        lo, f_lo, hi, f_hi = near
    elif f0 > 0.0:  # faster than the minimum-energy cycle: w > 0, bracketed by decades in φ = log w
        to_w, phi, decade = math.exp, 0.0, math.log(10.0)
        f_phi = total(1.0)[0]
        if f_phi > 0.0:
            while f_phi > 0.0:
                lo, f_lo, phi = phi, f_phi, phi + decade
                f_phi = total(to_w(phi))[0]
            hi, f_hi = phi, f_phi
        else:
            while f_phi <= 0.0:
                hi, f_hi, phi = phi, f_phi, phi - decade
                f_phi = total(to_w(phi))[0]
            lo, f_lo = phi, f_phi
    else:  # slower: w = −B·φ, φ ∈ (0, 1); the library bracketed at φ = 1 − 1e-6, where the friction robot's
        # weighted barrier finds no descent direction (from φ ≈ 0.9 on): halve the distance to 1 until bracketed
        rate = holding_rate(dyns, limits)
        to_w = lambda phi: -rate * phi  # noqa: E731
        lo, f_lo, hi = 0.0, f0, 0.5
        f_hi = total(to_w(hi))[0]
        while f_hi < 0.0:
            lo, f_lo, hi = hi, f_hi, 0.5 * (1.0 + hi)
            f_hi = total(to_w(hi))[0]
    side = 0
    for _ in range(100):  # Illinois
        phi = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        f, effort = total(to_w(phi))
        if abs(f) <= rtol * cycle_time:
            return effort, to_w(phi)
        if (f > 0.0) == (f_lo > 0.0):
            lo, f_lo = phi, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = phi, f
            if side == 1:
                f_lo *= 0.5
            side = 1
    raise AssertionError("the reference search did not converge")


def energy_legs(robot, motor, task):
    """The legs' coefficients on the planner's energy grids, the limits, the minimum-time laws and the
    minimum-energy cycle time [s]."""
    fastest = plan_cycle(robot, motor, task, options=OPTIONS)
    dyns = [path_dynamics(leg.params, leg.path, graded_grid(leg.path, OPTIONS.n_energy, (0.3, 0.3, 0.4), leg.law))
            for leg in fastest.legs]
    least = sum(kappa_timing(d, fastest.limits, 0.0).duration for d in dyns)
    return dyns, fastest.limits, [leg.law for leg in fastest.legs], fastest.cycle_time, least


CASES = {
    "thesis": (THESIS, MOTOR, TASK),
    # other sizes and a payload on the outward leg: the IRB 360-sized robot with a motor sized for it
    "irb360": (IRB.params, sized_motor(IRB), IRB.task()),
    # asymmetric legs (±5 mm) with motor friction
    "asymmetric+friction": (asymmetric_robot().replace(viscous_friction=(0.5, 0.4, 0.6),
                                                       coulomb_friction=(2.0, 1.5, 2.5)),
                            MOTOR, CycleTask([-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6], payload=0.5)),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_joint_solve_matches_the_secant_search(name):
    dyns, limits, fastest, minimum, least = energy_legs(*CASES[name])
    weights = []
    # near the minimum, between, the minimum-energy time itself (w ≈ 0) and slower than it (w < 0)
    for s in (1.03 * minimum, 0.5 * (minimum + least), least, 1.25 * least):
        timings, w = fixed_time_timing(dyns, limits, s, fastest=fastest)
        effort, w_ref = secant_fixed_time(dyns, limits, s, guess=w)
        assert sum(t.duration for t in timings) == pytest.approx(s, rel=1e-9)
        assert sum(t.effort for t in timings) == pytest.approx(effort, rel=1e-6)
        assert w == pytest.approx(w_ref, rel=W_REL, abs=W_ABS)
        weights.append(w)
    assert weights[0] > weights[1] > 0.0 > weights[3]  # the cases span both signs of w


def test_unreachable_cycle_times_are_the_searchs_errors():
    dyns, limits, fastest, *_ = energy_legs(THESIS, MOTOR, TASK)
    with pytest.raises(ConvergenceError, match=r"cycle time 0.2915 s is too close to the minimum to reach") as err:
        fixed_time_timing(dyns, limits, 0.2915, fastest=fastest)  # above the planner's minimum, below this grid's
    assert err.value.residual > 0.0
    with pytest.raises(ConvergenceError, match=r"cycle time 5 s is too long: even lingering costs less") as err:
        fixed_time_timing(dyns, limits, 5.0, fastest=fastest)


def test_the_start_does_not_matter():
    dyns, limits, fastest, *_ = energy_legs(THESIS, MOTOR, TASK)
    warm, w = fixed_time_timing(dyns, limits, 0.4, fastest=fastest)
    cold, w_cold = fixed_time_timing(dyns, limits, 0.4)  # the start solved on the energy grids instead
    # one strictly convex-in-practice optimum: the starts differ, the barrier stops at a gap of 1e-9 of the cost
    assert sum(t.effort for t in cold) == pytest.approx(sum(t.effort for t in warm), rel=1e-8)
    assert w_cold == pytest.approx(w, rel=1e-6)
    assert np.all(np.diff(warm[0].law.s) > 0.0)
