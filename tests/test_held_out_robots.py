"""Held-out robots: four rotary deltas that are not the thesis's, through the workspace, the kinematics, the
cycle planner and both descriptions, each with the limits derived from its geometry alone.

The robots (``helpers.HELD_OUT_ROBOTS``): IRB 360-1/1600-sized (L1 0.524, L2 1.244, RA 0.1637, RB 0.0439 m),
a desktop delta (L1 0.1 m), a large one (L1 1 m) and one with L2 < L1 (0.5 m / 0.4 m). Their motors are sized
for them from their holding torque (``helpers.sized_motor``), written to a motor file and read back.

Tolerances:

| check | tolerance | reason |
|---|---|---|
| FK ∘ IK, IK ∘ FK | 1e-12 · size m, 1e-11 rad | closed forms; σ_min/σ_max > 0.2 there bounds the amplification by 5 |
| cylinder against the reachable one | ≥ 50 % of its volume; size + 3 cells | the search is conservative by a cell |
| IRB 360 cylinder against ABB's Ø1600 mm | 5 % | the published working diameter; cells of 1/60 of 1.77 m |
| minimum-time cycle on the envelope | margin in [0, 1e-3] | it rides the envelope less a 1e-4 planning margin |
| closures of the URDF and MJCF models | 1e-12 · size m | the same closed-form angles through Pinocchio and MuJoCo |
| total masses | 1e-12 relative | sums of the same masses |
"""

from __future__ import annotations

import functools
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from helpers import HELD_OUT_ROBOTS, HeldOutRobot, sized_motor

from delta_pin import (
    InfeasibleError,
    MotorParams,
    SolverOptions,
    forward_kinematics,
    in_effective_workspace,
    inverse_kinematics,
    joint_motion,
    plan_cycle,
    urdf_text,
)
from delta_pin.analysis.inscribed import largest_cylinder
from delta_pin.analysis.volume import estimate_volume
from delta_pin.analysis.workspace import evaluate_grid
from delta_pin.derived_limits import DEXTERITY_MIN, ROBOT_LIMITS
from delta_pin.description import total_mass
from delta_pin.export.mjcf import mjcf_text
from delta_pin.pinocchio_model import DeltaModel
from delta_pin.sim.mujoco_engine import MujocoDelta

ROBOTS = {robot.name: robot for robot in HELD_OUT_ROBOTS}
OPTIONS = SolverOptions(n_points=120, n_energy=60)  # the design's grids: within 0.4 % of the fine ones


def by_name(test):
    return pytest.mark.parametrize("name", list(ROBOTS))(test)


@functools.cache
def workspace(name: str) -> dict:
    """The robot's default workspace (grid counts, volume, cylinder) and its reachable set's cylinder.

    The reachable set: the same grid, branch and motor range with the passive angles anywhere in (0, π), no
    singularity margin, and the box its own (derived from θ3 ∈ (0, π): the reach).
    """
    robot = ROBOTS[name]
    p = robot.params
    _, _, flags = evaluate_grid(p, workers=1)
    reach = p.replace(theta2_min=0.0, theta2_max=math.pi, theta3_min=0.0, theta3_max=math.pi, dexterity_min=0.0)
    return {"reachable": len(flags), "effective": int(np.count_nonzero(flags == 0)),
            "volume": estimate_volume(p, robot.cell_m, workers=1),
            "cylinder": largest_cylinder(p, robot.cell_m, workers=1),
            "reachable_volume": estimate_volume(reach, robot.cell_m, workers=1),
            "reachable_cylinder": largest_cylinder(reach, robot.cell_m, workers=1)}


# ---------------------------------------------------------------------------- the workspace
@by_name
def test_the_limits_are_derived_from_the_geometry(name):
    p = ROBOTS[name].params
    assert not p.is_thesis_geometry and set(p.limit_sources().values()) == {"derived"}
    assert (p.det_jx_min, p.det_jtheta_min, p.dexterity_min, p.z_max) == (0.0, 0.0, DEXTERITY_MIN, 0.0)
    assert set(ROBOT_LIMITS) <= set(p.workspace_limits())


@pytest.mark.slow
@by_name
def test_the_default_workspace_is_non_empty_and_its_cylinder_a_sensible_fraction(name):
    """Without touching a limit: most reachable grid points are effective, and the usable cylinder is most of
    the one the reachable set holds (the margins cost volume where the robot is near-singular, not its core)."""
    robot, w = ROBOTS[name], workspace(name)
    c, rc = w["cylinder"], w["reachable_cylinder"]
    assert w["effective"] >= 0.3 * w["reachable"] > 0
    assert 0.3 * w["reachable_volume"] <= w["volume"] <= w["reachable_volume"]
    assert 0.5 * rc.volume_m3 <= c.volume_m3
    assert c.diameter_m <= rc.diameter_m + 3 * robot.cell_m and c.height_m <= rc.height_m + 3 * robot.cell_m
    # the cylinder lies in the effective workspace: its axis, rim and caps, sampled independently
    phi = np.linspace(0.0, 2.0 * np.pi, 90, endpoint=False)
    z = np.linspace(c.z_min_m, c.z_max_m, 25)
    rim = np.column_stack([np.tile(c.radius_m * np.cos(phi), len(z)), np.tile(c.radius_m * np.sin(phi), len(z)),
                           np.repeat(z, len(phi))])
    axis = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    assert np.all(in_effective_workspace(robot.params, np.vstack([rim, axis])))


