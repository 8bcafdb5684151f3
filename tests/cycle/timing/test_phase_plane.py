"""Timing along a path: coefficients, time laws, minimum time (envelope, bang-bang, toppra), physics.

| check | tolerance | reason |
|---|---|---|
| a·s̈ + b·ṡ² + c vs direct inverse dynamics | 1e-10 of peak |τ| | exact identity (ID is affine in q̈, quadratic in q̇); observed ~1e-14 |
| interval durations vs adaptive quadrature | 1e-11 relative | 16-point Gauss–Legendre on an end-clustered variable |
| within-interval motion vs an ODE solve | 1e-9 m, 1e-8 m/s | closed form vs solve_ivp at rtol 1e-12 |
| fine-resampled minimum-time torques vs the full envelope | excess ≤ 1e-6 of T | issue requirement; observed ≤ −4.9e-5 (planning margin 1e-4 + mid-interval check) |
| bang-bang: time with some constraint within 1e-3 of its limit | ≥ 95 % | issue requirement; observed 97.4 % (1000 points; 99.5 % within 1e-2); the rest: switch intervals and the constant-s̈ intervals leaving rest |
| constant-s̈ scheme vs toppra, same grid, constant limits | 1e-6 relative | same discretization (TOPP-RA's interpolation scheme); observed ~1e-8 (toppra's LP tolerance) |
| default timing vs toppra | 1 % | issue requirement; observed 0.1–0.3 % faster (a second-order discretization on a graded grid converges from below) |
| κ = 1 barrier vs TOPP passes, same grid and margins | 1e-3 relative | two solvers of one discrete problem; the greedy forward pass is slightly suboptimal near the MVC touch (observed 5.5e-5 at 200 points) |
| time reversal (torques of the law played backwards) | 1e-9 of peak |τ| | exact symmetry without friction |
"""  # noqa: E501 - Markdown table rows cannot wrap

import numpy as np
import pytest
from helpers import THESIS, assert_barrier_derivatives
from scipy.integrate import quad, solve_ivp

from delta_pin import InfeasibleError, joint_motion, torques
from delta_pin.cycle.coefficients import path_dynamics
from delta_pin.cycle.grid_laws import TimeLaw
from delta_pin.cycle.path import pick_place_path
from delta_pin.cycle.timing.constraints import Limits
from delta_pin.cycle.timing.energy import BarrierProblem, feasible_start, kappa_timing
from delta_pin.cycle.timing.phase_plane import minimum_time, time_optimal, timing_grid
from delta_pin.motor import MotorParams

MOTOR = MotorParams.example()
ROBOT = MOTOR.apply_to(THESIS)
PICK, PLACE = np.array([-0.1525, 0.0, -0.6]), np.array([0.1525, 0.0, -0.6])
PATH = pick_place_path(PICK, PLACE, 0.025)
LIMITS = Limits.from_motor(MOTOR)


def resample(params, path, law, per_interval=9, uniform=20001):
    """Torques, arm speeds, platform v and a by inverse dynamics of the resampled law: per interval
    (both ends) and on a uniform time grid."""
    out = []
    times = np.linspace(0.0, law.duration, uniform)
    for q in (law.sample(per_interval), law.at(times)):
        s, sd, sdd = q.s, q.sd, q.sdd
        p, dp, ddp = path.evaluate(s)
        v, a = dp * sd[:, None], dp * sdd[:, None] + ddp * (sd**2)[:, None]
        motion = joint_motion(params, p, v, a)
        out.append((torques(params, motion, "pinocchio"), motion.theta_dot, v, a))
    return out


@pytest.fixture(scope="module")
def fastest():
    return time_optimal(ROBOT, PATH, LIMITS, 1000)


# ---------------------------------------------------------------------------- coefficients and laws
@pytest.mark.parametrize("mass_model, method", [("lumped", "pinocchio"), ("lumped", "lagrange"),
                                                ("distributed", "pinocchio"), ("adams", "pinocchio")])
