"""Benchmarks of delta_pin, measured in one run on one machine: ``python scripts/bench.py [--json]``.

Each figure is the median over repeats. Ratios only mean something between numbers of the same
run, so the table prints them side by side.

* ``pinocchio_id_us``: closed-loop Pinocchio inverse dynamics (structured solver) per sample over a
  10,000-sample trajectory, given the closed-form joint motion (``trajectory.joints``).
* ``pinocchio_id_reference_us``: the same by the structured solver as it was before batching
  (:func:`_reference_forces`: a Python loop of ``pin.rnea``, batched LU solves and determinants);
  ``structured_vs_reference_rel``: the largest torque difference between the two over the peak |τ|.
* ``method_a_us`` / ``method_b_us``: Methods A and B per sample, vectorized over the same samples.
* ``scalar_a_us``: Method A one sample at a time in plain Python (``lagrange.torques_reference``),
  a stand-in for a straightforward scalar implementation such as the thesis's.
* ``rnea_us``: one bare ``pin.rnea`` call per sample from Python on the delta model: the floor of
  any per-sample Pinocchio path (the reference solver's).
* ``rnea_parallel_us``: one ``pin.rneaInParallel`` call (1 thread, pool made beforehand) over all
  samples, per sample: the floor of the batched solver; ``model_pool_us``: making that pool, per call.
* ``generic_id_us``: the generic dense closed-loop solver, for comparison.
* ``workspace_5deg_s``, ``workspace_1deg_s``: the workspace grid (FK and constraints of every motor
  angle combination); ``*_full_s`` add the volume, cylinder and box; ``workspace_1deg_peak_mb``
  is the peak resident memory of the 1° run (each workspace run in a fresh process).
* ``cycle_leg_1000_s``: minimum-time timing of the default pick-and-place cycle's path (25/305/25 mm,
  example motor) on a 1,000-point grid: graded grid, coefficients, passes, margin check.
* ``cycle_plan_s``: the whole default cycle (both legs at 1,000 points, workspace and holding checks).
* ``cycle_plan_curve_s``: the same with the illustrative catalogue-curve servo (the piecewise envelope's
  steps); ``cycle_plan_grip_s``: with 1 kg and ``max_grip_force`` 60 N (the grip limit's steps);
  ``cycle_plan_friction_s``: the thesis robot with motor friction 0.5 N·m·s/rad and 2 N·m (the friction's
  windows in the passes, its margin rounds).
* ``cycle_plan_jerk_s``: the default cycle with ``max_jerk`` 5000 m/s³ (the bang-bang plan, then one IPOPT
  collocation per leg and margin round; median of at most 3); ``cycle_plan_jerk_ratio``: over ``cycle_plan_s``.
* ``cycle_plan_conveyor_s``: the default cycle with 1 kg picked off a belt at 0.5 m/s (the intercept's
  return-leg solves, the other legs); ``cycle_plan_conveyor_static_s`` the static plan of the same task in the
  same run; ``cycle_conveyor_solves`` the minimum-time leg solves it took.
* ``design_eval_s``: one :func:`~delta_pin.design.evaluate_design` of the thesis robot (default problem);
  its split ``design_workspace_s`` (the cylinder's placement and certificate), ``design_time_optimal_s``
  (the minimum-time plan), ``design_energy_timing_s`` (the energy plan less the minimum-time one it starts
  from); ``design_per_s_1`` / ``design_per_s_2``: designs per second in-process and on a 2-process Dask
  LocalCluster (8 designs, warmed up), measured in the same run.
* ``mujoco_rollout_steps_per_s`` / ``mujoco_loop_steps_per_s``: MuJoCo RK4 steps per second of the
  open-loop replay of thesis trajectory 1 (distributed model, 1e-4 s), stepped by ``mujoco.rollout``
  (the library's path) and by a plain Python ``mj_step`` loop with the same controls (the path it
  replaced); ``mujoco_mj_step_us`` is the C cost of one step alone, the floor of either.
* ``control_step_us``: computed-torque's compute per tick (its ``step``, median over a closed-loop run of
  thesis trajectory 1 at 1 kHz on the nominal plant), and its split, each timed alone on the run's
  logged encoder states: ``control_step_filter_us`` (the reference lookup and the differenced-error rate),
  ``control_step_kinematics_us`` (FK and the closure-consistent joint state), ``control_step_rnea_us``
  (the one ``pin.rnea``), ``control_step_solve_us`` (the virtual-work projection to motor torques);
  ``control_vectorized_id_us`` is the same inverse dynamics of one state through the library's
  vectorized path (FK, joint_motion, the structured solver), the alternative a tick would otherwise take.
  ``control_step_pd_us``, ``control_step_pd_gravity_us``, ``control_step_pd_feedforward_us``: the other
  controllers' medians in the same run. ``control_tick_us``: wall time per tick of the whole loop at the
  default plant step (10 MuJoCo steps per tick), ``control_tick_coarse_us`` at the validation's 1e-3 s.
* ``startup_help_s`` / ``startup_import_s``: ``delta-pin --help`` and ``python -c "import delta_pin"`` as whole
  fresh processes (:mod:`startup`: medians of at least 5, bytecode cached); with ``--startup-baseline DIR`` also
  those of the checkout in DIR (``*_baseline_s``), e.g. a copy of another branch, to compare in one run.
  ``--startup`` measures only these and ``rnea_us`` (seconds instead of minutes), ``--design`` the design rows.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import startup  # scripts/startup.py and scripts/yardstick.py (scripts/ is on the path when this file runs)
import yardstick
from tqdm import tqdm

from delta_pin import CycleTask, DeltaParams, SingularConfigurationError, builtin_trajectory, leg_axes
from delta_pin.dynamics import delta_model, lagrange, pinocchio_forces, torques, virtual_work

SAMPLES = 10_000


# ---------------------------------------------------------------------------- the solver before batching
def _reference_leg_jacobians(model, motion) -> np.ndarray:
    """The structured solver's leg Jacobians before batching (world frame), (N, leg, xyz, joint)."""
    params = model.params
    u, w = leg_axes(params)
    down = np.array([0.0, 0.0, -1.0])
    theta1, theta2, beta = motion.q[..., 0], motion.q[..., 1], motion.q[..., 2]
    psi = theta1 + theta2

    def g_prime(angle):
        return -np.sin(angle)[..., None] * u[None] + np.cos(angle)[..., None] * down

    g_psi = np.cos(psi)[..., None] * u[None] + np.sin(psi)[..., None] * down
    d_psi = params.L2 * np.cos(beta)[..., None] * g_prime(psi)
    d_beta = params.L2 * (-np.sin(beta)[..., None] * g_psi + np.cos(beta)[..., None] * w[None])
    d_theta1 = params.L1 * g_prime(theta1) + d_psi
    return np.stack([d_theta1, d_psi, d_beta], axis=-1)


