"""``delta-pin validate`` on a subset: outputs, keys, bounds, and numbers that come from the run."""

import json

import pytest

from delta_pin.cli import main
from delta_pin.description import MASS_MODELS
from delta_pin.validate import report_markdown, run_validation, summary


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
        # MuJoCo: rigid inverse within 1e-9 of the peak, open-loop replay within 5e-6 m, closures sub-nanometre
        for key in ("mujoco_inverse_rel", "mujoco_replay_end_error_m", "mujoco_replay_constraint_violation_m"):
            assert set(entry[key]) == set(MASS_MODELS)
        for mm in MASS_MODELS:
            assert entry["mujoco_inverse_rel"][mm] <= 1e-9
            assert entry["mujoco_replay_end_error_m"][mm] <= 5e-6
            assert entry["mujoco_replay_constraint_violation_m"][mm] <= 1e-9
    assert summary["meta"]["mujoco_version"] and summary["meta"]["mujoco_timestep_s"] == 1e-4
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
    inverse = max(summary[n]["mujoco_inverse_rel"][mm] for n in ("1", "5") for mm in MASS_MODELS)
    assert f"{inverse:.1e} of the peak" in head
    assert "## 6. MuJoCo" in report and "6 of 6 runs end within the target" in report
    for name in ("torques_methods_1.png", "torques_mass_models_5.png", "adams_1.png", "replay_error.png",
                 "mujoco_replay_error.png"):
        assert (out / name).stat().st_size > 10_000
        assert f"]({name})" in report


@pytest.mark.parametrize("text, fragment", [("9", "no thesis trajectory 9"), ("a-b", "expects numbers"),
                                            ("5-1", "expects numbers")])
def test_bad_trajectory_lists(tmp_path, capsys, text, fragment):
    assert main(["validate", "--out", str(tmp_path), "--trajectories", text]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1


def test_validation_without_mujoco_says_so(monkeypatch):
    """MuJoCo is optional: without it the run still completes and the report says what was skipped."""
    import delta_pin.validate as validate_module

    results = run_validation([4], progress=False, mujoco=False)
    entry = summary(results)["4"]
    assert not any(key.startswith("mujoco") for key in entry)
    assert "not requested" in report_markdown(results, {})
    monkeypatch.setattr(validate_module, "mujoco_version", lambda: None)  # as if it were not installed
    report = report_markdown(results, {})
    assert "MuJoCo is not installed" in report and "pip install .[mujoco]" in report


def test_runs_beyond_the_mujoco_target_are_replayed_with_a_pd_loop(monkeypatch):
    """A run over the 5e-6 m target (here: any run, with the target lowered to 1e-12 m) gets a PD replay,
    whose idle loop and small end error the summary and the report state."""
    import delta_pin.validate as validate_module

    monkeypatch.setattr(validate_module, "MUJOCO_END_ERROR_BOUND", 1e-12)
    results = run_validation([1], progress=False)
    entry = summary(results)["1"]
    (mm, end), = entry["mujoco_pd_replay_end_error_m"].items()
    assert mm == max(MASS_MODELS, key=lambda k: entry["mujoco_replay_end_error_m"][k])
    assert end <= 5e-6 and entry["mujoco_pd_max_torque_Nm"][mm] <= 1e-2
    report = report_markdown(results, {})
    assert "0 of 3 runs end within the target" in report and "Replayed with a PD loop" in report
    assert f"{entry['mujoco_pd_max_torque_Nm'][mm]:.3g} N·m" in report
