"""The generic closed-loop inverse dynamics on mechanisms that are not the delta.

Tolerances (check — tolerance: reason):

* UR5 without constraints vs rnea — 1e-12 of peak: the same rnea through an identity null space;
  rounding only.
* batched vs per-sample rnea — bit for bit: the same C++ rnea per sample.
* four-bar vs its hand solution — 1e-10 relative: two exact solutions, the hand one through two
  2 × 2 solves and a power ratio.
* closure after Newton, J_c·v, J_c·a + J̇_c·v — 1e-13 (m, rad, their rates): Newton converges
  quadratically to rounding (observed ≤ 1e-15; link lengths ≤ 0.4 m).
* constraintDynamics round trip — 1e-9 relative: forward and inverse dynamics are independent solves
  of well-conditioned systems (measured condition numbers: open-chain M ≤ 1.3e3 for the 7R, ≤ 9 for
  the five-bar; J_c's nonzero part ≤ 24; Nᵀ·Sᵀ ≤ 2.5); observed 6e-15 (five-bar) and 3e-14 (7R).
* power: vᵀ·rnea = τᵀ·θ̇ — 1e-12 relative: constraint forces do no work (J_c·v = 0 to 1e-15);
  observed 3e-16 (five-bar), 2e-14 (7R).
* power: d(T + V)/dt = τᵀ·θ̇ — 1e-8 relative: central difference, h = 1e-5 s: O(h²) truncation
  (deterministic) observed 5e-10 (five-bar) and 3e-9 (7R), rounding ε·E/h ≈ 1e-10 W.
"""

import importlib.metadata
import re
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

from delta_pin import InvalidParametersError, SingularConfigurationError
from delta_pin.dynamics.closed_loop import inverse_dynamics, open_chain_forces, solve_actuation


def ur5_model() -> pin.Model:
    files = [f for f in importlib.metadata.files("example-robot-data") if str(f).endswith("ur5_robot.urdf")]
    assert files, "example-robot-data ships ur5_robot.urdf"
    return pin.buildModelFromUrdf(str(files[0].locate()))


def test_serial_arm_without_constraints_equals_rnea():
    model = ur5_model()
    data = model.createData()
    rng = np.random.default_rng(3)
    q = np.array([pin.randomConfiguration(model) for _ in range(20)])
    v, a = rng.normal(size=(20, model.nv)), rng.normal(size=(20, model.nv))
    out = inverse_dynamics(model, data, pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData(),
                           np.arange(model.nv), q, v, a)
    expected = np.array([pin.rnea(model, data, q[k], v[k], a[k]) for k in range(20)])
    np.testing.assert_allclose(out.tau, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    assert out.constraint_forces.shape == (20, 0) and out.mobility == model.nv


def test_batched_rnea_is_bit_identical_to_the_per_sample_loop():
    """One rneaInParallel call runs the same C++ rnea per sample as a Python loop: equal bit for bit."""
    model = ur5_model()
    data = model.createData()
    rng = np.random.default_rng(5)
    q = np.array([pin.randomConfiguration(model) for _ in range(50)])
    v, a = rng.normal(size=(50, model.nv)), rng.normal(size=(50, model.nv))
    expected = np.array([pin.rnea(model, data, q[k], v[k], a[k]) for k in range(50)])
    for threads in (1, 2):
        assert np.array_equal(open_chain_forces(model, data, q, v, a, num_threads=threads), expected)


# ---------------------------------------------------------------------------- planar four-bar
L1, L2, L3, D = 0.2, 0.5, 0.4, 0.45  # crank, coupler, rocker, ground [m]
M3, R3, IC3, G = 1.5, 0.25, 0.01, 9.81  # rocker mass [kg], com distance [m], inertia about com [kg·m²], g


def four_bar():
    """Crank A (origin) → coupler B; rocker D at (D, 0); coupler tip pinned to the rocker tip (3-D point)."""
    model = pin.Model()
    ja = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "crank")
    jb = model.addJoint(ja, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([L1, 0, 0])), "coupler")
    jd = model.addJoint(0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([D, 0, 0])), "rocker")
    model.appendBodyToJoint(jd, pin.Inertia(M3, np.array([R3, 0, 0]), np.diag([IC3, IC3, IC3])), pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, -G, 0.0])
    cms = pin.StdVec_RigidConstraintModel()
    cms.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, jb,
                                        pin.SE3(np.eye(3), np.array([L2, 0, 0])), jd,
                                        pin.SE3(np.eye(3), np.array([L3, 0, 0])), pin.ReferenceFrame.LOCAL))
    cds = pin.StdVec_RigidConstraintData()
    cds.append(cms[0].createData())
    return model, model.createData(), cms, cds