def _reference_forces(model, motion, f_ext=None):
    """``delta_pin.dynamics.leg_solver.forces`` as it was before batching, for this benchmark only.

    One ``pin.rnea`` call per sample from Python, batched ``numpy.linalg`` solves and determinants
    of the 2 × 2 Gram and 3 × 3 platform systems. Returns τ (N, 3) [N·m] and λ (N, 3, 3) [N].
    """
    q, v, a = model.to_generalized(motion)
    m, d = model.model, model.data
    b = np.array([pin.rnea(m, d, q[k], v[k], a[k]) for k in range(q.shape[0])])
    b_leg = b[:, model.leg_q]
    b_plat = b[:, model.platform_q]
    if f_ext is not None:
        b_plat = b_plat - np.broadcast_to(np.asarray(f_ext, dtype=float), b_plat.shape)
    jac = _reference_leg_jacobians(model, motion)
    passive = np.swapaxes(jac[..., 1:], -1, -2)
    gram = passive @ np.swapaxes(passive, -1, -2)
    det = np.linalg.det(gram)
    scale = (model.params.L2**2) ** 2
    if np.any(det <= 1e-12 * scale):
        k, leg = np.argwhere(det <= 1e-12 * scale)[0]
        raise SingularConfigurationError(f"leg {leg + 1}'s passive joints are singular at sample {k}", int(k),
                                         float(det[k, leg]))
    lam0 = (np.swapaxes(passive, -1, -2) @ np.linalg.solve(gram, b_leg[..., 1:, None]))[..., 0]
    normal = np.cross(jac[..., 1], jac[..., 2])
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    columns = np.swapaxes(normal, -1, -2)
    det_f = np.linalg.det(columns)
    if np.any(np.abs(det_f) <= 1e-12):
        k = int(np.argmax(np.abs(det_f) <= 1e-12))
        raise SingularConfigurationError(f"the forearm directions are coplanar at sample {k} (det J_x = "
                                         f"{det_f[k]:.3g})", k, float(det_f[k]))
    mu = np.linalg.solve(columns, (-b_plat - lam0.sum(axis=1))[..., None])[..., 0]
    lam = lam0 + mu[..., None] * normal
    tau = b_leg[..., 0] - np.einsum("nlx,nlx->nl", jac[..., 0], lam)
    return tau, lam


