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

**Forward replay** (:func:`replay`). Pinocchio's torques drive MuJoCo's motors, RK4 at ``timestep``
from the exact initial state, for any :class:`~delta_pin.motion.Motion` (a line, a cycle, …). Steps are
aligned with every switch time of the motion (:mod:`delta_pin.sim.mujoco_loop`); a ``motor``
actuator holds its control over a step, so each step's feed-forward is the *mean* of the motion's
torque over the step (two-point Gauss–Legendre, exact to O(h⁴)), which gives the velocity change of
each step the right impulse even where the acceleration jumps. The torques come from Pinocchio's
RNEA at every node, each for its segment's robot (:func:`~delta_pin.dynamics.dispatch.sampled_torques`),
never from interpolating a coarse grid, and each segment is stepped on the MuJoCo model of its robot
(a cycle's payload rides on the platform body from pick to place only; the state and the solver's
warm start carry across). A controller object (:mod:`delta_pin.sim.controllers`) turns the
feed-forward into the motor commands: open loop by default, ``pd=(Kp, Kd)`` for a PD loop on the
motor angles around it, or any ``controller=``.

The replay departs from exact forward dynamics by O(dt²): the held command (its step mean is right,
its position effect is off by ~dt²/12 of the torque change) and the soft closures (time constant
clamped at 2·dt). A well-conditioned motion hardly notices (thesis trajectories 1–7 end within
6e-7 m at 1e-4 s); an open-loop unstable one amplifies it (trajectory 8 ends 3e-5–8e-5 m off at
1e-4 s, 2e-6–5e-6 m at 2.5e-5 s). ``pd=(Kp, Kd)`` closes the loop.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from types import ModuleType
from typing import Literal

import numpy as np

from ..description import check_mass_model
from ..errors import DeltaPinError, InvalidParametersError, MissingDependencyError, as_float_array, as_real
from ..export.mjcf import DEFAULT_TIMESTEP, LEG_JOINTS, LEGS, PLATFORM_JOINTS, mjcf_text
from ..kinematics import JointMotion, closure_gaps
from ..motion import Motion, check_motion, segment_robots
from ..params import DeltaParams
from ..straight_line import Trajectory
from .controllers import DEFAULT_PD_GAINS, Controller, FeedForward, PDController, check_gains
from .mujoco_loop import GAUSS_NODES, StepSchedule, simulate, step_schedule
from .replay import Tracking

__all__ = [
    "DEFAULT_PD_GAINS",
    "GAUSS_NODES",
    "MIN_MUJOCO",
    "MujocoDelta",
    "MujocoInverse",
    "MujocoReplay",
    "StepSchedule",
    "captured_warnings",
    "feed_torques",
    "inverse_agreement",
    "inverse_torques",
    "replay",
    "require_mujoco",
    "soft_inverse",
    "step_schedule",
]

MIN_MUJOCO = (3, 2)
"""Oldest MuJoCo release with site-based ``connect`` and the API used here."""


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
def captured_warnings(mujoco: ModuleType) -> Iterator[list[str]]:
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
        mujoco: the ``mujoco`` module (so code using an engine needs no import of its own).
        model, data: ``mujoco.MjModel`` / ``MjData``.
        platform_body: the platform body's id (its mass is the platform's plus the payload's).
        leg_q, leg_v: (3, 3) qpos / dof addresses of the leg joints, (leg, joint) as in ``LEG_JOINTS``.
        platform_q, platform_v: (3,) addresses of the platform slides x, y, z.
        actuated_v: (3,) dof addresses of the motors; actuators: (3,) their actuator ids, motor order.
        site_a, site_b: (3,) ids of the sites ``leg<i>_loop_a`` (forearm tips) and ``leg<i>_loop_b``.
    """

    def __init__(self, params: DeltaParams | None = None, mass_model: str = "lumped", *,
                 timestep: float = DEFAULT_TIMESTEP):
        mujoco = require_mujoco()
        self.mujoco = mujoco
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
        self.platform_body = int(m.body("platform").id)
        self._jac = (np.zeros((3, m.nv)), np.zeros((3, m.nv)))

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    def to_generalized(self, motion: JointMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """qpos, qvel, qacc in MuJoCo's order for a :class:`JointMotion`, each (N, nq)."""
        out: list[np.ndarray] = []
        for leg, plat, idx_leg, idx_plat, size in ((motion.q, motion.p, self.leg_q, self.platform_q, self.model.nq),
                                                   (motion.qd, motion.v, self.leg_v, self.platform_v, self.nv),
                                                   (motion.qdd, motion.a, self.leg_v, self.platform_v, self.nv)):
            x = np.empty((len(motion), size))
            x[:, idx_leg] = leg
            x[:, idx_plat] = plat
            out.append(x)
        qpos, qvel, qacc = out
        return qpos, qvel, qacc

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray | None = None) -> None:
        """Load a state and run the position and velocity stages (``mj_forward``)."""
        self.data.qpos[:] = qpos
        self.data.qvel[:] = 0.0 if qvel is None else qvel
        self.mujoco.mj_forward(self.model, self.data)

    def equality_residual(self) -> np.ndarray:
        """``loop_a − loop_b`` site positions [m] of the current state, world axes, (9,) (legs in order)."""
        x = self.data.site_xpos
        return (x[self.site_a] - x[self.site_b]).reshape(-1)

    def equality_jacobian(self) -> np.ndarray:
        """J_eq (9, nv): ∂(loop_a − loop_b)/∂q̇ from ``mj_jacSite`` at the current (computed) positions."""
        jac = np.empty((9, self.nv))
        ja, jb = self._jac
        for leg, (sa, sb) in enumerate(zip(self.site_a, self.site_b, strict=True)):
            self.mujoco.mj_jacSite(self.model, self.data, ja, None, int(sa))
            self.mujoco.mj_jacSite(self.model, self.data, jb, None, int(sb))
            jac[3 * leg:3 * leg + 3] = ja - jb
        return jac

    def mass_matrix(self) -> np.ndarray:
        """The open-chain joint-space mass matrix (nv, nv) [SI] at the current state (armature included)."""
        out = np.zeros((self.nv, self.nv))
        try:  # MuJoCo 4 takes the data; 3.x took the packed matrix data.qM
            self.mujoco.mj_fullM(self.model, self.data, out)
        except TypeError:
            self.mujoco.mj_fullM(self.model, out, self.data.qM)
        return out

    def disabled(self, *flags: str) -> _Disabled:
        """Context manager: the given ``mjtDisableBit`` names (e.g. ``"EQUALITY"``) disabled inside it."""
        return _Disabled(self, flags)


