"""MuJoCo as a second, independent engine: rigid inverse cross-check and forward replay.

Pinocchio's ``constraintDynamics`` shares Pinocchio's code with the inverse dynamics it checks;
MuJoCo does not (its own model compiler, recursive algorithms, soft equality constraints and
integrators). The MJCF comes from :mod:`delta_pin.export.mjcf`, built from the same parameters.

**Rigid inverse cross-check** (:func:`inverse_torques`). With the equality constraints disabled,
``mj_inverse`` at the closed-form q, q̇, q̈ returns the generalized forces of the open chains,
``qfrc_inverse = M(q)·q̈ + c(q, q̇)`` (armature included). In the closed mechanism the motors and the
loop closures supply them: ``Sᵀ·τ + J_eqᵀ·λ = qfrc_inverse``, with J_eq the 9 × nv Jacobian of the
three site differences ``loop_a − loop_b`` (from ``mj_jacSite``) and S selecting the motor DoFs.
:func:`delta_pin.dynamics.closed_loop.solve_actuation` solves it by null-space projection.

**Why MuJoCo's own inverse with the equalities enabled is not the actuator torque.** MuJoCo's
constraints are soft: its inverse dynamics *infers* the constraint force from the motion,
``f = −D·(J·q̈ − a_ref)``, with the gain D = 1/R set by ``solimp`` (and the inverse mass) and the
reference acceleration ``a_ref = −J̇·q̇ − b·J·q̇ − k·r`` from ``solref`` (MuJoCo 4.0's, measured: it
includes the −J̇·q̇ term). That makes inverse dynamics
well defined for *any* q̈, but at a rigidly consistent state (r = 0, J·q̇ = 0, J·q̈ = −J̇·q̇) it
infers no closure force at all (f ≈ 0, only rounding times D), and ``qfrc_inverse`` charges the
whole open-chain force M·q̈ + c to the joints: passive elbows and platform slides included, and the
motor entries are the open chains' forces, not the closed loop's torques. Getting the rigid λ out
of the soft model would take an acceleration that violates the closures by exactly R·λ, an amount
that depends on ``solimp``. The actuator torques need the rigid solve above; :func:`soft_inverse`
exists to show the difference (see the tests).

**Forward replay** (:func:`replay`). Pinocchio's torques drive MuJoCo's motors open loop (or with an
optional PD loop on the motor angles around the reference), RK4 at ``timestep`` from the exact
initial state. Steps are aligned with the LSPB switch times (:func:`delta_pin.sim.replay.step_grid`); a
``motor`` actuator holds its control over a step, so each step's control is the *mean* of the
analytic-trajectory torque over the step (two-point Gauss–Legendre, exact to O(h⁴)), which gives
the velocity change of each step the right impulse even where the acceleration jumps. The torques
come from Pinocchio's RNEA at every node (:func:`feed_torques`), never from interpolating a coarse grid.

The replay departs from exact forward dynamics by O(dt²): the held command (its step mean is right,
its position effect is off by ~dt²/12 of the torque change) and the soft closures (time constant
clamped at 2·dt). A well-conditioned motion hardly notices (thesis trajectories 1–7 end within
6e-7 m at 1e-4 s); an open-loop unstable one amplifies it (trajectory 8 ends 3e-5–8e-5 m off at
1e-4 s, 2e-6–5e-6 m at 2.5e-5 s). ``pd=(Kp, Kd)`` closes the loop.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from ..description import check_mass_model
from ..errors import DeltaPinError, InvalidParametersError, MissingDependencyError, as_float_array, as_real
from ..export.mjcf import DEFAULT_TIMESTEP, LEG_JOINTS, LEGS, PLATFORM_JOINTS, mjcf_text
from ..kinematics import JointMotion, closure_gaps
from ..params import DeltaParams
from ..trajectory import Trajectory, sample_line
from .replay import Tracking, step_grid

MIN_MUJOCO = (3, 2)
"""Oldest MuJoCo release with site-based ``connect`` and the API used here."""
DEFAULT_PD_GAINS = (1e4, 200.0)
"""Kp [N·m/rad], Kd [N·m·s/rad] of the optional PD loop: ~100 rad/s, critically damped, on an arm of
~1 kg·m², far below the 1e4 rad/s step rate (so holding it over a step is harmless)."""
GAUSS_NODES = (0.5 - 0.5 / math.sqrt(3.0), 0.5 + 0.5 / math.sqrt(3.0))
"""Two-point Gauss–Legendre nodes on [0, 1] (equal weights): the step mean of a smooth torque to O(h⁴)."""


def require_mujoco() -> ModuleType:
    """The ``mujoco`` module, or a :class:`MissingDependencyError` saying how to install it.

    Raises:
        MissingDependencyError: MuJoCo is not installed (the ``mujoco`` extra), or older than
            :data:`MIN_MUJOCO`; ``install`` holds the pip command, which the message quotes.
    """
    try:
        import mujoco
    except ImportError:
        install = "pip install delta_pin[mujoco]"
        raise MissingDependencyError(f"MuJoCo is not installed: {install}", "mujoco", install) from None
    version = tuple(int(x) for x in mujoco.__version__.split(".")[:2])
    if version < MIN_MUJOCO:
        install = "pip install -U 'delta_pin[mujoco]'"
        raise MissingDependencyError(f"MuJoCo {mujoco.__version__} is too old: delta_pin needs mujoco >= "
                                     f"{'.'.join(map(str, MIN_MUJOCO))} ({install})", "mujoco", install,
                                     mujoco.__version__)
    return mujoco


@contextmanager
def captured_warnings(mujoco):
    """Collect MuJoCo's warnings in a list while inside; restore the previous handler after.

    MuJoCo's default handler appends every warning to ``MUJOCO_LOG.TXT`` in the working directory,
    a file the user never asked for; the engine reports what matters (divergence) as errors. The
    handler is process-global: do not step MuJoCo from two threads of one process inside it.
    """
    previous = mujoco.get_mju_user_warning()
    messages: list[str] = []
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


# ---------------------------------------------------------------------------- the model
class MujocoDelta:
    """The MJCF of a delta loaded into MuJoCo, with the index maps the checks need.

    Attributes:
        params, mass_model, xml: what it was built from (the MJCF text).
        model, data: ``mujoco.MjModel`` / ``MjData``.
        leg_q, leg_v: (3, 3) qpos / dof addresses of the leg joints, (leg, joint) as in ``LEG_JOINTS``.
        platform_q, platform_v: (3,) addresses of the platform slides x, y, z.
        actuated_v: (3,) dof addresses of the motors; actuators: (3,) their actuator ids, motor order.
        site_a, site_b: (3,) ids of the sites ``leg<i>_loop_a`` (forearm tips) and ``leg<i>_loop_b``.
    """

    def __init__(self, params: DeltaParams | None = None, mass_model: str = "lumped", *,
                 timestep: float = DEFAULT_TIMESTEP):
        mujoco = require_mujoco()
        self._mj = mujoco
        self.params = DeltaParams() if params is None else params
        self.mass_model = check_mass_model(mass_model)
        self.xml = mjcf_text(self.params, mass_model, timestep=timestep)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        qadr = lambda name: int(m.jnt_qposadr[m.joint(name).id])  # noqa: E731
        vadr = lambda name: int(m.jnt_dofadr[m.joint(name).id])  # noqa: E731
        names = [[f"leg{i}_{j}" for j in LEG_JOINTS] for i in LEGS]
        self.leg_q = np.array([[qadr(n) for n in row] for row in names])
        self.leg_v = np.array([[vadr(n) for n in row] for row in names])
        self.platform_q = np.array([qadr(n) for n in PLATFORM_JOINTS])
        self.platform_v = np.array([vadr(n) for n in PLATFORM_JOINTS])
        self.actuated_v = self.leg_v[:, 0].copy()
        self.actuators = np.array([m.actuator(f"motor{i}").id for i in LEGS])
        self.site_a = np.array([m.site(f"leg{i}_loop_a").id for i in LEGS])
        self.site_b = np.array([m.site(f"leg{i}_loop_b").id for i in LEGS])
        self._jac = (np.zeros((3, m.nv)), np.zeros((3, m.nv)))

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    def to_generalized(self, motion: JointMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """qpos, qvel, qacc in MuJoCo's order for a :class:`JointMotion`, each (N, nq)."""
        out = []
        for leg, plat, idx_leg, idx_plat, size in ((motion.q, motion.p, self.leg_q, self.platform_q, self.model.nq),
                                                   (motion.qd, motion.v, self.leg_v, self.platform_v, self.nv),
                                                   (motion.qdd, motion.a, self.leg_v, self.platform_v, self.nv)):
            x = np.empty((len(motion), size))
            x[:, idx_leg] = leg
            x[:, idx_plat] = plat
            out.append(x)
        return tuple(out)

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray | None = None) -> None:
        """Load a state and run the position and velocity stages (``mj_forward``)."""
        self.data.qpos[:] = qpos
        self.data.qvel[:] = 0.0 if qvel is None else qvel
        self._mj.mj_forward(self.model, self.data)

    def equality_residual(self) -> np.ndarray:
        """``loop_a − loop_b`` site positions [m] of the current state, world axes, (9,) (legs in order)."""
        x = self.data.site_xpos
        return (x[self.site_a] - x[self.site_b]).reshape(-1)

    def equality_jacobian(self) -> np.ndarray:
        """J_eq (9, nv): ∂(loop_a − loop_b)/∂q̇ from ``mj_jacSite`` at the current (computed) positions."""
        jac = np.empty((9, self.nv))
        ja, jb = self._jac
        for leg, (sa, sb) in enumerate(zip(self.site_a, self.site_b)):
            self._mj.mj_jacSite(self.model, self.data, ja, None, int(sa))
            self._mj.mj_jacSite(self.model, self.data, jb, None, int(sb))
            jac[3 * leg:3 * leg + 3] = ja - jb
        return jac

    def mass_matrix(self) -> np.ndarray:
        """The open-chain joint-space mass matrix (nv, nv) [SI] at the current state (armature included)."""
        out = np.zeros((self.nv, self.nv))
        try:  # MuJoCo 4 takes the data; 3.x took the packed matrix data.qM
            self._mj.mj_fullM(self.model, self.data, out)
        except TypeError:
            self._mj.mj_fullM(self.model, out, self.data.qM)
        return out

    def disabled(self, *flags):
        """Context manager: the given ``mjtDisableBit`` names (e.g. ``"EQUALITY"``) disabled inside it."""
        return _Disabled(self, flags)


