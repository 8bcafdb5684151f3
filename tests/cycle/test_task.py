"""The cycle's task and options: checked when made, frozen, and the legs a task makes."""

import dataclasses

import numpy as np
import pytest

from delta_pin import InvalidParametersError
from delta_pin.cycle.task import CycleTask, SolverOptions

PICK, PLACE = [-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6]


@pytest.mark.parametrize("kwargs, message", [
    (dict(payload=-1.0), "payload must be ≥ 0 kg, got -1.0"),
    (dict(payload=float("nan")), "payload must be ≥ 0 kg, got nan"),
    (dict(payload="1"), "payload must be a number, got '1'"),
    (dict(path_kind="zigzag"), "unknown path 'zigzag'; expected one of ph, corner"),
    (dict(place=PICK), r"pick and place coincide at \(-0.1525, 0, -0.6\) m"),
    (dict(place=[-0.1525, 0.0, -0.5]), "apart horizontally"),
    (dict(pick=[0.0, 0.0]), r"pick must be a point \(x, y, z\) in m, got shape \(2,\)"),
    (dict(height=0.0), "lift height must be > 0 m, got 0.0"),
    (dict(height=True), "height must be a number, got True"),
    (dict(fillet_width=0.2), r"fillet width must lie in \[0.001, 0.1525\] m"),
    (dict(fillet_width=0.05, path_kind="corner"), "fillet_width applies only to the ph path, not 'corner'"),
    (dict(max_speed=0.0), "max_speed must be > 0 m/s, got 0.0"),
    (dict(max_accel=-1.0), "max_accel must be > 0 m/s², got -1.0"),
])
def test_a_task_is_checked_when_made(kwargs, message):
    with pytest.raises(InvalidParametersError, match=message):
        CycleTask(**{"pick": PICK, "place": PLACE, **kwargs})


@pytest.mark.parametrize("kwargs, message", [
    (dict(n_points=2), r"n_points must be an integer ≥ 3 \(a path grid needs at least 3 points\), got 2"),
    (dict(n_energy=150.0), "n_energy must be an integer ≥ 3"),
    (dict(n_points=True), "n_points must be an integer ≥ 3"),
    (dict(margin=0.5), r"margin must lie in \[0, 0.5\), got 0.5"),
    (dict(margin=float("nan")), r"margin must lie in \[0, 0.5\), got nan"),
    (dict(mass_model="steel"), "unknown mass model 'steel'; expected one of lumped, distributed, adams"),
])
def test_options_are_checked_when_made(kwargs, message):
    with pytest.raises(InvalidParametersError, match=message):
        SolverOptions(**kwargs)


def test_task_values_are_frozen_floats_and_paths():
    task = CycleTask(np.array(PICK), (np.float64(0.1525), 0, -0.6), height=np.float64(0.03), payload=1)
    assert task == CycleTask(PICK, PLACE, 0.03, payload=1.0) and hash(task) == hash(CycleTask(PICK, PLACE, 0.03, 1.0))
    assert task.pick == tuple(PICK) and all(type(v) is float for v in (*task.pick, *task.place, task.payload))
    with pytest.raises(dataclasses.FrozenInstanceError):
        task.payload = 2.0
    # the legs are the path and its reverse; the path rises 30 mm above the points
    (out_name, out, loaded), (back_name, back, empty) = task.legs
    assert (out_name, loaded, back_name, empty) == ("pick→place", True, "place→pick", False)
    assert out == task.path and back.length == pytest.approx(out.length, rel=1e-12)
    p = out.sample().p
    assert p[:, 2].max() == pytest.approx(-0.6 + 0.03, abs=1e-12)
    corner = dataclasses.replace(task, path_kind="corner")
    assert [name for name, *_ in corner.legs] == [f"{d} {k}/3" for d in ("pick→place", "place→pick") for k in (1, 2, 3)]