@pytest.mark.slow
def test_the_irb360_sized_robot_gets_abb_s_working_diameter():
    """The IRB 360-1/1600 works in a Ø1600 mm range (the "1600" of its name): the limits derived from the
    geometry alone (σ_min/σ_max > 0.2, the passive-angle limits) give the same diameter within 5 %."""
    assert workspace("irb360")["cylinder"].diameter_m == pytest.approx(1.6, rel=0.05)


# ---------------------------------------------------------------------------- kinematics
@by_name
def test_ik_and_fk_round_trips_in_the_effective_workspace(name):
    """Random points of the effective workspace: FK(IK(p)) = p, and IK(FK(θ)) = θ."""
    robot = ROBOTS[name]
    p = robot.params
    rng = np.random.default_rng(25)
    pts = rng.uniform([p.x_min, p.y_min, p.z_min], [p.x_max, p.y_max, p.z_max], size=(20000, 3))
    pts = pts[in_effective_workspace(p, pts)]
    assert len(pts) > 1000
    theta = inverse_kinematics(p, pts)
    np.testing.assert_allclose(forward_kinematics(p, theta), pts, rtol=0, atol=1e-12 * robot.size)
    np.testing.assert_allclose(inverse_kinematics(p, forward_kinematics(p, theta)), theta, rtol=0, atol=1e-11)


# ---------------------------------------------------------------------------- a cycle with a motor sized for it
def motor_file(robot: HeldOutRobot, tmp_path, **change) -> MotorParams:
    """The sized motor written as a motor file and read back (what ``delta-pin cycle --motor`` reads)."""
    path = tmp_path / f"{robot.name}_motor.toml"
    values = sized_motor(robot, **change).as_dict()
    path.write_text("[motor]\n" + "".join(f"{k} = {v!r}\n" if not isinstance(v, str) else f'{k} = "{v}"\n'
                                          for k, v in values.items()), encoding="utf-8")
    return MotorParams.from_toml(path)


@by_name
def test_a_cycle_is_planned_with_a_motor_sized_for_the_robot(name, tmp_path):
    """The minimum-time cycle rides the sized motor's envelope (it is used, never exceeded); at twice that time
    the motor runs the cycle continuously (RMS torque within its rating): sized for the robot."""
    robot = ROBOTS[name]
    motor = motor_file(robot, tmp_path)
    assert motor == sized_motor(robot)
    fastest = plan_cycle(robot.params, motor, robot.task(), options=OPTIONS)
    margin = fastest.metrics.envelope_margin
    assert 0.05 < fastest.cycle_time < 2.0 and fastest.cycle_time == fastest.minimum_time
    assert 0.0 <= margin.min() <= 1e-3 and np.all(margin >= 0.0)
    relaxed = plan_cycle(robot.params, motor, robot.task(), objective="energy", cycle_time=2 * fastest.cycle_time,
                         options=OPTIONS)
    assert relaxed.metrics.rms_ratio.max() < 1.0 < fastest.metrics.rms_ratio.max()


@by_name
def test_a_motor_too_weak_for_the_robot_is_refused(name, tmp_path):
    """Sized below the holding torque (0.9× it), the same motor cannot hold the platform: refused, named."""
    robot = ROBOTS[name]
    with pytest.raises(InfeasibleError, match="too weak to hold the platform"):
        plan_cycle(robot.params, motor_file(robot, tmp_path, headroom=0.9), robot.task(), options=OPTIONS)


# ---------------------------------------------------------------------------- the descriptions
def closed_configuration(robot: HeldOutRobot):
    """The joint motion at rest at the middle of the robot's axis interval (inside its effective workspace)."""
    z0, z1 = robot.axis_interval()
    return joint_motion(robot.params, [[0.0, 0.0, 0.5 * (z0 + z1)]])


@by_name
def test_the_urdf_loads_in_pinocchio_and_closes(name):
    """Pinocchio builds the open-chain model; its masses sum to the robot's, and at the closed-form angles
    every forearm tip frame sits on its platform socket."""
    robot = ROBOTS[name]
    p = robot.params
    text = urdf_text(p, "lumped")
    model = pin.buildModelFromXML(text)
    assert sum(model.inertias[i].mass for i in range(model.njoints)) == pytest.approx(p.total_mass, rel=1e-12)
    assert total_mass(text) == pytest.approx(p.total_mass, rel=1e-12)
    dm = DeltaModel(p, "lumped")
    q = dm.to_generalized(closed_configuration(robot))[0][0]
    pin.framesForwardKinematics(dm.model, dm.data, q)
    for i in (1, 2, 3):
        a, b = (dm.data.oMf[dm.model.getFrameId(f"leg{i}_loop_{end}")].translation for end in "ab")
        assert np.max(np.abs(a - b)) <= 1e-12 * robot.size


@by_name
def test_the_mjcf_loads_in_mujoco_and_closes(name):
    """MuJoCo loads the MJCF; its mass is the robot's, and at the closed-form angles the closure sites meet."""
    robot = ROBOTS[name]
    p = robot.params
    model = mujoco.MjModel.from_xml_string(mjcf_text(p, "lumped"))
    assert mujoco.mj_getTotalmass(model) == pytest.approx(p.total_mass, rel=1e-12)
    eng = MujocoDelta(p, "lumped")
    q, v, _ = (x[0] for x in eng.to_generalized(closed_configuration(robot)))
    eng.set_state(q, v)
    assert np.max(np.abs(eng.equality_residual())) <= 1e-12 * robot.size