def median_time(fn, repeats: int) -> float:
    """Median wall time [s] of ``fn()`` over ``repeats`` runs (after one warm-up run)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def workspace_child(step_deg: float, full: bool) -> None:
    """Time one workspace run (the grid alone, or the full analysis) and print its peak RSS [MB]."""
    from delta_pin.analysis.workspace import analyze_workspace, evaluate_grid

    params = DeltaParams().replace(theta1_step_deg=step_deg)
    start = time.perf_counter()
    if full:
        analyze_workspace(params)
    else:
        evaluate_grid(params)
    elapsed = time.perf_counter() - start
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({"seconds": elapsed, "peak_mb": peak_mb}))


def workspace_run(step_deg: float, repeats: int) -> dict[str, float]:
    """Median grid and full-analysis times [s] and the largest peak memory [MB], each run in a fresh process."""
    runs = {"grid": [], "full": []}
    for _ in range(repeats):
        for kind in runs:
            out = subprocess.run([sys.executable, __file__, "--workspace-child", str(step_deg), kind], check=True,
                                 capture_output=True, text=True).stdout
            runs[kind].append(json.loads(out.strip().splitlines()[-1]))
    return {"grid_s": statistics.median(r["seconds"] for r in runs["grid"]),
            "full_s": statistics.median(r["seconds"] for r in runs["full"]),
            "peak_mb": max(r["peak_mb"] for r in runs["grid"] + runs["full"])}


def cycle_run(repeats: int) -> dict[str, float]:
    """Median times [s] of the default cycle's minimum-time timing (one leg) and of the whole plan."""
    from delta_pin.cycle import CycleTask, MotorParams, plan_cycle, time_optimal
    from delta_pin.cycle.timing.constraints import Limits

    motor = MotorParams.example()
    robot = motor.apply_to(DeltaParams())
    task = CycleTask([-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6], 0.025)
    limits = Limits.from_motor(motor)
    servo = MotorParams.packaged("servo")
    gripped = CycleTask(task.pick, task.place, 0.025, payload=1.0, max_grip_force=60.0)
    return {"cycle_leg_1000_s": median_time(lambda: time_optimal(robot, task.path, limits, 1000), repeats),
            "cycle_plan_s": median_time(lambda: plan_cycle(DeltaParams(), motor, task), repeats),
            "cycle_plan_curve_s": median_time(lambda: plan_cycle(DeltaParams(), servo, task), repeats),
            "cycle_plan_grip_s": median_time(lambda: plan_cycle(DeltaParams(), motor, gripped), repeats),
            "cycle_plan_friction_s": median_time(lambda: plan_cycle(FRICTION_ROBOT, motor, task), repeats),
            **steps_run(task, repeats), **jerk_run(task, repeats), **conveyor_run(task, repeats)}


FRICTION_ROBOT = DeltaParams(viscous_friction=(0.5, 0.5, 0.5), coulomb_friction=(2.0, 2.0, 2.0))
"""The thesis robot with 0.5 N·m·s/rad and 2 N·m per motor (``cycle_plan_friction_s``)."""


def jerk_run(task: CycleTask, repeats: int) -> dict[str, float]:
    """The default cycle planned with a jerk limit, against the bang-bang plan in the same run [s]."""
    from delta_pin.cycle import MotorParams, plan_cycle

    motor = MotorParams.example()
    limited = CycleTask(task.pick, task.place, task.height, max_jerk=5000.0)
    bang = median_time(lambda: plan_cycle(DeltaParams(), motor, task), min(repeats, 3))
    jerk = median_time(lambda: plan_cycle(DeltaParams(), motor, limited), min(repeats, 3))
    return {"cycle_plan_jerk_s": jerk, "cycle_plan_jerk_ratio": jerk / bang}


def conveyor_run(task, repeats: int) -> dict[str, float]:
    """Median time [s] of the default cycle with 1 kg picked off a belt at 0.5 m/s (intercept and legs), its
    minimum-time solves, and the static plan of the same task in the same run (at most 3 repeats: a plan takes
    seconds)."""
    from delta_pin.cycle import CycleTask, MotorParams, plan_cycle
    from delta_pin.cycle.conveyor.plan import plan_conveyor
    from delta_pin.cycle.conveyor.task import ConveyorTask

    motor, loaded = MotorParams.example(), CycleTask(task.pick, task.place, 0.025, payload=1.0)
    belt = ConveyorTask(loaded, 0.5)
    n = min(repeats, 3)
    plan = plan_conveyor(DeltaParams(), motor, belt)
    return {"cycle_plan_conveyor_s": median_time(lambda: plan_conveyor(DeltaParams(), motor, belt), n),
            "cycle_plan_conveyor_static_s": median_time(lambda: plan_cycle(DeltaParams(), motor, loaded), n),
            "cycle_conveyor_solves": float(plan.intercept.iterations + 1)}


def steps_run(task, repeats: int) -> dict[str, float]:
    """Median time [s] of the STEP/DIR schedule of the default cycle with the stepper (200 × 16), pulses per
    second, and the plan it is generated from in the same run."""
    from delta_pin.cycle import MotorParams, plan_cycle, pulse_schedule

    stepper = MotorParams.packaged("stepper")
    cycle = plan_cycle(DeltaParams(), stepper, task)
    pulses = int(pulse_schedule(cycle).pulse_counts.sum())
    seconds = median_time(lambda: pulse_schedule(cycle), repeats)
    return {"steps_schedule_s": seconds, "steps_pulses": pulses, "steps_pulses_per_s": pulses / seconds,
            "steps_plan_s": median_time(lambda: plan_cycle(DeltaParams(), stepper, task), repeats)}