def four_bar_by_hand(t1, w1, a1):
    """Position, velocity and acceleration analysis from the loop l1·e1 + l2·e2 = d + l3·e3, and τ."""
    b = L1 * np.array([np.cos(t1), np.sin(t1)])
    dvec = np.array([D, 0.0])
    gap = dvec - b
    dist = np.linalg.norm(gap)
    along = (L2**2 - L3**2 + dist**2) / (2 * dist)
    h = np.sqrt(L2**2 - along**2)
    normal = np.array([-gap[1], gap[0]]) / dist
    c = b + along * gap / dist + h * normal  # the assembly with the joint above the line B–D
    t2 = np.arctan2(*(c - b)[::-1])
    t3 = np.arctan2(*(c - dvec)[::-1])
    # velocities: l1 w1 i e1 + l2 w2 i e2 = l3 w3 i e3 (real and imaginary parts)
    perp = lambda t: np.array([-np.sin(t), np.cos(t)])  # noqa: E731
    par = lambda t: np.array([np.cos(t), np.sin(t)])  # noqa: E731
    mat = np.column_stack([L2 * perp(t2), -L3 * perp(t3)])
    w2, w3 = np.linalg.solve(mat, -L1 * w1 * perp(t1))
    rhs = -L1 * (a1 * perp(t1) - w1**2 * par(t1)) + L2 * w2**2 * par(t2) - L3 * w3**2 * par(t3)
    a2, a3 = np.linalg.solve(mat, rhs)
    # Only the rocker has mass: its generalized force, transmitted by power: τ·ω1 = Q3·ω3.
    q3 = (IC3 + M3 * R3**2) * a3 + M3 * G * R3 * np.cos(t3)
    tau = q3 * w3 / w1
    q = np.array([t1, t2 - t1, t3])
    return q, np.array([w1, w2 - w1, w3]), np.array([a1, a2 - a1, a3]), tau


@pytest.mark.parametrize("t1, w1, a1", [(0.3, 2.0, -5.0), (1.2, -1.5, 10.0), (2.5, 3.0, 0.0)])
def test_four_bar_matches_its_hand_solution(t1, w1, a1):
    model, data, cms, cds = four_bar()
    q, v, a, tau = four_bar_by_hand(t1, w1, a1)
    out = inverse_dynamics(model, data, cms, cds, [0], q, v, a)
    # the planar loop has one redundant constraint row (z): mobility is still 1
    assert out.mobility == 1
    assert out.tau[0, 0] == pytest.approx(tau, rel=1e-10, abs=1e-12)
    # λ really balances the equation of motion
    jc = pin.getConstraintsJacobian(model, data, cms, cds)
    b = pin.rnea(model, data, q, v, a)
    resid = b - jc.T @ out.constraint_forces[0]
    resid[0] -= out.tau[0, 0]
    assert np.max(np.abs(resid)) <= 1e-10 * max(1.0, np.abs(b).max())


def test_ill_posed_actuation_is_an_error():
    model, data, cms, cds = four_bar()
    q, v, a, _ = four_bar_by_hand(0.3, 2.0, -5.0)
    with pytest.raises(SingularConfigurationError, match=r"over-actuated: 2 actuated joints on a mechanism of "
                                                         r"mobility 1 .*not unique"):
        inverse_dynamics(model, data, cms, cds, [0, 2], q, v, a)  # two motors on a 1-DoF loop
    with pytest.raises(SingularConfigurationError, match=r"under-actuated: 0 actuated joints on a mechanism of "
                                                         r"mobility 1 .*no torques reproduce an arbitrary motion"):
        inverse_dynamics(model, data, cms, cds, [], q, v, a)