def test_coefficients_reproduce_direct_inverse_dynamics(mass_model, method):
    rng = np.random.default_rng(7)
    params = ROBOT.replace(payload=0.7)
    grid = np.sort(np.concatenate([[0.0, PATH.length], rng.uniform(0.0, PATH.length, 40)]))
    dyn = path_dynamics(params, PATH, grid, mass_model=mass_model, method=method)
    sd = rng.uniform(-5.0, 5.0, len(grid))
    sdd = rng.uniform(-150.0, 150.0, len(grid))
    motion = joint_motion(params, dyn.p, dyn.dp * sd[:, None], dyn.dp * sdd[:, None] + dyn.ddp * (sd**2)[:, None])
    direct = torques(params, motion, "pinocchio", mass_model)
    via_abc = dyn.torque(sdd, sd**2)
    assert np.max(np.abs(via_abc - direct)) <= 1e-10 * np.max(np.abs(direct))
    np.testing.assert_allclose(dyn.dtheta * sd[:, None], motion.theta_dot, rtol=1e-12, atol=1e-12)


def test_time_law_durations_and_motion():
    s = np.array([0.0, 0.01, 0.02, 0.035, 0.04])
    x = np.array([0.0, 0.5, 0.7, 0.9, 0.0])
    h = np.diff(s)
    alpha = np.array([30.0, 5.0, 0.0, -20.0])
    law = TimeLaw(s, x, alpha, np.diff(x) / h - alpha)
    for i in range(4):
        c = (law.omega[i] - alpha[i]) / h[i]
        ref = quad(lambda g, i=i, c=c: 1.0 / np.sqrt(x[i] + 2 * alpha[i] * g + c * g * g), 0.0, h[i],
                   epsabs=1e-16, epsrel=1e-13, limit=200)[0]
        assert law.dt[i] == pytest.approx(ref, rel=1e-11)
        sol = solve_ivp(lambda t, y, i=i, c=c: [y[1], alpha[i] + c * y[0]], [0.0, law.dt[i]], [0.0, np.sqrt(x[i])],
                        rtol=1e-12, atol=1e-14, dense_output=True)
        tau = np.linspace(0.0, law.dt[i], 9)
        si, sdi, sddi = law.local(np.full(9, i), tau)
        np.testing.assert_allclose(si - s[i], sol.sol(tau)[0], atol=1e-9)
        np.testing.assert_allclose(sdi, sol.sol(tau)[1], atol=1e-8)
        np.testing.assert_allclose(sddi, alpha[i] + c * (si - s[i]), atol=1e-9)
    constant = TimeLaw.constant(s, x)
    np.testing.assert_allclose(constant.dt, 2 * h / (np.sqrt(x[:-1]) + np.sqrt(x[1:])), rtol=1e-15)
    assert law.reversed().duration == pytest.approx(law.duration, rel=1e-14)


# ---------------------------------------------------------------------------- minimum time
def test_minimum_time_never_exceeds_the_envelope_and_is_bang_bang(fastest):
    (tau, speed, _, _), (tau_u, speed_u, _, _) = resample(ROBOT, PATH, fastest.law)
    full = np.asarray(LIMITS.torque)
    excess = (np.abs(tau) - LIMITS.available(speed)) / full
    assert excess.max() <= 1e-6
    assert ((np.abs(tau_u) - LIMITS.available(speed_u)) / full).max() <= 1e-6
    usage = (np.abs(tau_u) / LIMITS.available(speed_u)).max(axis=1)
    assert np.mean(usage >= 1.0 - 1e-3) >= 0.95  # uniform in time: a fraction of the duration
    assert fastest.duration == pytest.approx(0.1453, rel=2e-3)  # one leg of the benchmark cycle (sanity)