def design_run(repeats: int) -> dict[str, float]:
    """One design evaluation (thesis robot, default problem), its split, designs/s inline and on 2 Dask workers."""
    from delta_pin.cycle import plan_cycle
    from delta_pin.design import DesignProblem, design_params, evaluate_design
    from delta_pin.design.evaluate import check_cylinder
    from delta_pin.design.parallel import DaskEvaluator, InlineEvaluator

    problem = DesignProblem()
    result = evaluate_design(problem)
    prm = design_params(result.params, problem.diameter, result.z_bottom_m, result.z_top_m)
    task, motor, options = problem.task(0.5 * (result.z_bottom_m + result.z_top_m)), problem.motor, problem.options
    out = {"design_eval_s": median_time(lambda: evaluate_design(problem), repeats),
           "design_workspace_s": median_time(lambda: check_cylinder(problem, problem.params), repeats),
           "design_time_optimal_s": median_time(lambda: plan_cycle(prm, motor, task, options=options), repeats)}
    out["design_energy_timing_s"] = median_time(lambda: plan_cycle(  # less the minimum-time plan it starts from
        prm, motor, task, objective="energy", cycle_time=problem.cycle_time, options=options).metrics, repeats) - \
        out["design_time_optimal_s"]
    designs = [{"L1": 0.35 + 0.05 * k, "L2": 0.9, "RA": 0.2, "gear_ratio": 30.0} for k in range(8)]
    start = time.perf_counter()
    InlineEvaluator().map(problem, designs)
    out["design_per_s_1"] = len(designs) / (time.perf_counter() - start)
    with DaskEvaluator(2) as evaluator:
        evaluator.map(problem, designs[:2])  # warm the workers (imports, scatter)
        start = time.perf_counter()
        evaluator.map(problem, designs)
        out["design_per_s_2"] = len(designs) / (time.perf_counter() - start)
    return out
def record_run(repeats: int) -> dict[str, float]:
    """Median time [s] of writing thesis trajectory 8 (4021 samples, 1 ms) as an MCAP recording, and its rate."""
    import tempfile

    from delta_pin.export.recording import RobotStates, write_recording

    params = DeltaParams()
    traj = builtin_trajectory(8, params, dt=1e-3)
    states = RobotStates.from_joint_motion(traj.t, traj.joints, torques(params, traj.joints, "pinocchio"))
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch) / "t8.mcap"
        seconds = median_time(lambda: write_recording(out, states, params), repeats)
    return {"record_t8_s": seconds, "record_samples_per_s": len(traj) / seconds}


def calibration_run(repeats: int) -> dict[str, float]:
    """Median times [s] of the calibration: a 40-pose plan, a 40-pose fit, and the identification Jacobian of 500
    poses analytically (implicit function theorem) against central differences (36 FK calls)."""
    from delta_pin.calibrate import calibrate_kinematics, plan_poses
    from delta_pin.calibrate.kinematic_model import identification_jacobian, platform_positions
    from delta_pin.calibrate.legs import parameter_vector
    from delta_pin.calibrate.pose_plan import workspace_poses
    from delta_pin.calibrate.synthetic import measure as measure_robot
    from delta_pin.calibrate.synthetic import perturbed_robot

    params = DeltaParams()
    plan = plan_poses(params, 40)
    rng = np.random.default_rng(0)
    data, _ = measure_robot(perturbed_robot(params, rng), plan.theta, rng)
    pi, theta = parameter_vector(params), workspace_poses(params, 500, rng)[1]

    def differences() -> np.ndarray:
        steps = 1e-6 * np.eye(len(pi))
        return np.stack([(platform_positions(pi + e, theta)[0] - platform_positions(pi - e, theta)[0]) / 2e-6
                         for e in steps], axis=-1)

    return {"calibration_plan_40_s": median_time(lambda: plan_poses(params, 40), repeats),
            "calibration_fit_40_s": median_time(lambda: calibrate_kinematics(params, data), repeats),
            "calibration_jacobian_500_us": median_time(lambda: identification_jacobian(pi, theta), repeats) * 1e6,
            "calibration_fd_jacobian_500_us": median_time(differences, repeats) * 1e6}


def identify_run(repeats: int) -> dict[str, float]:
    """Identification: the closed-loop regressor per sample (a Python loop of computeJointTorqueRegressor,
    projected), against the structured inverse dynamics per sample in the same run, and one identification
    of thesis trajectories 1–4 at 1 ms (the models cached, as in a command's second call)."""
    from delta_pin.identify import closed_loop_regressor, identify
    from delta_pin.kinematics import JointMotion

    params = DeltaParams()
    model = delta_model(params, "lumped")
    joints = builtin_trajectory(1, params, dt=1e-3).joints
    n = len(joints)
    parts = [builtin_trajectory(k, params, dt=1e-3).joints for k in (1, 2, 3, 4)]
    data = JointMotion(*[np.concatenate([getattr(j, f) for j in parts]) for f in ("p", "v", "a", "q", "qd", "qdd")])
    tau = torques(params, data, "pinocchio")
    identify(params, data, tau)  # builds and caches the models and the base parameters
    regressor_us = median_time(lambda: closed_loop_regressor(model, joints), repeats) / n * 1e6
    id_us = median_time(lambda: torques(params, joints, "pinocchio"), repeats) / n * 1e6
    return {"identify_regressor_us": regressor_us, "identify_regressor_vs_id": regressor_us / id_us,
            "identify_fit_s": median_time(lambda: identify(params, data, tau), repeats),
            "identify_fit_samples": float(len(data))}