def test_actuator_that_cannot_move_the_mechanism_is_an_error():
    # J_c = [1, 0]: joint 0 is locked, so a motor on joint 0 cannot drive the free joint 1.
    jc = np.array([[[1.0, 0.0]]])
    with pytest.raises(SingularConfigurationError, match="actuation singularity"):
        solve_actuation(jc, np.array([[1.0, 2.0]]), [0])
    out = solve_actuation(jc, np.array([[1.0, 2.0]]), [1])
    np.testing.assert_allclose(out.tau, [[2.0]])
    np.testing.assert_allclose(out.constraint_forces, [[1.0]])


# ---------------------------------------------------------------------------- closed loops written with the API
def rod(mass: float, length: float, radius: float = 0.02) -> pin.Inertia:
    """A uniform rod along the body's x axis from its joint: every body has mass and a full inertia
    (constraintDynamics returns NaN with massless bodies)."""
    axial, transverse = 0.5 * mass * radius**2, mass * (3 * radius**2 + length**2) / 12
    return pin.Inertia(mass, np.array([length / 2, 0.0, 0.0]), np.diag([axial, transverse, transverse]))


@dataclass
class Mechanism:
    """A closed-loop model, its closures and the frames they pin together (for the drift term)."""

    model: pin.Model
    data: pin.Data
    cms: pin.StdVec_RigidConstraintModel
    cds: pin.StdVec_RigidConstraintData
    frames: list  # (frame on joint1, frame on joint2) per closure, at the closure's placements
    actuated: np.ndarray
    q_guess: np.ndarray  # near an assembly

    @property
    def passive(self) -> np.ndarray:
        return np.setdiff1d(np.arange(self.model.nv), self.actuated)


def _closures(model, specs):
    """RigidConstraintModels (LOCAL) from (type, joint1, placement1, joint2, placement2), with frames at both ends."""
    cms, cds, frames = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData(), []
    for i, (kind, j1, m1, j2, m2) in enumerate(specs):
        cm = pin.RigidConstraintModel(kind, model, j1, m1, j2, m2, pin.ReferenceFrame.LOCAL)
        cms.append(cm)
        frames.append(tuple(model.addFrame(pin.Frame(f"closure{i}_{end}", j, m, pin.FrameType.OP_FRAME))
                            for end, j, m in (("a", j1, m1), ("b", j2, m2))))
    for cm in cms:
        cds.append(cm.createData())
    return cms, cds, frames


def five_bar() -> Mechanism:
    """Planar five-bar in the xy plane (gravity −y): motors at A1 = 0 and A2 = (0.25, 0, 0), proximal links
    0.3 m, distal links 0.35 m whose tips are pinned by a 3-D point closure (its z row is redundant)."""
    base, prox, dist = 0.25, 0.3, 0.35
    model = pin.Model()
    model.gravity.linear = np.array([0.0, -9.81, 0.0])
    a1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a1")
    b1 = model.addJoint(a1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([prox, 0, 0])), "b1")
    a2 = model.addJoint(0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([base, 0, 0])), "a2")
    b2 = model.addJoint(a2, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([prox, 0, 0])), "b2")
    for joint, mass, length in ((a1, 1.2, prox), (b1, 0.8, dist), (a2, 1.0, prox), (b2, 0.7, dist)):
        model.appendBodyToJoint(joint, rod(mass, length), pin.SE3.Identity())
    tip = pin.SE3(np.eye(3), np.array([dist, 0, 0]))
    cms, cds, frames = _closures(model, [(pin.ContactType.CONTACT_3D, b1, tip, b2, tip)])
    return Mechanism(model, model.createData(), cms, cds, frames, np.array([0, 2]), np.array([2.0, -2.0, 1.1, 2.0]))