def test_caps_are_respected_and_bind():
    limits = Limits.from_motor(MOTOR, max_speed=2.5, max_accel=60.0)
    res = time_optimal(ROBOT, PATH, limits, 600)
    (tau, speed, v, a), (tau_u, speed_u, v_u, a_u) = resample(ROBOT, PATH, res.law)
    assert np.linalg.norm(v, axis=1).max() <= 2.5 * (1 + 1e-6)
    assert np.linalg.norm(a, axis=1).max() <= 60.0 * (1 + 1e-6)
    assert ((np.abs(tau) - limits.available(speed)) / np.asarray(limits.torque)).max() <= 1e-6
    usage = np.maximum((np.abs(tau_u) / limits.available(speed_u)).max(axis=1),
                       np.maximum(np.linalg.norm(v_u, axis=1) / 2.5, np.linalg.norm(a_u, axis=1) / 60.0))
    assert np.mean(usage >= 1.0 - 1e-3) >= 0.95
    assert res.duration > time_optimal(ROBOT, PATH, LIMITS, 600).duration


def toppra_time(params, path, grid, torque_limit):
    import toppra as ta  # a test dependency: missing, the test must fail, not skip
    import toppra.algorithm as algo
    import toppra.constraint as tc
    from toppra.interpolator import AbstractGeometricPath

    class Path(AbstractGeometricPath):
        def __call__(self, s, order=0):
            return path.evaluate(np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, path.length))[order]

        @property
        def dof(self):
            return 3

        @property
        def path_interval(self):
            return np.array([0.0, path.length])

    def inv_dyn(q, qd, qdd):
        return torques(params, joint_motion(params, q[None], qd[None], qdd[None]), "pinocchio")[0]

    ta.setup_logging("WARNING")
    limit = np.array([[-torque_limit, torque_limit]] * 3)
    constraint = tc.JointTorqueConstraint(inv_dyn, limit, np.zeros(3),
                                          discretization_scheme=tc.DiscretizationType.Interpolation)
    instance = algo.TOPPRA([constraint], Path(), gridpoints=grid, solver_wrapper="seidel")
    instance.compute_parameterization(0.0, 0.0)
    sd = np.asarray(instance.problem_data.sd_vec)
    return float(np.sum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:])))


@pytest.mark.slow
def test_toppra_agrees_with_constant_torque_limits():
    limit = MOTOR.joint_peak_torque
    constant = Limits((limit,) * 3, margin=0.0)
    grid = np.linspace(0.0, PATH.length, 300)
    reference = toppra_time(ROBOT, PATH, grid, limit)
    same = minimum_time(path_dynamics(ROBOT, PATH, grid), constant, scheme="constant", check=False)
    assert abs(same.duration / reference - 1.0) <= 1e-6
    default = time_optimal(ROBOT, PATH, Limits((limit,) * 3), 1000)
    assert abs(default.duration / reference - 1.0) <= 0.01


def test_kappa_one_reproduces_minimum_time():
    grid = timing_grid(ROBOT, PATH, LIMITS, 200)
    dyn = path_dynamics(ROBOT, PATH, grid)
    passes = minimum_time(dyn, LIMITS, scheme="constant", check=False)
    barrier = kappa_timing(dyn, LIMITS, 1.0, check=False)
    assert abs(barrier.duration / passes.duration - 1.0) <= 1e-3
    assert np.all(barrier.law.x <= passes.beta * (1 + 1e-9))  # below the controllable bound


def test_barrier_derivatives_against_finite_differences():
    limits = Limits.from_motor(MOTOR, max_speed=3.0, max_accel=80.0)
    dyn = path_dynamics(ROBOT, PATH, 14)
    margins = np.full(14, limits.margin)
    x = feasible_start(dyn, limits, margins)
    problem = BarrierProblem(dyn, limits, margins, 0.7, 0.3)
    inner = assert_barrier_derivatives(problem, x, 50.0)
    assert np.abs(np.triu(inner, 2)).max() == 0.0  # tridiagonal