class _Disabled:
    def __init__(self, engine: MujocoDelta, flags):
        self.opt = engine.model.opt
        self.bits = 0
        for name in flags:
            self.bits |= int(getattr(engine._mj.mjtDisableBit, f"mjDSBL_{name}"))

    def __enter__(self):
        self.saved = int(self.opt.disableflags)
        self.opt.disableflags = self.saved | self.bits
        return self

    def __exit__(self, *exc):
        self.opt.disableflags = self.saved
        return False


# ---------------------------------------------------------------------------- rigid inverse dynamics
@dataclass(frozen=True)
class MujocoInverse:
    """MuJoCo's rigid inverse dynamics of N samples (:func:`inverse_torques`).

    Attributes:
        tau: (N, 3) motor torques [N·m], motor order.
        constraint_forces: (N, 9) λ [N]: the force on each forearm tip from the platform, world axes.
        qfrc_inverse: (N, nv) MuJoCo's open-chain generalized forces, MuJoCo's DoF order.
        equality_violation: (N,) largest |loop_a − loop_b| component at the sample [m].
        equality_velocity: (N,) largest |J_eq·q̇| component [m/s].
    """

    tau: np.ndarray
    constraint_forces: np.ndarray
    qfrc_inverse: np.ndarray
    equality_violation: np.ndarray
    equality_velocity: np.ndarray