def seven_r_loop(seed: int = 7) -> Mechanism:
    """A spatial single loop of seven revolutes (random skew axes, ~0.25 m links) whose last link is welded
    to the ground by a 6-D closure: generically 7 − 6 = 1 degree of freedom, one motor on the first joint.

    The ground frame is the last link's placement at a random configuration, so the loop assembles there.
    """
    rng = np.random.default_rng(seed)
    model = pin.Model()
    joint = 0
    for i in range(7):
        placement = pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-1.2, 1.2, 3)),
                            rng.uniform(-0.1, 0.1, 3) + np.array([0.25 if i else 0.0, 0.0, 0.0]))
        joint = model.addJoint(joint, pin.JointModelRZ(), placement, f"j{i}")
        mass, com = rng.uniform(0.5, 1.5), rng.uniform(-0.05, 0.05, 3) + np.array([0.1, 0, 0])  # draws in order
        model.appendBodyToJoint(joint, pin.Inertia(mass, com, np.diag(rng.uniform(0.005, 0.02, 3))), pin.SE3.Identity())
    tip = pin.SE3(np.eye(3), np.array([0.2, 0.0, 0.0]))
    q0 = rng.uniform(-1.0, 1.0, 7)
    data = model.createData()
    pin.forwardKinematics(model, data, q0)
    ground = data.oMi[joint] * tip
    cms, cds, frames = _closures(model, [(pin.ContactType.CONTACT_6D, joint, tip, 0, ground)])
    return Mechanism(model, model.createData(), cms, cds, frames, np.array([0]), q0)


MECHANISMS = {"five-bar": five_bar, "7R loop": seven_r_loop}