def measure(repeats: int, baseline: Path | None = None) -> dict[str, float]:
    params = DeltaParams()
    spec = builtin_trajectory(5, params, dt=1e-3)
    traj = builtin_trajectory(5, params, dt=spec.profile.duration / (SAMPLES - 1))
    n = len(traj)
    model = delta_model(params, "lumped")
    q, v, a = model.to_generalized(traj.joints)
    p_list, v_list, a_list = traj.p.tolist(), traj.v.tolist(), traj.a.tolist()
    short = slice(0, 2000)  # the scalar loop and the generic solver are slow: time a slice
    q_cols, v_cols, a_cols = q.T, v.T, a.T  # (nq, N) column-major views, as rneaInParallel takes them
    pool = pin.ModelPool(model.model, 1)
    new, old = torques(params, traj.joints, "pinocchio"), _reference_forces(model, traj.joints)[0]
    out = {
        "samples": n,
        "pinocchio_id_us": median_time(lambda: torques(params, traj.joints, "pinocchio"), repeats) / n * 1e6,
        "pinocchio_id_reference_us": median_time(lambda: _reference_forces(model, traj.joints), repeats) / n * 1e6,
        "structured_vs_reference_rel": float(np.max(np.abs(new - old)) / np.max(np.abs(old))),
        "method_a_us": median_time(lambda: lagrange.torques(params, traj.p, traj.v, traj.a), repeats) / n * 1e6,
        "method_b_us": median_time(lambda: virtual_work.torques(params, traj.p, traj.v, traj.a), repeats) / n * 1e6,
        "scalar_a_us": median_time(lambda: lagrange.torques_reference(params, p_list[short], v_list[short],
                                                                      a_list[short]), repeats) / 2000 * 1e6,
        "rnea_us": yardstick.rnea_us(SAMPLES, repeats),  # the same figure .ci/run and the tests' header print
        "rnea_parallel_us": median_time(lambda: pin.rneaInParallel(1, pool, q_cols, v_cols, a_cols),
                                        repeats) / n * 1e6,
        "model_pool_us": median_time(lambda: pin.ModelPool(model.model, 1), 5 * repeats) * 1e6,
    }
    sub = builtin_trajectory(5, params, dt=spec.profile.duration / 1999)
    out["generic_id_us"] = median_time(lambda: pinocchio_forces(model, sub.joints), repeats) / len(sub) * 1e6

    def workspace() -> dict[str, float]:
        five, one = workspace_run(5.0, repeats), workspace_run(1.0, max(1, repeats // 2))
        return {"workspace_5deg_s": five["grid_s"], "workspace_5deg_full_s": five["full_s"],
                "workspace_1deg_s": one["grid_s"], "workspace_1deg_full_s": one["full_s"],
                "workspace_1deg_peak_mb": one["peak_mb"]}

    groups = [("workspace", workspace), ("cycle", lambda: cycle_run(repeats)), ("design", lambda: design_run(repeats)),
              ("record", lambda: record_run(repeats)), ("mujoco", lambda: mujoco_run(repeats)),
              ("control", lambda: control_run(repeats)), ("calibration", lambda: calibration_run(repeats)),
              ("identify", lambda: identify_run(repeats)), ("startup", lambda: startup.startup_run(repeats, baseline))]
    # a run takes minutes: a progress bar on stderr (only on a terminal), one step per group
    with tqdm(total=len(groups), desc="bench", unit="group", file=sys.stderr, disable=not sys.stderr.isatty(),
              leave=False) as bar:
        for name, run in groups:
            bar.set_postfix_str(name)
            out.update(run())
            bar.update()
    return out


def mujoco_run(repeats: int) -> dict[str, float]:
    """Steps per second of the open-loop MuJoCo replay: rollout against a Python mj_step loop."""
    import mujoco

    from delta_pin.sim.mujoco_engine import MujocoDelta, captured_warnings, replay, step_schedule
    from delta_pin.sim.mujoco_loop import step_open_loop

    params = DeltaParams()
    traj = builtin_trajectory(1, params)
    sched = step_schedule(traj)
    feed = replay(params, traj, "distributed", schedule=sched).feed_torque
    eng = MujocoDelta(params, "distributed")
    q_ref, v_ref, _ = eng.to_generalized(sched.reference.joints)
    controls = np.zeros((sched.steps, eng.model.nu))
    controls[:, eng.actuators] = feed
    first = {ph: int(np.flatnonzero(sched.stretch == ph)[0]) for ph in np.unique(sched.stretch)}
    m, d = eng.model, eng.data

    def rollout_path():
        eng.set_state(q_ref[0], v_ref[0])
        step_open_loop([eng], sched, controls)

    def loop_path():
        eng.set_state(q_ref[0], v_ref[0])
        for k, ph in enumerate(sched.stretch):
            m.opt.timestep = sched.h[first[ph]]
            d.ctrl[:] = controls[k]
            mujoco.mj_step(m, d)

    def bare_steps():
        eng.set_state(q_ref[0], v_ref[0])
        for _ in range(sched.steps):
            mujoco.mj_step(m, d)

    with captured_warnings(mujoco):  # no MUJOCO_LOG.TXT in the working directory
        t_roll, t_loop = median_time(rollout_path, repeats), median_time(loop_path, repeats)
        t_step = median_time(bare_steps, repeats)
    return {"mujoco_steps": sched.steps, "mujoco_rollout_steps_per_s": sched.steps / t_roll,
            "mujoco_loop_steps_per_s": sched.steps / t_loop, "mujoco_mj_step_us": t_step / sched.steps * 1e6}


def control_run(repeats: int) -> dict[str, float]:
    """The controllers' compute per tick in closed-loop runs, and computed-torque's split (see the docstring)."""
    from delta_pin import MotorParams, forward_kinematics, jacobians, joint_motion
    from delta_pin.sim.control_run import ControlOptions, run_control

    motor = MotorParams.example()
    robot = motor.apply_to(DeltaParams())
    traj = builtin_trajectory(1, robot)
    out: dict[str, float] = {}
    ticks = []
    for _ in range(max(1, repeats // 2)):
        start = time.perf_counter()
        runs = run_control(traj, "all", motor)
        ticks.append((time.perf_counter() - start) / (4 * len(runs["pd"].tau)))
    keys = (("computed-torque", "control_step_us"), ("pd", "control_step_pd_us"),
            ("pd-gravity", "control_step_pd_gravity_us"), ("pd-feedforward", "control_step_pd_feedforward_us"))
    for name, key in keys:
        out[key] = runs[name].summary()["step_time_us"]
    start = time.perf_counter()
    coarse = run_control(traj, "all", motor, ControlOptions(timestep=1e-3, log_acceleration=False))
    out["control_tick_us"] = statistics.median(ticks) * 1e6
    out["control_tick_coarse_us"] = (time.perf_counter() - start) / (4 * len(coarse["pd"].tau)) * 1e6
    # the split, on the run's own measured states: each part timed over every tick, repeated
    from delta_pin.dynamics import delta_model
    from delta_pin.sim.servo import ErrorRate
    from delta_pin.sim.tick_dynamics import TickDynamics

    run = runs["computed-torque"]
    theta = run.theta_measured.tolist()
    ref, rate_ref = run.theta_ref.tolist(), run.reference.theta_dot.tolist()
    acc = run.reference.theta_ddot.tolist()
    tick = TickDynamics(delta_model(robot, "lumped"))
    rate = ErrorRate(run.reference.period)
    n = len(theta)
    est = [rate.update(ref[k], rate_ref[k], theta[k])[2] for k in range(n)]

    def filter_part():
        for k in range(n):
            rate.update(ref[k], rate_ref[k], theta[k])

    def kinematics_part():
        for k in range(n):
            tick.state(theta[k], est[k], acc[k])

    tick.state(theta[0], est[0], acc[0])
    b = tick.rnea()
    out["control_step_filter_us"] = median_time(filter_part, repeats) / n * 1e6
    out["control_step_kinematics_us"] = median_time(kinematics_part, repeats) / n * 1e6
    out["control_step_rnea_us"] = median_time(lambda: [tick.rnea() for _ in range(n)], repeats) / n * 1e6
    out["control_step_solve_us"] = median_time(lambda: [tick.project(b) for _ in range(n)], repeats) / n * 1e6
    def vectorized_one():
        th = np.array(theta[100])
        p = forward_kinematics(robot, th)
        j_x, j_theta = jacobians(robot, p, th)
        v = np.linalg.solve(j_x, j_theta * np.array(est[100]))
        return torques(robot, joint_motion(robot, p[None], v[None], np.zeros((1, 3))), "pinocchio")

    out["control_vectorized_id_us"] = median_time(lambda: [vectorized_one() for _ in range(50)], repeats) / 50 * 1e6
    out["control_ticks"] = n
    return out


def design_rows(r: dict[str, float]) -> list[tuple[str, str, str]]:
    return [("design: one evaluation (thesis robot)", f"{r['design_eval_s']:.3f} s", f"target ≤ 0.3; workspace "
             f"{r['design_workspace_s']:.3f} s, time-optimal {r['design_time_optimal_s']:.3f} s, energy "
             f"{r['design_energy_timing_s']:.3f} s"),
            ("design: designs per second, 1 / 2 workers", f"{r['design_per_s_1']:.2f} / {r['design_per_s_2']:.2f}",
             f"{r['design_per_s_2'] / r['design_per_s_1']:.2f}× with 2 workers (target ≥ 1.6×)")]


def table(r: dict[str, float]) -> str:
    rows = [
        ("closed-loop Pinocchio ID (structured)", f"{r['pinocchio_id_us']:.2f} µs/sample",
         f"target ≤ 20; {r['pinocchio_id_us'] / r['pinocchio_id_reference_us']:.2f}× the unbatched (target ≤ 0.6×)"),
        ("closed-loop Pinocchio ID (structured, unbatched)", f"{r['pinocchio_id_reference_us']:.2f} µs/sample",
         f"the solver before batching; max |Δτ| {r['structured_vs_reference_rel']:.1e} of peak"),
        ("closed-loop Pinocchio ID (generic dense)", f"{r['generic_id_us']:.2f} µs/sample", ""),
        ("bare pin.rnea call (floor)", f"{r['rnea_us']:.2f} µs/sample", "one Python call per sample"),
        ("pin.rneaInParallel, 1 thread (floor)", f"{r['rnea_parallel_us']:.2f} µs/sample",
         f"one call per batch; its ModelPool {r['model_pool_us']:.0f} µs/call"),
        ("Method A, vectorized", f"{r['method_a_us']:.3f} µs/sample", "target ≤ 2"),
        ("Method B, vectorized", f"{r['method_b_us']:.3f} µs/sample", "target ≤ 2"),
        ("Method A, plain-Python scalar loop", f"{r['scalar_a_us']:.2f} µs/sample",
         f"{r['scalar_a_us'] / r['method_a_us']:.0f}× slower than vectorized (target ≥ 30×)"),
        ("workspace, 5° grid (37³)", f"{r['workspace_5deg_s']:.3f} s", "target < 0.5"),
        ("workspace, 5° grid + volume, cylinder, box", f"{r['workspace_5deg_full_s']:.3f} s", ""),
        ("workspace, 1° grid (181³)", f"{r['workspace_1deg_s']:.2f} s", "target < 10"),
        ("workspace, 1° grid + volume, cylinder, box", f"{r['workspace_1deg_full_s']:.2f} s", ""),
        ("workspace, 1° grid peak memory", f"{r['workspace_1deg_peak_mb']:.0f} MB", "target < 2000"),
        ("cycle: minimum time, one leg, 1000 points", f"{r['cycle_leg_1000_s']:.3f} s", "target < 0.5"),
        ("cycle: default cycle planned (two legs)", f"{r['cycle_plan_s']:.3f} s", ""),
        ("cycle: with the catalogue-curve servo", f"{r['cycle_plan_curve_s']:.3f} s",
         f"{r['cycle_plan_curve_s'] / r['cycle_plan_s']:.2f}× the straight line"),
        ("cycle: 1 kg with a 60 N grip limit", f"{r['cycle_plan_grip_s']:.3f} s",
         f"{r['cycle_plan_grip_s'] / r['cycle_plan_s']:.2f}× the unlimited plan"),
        ("cycle: with motor friction 0.5 N·m·s/rad, 2 N·m", f"{r['cycle_plan_friction_s']:.3f} s",
         f"{r['cycle_plan_friction_s'] / r['cycle_plan_s']:.2f}× the frictionless plan"),
        ("cycle: jerk-limited, 5000 m/s³ (IPOPT)", f"{r['cycle_plan_jerk_s']:.3f} s",
         f"{r['cycle_plan_jerk_ratio']:.1f}× the bang-bang plan"),
        ("cycle: 1 kg off a belt at 0.5 m/s (intercept + legs)", f"{r['cycle_plan_conveyor_s']:.3f} s",
         f"{r['cycle_plan_conveyor_s'] / r['cycle_plan_conveyor_static_s']:.2f}× the static plan; "
         f"{r['cycle_conveyor_solves']:.0f} leg solves"),
        ("steps: stepper cycle's STEP/DIR schedule, 200 × 16", f"{r['steps_schedule_s']:.3f} s",
         f"{r['steps_pulses']:.0f} pulses, {r['steps_pulses_per_s']:.0f} pulses/s; "
         f"{r['steps_schedule_s'] / r['steps_plan_s']:.2f}× its plan"),
        *design_rows(r),
        ("record: thesis trajectory 8 → MCAP (4021 samples)", f"{r['record_t8_s']:.3f} s",
         f"{r['record_samples_per_s']:.0f} samples/s (JointState + TF each)"),
        ("MuJoCo replay, mujoco.rollout", f"{r['mujoco_rollout_steps_per_s']:.0f} steps/s",
         f"{r['mujoco_rollout_steps_per_s'] / r['mujoco_loop_steps_per_s']:.2f}× the Python loop (target ≥ 5×)"),
        ("MuJoCo replay, Python mj_step loop", f"{r['mujoco_loop_steps_per_s']:.0f} steps/s", ""),
        ("MuJoCo mj_step alone (C floor)", f"{r['mujoco_mj_step_us']:.1f} µs/step",
         f"at most {1e6 / r['mujoco_mj_step_us'] / r['mujoco_loop_steps_per_s']:.2f}× the loop by leaving Python"),
        ("control: computed-torque step (median)", f"{r['control_step_us']:.1f} µs/tick",
         f"target ≤ 30; {r['control_step_us'] / r['rnea_us']:.1f}× a bare pin.rnea call"),
        ("  split: filter (reference, error rate)", f"{r['control_step_filter_us']:.1f} µs/tick", ""),
        ("  split: kinematics (FK, joint state)", f"{r['control_step_kinematics_us']:.1f} µs/tick", ""),
        ("  split: rnea", f"{r['control_step_rnea_us']:.1f} µs/tick", ""),
        ("  split: solve (projection to motors)", f"{r['control_step_solve_us']:.1f} µs/tick", ""),
        ("control: the same ID, vectorized path", f"{r['control_vectorized_id_us']:.0f} µs/state",
         f"{r['control_vectorized_id_us'] / r['control_step_us']:.0f}× the tick's float path"),
        ("control: pd / pd-gravity / pd-feedforward step",
         f"{r['control_step_pd_us']:.1f} / {r['control_step_pd_gravity_us']:.1f} / "
         f"{r['control_step_pd_feedforward_us']:.1f} µs", ""),
        ("control: loop per tick, 1e-4 s plant step", f"{r['control_tick_us']:.0f} µs/tick",
         f"10 mj_steps + a controller; {r['control_tick_coarse_us']:.0f} µs at the validation's 1e-3 s"),
        ("calibration: plan of 40 poses (2000 candidates)", f"{r['calibration_plan_40_s']:.3f} s", ""),
        ("calibration: fit of 40 poses", f"{r['calibration_fit_40_s']:.3f} s", "with its structural identifiability"),
        ("calibration: identification Jacobian, 500 poses", f"{r['calibration_jacobian_500_us']:.0f} µs",
         f"{r['calibration_fd_jacobian_500_us'] / r['calibration_jacobian_500_us']:.1f}× faster than central "
         "differences"),
        ("identify: closed-loop regressor", f"{r['identify_regressor_us']:.1f} µs/sample",
         f"{r['identify_regressor_vs_id']:.1f}× the structured inverse dynamics"),
        ("identify: one fit, thesis trajectories 1–4", f"{r['identify_fit_s']:.3f} s",
         f"{r['identify_fit_samples']:.0f} samples, 11 parameters (the rotors free)"),
    ]
    lines = aligned([*rows, *startup.startup_rows(r)])
    lines.append(f"(pinocchio ID / rnea loop floor: {r['pinocchio_id_us'] / r['rnea_us']:.1f}×, "
                 f"/ rneaInParallel floor: {r['pinocchio_id_us'] / r['rnea_parallel_us']:.1f}×; "
                 f"unbatched / batched: {r['pinocchio_id_reference_us'] / r['pinocchio_id_us']:.1f}×; "
                 f"generic / structured: {r['generic_id_us'] / r['pinocchio_id_us']:.1f}×; {r['samples']} samples)")
    return "\n".join(lines)


def aligned(rows: list[tuple[str, str, str]]) -> list[str]:
    width = max(len(a) for a, _, _ in rows)
    return [f"{'quantity':<{width}}  {'median':>18}  note", "-" * (width + 40),
            *(f"{a:<{width}}  {b:>18}  {c}" for a, b, c in rows)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per measurement (median)")
    parser.add_argument("--startup", action="store_true", help="only the start-up times and rnea_us (seconds)")
    parser.add_argument("--design", action="store_true", help="only the design rows and rnea_us (a minute)")
    parser.add_argument("--startup-baseline", type=Path, metavar="DIR",
                        help="also time the start-up of the checkout in DIR (e.g. a copy of main), in the same run")
    parser.add_argument("--workspace-child", nargs=2, metavar=("STEP_DEG", "KIND"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.workspace_child is not None:
        step, kind = args.workspace_child
        workspace_child(float(step), kind == "full")
        return 0
    if args.startup or args.design:
        part = design_run(args.repeats) if args.design else startup.startup_run(args.repeats, args.startup_baseline)
        result = {"rnea_us": yardstick.rnea_us(SAMPLES, args.repeats), **part}
        rows = design_rows(result) if args.design else startup.startup_rows(result)
        rnea = [("bare pin.rnea call (the yardstick)", f"{result['rnea_us']:.2f} µs/sample", "targets: at 2 µs" if not
                 args.design else f"design eval. at 2 µs: {2 * result['design_eval_s'] / result['rnea_us']:.3f}s")]
        print(json.dumps(result, indent=2) if args.json else "\n".join(aligned([*rnea, *rows])))
        return 0
    result = measure(args.repeats, args.startup_baseline)
    print(json.dumps(result, indent=2) if args.json else table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
