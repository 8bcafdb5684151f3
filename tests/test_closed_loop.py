"""The generic closed-loop inverse dynamics on mechanisms that are not the delta."""

import importlib.metadata

import numpy as np
import pinocchio as pin
import pytest

from delta_pin import SingularConfigurationError
from delta_pin.closed_loop import generalized_forces, inverse_dynamics, solve_actuation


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
        assert np.array_equal(generalized_forces(model, data, q, v, a, num_threads=threads), expected)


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
    with pytest.raises(SingularConfigurationError, match="ill-posed actuation"):
        inverse_dynamics(model, data, cms, cds, [0, 2], q, v, a)  # two motors on a 1-DoF loop
    with pytest.raises(SingularConfigurationError, match="ill-posed actuation"):
        inverse_dynamics(model, data, cms, cds, [], q, v, a)


def test_actuator_that_cannot_move_the_mechanism_is_an_error():
    # J_c = [1, 0]: joint 0 is locked, so a motor on joint 0 cannot drive the free joint 1.
    jc = np.array([[[1.0, 0.0]]])
    with pytest.raises(SingularConfigurationError, match="actuation singularity"):
        solve_actuation(jc, np.array([[1.0, 2.0]]), [0])
    out = solve_actuation(jc, np.array([[1.0, 2.0]]), [1])
    np.testing.assert_allclose(out.tau, [[2.0]])
    np.testing.assert_allclose(out.constraint_forces, [[1.0]])
