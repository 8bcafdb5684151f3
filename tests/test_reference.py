"""The thesis data shipped in the package: present, complete and in the documented units."""

import numpy as np
import pytest

from delta_pin import InvalidParametersError, thesis_adams, thesis_ros, thesis_trajectory


@pytest.mark.parametrize("n", range(1, 9))
def test_trajectory_table_is_consistent(n):
    tr = thesis_trajectory(n)
    length = np.linalg.norm(np.subtract(tr.end, tr.start))
    assert tr.length == pytest.approx(length, rel=1e-14)  # the table's L is |P_f − P_i|
    assert tr.blend_time == pytest.approx(tr.vmax / tr.amax, rel=1e-14)
    assert tr.duration == pytest.approx(tr.length / tr.vmax + tr.blend_time, rel=1e-14)
    assert (tr.pas1, tr.pas2) == (50, 150)


@pytest.mark.parametrize("n", range(1, 9))
def test_ros_and_adams_files(n):
    ros, adams = thesis_ros(n), thesis_adams(n)
    assert len(ros) == 251 and len(adams) == 1001
    assert ros.t_s[0] == 0.0 and ros.t_s[-1] == pytest.approx(thesis_trajectory(n).duration, abs=1e-12)
    np.testing.assert_allclose(ros[["x_m", "y_m", "z_m"]][0].tolist(), thesis_trajectory(n).start, atol=1e-15)
    assert adams.t_s[0] == 0.0
    assert np.all(np.isfinite(adams.tau1_Nm))
    if n >= 4:  # ADAMS ends at T on trajectories 4–8, at its own step T/1000 (the reference README)
        assert adams.t_s[-1] == pytest.approx(thesis_trajectory(n).duration, abs=1e-6)
        assert np.diff(adams.t_s).mean() == pytest.approx(thesis_trajectory(n).adams_dt, rel=1e-6)


def test_unknown_trajectory_is_an_error():
    with pytest.raises(InvalidParametersError, match="trajectory 9"):
        thesis_trajectory(9)
    with pytest.raises(InvalidParametersError, match="available: 1, 2, 3, 4, 5, 6, 7, 8"):
        thesis_adams(9)
