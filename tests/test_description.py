"""The xacro → URDF description: regeneration, loaders, masses, discovery, errors."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers import THESIS

from delta_pin import InvalidParametersError, actuated_joints, closure_pairs, urdf_text
from delta_pin.description import MASS_MODELS, URDF_FILES, total_mass, xacro_text

ROOT = Path(__file__).resolve().parent.parent

_PIN_AXES = {"RX": (1, 0, 0), "RY": (0, 1, 0), "RZ": (0, 0, 1), "PX": (1, 0, 0), "PY": (0, 1, 0), "PZ": (0, 0, 1)}


@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_committed_urdf_equals_fresh_regeneration(mass_model):
    committed = (ROOT / "urdf" / URDF_FILES[mass_model]).read_text(encoding="utf-8")
    assert committed == urdf_text(THESIS, mass_model), "run: python scripts/regenerate_urdf.py"


def test_packaged_xacro_is_the_repository_xacro():
    assert xacro_text() == (ROOT / "xacro" / "delta.urdf.xacro").read_text(encoding="utf-8")


@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_yourdfpy_and_pinocchio_agree(tmp_path, mass_model):
    text = urdf_text(THESIS, mass_model)
    path = tmp_path / "delta.urdf"
    path.write_text(text)
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    model = pin.buildModelFromUrdf(str(path))
    movable = {j.name: j for j in robot.robot.joints if j.type != "fixed"}
    pin_names = [model.names[i] for i in range(1, model.njoints)]
    assert sorted(movable) == sorted(pin_names)
    assert model.nq == model.nv == 12
    for jid in range(1, model.njoints):
        name = model.names[jid]
        ujoint = movable[name]
        kind = model.joints[jid].shortname().replace("JointModel", "")
        assert kind[0] == {"revolute": "R", "prismatic": "P"}[ujoint.type]
        np.testing.assert_array_equal(_PIN_AXES[kind], ujoint.axis)
        iq = model.idx_qs[jid]
        assert model.lowerPositionLimit[iq] == pytest.approx(ujoint.limit.lower, abs=1e-15)
        assert model.upperPositionLimit[iq] == pytest.approx(ujoint.limit.upper, abs=1e-15)


@pytest.mark.parametrize("mass_model", MASS_MODELS)
def test_total_mass_equals_the_parameters_sum(mass_model):
    params = THESIS.replace(payload=0.7, m_elbow=0.1)
    expected = 3 * params.m1 + 6 * params.m2 + 3 * params.m_elbow + params.mp + params.payload
    text = urdf_text(params, mass_model)
    assert total_mass(text) == pytest.approx(expected, rel=1e-14)
    model = pin.buildModelFromXML(text)
    assert sum(model.inertias[i].mass for i in range(model.njoints)) == pytest.approx(expected, rel=1e-14)


def test_lumped_masses_are_the_thesis_model():
    model = pin.buildModelFromXML(urdf_text(THESIS, "lumped"))
    arm = model.inertias[model.getJointId("leg1_motor")]
    # arm inertia about the shaft (m1/3 + 2 r m2)·L1² with the elbow mass riding on the arm
    i_shaft = arm.inertia[1, 1] + arm.mass * (arm.lever[0] ** 2 + arm.lever[2] ** 2)
    assert i_shaft == pytest.approx((THESIS.m1 / 3 + THESIS.m2) * THESIS.L1**2, rel=1e-14)
    assert model.inertias[model.getJointId("leg1_elbow_b")].mass == 0.0  # forearms massless
    assert model.inertias[model.getJointId("platform_z")].mass == pytest.approx(2.4825, rel=1e-14)


def test_adams_arm_inertia():
    model = pin.buildModelFromXML(urdf_text(THESIS, "adams"))
    arm = model.inertias[model.getJointId("leg1_motor")]
    i_shaft = arm.inertia[1, 1] + arm.mass * (arm.lever[0] ** 2 + arm.lever[2] ** 2)
    assert i_shaft == pytest.approx(0.468, abs=5e-4)  # reference README: ≈ 0.468 kg·m²


def test_discovery():
    text = urdf_text()
    assert closure_pairs(text) == [(f"leg{i}_loop_a", f"leg{i}_loop_b") for i in (1, 2, 3)]
    assert actuated_joints(text) == ["leg1_motor", "leg2_motor", "leg3_motor"]


@pytest.mark.parametrize("reader, old, new, element", [
    (closure_pairs, '<link name="leg2_loop_a"', "<link", "link"),
    (actuated_joints, '<joint name="leg3_motor">', "<joint>", "joint"),  # the transmission's joint
    (total_mass, '<mass value="', '<mass kilograms="', "mass"),
])
def test_urdf_element_without_its_required_attribute(reader, old, new, element):
    text = urdf_text()
    assert old in text
    attribute = "value" if element == "mass" else "name"
    with pytest.raises(InvalidParametersError, match=f"URDF <{element}> element without the required attribute "
                                                     f"'{attribute}'"):
        reader(text.replace(old, new, 1))


def test_bad_mass_model():
    with pytest.raises(InvalidParametersError, match="unknown mass model 'foo'"):
        urdf_text(THESIS, "foo")


def test_xacro_itself_rejects_a_bad_mass_model():
    import xacro

    with pytest.raises(xacro.XacroException, match="unknown mass_model 'foo'"):
        xacro.process_doc(xacro.parse(xacro_text()), mappings={"mass_model": "foo"})


def test_parameters_reach_the_urdf():
    model = pin.buildModelFromXML(urdf_text(THESIS.replace(L1=0.5, L2=1.0)))
    elbow = model.jointPlacements[model.getJointId("leg2_elbow_a")]
    np.testing.assert_allclose(elbow.translation, [0.5, 0, 0], atol=1e-15)
    tip = model.frames[model.getFrameId("leg2_loop_a")].placement
    np.testing.assert_allclose(tip.translation, [1.0, 0, 0], atol=1e-15)