def closure_error(mech: Mechanism, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closure residual r (rows like J_c's: LOCAL frame of each closure's first frame) and J_c = ∂r/∂q at q."""
    m, d = mech.model, mech.data
    pin.computeJointJacobians(m, d, q)
    rows = []
    for cm, cd in zip(mech.cms, mech.cds, strict=True):
        cm.calc(m, d, cd)
        if cm.type == pin.ContactType.CONTACT_3D:
            rows.append(cd.oMc1.rotation.T @ (cd.oMc1.translation - cd.oMc2.translation))
        else:  # 6-D: the twist taking frame 1 to frame 2 is minus the first-order error J_c·δq
            rows.append(-pin.log6(cd.c1Mc2).vector)
    return np.concatenate(rows), pin.getConstraintsJacobian(m, d, mech.cms, mech.cds)


def velocity_drift(mech: Mechanism, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """J̇_c·v: the closures' relative classical acceleration at zero joint acceleration (LOCAL rows).

    Classical, not spatial: the spatial acceleration of a point is not the second derivative of its position.
    """
    m, d = mech.model, mech.data
    pin.forwardKinematics(m, d, q, v, np.zeros(m.nv))
    pin.updateFramePlacements(m, d)
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rows = []
    for cm, (f1, f2) in zip(mech.cms, mech.frames, strict=True):
        rel = pin.getFrameClassicalAcceleration(m, d, f1, world) - pin.getFrameClassicalAcceleration(m, d, f2, world)
        rot_t = d.oMf[f1].rotation.T
        rows.append(rot_t @ rel.linear if cm.type == pin.ContactType.CONTACT_3D
                    else np.concatenate([rot_t @ rel.linear, rot_t @ rel.angular]))
    return np.concatenate(rows)


def consistent_state(mech: Mechanism, q_guess, theta, theta_dot, theta_ddot):
    """q, v, a with the actuated joints at θ, θ̇, θ̈: q by Newton on the closure residual over the passive
    joints, v in ker J_c, a with J_c·a + J̇_c·v = 0 (least squares: the five-bar's J_c has a redundant row)."""
    act, pas = mech.actuated, mech.passive
    q = np.array(q_guess, dtype=float)
    q[act] = theta
    for _ in range(30):
        r, jc = closure_error(mech, q)
        if np.max(np.abs(r)) <= 1e-15:
            break
        q[pas] -= np.linalg.lstsq(jc[:, pas], r, rcond=None)[0]
    r, jc = closure_error(mech, q)
    v, a = np.zeros(mech.model.nv), np.zeros(mech.model.nv)
    v[act], a[act] = theta_dot, theta_ddot
    v[pas] = -np.linalg.lstsq(jc[:, pas], jc[:, act] @ v[act], rcond=None)[0]
    drift = velocity_drift(mech, q, v)
    a[pas] = -np.linalg.lstsq(jc[:, pas], jc[:, act] @ a[act] + drift, rcond=None)[0]
    # the state really is consistent (the checks below mean nothing otherwise)
    assert np.max(np.abs(r)) <= 1e-13
    assert np.max(np.abs(jc @ v)) <= 1e-13 and np.max(np.abs(jc @ a + drift)) <= 1e-13
    return q, v, a


def batch(mech: Mechanism):
    """Three consistent samples along the mechanism's motion, (3, nq), (3, nv), (3, nv), and θ̇ (3, n_act)."""
    qs, vs, as_, rates = [], [], [], []
    q = mech.q_guess
    home = mech.q_guess[mech.actuated]
    for k in range(3):
        theta = home + 0.1 * (k + 1) * np.linspace(1.0, -0.5, mech.actuated.size)
        theta_dot = np.linspace(1.5, -0.8, mech.actuated.size) * (1 + 0.2 * k)
        q, v, a = consistent_state(mech, q, theta, theta_dot, np.linspace(-3.0, 4.0, mech.actuated.size) - k)
        qs.append(q), vs.append(v), as_.append(a), rates.append(theta_dot)
    return np.array(qs), np.array(vs), np.array(as_), np.array(rates)


def solve(mech: Mechanism, actuated, q, v, a):
    return inverse_dynamics(mech.model, mech.data, mech.cms, mech.cds, actuated, q, v, a)


@pytest.mark.parametrize("name, rank", [("five-bar", 2), ("7R loop", 6)])
def test_mobility_is_nv_minus_the_constraint_rank(name, rank):
    """Five-bar: 3 point-closure rows of rank 2 (planar), mobility 4 − 2 = 2; 7R: rank 6, mobility 1."""
    mech = MECHANISMS[name]()
    q, v, a, _ = batch(mech)
    for qk in q:
        sv = np.linalg.svd(closure_error(mech, qk)[1], compute_uv=False)
        assert np.sum(sv > 1e-10 * sv[0]) == rank
        assert sv[rank - 1] > 1e-2 * sv[0]  # well away from a constraint singularity
    assert solve(mech, mech.actuated, q, v, a).mobility == mech.model.nv - rank == mech.actuated.size


@pytest.mark.parametrize("name", MECHANISMS)
def test_torques_reproduce_the_motion_in_forward_constraint_dynamics(name):
    mech = MECHANISMS[name]()
    q, v, a, _ = batch(mech)
    out = solve(mech, mech.actuated, q, v, a)
    m, d = mech.model, mech.data
    for cm in mech.cms:  # the state is exactly consistent: no stabilization, the plain rigid closure
        cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(0.0, 0.0))
    pin.initConstraintDynamics(m, d, mech.cms, mech.cds)
    # mu > 0: the five-bar's redundant row makes its KKT matrix singular (mu = 0 gives NaN); the proximal
    # iterations converge to the exact solution of the consistent system (in 3 iterations here).
    prox = pin.ProximalSettings(1e-14, 1e-10, 50)
    for k in range(q.shape[0]):
        tau = np.zeros(m.nv)
        tau[mech.actuated] = out.tau[k]
        ddq = pin.constraintDynamics(m, d, q[k], v[k], tau, mech.cms, mech.cds, prox)
        assert np.max(np.abs(ddq - a[k])) <= 1e-9 * np.max(np.abs(a[k]))


@pytest.mark.parametrize("name", MECHANISMS)
def test_power_balance(name):
    """τ·θ̇ = d/dt (kinetic + potential energy): the constraint forces do no work (vᵀJ_cᵀλ = 0)."""
    mech = MECHANISMS[name]()
    m, d = mech.model, mech.data
    q, v, a, theta_dot = batch(mech)
    tau = solve(mech, mech.actuated, q, v, a).tau
    power = np.einsum("ni,ni->n", tau, theta_dot)
    assert np.all(np.abs(power) > 0.1)  # the motors do work: a balance of zeros would prove nothing
    for k in range(q.shape[0]):
        assert v[k] @ pin.rnea(m, d, q[k], v[k], a[k]) == pytest.approx(power[k], rel=1e-12)
    # the energy rate by central differences along the motion θ(t) = θ + θ̇t + θ̈t²/2 (passive joints by closure)
    h = 1e-5
    act = mech.actuated
    for k in range(q.shape[0]):
        theta, theta_ddot = q[k, act], a[k, act]
        energy = []
        for sign in (1.0, -1.0):
            qs, vs, _ = consistent_state(mech, q[k], theta + sign * h * theta_dot[k] + 0.5 * h * h * theta_ddot,
                                         theta_dot[k] + sign * h * theta_ddot, theta_ddot)
            energy.append(pin.computeKineticEnergy(m, d, qs, vs) + pin.computePotentialEnergy(m, d, qs))
        assert (energy[0] - energy[1]) / (2 * h) == pytest.approx(power[k], rel=1e-8)


# ---------------------------------------------------------------------------- strict inputs
@pytest.mark.parametrize("bad, message", [
    ([0, -3], "index -3 is outside 0 ≤ i < nv = 4"),  # numpy would wrap −3 around to joint 1
    ([1.0, 2.7], "integer velocity indices, got [1.0, 2.7]"),  # numpy would truncate 2.7 to 2
    ([0.0, 2.0], "integer velocity indices, got [0.0, 2.0]"),
    ([0, 7], "index 7 is outside 0 ≤ i < nv = 4"),
    ([2, 2], "lists velocity index 2 more than once"),
    ([0, True], "integer velocity indices, got [0, True]"),
    (np.array([True, False, True, False]), "integer velocity indices, got [True, False, True, False]"),  # a mask
    ([[0, 2]], "1-D sequence of velocity indices, got [[0, 2]]"),
    (2, "1-D sequence of velocity indices, got 2"),
])
def test_malformed_actuated_joints_are_refused(bad, message):
    mech = five_bar()
    q, v, a, _ = batch(mech)
    with pytest.raises(InvalidParametersError, match=re.escape(message)) as err:
        solve(mech, bad, q, v, a)
    assert err.value.name == "actuated_v" and err.value.value is bad


def test_numpy_integer_indices_are_accepted():
    mech = five_bar()
    q, v, a, _ = batch(mech)
    expected = solve(mech, [0, 2], q, v, a).tau
    for indices in (np.array([0, 2], dtype=np.int32), np.array([0, 2], dtype=np.uint8), [np.int64(0), np.int16(2)]):
        assert np.array_equal(solve(mech, indices, q, v, a).tau, expected)


def test_malformed_states_are_refused():
    mech = five_bar()
    q, v, a, _ = batch(mech)
    cases = [
        ((q[:, :3], v, a), "q must have shape (4,) or (N, 4) (nq = 4), got (3, 3)"),
        ((q, v[:2], a), "q, v, a must have the same number of samples, got 3, 2, 3"),
        ((q[None], v, a), "q must have shape (4,) or (N, 4) (nq = 4), got (1, 3, 4)"),
        ((q[:0], v[:0], a[:0]), "q has no samples"),
        ((q, v, np.where(np.arange(3)[:, None] == 1, np.nan, a)), "a has a non-finite value at sample 1"),
        ((q, np.full_like(v, "x", dtype=object), a), "v must be a numeric array"),
    ]
    for (qq, vv, aa), message in cases:
        with pytest.raises(InvalidParametersError, match=re.escape(message)):
            solve(mech, mech.actuated, qq, vv, aa)


def test_configuration_and_velocity_widths_are_nq_and_nv():
    """A spherical joint has nq = 4 (quaternion) but nv = 3: each array is checked against its own width."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(joint, rod(1.0, 0.3), pin.SE3.Identity())
    data = model.createData()
    none_m, none_d = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
    q, v = pin.neutral(model), np.array([0.1, -0.2, 0.3])
    out = inverse_dynamics(model, data, none_m, none_d, [0, 1, 2], q, v, v)
    np.testing.assert_array_equal(out.tau[0], pin.rnea(model, data, q, v, v))
    with pytest.raises(InvalidParametersError, match=re.escape("v must have shape (3,) or (N, 3) (nv = 3), got (4,)")):
        inverse_dynamics(model, data, none_m, none_d, [0, 1, 2], q, q, v)


@pytest.mark.parametrize("name, actuated, message", [
    ("five-bar", [0, 1, 2], "over-actuated: 3 actuated joints on a mechanism of mobility 2 "),
    ("five-bar", [0], "under-actuated: 1 actuated joint on a mechanism of mobility 2 "),
    ("7R loop", [0, 3], "over-actuated: 2 actuated joints on a mechanism of mobility 1 "),
    ("7R loop", [], "under-actuated: 0 actuated joints on a mechanism of mobility 1 "),
])
def test_over_and_under_actuation_are_told_apart(name, actuated, message):
    mech = MECHANISMS[name]()
    q, v, a, _ = batch(mech)
    tail = "the torques are not unique" if message.startswith("over") else "no torques reproduce an arbitrary motion"
    with pytest.raises(SingularConfigurationError, match=re.escape(message) + ".*" + tail):
        solve(mech, actuated, q, v, a)


def nearly_locked(deltas) -> np.ndarray:
    """J_c = [1, 0, −δ] per sample: ker J_c = span{(0, 1, 0), (δ, 0, 1)}, so motors on joints 0 and 1 give
    Nᵀ·Sᵀ with singular values 1 and δ/√(1 + δ²): condition number ≈ 1/δ."""
    return np.array([[[1.0, 0.0, -d]] for d in deltas])


def test_a_batch_singular_everywhere_names_its_first_sample():
    deltas = [1e-11, 1e-12, 1e-13]  # all beyond cond_max = 1e6 (the package's COND_MAX), the worst last
    with pytest.raises(SingularConfigurationError, match="actuation singularity at sample 0:") as err:
        solve_actuation(nearly_locked(deltas), np.ones((3, 3)), [0, 1])
    assert err.value.index == 0 and err.value.value == pytest.approx(1e11, rel=1e-3)
    with pytest.raises(SingularConfigurationError, match="actuation singularity at sample 1:"):
        solve_actuation(nearly_locked([1.0, 1e-12, 1e-13]), np.ones((3, 3)), [0, 1])
    out = solve_actuation(nearly_locked([1.0, 0.5, 1e-3]), np.ones((3, 3)), [0, 1])  # within cond_max: solved
    assert np.all(np.isfinite(out.tau))
    with pytest.raises(SingularConfigurationError, match=r"condition number 1e\+07 exceeds 1e\+06"):
        solve_actuation(nearly_locked([1e-7]), np.ones((1, 3)), [0, 1])  # κ ≈ 1/δ: beyond the default
    solve_actuation(nearly_locked([1e-7]), np.ones((1, 3)), [0, 1], cond_max=1e8)  # a caller's own limit


def test_a_nearly_rank_deficient_constraint_jacobian_is_refused():
    """Singular values of J_c between rank_tol·σ_max (rounding: a redundant row) and σ_max/cond_max: the rank
    is full, but the null space it gives is not determined to working precision; refused, naming κ."""
    def jc(eps):  # two constraint rows on three joints, the second nearly a copy of the first
        return np.array([[[1.0, 0.0, 0.0], [1.0, eps, 0.0]]])

    out = solve_actuation(jc(1e-3), np.ones((1, 3)), [2])  # κ ≈ 2e3: solved
    assert out.mobility == 1 and np.all(np.isfinite(out.tau))
    with pytest.raises(SingularConfigurationError, match=r"nearly rank-deficient at sample 0: .*constraint "
                                                         r"singularity \(condition number of its 2 nonzero singular "
                                                         r"values 2e\+08 ≥ 1e\+06\)") as info:
        solve_actuation(jc(1e-8), np.ones((1, 3)), [2])
    assert info.value.value == pytest.approx(2e8, rel=1e-3)
    assert solve_actuation(jc(1e-12), np.ones((1, 3)), [1, 2]).mobility == 2  # below rank_tol: a redundant row


def test_a_constraint_rank_drop_names_the_first_dropped_sample():
    jc = np.array([[[0.0, 0.0]], [[1.0, 0.0]], [[1.0, 0.0]]])  # the closure row vanishes at sample 0 only
    with pytest.raises(SingularConfigurationError, match="rank changes from 1 to 0 at sample 0"):
        solve_actuation(jc, np.ones((3, 2)), [1])
