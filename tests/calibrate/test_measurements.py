"""Measurements files (``delta_pin.calibrate.measurements``): a column named twice is refused, copied rows and
repeated poses are found exactly (bit for bit), whatever the order of the rows; every value lies in its column's
physical range, and that range is physical (no closed configuration of a robot lies beyond its reach). The
table reading itself is ``tests/test_tables.py``'s."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin import DeltaParams
from delta_pin.calibrate import Measurements, read_measurements, write_measurements
from delta_pin.calibrate.measurements import distinct_rows, pose_index
from delta_pin.errors import InvalidParametersError


@pytest.mark.parametrize("header, column, where", [
    ("theta1,theta2,theta3,x,y,z,x", "x", "columns 4, 7"),
    ("theta1,theta1,theta2,theta3,x,y,z", "theta1", "columns 1, 2"),
    ("theta1,theta2,theta3,x,y,z,sigma_m, sigma_m", "sigma_m", "columns 7, 8"),  # the reader strips the names
])
def test_a_column_that_is_read_may_be_named_only_once(tmp_path, header, column, where):
    path = tmp_path / "m.csv"
    cells = header.count(",") + 1
    path.write_text(header + "\n" + ",".join(["0.1"] * cells) + "\n", encoding="utf-8")
    with pytest.raises(InvalidParametersError, match=f"column {column} appears 2 times in the header \\({where}\\)"):
        read_measurements(path)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 12), st.integers(0, 12), st.integers(0, 4), st.booleans())
def test_copies_and_repeated_poses_are_found_whatever_the_order(seed, poses, copies, repeats, sigma):
    """``poses`` distinct poses, ``repeats`` of them measured once more (other positions), ``copies`` rows copied,
    all shuffled: the copies are dropped (the first occurrence kept), and the pose index groups equal angles."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-0.3, 0.9, (poses, 3))
    position = rng.normal(0.0, 0.1, (poses, 3))
    again = rng.integers(0, poses, repeats)
    theta = np.vstack([theta, theta[again]])
    position = np.vstack([position, position[again] + 1e-5 * np.arange(1, repeats + 1)[:, None]])  # each new
    copy = rng.integers(0, len(theta), copies)
    order = rng.permutation(len(theta) + copies)
    theta, position = np.vstack([theta, theta[copy]])[order], np.vstack([position, position[copy]])[order]
    data = Measurements(theta, position, np.full(len(theta), 2e-5) if sigma else None)
    kept_data, kept, original = distinct_rows(data)
    assert len(kept) == poses + repeats and np.all(np.diff(kept) > 0)
    assert np.array_equal(kept_data.theta, theta[kept]) and np.array_equal(kept_data.position, position[kept])
    assert np.array_equal(theta[original], theta) and np.array_equal(position[original], position)
    assert np.all(original <= np.arange(len(theta)))  # a copy points at an earlier (or its own) row
    pose = pose_index(kept_data.theta)
    assert pose.max() + 1 == poses and pose[0] == 0
    first_seen = [int(np.flatnonzero(pose == k)[0]) for k in range(poses)]
    assert first_seen == sorted(first_seen)  # numbered in order of appearance
    same = np.all(kept_data.theta[:, None, :] == kept_data.theta[None, :, :], axis=2)
    assert np.array_equal(same, pose[:, None] == pose[None, :])


def test_write_and_read_round_trip_keeps_every_bit(tmp_path):
    rng = np.random.default_rng(1)
    data = Measurements(rng.uniform(-0.3, 0.9, (7, 3)), rng.normal(0, 0.3, (7, 3)), rng.uniform(1e-6, 1e-4, 7))
    write_measurements(tmp_path / "m.csv", data)
    back = read_measurements(tmp_path / "m.csv")
    assert np.array_equal(back.theta, data.theta) and np.array_equal(back.position, data.position)
    assert np.array_equal(back.sigma, data.sigma)


def test_read_measurements_holds_positions_to_the_given_robots_reach(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("theta1,theta2,theta3,x,y,z\n0.1,0.2,0.3,0,0,-2.5\n", encoding="utf-8")
    read_measurements(path)  # the thesis robot: within 3.32 m
    small = DeltaParams(L1=0.3, L2=0.5, RA=0.1, RB=0.04)  # reach 0.86 m
    with pytest.raises(InvalidParametersError, match=r"column z must lie in \[-1\.72, 1\.72\] m \(twice the robot's "
                                                     r"reach of 0\.86 m; are they in m\?\), got -2\.5 m$"):
        read_measurements(path, small)
