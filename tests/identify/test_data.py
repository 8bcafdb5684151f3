"""Identification data files (``delta_pin.identify.data``): a control log of several controllers' runs.

The log is written with ``delta-pin control``'s own column names (``SHARED``, ``COLUMNS``: if the command renames
a column, these tests fail), from two different thesis trajectories as two controllers' runs, so that a run read
in the wrong place or pooled wrongly shows.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import THESIS

from delta_pin import InvalidParametersError
from delta_pin.commands.control import COLUMNS, SHARED
from delta_pin.dynamics import torques
from delta_pin.identify import load_data
from delta_pin.motion import take
from delta_pin.straight_line import builtin_trajectory


def write_log(path, runs):
    """A ``control --controller all``-style CSV: the shared columns, then each run's, prefixed with its name."""
    t = next(iter(runs.values()))[0]
    header = list(SHARED)
    blocks = [t[:, None], np.zeros((len(t), 6))]
    for name, (_, joints) in runs.items():
        tau = torques(THESIS, joints)
        header += [f"{name}_{c}" for c in COLUMNS]
        blocks += [joints.p, joints.v, joints.a, joints.theta, tau + 1.0, tau]  # the commanded torques off by 1 N·m
    np.savetxt(path, np.hstack(blocks), delimiter=",", header=",".join(header), comments="")


@pytest.fixture(scope="module")
def runs():
    """Two controllers' runs, (t [s], joint motion), of one length: thesis trajectories 1 and 2."""
    one = builtin_trajectory(1, THESIS, dt=0.01)
    other = builtin_trajectory(2, THESIS, dt=0.01)
    index = np.arange(min(len(one.t), len(other.t)))
    return {"pd": (one.t[index], take(one.joints, index)), "computed-torque": (one.t[index], take(other.joints, index))}


def test_a_log_of_several_runs_is_pooled_in_order_and_one_can_be_chosen(runs, tmp_path):
    """Every run is read from its own columns (the applied torques, not the commanded), pooled in file order with
    the times following on; ``controller`` picks one run, bit for bit the same numbers."""
    path = tmp_path / "log.csv"
    write_log(path, runs)
    data = load_data(path, THESIS)
    t = runs["pd"][0]
    n = len(t)
    assert data.runs == ("pd", "computed-torque") and len(data) == 2 * n and data.layout == "platform"
    assert np.all(np.diff(data.t) > 0.0)
    assert np.allclose(data.t[n:] - data.t[n], t - t[0], rtol=0, atol=1e-12)
    for k, (_, joints) in enumerate(runs.values()):
        # the CSV's repr floats read back exactly; the joint motion is recomputed from them
        assert np.array_equal(data.joints.p[k * n:(k + 1) * n], joints.p)
        assert np.array_equal(data.tau[k * n:(k + 1) * n], torques(THESIS, joints))
    one = load_data(path, THESIS, controller="computed-torque")
    assert one.runs == ("computed-torque",) and np.array_equal(one.tau, data.tau[n:])
    assert np.array_equal(one.t, t)


def test_an_unknown_controller_is_refused_naming_the_files_runs(runs, tmp_path):
    path = tmp_path / "log.csv"
    write_log(path, runs)
    with pytest.raises(InvalidParametersError, match=r"'pid'.*its controllers: pd, computed-torque"):
        load_data(path, THESIS, controller="pid")
    plain = tmp_path / "plain.csv"
    write_log(plain, {"x": runs["pd"]})
    text = plain.read_text(encoding="utf-8").replace("x_", "")  # one run, unprefixed: control with one controller
    plain.write_text(text, encoding="utf-8")
    assert load_data(plain, THESIS).runs == ()
    with pytest.raises(InvalidParametersError, match="not a log of several controllers"):
        load_data(plain, THESIS, controller="pd")