def inverse_torques(params: DeltaParams, motion: JointMotion, mass_model: str = "lumped", *,
                    engine: MujocoDelta | None = None) -> MujocoInverse:
    """Motor torques from MuJoCo's ``mj_inverse`` with the equalities disabled and a rigid closure solve.

    Args:
        motion: a closure-consistent joint motion (e.g. ``trajectory.joints``).
        engine: a :class:`MujocoDelta` of ``params``/``mass_model`` to reuse (built if omitted).

    Raises:
        SingularConfigurationError: the closure solve is singular (see ``solve_actuation``).
    """
    from ..dynamics.closed_loop import solve_actuation

    eng = MujocoDelta(params, mass_model) if engine is None else engine
    mj, m, d = eng._mj, eng.model, eng.data
    q, v, a = eng.to_generalized(motion)
    n = len(motion)
    qfrc = np.empty((n, eng.nv))
    jac = np.empty((n, 9, eng.nv))
    sites = np.concatenate([eng.site_a, eng.site_b])
    xpos = np.empty((n, 6, 3))
    with eng.disabled("EQUALITY", "CONTACT"):
        for k in range(n):
            d.qpos[:], d.qvel[:], d.qacc[:] = q[k], v[k], a[k]
            mj.mj_inverse(m, d)  # positions, com, Jacobian prerequisites and qfrc_inverse
            qfrc[k] = d.qfrc_inverse
            jac[k] = eng.equality_jacobian()
            xpos[k] = d.site_xpos[sites]
    viol = np.max(np.abs(xpos[:, :3] - xpos[:, 3:]), axis=(1, 2))
    vel = np.max(np.abs(np.einsum("nij,nj->ni", jac, v)), axis=1)
    forces = solve_actuation(jac, qfrc, eng.actuated_v)
    # solve_actuation's λ multiplies J_eqᵀ on the left-hand side, i.e. it is the force the closure
    # applies to the forearm tip (and −λ to the platform), in world axes.
    return MujocoInverse(tau=forces.tau, constraint_forces=forces.constraint_forces, qfrc_inverse=qfrc,
                         equality_violation=viol, equality_velocity=vel)