class _Disabled:
    """The context manager of :meth:`MujocoDelta.disabled`: sets the flags' bits on entry, restores on exit."""

    def __init__(self, engine: MujocoDelta, flags: Iterable[str]):
        self.opt = engine.model.opt
        self.bits = 0
        for name in flags:
            self.bits |= int(getattr(engine.mujoco.mjtDisableBit, f"mjDSBL_{name}"))

    def __enter__(self) -> _Disabled:
        self.saved = int(self.opt.disableflags)
        self.opt.disableflags = self.saved | self.bits
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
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
    mj, m, d = eng.mujoco, eng.model, eng.data
    q, v, a = eng.to_generalized(motion)
    n = len(motion)
    qfrc = np.empty((n, eng.nv))
    jac = np.empty((n, 9, eng.nv))
    sites = np.concatenate([eng.site_a, eng.site_b])
    xpos = np.empty((n, 6, 3))
    # MuJoCo's inverse gives the viscous friction (joint damping, a passive force) itself; its dry friction
    # is a soft constraint whose inverse, like the closures', infers the force from an acceleration residual
    # (zero at a consistent state), so it is disabled here and c·sign θ̇ added in closed form below.
    with eng.disabled("EQUALITY", "CONTACT", "FRICTIONLOSS"):
        for k in range(n):
            d.qpos[:], d.qvel[:], d.qacc[:] = q[k], v[k], a[k]
            mj.mj_inverse(m, d)  # positions, com, Jacobian prerequisites and qfrc_inverse
            qfrc[k] = d.qfrc_inverse
            jac[k] = eng.equality_jacobian()
            xpos[k] = d.site_xpos[sites]
    viol = np.max(np.abs(xpos[:, :3] - xpos[:, 3:]), axis=(1, 2))
    vel = np.max(np.abs(np.einsum("nij,nj->ni", jac, v)), axis=1)
    forces = solve_actuation(jac, qfrc, eng.actuated_v)
    coulomb = np.asarray(eng.params.coulomb_friction)
    tau = forces.tau + coulomb * np.sign(v[:, eng.actuated_v]) if np.any(coulomb) else forces.tau
    # solve_actuation's λ multiplies J_eqᵀ on the left-hand side, i.e. it is the force the closure
    # applies to the forearm tip (and −λ to the platform), in world axes.
    return MujocoInverse(tau=tau, constraint_forces=forces.constraint_forces, qfrc_inverse=qfrc,
                         equality_violation=viol, equality_velocity=vel)


