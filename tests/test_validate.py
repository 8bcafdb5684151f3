"""``delta-pin validate`` on a subset: outputs, keys, bounds, and numbers that come from the run."""

import json

import pytest

from delta_pin.cli import main
from delta_pin.description import MASS_MODELS


@pytest.fixture(scope="module")
def validation(tmp_path_factory):
    out = tmp_path_factory.mktemp("validation")
    assert main(["validate", "--out", str(out), "--trajectories", "1,5", "--quiet"]) == 0
    return out, json.loads((out / "summary.json").read_text())


def test_summary_keys_and_bounds(validation):
    _, summary = validation
    assert set(summary) == {"1", "5", "meta"}
    for n in ("1", "5"):
        entry = summary[n]
        peak = max(max(v) for v in entry["peak_torque_Nm"].values())
        # the three methods agree to 1e-9 of the peak torque
        assert entry["agreement"]["pinocchio_vs_lagrange_Nm"] <= 1e-9 * peak
        assert entry["agreement"]["lagrange_vs_virtual_work_Nm"] <= 1e-9 * peak
        assert set(entry["replay_end_error_m"]) == set(MASS_MODELS)
        for mm in ("distributed", "adams"):
            assert entry["replay_end_error_m"][mm] <= 1e-6
        assert all(len(entry["peak_torque_Nm"][mm]) == 3 for mm in MASS_MODELS)
    adams = summary["1"]["adams_rms_Nm"]
    assert max(adams["adams"]) <= 1.5 and max(adams["lumped"]) <= 3.7
    assert len(adams["thesis_stored"]) == 3
    assert "adams_rms_Nm" not in summary["5"]  # no ADAMS data for the slow trajectories
    assert summary["1"]["thesis_stored"]["reproduction_Nm"] <= 1e-9


def test_report_opens_with_a_summary_of_the_run(validation):
    out, summary = validation
    report = (out / "report.md").read_text()
    head = report.split("## 1.", 1)[0]
    assert "## Summary" in head and len(head.splitlines()) < 20
    end = max(summary[n]["replay_end_error_m"]["distributed"] for n in ("1", "5"))
    assert f"{end:.3g}" in head  # the summary's numbers are the run's
    assert f"{summary['1']['thesis_stored']['correction_Nm']:.2f}" in report
    for name in ("torques_methods_1.png", "torques_mass_models_5.png", "adams_1.png", "replay_error.png"):
        assert (out / name).stat().st_size > 10_000
        assert f"]({name})" in report


@pytest.mark.parametrize("text, fragment", [("9", "no thesis trajectory 9"), ("a-b", "expects numbers"),
                                            ("5-1", "expects numbers")])
def test_bad_trajectory_lists(tmp_path, capsys, text, fragment):
    assert main(["validate", "--out", str(tmp_path), "--trajectories", text]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1