# ---------------------------------------------------------------------------- physics
def test_time_reversal_symmetry(fastest):
    """Played backwards on the reversed path, the law needs the same torques at mirrored instants."""
    back_path = PATH.reversed()
    back = fastest.law.reversed()
    t = np.linspace(0.0, fastest.duration, 401)[1:-1]
    q, qb = fastest.law.at(t), back.at(fastest.duration - t, side="left")
    fwd = joint_motion(ROBOT, *_platform(PATH, q.s, q.sd, q.sdd))
    rev = joint_motion(ROBOT, *_platform(back_path, qb.s, qb.sd, qb.sdd))
    tau_f, tau_r = torques(ROBOT, fwd, "pinocchio"), torques(ROBOT, rev, "pinocchio")
    assert np.max(np.abs(tau_f - tau_r)) <= 1e-9 * np.max(np.abs(tau_f))
    np.testing.assert_allclose(rev.theta_dot, -fwd.theta_dot, atol=1e-9)
    # and the minimum time of the reversed path is the same
    assert time_optimal(ROBOT, back_path, LIMITS, 1000).duration == pytest.approx(fastest.duration, rel=1e-4)


def _platform(path, s, sd, sdd):
    p, dp, ddp = path.evaluate(s)
    return p, dp * sd[:, None], dp * sdd[:, None] + ddp * (sd**2)[:, None]


@pytest.mark.slow
def test_higher_lift_or_heavier_payload_is_never_faster():
    times = [time_optimal(ROBOT, pick_place_path(PICK, PLACE, h), LIMITS, 400).duration
             for h in (0.01, 0.025, 0.05, 0.1)]
    assert np.all(np.diff(times) > 0.0)
    times = [time_optimal(ROBOT.replace(payload=m), PATH, LIMITS, 400).duration for m in (0.0, 0.5, 1.0, 2.0, 4.0)]
    assert np.all(np.diff(times) > 0.0)


def test_weak_motor_names_the_point():
    weak = Limits((20.0, 20.0, 20.0), (17.0, 17.0, 17.0))
    dyn = path_dynamics(ROBOT.replace(payload=2.0), PATH, 100)
    with pytest.raises(InfeasibleError, match=r"motor 1 is too weak to hold the platform .* at \(-0.1525, 0"):
        minimum_time(dyn, weak)


@pytest.mark.slow
def test_random_cycles_stay_inside_the_envelope():
    """Random pick/place points in the workspace, lifts, payloads and caps (a fixed seed): every
    leg's fine-resampled torques stay inside the full envelope and the caps."""
    from delta_pin.cycle.planner import plan_cycle
    from delta_pin.cycle.task import CycleTask, SolverOptions

    rng = np.random.default_rng(2024)
    for case in range(6):
        pick, place = (np.array([*rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.72, -0.4)]) for _ in range(2))
        caps = dict(max_speed=float(rng.uniform(1.0, 4.0)), max_accel=float(rng.uniform(20.0, 80.0))) \
            if case % 3 == 2 else {}
        task = CycleTask(pick, place, float(rng.uniform(0.005, 0.08)), payload=float(rng.choice([0.0, 1.0, 3.0])),
                         path_kind="corner" if case == 4 else "ph", **caps)
        cycle = plan_cycle(THESIS, MOTOR, task, options=SolverOptions(n_points=300))
        for leg in cycle.legs:
            (tau, speed, v, a), _ = resample(leg.params, leg.path, leg.law, uniform=3)
            excess = (np.abs(tau) - cycle.limits.available(speed)) / np.asarray(cycle.limits.torque)
            assert excess.max() <= 1e-6, (case, leg.name)
            if caps:
                assert np.linalg.norm(v, axis=1).max() <= caps["max_speed"] * (1 + 1e-6)
                assert np.linalg.norm(a, axis=1).max() <= caps["max_accel"] * (1 + 1e-6)