def soft_inverse(engine: MujocoDelta, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
    """MuJoCo's ``qfrc_inverse`` (nv,) with the equality constraints *enabled* (the soft model's answer).

    Not actuator torques (see the module docstring): the soft constraint force is computed from the
    state and ``solref``/``solimp``, and the rest is attributed to every DoF, passive ones included.
    """
    mj, d = engine.mujoco, engine.data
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
    if not isinstance(trajectory, Trajectory):
        raise InvalidParametersError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}",
                                     "trajectory", trajectory)
    if reference is None:
        from ..dynamics.dispatch import torques

        reference = torques(params, trajectory.joints, "pinocchio", mass_model)
    reference = as_float_array(reference, "reference")
    if reference.shape != (len(trajectory), 3) or not np.all(np.isfinite(reference)):
        raise InvalidParametersError(f"reference must be finite torques ({len(trajectory)}, 3) [N·m], got shape "
                                     f"{reference.shape}{'' if np.all(np.isfinite(reference)) else ' with NaN/inf'}",
                                     "reference", reference.shape)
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
class MujocoReplay(Tracking):
    """Result of :func:`replay`: the :class:`~delta_pin.sim.replay.Tracking` fields (the constraint
    violation from MuJoCo's site positions), and

    Attributes:
        feed_torque: (S, 3) each step's feed-forward torque, the step mean of Pinocchio's [N·m].
        pd_torque: (S, 3) the feedback part of the applied torque per step [N·m] (the PD loop's own
            torque; zeros open loop); max_pd_torque its max |·|.
        pd_gains: (Kp [N·m/rad], Kd [N·m·s/rad]) of a PD loop, or None.
        timestep: the longest step [s].
        torque: (S, 3) the torque applied over each step [N·m].
        platform_mass: (S,) the plant's platform body mass over each step [kg] (platform + payload).
    """

    feed_torque: np.ndarray
    pd_torque: np.ndarray
    max_pd_torque: float
    pd_gains: tuple[float, float] | None
    timestep: float
    torque: np.ndarray
    platform_mass: np.ndarray


def replay(params: DeltaParams | None, motion: Motion, mass_model: str = "distributed", *,
           timestep: float = DEFAULT_TIMESTEP, pd: tuple[float, float] | None = None,
           controller: Controller | None = None, torque_params: DeltaParams | None = None,
           schedule: StepSchedule | None = None, feed: np.ndarray | None = None) -> MujocoReplay:
    """Drive MuJoCo's delta with Pinocchio's torques for a motion; RK4, exact initial state.

    Open loop the controls are known before the run, so MuJoCo steps them by itself
    (``mujoco.rollout``, one call per stretch, the solver's warm start carried across): the same
    ``mj_step`` sequence as a Python loop, bit for bit, without the interpreter between steps. A
    controller that measures the state (``pd``, most custom ones) runs in the Python loop.

    Args:
        params: the robot (checked to be every segment's), or None to take each segment's robot
            from the motion (the MJCF of each segment and its torques).
        motion: the planned motion (a :class:`~delta_pin.straight_line.Trajectory`, a cycle, …).
        mass_model: ``lumped``, ``distributed`` or ``adams`` (the same for the MJCF and the torques).
        timestep: longest RK4 step [s] (steps are aligned with the motion's switch times).
        pd: optional (Kp, Kd) of a PD loop on the motor angles around the reference, sampled at each
            step start and held over the step like the feed-forward (a :class:`PDController`).
        controller: a controller to run instead, e.g. one built on this replay's ``schedule`` and
            ``feed`` (not with ``pd``).
        torque_params: the robot the feed torques are computed for on every segment (default: each
            segment's own); a different mass (say a 10 g heavier payload) shows how the replay
            exposes a model error.
        schedule: a :func:`step_schedule` of the same motion and timestep to reuse (it does not
            depend on the mass model).
        feed: the step-mean feed torques (S, 3) [N·m] of this schedule and mass model to reuse (a
            previous replay's ``feed_torque``); ``torque_params`` is then ignored.

    Raises:
        InvalidParametersError: bad timestep or gains, ``pd`` with ``controller``, a schedule of
            another timestep or motion, a feed of another shape, ``params`` not the motion's robot.
        DeltaPinError: the simulation produced non-finite states.
    """
    check_mass_model(mass_model)
    motion = check_motion(motion)
    robots = segment_robots(motion, params)
    if not (math.isfinite(as_real(timestep, "timestep", "s")) and timestep > 0.0):
        raise InvalidParametersError(f"timestep must be > 0 s, got {timestep}", "timestep", timestep)
    if pd is not None:
        if controller is not None:
            raise InvalidParametersError("give either pd gains or a controller, not both", "pd", pd)
        pd = check_gains(pd)
    sched = _checked_schedule(motion, timestep, schedule)
    feed = _step_mean_feed(motion, sched, mass_model, torque_params) if feed is None else _checked_feed(feed, sched)
    feed_forward = FeedForward(sched.t[:-1], feed)
    if controller is None:
        controller = feed_forward if pd is None else PDController(
            feed_forward, sched.t[:-1], sched.reference.theta[:-1], sched.reference.theta_dot[:-1], pd)
    plants = _segment_plants(robots, mass_model, timestep)
    mj = plants[0].mujoco
    with captured_warnings(mj) as warnings:
        run = simulate(plants, sched, controller)
    qpos = run.qpos
    # Every MuJoCo warning here means a bad control or an unstable simulation (it then zeroes the
    # control or the state and carries on): the replay has failed, whatever it ended at.
    if warnings or not np.all(np.isfinite(qpos)):
        detail = warnings[0] if warnings else (
            f"non-finite state at t = {sched.t[int(np.argmax(~np.all(np.isfinite(qpos), axis=1)))]:.6g} s")
        raise DeltaPinError(f"MuJoCo replay diverged ({mass_model} model): {detail}")
    if isinstance(controller, PDController):
        pd_torque, gains = controller.feedback, controller.gains
    else:
        pd_torque, gains = run.torque - feed, None
    return _result(plants[0], robots[0], sched, qpos, feed, run.torque, pd_torque, gains, timestep,
                   np.array([float(plants[int(k)].model.body_mass[plants[0].platform_body]) for k in sched.segment]))