def soft_inverse(engine: MujocoDelta, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
    """MuJoCo's ``qfrc_inverse`` (nv,) with the equality constraints *enabled* (the soft model's answer).

    Not actuator torques (see the module docstring): the soft constraint force is computed from the
    state and ``solref``/``solimp``, and the rest is attributed to every DoF, passive ones included.
    """
    mj, d = engine._mj, engine.data
    with engine.disabled("CONTACT"):
        d.qpos[:], d.qvel[:], d.qacc[:] = qpos, qvel, qacc
        mj.mj_inverse(engine.model, d)
        return d.qfrc_inverse.copy()


def inverse_agreement(params: DeltaParams, trajectory: Trajectory, mass_model: str,
                      reference: np.ndarray | None = None, *, engine: MujocoDelta | None = None) -> dict[str, float]:
    """MuJoCo's rigid inverse torques against Pinocchio's on a trajectory.

    Args:
        reference: Pinocchio's torques (N, 3) on ``trajectory`` (computed if omitted).

    Returns:
        ``rel`` = max |τ_MuJoCo − τ_Pinocchio| / max |τ_Pinocchio|, ``max_Nm``, ``peak_Nm``, and the
        largest equality violation [m] and J_eq·q̇ [m/s] at the closed-form states.
    """
    if reference is None:
        from ..dynamics.dispatch import torques

        reference = torques(params, trajectory.joints, "pinocchio", mass_model)
    inv = inverse_torques(params, trajectory.joints, mass_model, engine=engine)
    diff = float(np.max(np.abs(inv.tau - reference)))
    peak = float(np.max(np.abs(reference)))
    return {"rel": diff / peak, "max_Nm": diff, "peak_Nm": peak,
            "equality_violation_m": float(inv.equality_violation.max()),
            "equality_velocity_m_s": float(inv.equality_velocity.max())}


# ---------------------------------------------------------------------------- Pinocchio's feed torques
def feed_torques(params: DeltaParams, motion: JointMotion, mass_model: str) -> np.ndarray:
    """Pinocchio's closed-loop motor torques τ (N, 3) [N·m] for the replay's many samples.

    The structured solver of :mod:`delta_pin.dynamics.leg_solver` (one batched ``rnea`` call, the per-leg
    decoupling batched), i.e. :func:`delta_pin.dynamics.torques` with ``"pinocchio"``.
    """
    from ..dynamics.dispatch import torques

    return torques(params, motion, "pinocchio", mass_model)


# ---------------------------------------------------------------------------- forward replay
@dataclass(frozen=True)
class StepSchedule:
    """The RK4 steps of a replay and the trajectory evaluated where the replay needs it.

    Attributes:
        t: (S + 1,) step boundaries [s], aligned with the LSPB switches.
        h: (S,) step lengths [s]; phase: (S,) LSPB phase of each step.
        reference: the trajectory at ``t`` (each step's start state and its end target).
        nodes: the trajectory at the Gauss–Legendre nodes, (2S,) samples, node pairs per step, each
            with its step's phase.
    """

    t: np.ndarray
    h: np.ndarray
    phase: np.ndarray
    reference: Trajectory
    nodes: Trajectory

    @property
    def steps(self) -> int:
        return int(self.h.size)


def step_schedule(params: DeltaParams, trajectory: Trajectory, timestep: float = DEFAULT_TIMESTEP) -> StepSchedule:
    """Steps no longer than ``timestep`` [s] per LSPB phase, and the trajectory at their boundaries and nodes."""
    grid = step_grid(trajectory, timestep)
    t = np.concatenate([grid[0][1][:1]] + [ends[1:] for _, ends in grid])
    h = np.concatenate([np.diff(ends) for _, ends in grid])
    phase = np.concatenate([np.full(ends.size - 1, ph) for ph, ends in grid])
    starts = t[:-1]
    node_t = np.stack([starts + x * h for x in GAUSS_NODES], axis=1).reshape(-1)
    node_phase = np.repeat(phase, len(GAUSS_NODES))
    prof = trajectory.profile
    node_t = np.clip(node_t, 0.0, prof.duration)
    ref = sample_line(params, trajectory.start, trajectory.end, prof, t)
    nodes = sample_line(params, trajectory.start, trajectory.end, prof, node_t, node_phase)
    return StepSchedule(t=t, h=h, phase=phase, reference=ref, nodes=nodes)


@dataclass(frozen=True)
class MujocoReplay(Tracking):
    """Result of :func:`replay`: the :class:`~delta_pin.sim.replay.Tracking` fields (the constraint
    violation from MuJoCo's site positions), and

    Attributes:
        feed_torque: (S, 3) each step's feed-forward torque, the step mean of Pinocchio's [N·m].
        pd_torque: (S, 3) the PD loop's torque per step [N·m] (zeros open loop); max_pd_torque its max |·|.
        pd_gains: (Kp [N·m/rad], Kd [N·m·s/rad]) or None (open loop).
        timestep: the longest step [s].
    """

    feed_torque: np.ndarray
    pd_torque: np.ndarray
    max_pd_torque: float
    pd_gains: tuple[float, float] | None
    timestep: float


def replay(params: DeltaParams, trajectory: Trajectory, mass_model: str = "distributed", *,
           timestep: float = DEFAULT_TIMESTEP, pd: tuple[float, float] | None = None,
           torque_params: DeltaParams | None = None, schedule: StepSchedule | None = None,
           feed: np.ndarray | None = None) -> MujocoReplay:
    """Drive MuJoCo's delta with Pinocchio's torques for a trajectory; RK4, exact initial state.

    Open loop the controls are known before the run, so MuJoCo steps them by itself
    (``mujoco.rollout``, one call per LSPB phase, the solver's warm start carried across):
    the same ``mj_step`` sequence as a Python loop, bit for bit, without the interpreter between
    steps. With ``pd`` the loop needs the state at each step and runs in Python.

    Args:
        params, trajectory: the robot (MJCF and reference) and the planned motion.
        mass_model: ``lumped``, ``distributed`` or ``adams`` (the same for the MJCF and the torques).
        timestep: longest RK4 step [s] (steps are aligned with the LSPB switches).
        pd: optional (Kp, Kd) of a PD loop on the motor angles around the reference, sampled at each
            step start and held over the step like the feed-forward.
        torque_params: the robot the feed torques are computed for (default ``params``); a different
            mass (say a 10 g heavier payload) shows how the replay exposes a model error.
        schedule: a :func:`step_schedule` of the same trajectory and timestep to reuse (it does not
            depend on the mass model).
        feed: the step-mean feed torques (S, 3) [N·m] of this schedule and mass model to reuse (a
            previous replay's ``feed_torque``); ``torque_params`` is then ignored.

    Raises:
        InvalidParametersError: bad timestep or gains, a schedule of another timestep, or a feed of
            another shape.
        DeltaPinError: the simulation produced non-finite states.
    """
    check_mass_model(mass_model)
    if not (math.isfinite(as_real(timestep, "timestep", "s")) and timestep > 0.0):
        raise InvalidParametersError(f"timestep must be > 0 s, got {timestep}", "timestep", timestep)
    if pd is not None:
        gains = as_float_array(pd, "pd")
        if gains.shape != (2,) or not all(math.isfinite(g) and g >= 0.0 for g in gains):
            raise InvalidParametersError(f"PD gains (Kp, Kd) must be two finite numbers ≥ 0, got {pd!r}", "pd", pd)
        pd = (float(gains[0]), float(gains[1]))
    sched = step_schedule(params, trajectory, timestep) if schedule is None else schedule
    if sched.h.max() > timestep * (1.0 + 1e-9):
        raise InvalidParametersError(
            f"the schedule's steps ({sched.h.max():.6g} s) exceed the timestep {timestep} s", "schedule", sched.h.max())
    if abs(sched.t[-1] - trajectory.profile.duration) > 1e-12 * max(1.0, trajectory.profile.duration):
        raise InvalidParametersError(
            f"the schedule ends at {sched.t[-1]:.9g} s, the trajectory at {trajectory.profile.duration:.9g} s: "
            "a schedule of another trajectory", "schedule", sched.t[-1])
    if feed is None:
        feed_params = params if torque_params is None else torque_params
        feed = feed_torques(feed_params, sched.nodes.joints, mass_model)
        feed = feed.reshape(sched.steps, len(GAUSS_NODES), 3).mean(axis=1)
    else:
        feed = as_float_array(feed, "feed")
        if feed.shape != (sched.steps, 3) or not np.all(np.isfinite(feed)):
            raise InvalidParametersError(f"feed must have shape ({sched.steps}, 3) for this schedule and be finite, "
                                         f"got {feed.shape}", "feed", feed.shape)

    eng = MujocoDelta(params, mass_model, timestep=timestep)
    mj, m = eng._mj, eng.model
    q_ref, v_ref, _ = eng.to_generalized(sched.reference.joints)
    if hasattr(mj.mjtDisableBit, "mjDSBL_AUTORESET"):  # a diverging run must fail, not restart from qpos0
        m.opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_AUTORESET)
    eng.set_state(q_ref[0], v_ref[0])
    controls = np.zeros((sched.steps, m.nu))
    controls[:, eng.actuators] = feed
    with captured_warnings(mj) as warnings:
        if pd is None:
            qpos, pd_torque = step_open_loop(eng, sched, controls), np.zeros((sched.steps, 3))
        else:
            qpos, pd_torque = _step_with_pd(eng, sched, controls, q_ref, v_ref, pd)
    # Every MuJoCo warning here means a bad control or an unstable simulation (it then zeroes the
    # control or the state and carries on): the replay has failed, whatever it ended at.
    if warnings or not np.all(np.isfinite(qpos)):
        detail = warnings[0] if warnings else (
            f"non-finite state at t = {sched.t[int(np.argmax(~np.all(np.isfinite(qpos), axis=1)))]:.6g} s")
        raise DeltaPinError(f"MuJoCo replay diverged ({mass_model} model): {detail}")
    p = qpos[:, eng.platform_q]
    gaps = closure_gaps(params, qpos[:, eng.leg_q], p)
    violation = np.max(np.linalg.norm(gaps, axis=2), axis=1)
    p_ref = sched.reference.p
    error = np.linalg.norm(p - p_ref, axis=1)
    return MujocoReplay(t=sched.t, p=p, p_ref=p_ref, theta=qpos[:, eng.leg_q[:, 0]], theta_ref=sched.reference.theta,
                        error=error, constraint_violation=violation, end_error=float(error[-1]),
                        max_error=float(error.max()), feed_torque=feed, pd_torque=pd_torque,
                        max_pd_torque=float(np.max(np.abs(pd_torque))), pd_gains=pd, timestep=timestep,
                        steps=sched.steps)


