"""LegArrays: the per-leg geometry made once per robot, read-only, and invisible to equality and pickling.

Every comparison here is exact: the view must hold the very numbers the per-leg formulas give (the kinematics
reads nothing else, and the refactoring that introduced it promised every result bit for bit).
"""

import copy
import dataclasses
import pickle

import numpy as np
import pytest
from helpers import THESIS, asymmetric_geometries, asymmetric_robot
from hypothesis import given, settings

from delta_pin import DeltaParams
from delta_pin.kinematics import elbow_positions, inverse_kinematics, leg_axes
from delta_pin.leg_arrays import LegArrays
from delta_pin.params import LEG_FIELDS

ARRAYS = ("L1", "L2", "RA", "RB", "azimuth", "encoder_offset", "cos_azimuth", "sin_azimuth", "u", "w")


def expected(params: DeltaParams) -> dict[str, np.ndarray]:
    """Each array from its definition, leg by leg in plain Python floats (no shared code with the view)."""
    out = {name: np.array([getattr(params, name) + d for d in getattr(params, "d" + name)])
           for name in ("L1", "L2", "RA", "RB")}
    phi = [float(a) for a in params.motor_azimuths]
    out["azimuth"] = np.array(phi)
    out["encoder_offset"] = np.array([float(a) for a in params.encoder_offsets])
    out["cos_azimuth"], out["sin_azimuth"] = np.cos(phi), np.sin(phi)
    out["u"] = np.array([[np.cos(a), np.sin(a), 0.0] for a in phi])
    out["w"] = np.array([[-np.sin(a), np.cos(a), 0.0] for a in phi])
    return out


def test_the_view_is_made_once_per_robot():
    params = asymmetric_robot()
    view = params.leg_arrays
    assert params.leg_arrays is view and isinstance(view, LegArrays)
    assert leg_axes(params)[0] is view.u  # the kinematics reads the view, it does not rebuild it
    other = params.replace(L1=0.6)
    assert other.leg_arrays is not view and other.leg_arrays.L1[0] == 0.6 + params.dL1[0]
    assert dataclasses.replace(params).leg_arrays is not view  # a new robot, a new view (same numbers)


@pytest.mark.parametrize("name", ARRAYS)
def test_the_arrays_are_read_only(name):
    params = asymmetric_robot()
    array = getattr(params.leg_arrays, name)
    with pytest.raises(ValueError, match="read-only"):
        array[0] = 1.0
    if name in LEG_FIELDS:
        handed = params.leg_array(name)
        handed[0] = 1.0  # leg_array hands out a copy the caller may change
        assert array[0] != 1.0


@settings(max_examples=30, deadline=None)
@given(asymmetric_geometries())
def test_every_array_is_its_definition_on_asymmetric_robots(params):
    view, want = params.leg_arrays, expected(params)
    for name in ARRAYS:
        got = getattr(view, name)
        assert got.dtype == np.float64 and got.shape == want[name].shape
        assert np.array_equal(got, want[name]), name
    for name in LEG_FIELDS:
        assert np.array_equal(params.leg_array(name), getattr(view, name))
    assert view.lengths == tuple((leg.L1, leg.L2, leg.RA, leg.RB) for leg in params.legs)
    assert all(type(v) is float for leg in view.lengths for v in leg)


def test_a_symmetric_robot_has_the_scalars_exactly():
    view = THESIS.leg_arrays
    for name in ("L1", "L2", "RA", "RB"):
        assert np.all(getattr(view, name) == getattr(THESIS, name))
    assert view.lengths == ((THESIS.L1, THESIS.L2, THESIS.RA, THESIS.RB),) * 3


def test_equality_hashing_and_pickling_ignore_the_view():
    params = asymmetric_robot()
    fresh = DeltaParams(**params.as_dict())
    _ = params.leg_arrays  # made on one side only
    assert params == fresh and hash(params) == hash(fresh)
    for clone in (pickle.loads(pickle.dumps(params)), copy.copy(params), copy.deepcopy(params)):
        assert clone == params and hash(clone) == hash(params)
        assert "leg_arrays" not in vars(clone)  # not sent: the receiver derives its own
        assert clone.leg_arrays is not params.leg_arrays
        for name in ARRAYS:
            assert np.array_equal(getattr(clone.leg_arrays, name), getattr(params.leg_arrays, name))
    assert len(pickle.dumps(params)) == len(pickle.dumps(fresh))


def test_results_do_not_depend_on_when_the_view_was_made():
    """The kinematics of a robot whose view was made long ago and of a fresh copy agree bit for bit."""
    params = asymmetric_robot()
    theta = np.radians([[10.0, 20.0, 30.0], [40.0, -5.0, 15.0]])
    first = elbow_positions(params, theta)
    p = np.array([[0.05, 0.02, -0.8], [-0.1, 0.1, -0.7]])
    ik = inverse_kinematics(params, p)
    fresh = pickle.loads(pickle.dumps(params))
    assert np.array_equal(elbow_positions(fresh, theta), first)
    assert np.array_equal(inverse_kinematics(fresh, p), ik)