def _checked_schedule(motion: Motion, timestep: float, schedule: StepSchedule | None) -> StepSchedule:
    """The given schedule if it fits the motion and the time step, else a new one."""
    if schedule is None:
        return step_schedule(motion, timestep)
    if schedule.h.max() > timestep * (1.0 + 1e-9):
        raise InvalidParametersError(f"the schedule's steps ({schedule.h.max():.6g} s) exceed the timestep "
                                     f"{timestep} s", "schedule", schedule.h.max())
    duration = motion.duration
    if abs(schedule.t[-1] - duration) > 1e-12 * max(1.0, duration) or schedule.segment[-1] != len(motion.segments) - 1:
        raise InvalidParametersError(
            f"the schedule ends at {schedule.t[-1]:.9g} s, the motion at {duration:.9g} s: a schedule of another "
            "trajectory", "schedule", schedule.t[-1])
    return schedule


def _step_mean_feed(motion: Motion, sched: StepSchedule, mass_model: str,
                    torque_params: DeltaParams | None) -> np.ndarray:
    """Each step's mean (S, 3) [N·m] of Pinocchio's torques at its Gauss nodes, for each segment's robot
    (or ``torque_params`` on every segment)."""
    from ..dynamics.dispatch import sampled_torques

    if torque_params is None:
        tau = sampled_torques(motion, sched.nodes, "pinocchio", mass_model)
    else:
        tau = feed_torques(torque_params, sched.nodes.joints, mass_model)
    return tau.reshape(sched.steps, len(GAUSS_NODES), 3).mean(axis=1)


def _checked_feed(feed: object, sched: StepSchedule) -> np.ndarray:
    arr = as_float_array(feed, "feed")
    if arr.shape != (sched.steps, 3) or not np.all(np.isfinite(arr)):
        raise InvalidParametersError(f"feed must have shape ({sched.steps}, 3) for this schedule and be finite, "
                                     f"got {arr.shape}", "feed", arr.shape)
    return arr


def _segment_plants(robots: list[DeltaParams], mass_model: str, timestep: float) -> list[MujocoDelta]:
    """The MuJoCo model of each segment's robot (one per distinct robot), AUTORESET off."""
    built: dict[DeltaParams, MujocoDelta] = {}
    for robot in robots:
        if robot not in built:
            eng = MujocoDelta(robot, mass_model, timestep=timestep)
            mj = eng.mujoco
            if hasattr(mj.mjtDisableBit, "mjDSBL_AUTORESET"):  # a diverging run must fail, not restart from qpos0
                eng.model.opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_AUTORESET)
            built[robot] = eng
    return [built[robot] for robot in robots]


def _result(eng: MujocoDelta, robot: DeltaParams, sched: StepSchedule, qpos: np.ndarray, feed: np.ndarray,
            torque: np.ndarray, pd_torque: np.ndarray, gains: tuple[float, float] | None, timestep: float,
            platform_mass: np.ndarray) -> MujocoReplay:
    """The replay's tracking (positions, closure gaps from ``robot``'s geometry) and its torques."""
    p = qpos[:, eng.platform_q]
    gaps = closure_gaps(robot, qpos[:, eng.leg_q], p)
    violation = np.max(np.linalg.norm(gaps, axis=2), axis=1)
    p_ref = sched.reference.p
    error = np.linalg.norm(p - p_ref, axis=1)
    return MujocoReplay(t=sched.t, p=p, p_ref=p_ref, theta=qpos[:, eng.leg_q[:, 0]], theta_ref=sched.reference.theta,
                        error=error, constraint_violation=violation, end_error=float(error[-1]),
                        max_error=float(error.max()), feed_torque=feed, pd_torque=pd_torque,
                        max_pd_torque=float(np.max(np.abs(pd_torque))), pd_gains=gains, timestep=timestep,
                        steps=sched.steps, torque=torque, platform_mass=platform_mass)