def _phase_runs(sched: StepSchedule) -> list[tuple[int, int]]:
    """(first, end) step indices of each run of equal steps (one per LSPB phase)."""
    bounds = np.flatnonzero(np.diff(sched.phase)) + 1
    return list(zip(np.concatenate([[0], bounds]).tolist(), np.concatenate([bounds, [sched.steps]]).tolist()))


def step_open_loop(eng: MujocoDelta, sched: StepSchedule, controls: np.ndarray) -> np.ndarray:
    """Step ``eng`` from its current state through ``sched`` with known controls (S, nu).

    ``mujoco.rollout`` phase by phase (each phase one MuJoCo time step). Returns qpos (S + 1, nq) at
    the step boundaries; ``eng.data`` is left in the final state.
    """
    from mujoco import rollout

    mj, m, d = eng._mj, eng.model, eng.data
    spec = mj.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mj.mj_stateSize(m, spec))
    qpos = np.empty((sched.steps + 1, m.nq))
    qpos[0] = d.qpos
    for lo, hi in _phase_runs(sched):
        m.opt.timestep = float(sched.h[lo])
        mj.mj_getState(m, d, state, spec)
        # rollout steps ``d`` itself and leaves it in the final state, so its warm start (not part
        # of the physics state) carries into the next phase exactly as a plain mj_step loop does.
        states, _ = rollout.rollout(m, d, state, controls[None, lo:hi], initial_warmstart=d.qacc_warmstart.copy())
        qpos[lo + 1:hi + 1] = states[0, :, 1:1 + m.nq]  # the state vector starts with time, then qpos
    return qpos


def _step_with_pd(eng: MujocoDelta, sched: StepSchedule, controls: np.ndarray, q_ref: np.ndarray,
                  v_ref: np.ndarray, gains: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """qpos (S + 1, nq) and the PD torques (S, 3) of a replay with a PD loop on the motor angles."""
    mj, m, d = eng._mj, eng.model, eng.data
    kp, kd = gains
    motor_q, motor_v, act = eng.leg_q[:, 0], eng.actuated_v, eng.actuators
    q_motor, v_motor = q_ref[:, motor_q], v_ref[:, motor_v]  # the references at the step starts
    qpos = np.empty((sched.steps + 1, m.nq))
    qpos[0] = d.qpos
    pd_torque = np.empty((sched.steps, 3))
    ctrl, q, v, step = d.ctrl, d.qpos, d.qvel, mj.mj_step
    for lo, hi in _phase_runs(sched):
        m.opt.timestep = float(sched.h[lo])
        for k in range(lo, hi):
            fb = kp * (q_motor[k] - q[motor_q]) + kd * (v_motor[k] - v[motor_v])
            pd_torque[k] = fb
            ctrl[:] = controls[k]
            ctrl[act] += fb
            step(m, d)
            qpos[k + 1] = q
    return qpos, pd_torque
