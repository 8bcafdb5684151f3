"""``delta-pin validate`` on a subset: outputs, keys, bounds, and numbers that come from the run."""

import json
import shlex

import pytest

from delta_pin.analysis.report import report_markdown
from delta_pin.analysis.validate import run_validation, summary
from delta_pin.cli import main
from delta_pin.description import MASS_MODELS

NS = [str(n) for n in range(1, 9)]
"""The main job validates all eight thesis trajectories."""


@pytest.fixture(scope="module")
def validation(tmp_path_factory):
    """The README's main job as it is written (``delta-pin validate --out validation``: all eight trajectories, MuJoCo,
    the control section, on a worker per core), run once for this module; CI checks the main job through these
    tests instead of running it a second time."""
    out = tmp_path_factory.mktemp("validation") / "validation"
    assert main(main_job_argv(out)) == 0
    return out, json.loads((out / "summary.json").read_text())


def main_job_argv(out):
    """The README's main job (its first set-up command's ``delta-pin`` part), writing into ``out``, quiet."""
    from helpers import setup_commands

    job = shlex.split(setup_commands()[0].split("&& delta-pin ", 1)[1])
    assert job[:3] == ["validate", "--out", "validation"], job
    return [*job[:2], str(out), *job[3:], "--quiet"]


@pytest.mark.slow
@pytest.mark.xdist_group("validation-run")
def test_summary_keys_and_bounds(validation):
    """The run's bounds on every trajectory: the three methods agree, the replays close, the stored torques are
    reproduced, and the ADAMS RMS stays within the bounds of docs/validation.md (1.5 / 3.7 N·m on the fast
    trajectories 1–4 with the ADAMS layout / lumped masses, 0.5 N·m on the slow 5–8)."""
    _, summary = validation
    assert set(summary) == {*NS, "meta", "control"}
    for n in NS:
        entry = summary[n]
        peak = max(max(v) for v in entry["peak_torque_Nm"].values())
        # the three methods agree to 1e-9 of the peak torque
        assert entry["agreement"]["pinocchio_vs_lagrange_Nm"] <= 1e-9 * peak
        assert entry["agreement"]["lagrange_vs_virtual_work_Nm"] <= 1e-9 * peak
        assert set(entry["replay_end_error_m"]) == set(MASS_MODELS)
        for mm in ("distributed", "adams"):
            assert entry["replay_end_error_m"][mm] <= 1e-6
        assert all(len(entry["peak_torque_Nm"][mm]) == 3 for mm in MASS_MODELS)
        # MuJoCo: rigid inverse within 1e-9 of the peak, closures sub-nanometre
        for key in ("mujoco_inverse_rel", "mujoco_replay_end_error_m", "mujoco_replay_constraint_violation_m",
                    "linearized_growth_rate_1_s"):
            assert set(entry[key]) == set(MASS_MODELS)
        assert set(entry["open_loop_growth_rate_1_s"]) == {"pinocchio", "mujoco"}
        for mm in MASS_MODELS:
            assert entry["mujoco_inverse_rel"][mm] <= 1e-9
            assert entry["mujoco_replay_constraint_violation_m"][mm] <= 1e-9
        # the thesis's stored torques reproduced with its error to 1e-12 N·m (all eight have them now)
        assert entry["thesis_stored"]["reproduction_Nm"] <= 1e-12
        assert len(entry["adams_rms_Nm"]["thesis_stored"]) == 3
    assert summary["meta"]["mujoco_version"] and summary["meta"]["mujoco_timestep_s"] == 1e-4
    for n in NS:
        bounds = {"adams": 1.5, "lumped": 3.7} if int(n) <= 4 else {"adams": 0.5, "lumped": 0.5}
        for mm, bound in bounds.items():
            assert max(summary[n]["adams_rms_Nm"][mm]) <= bound, (n, mm, summary[n]["adams_rms_Nm"][mm])


@pytest.mark.slow
@pytest.mark.xdist_group("validation-run")
def test_every_trajectory_is_decided(validation):
    """Each run (trajectory and mass model) is judged open loop or, when the linearized plant amplifies beyond the
    threshold, closed loop. Open loop: MuJoCo's replay ends within the bound (5e-6 m). Closed loop: the PD replay
    ends within it with a loop adding ≤ 1e-3 of the peak torque, and the open-loop error grows at the linearized
    plant's rate (within 25 %) in both engines. Trajectory 1 is open loop and trajectory 8 closed loop on every
    mass model (both outcomes occur)."""
    _, summary = validation
    meta = summary["meta"]
    assert meta["mujoco_end_error_bound_m"] == 5e-6 and meta["pd_torque_bound_rel"] == 1e-3
    decided = {True: 0, False: 0}
    for n in NS:
        entry = summary[n]
        for mm in MASS_MODELS:
            grows = entry["linearized_amplification"][mm] > meta["exponential_amplification"]
            decided[grows] += 1
            if grows:
                peak = max(entry["peak_torque_Nm"][mm])
                assert entry["mujoco_pd_end_error_m"][mm] <= meta["mujoco_end_error_bound_m"], (n, mm)
                assert entry["mujoco_pd_max_torque_Nm"][mm] <= meta["pd_torque_bound_rel"] * peak, (n, mm)
                rate = entry["linearized_growth_rate_1_s"][mm]
                for engine in ("pinocchio", "mujoco"):
                    assert entry["open_loop_growth_rate_1_s"][engine][mm] == pytest.approx(rate, rel=0.25), (n, mm)
            else:
                assert entry["mujoco_replay_end_error_m"][mm] <= meta["mujoco_end_error_bound_m"], (n, mm)
    fast, slow = summary["1"], summary["8"]
    assert not fast["exponential_growth"] and "mujoco_pd_end_error_m" not in fast
    assert slow["exponential_growth"]
    assert min(slow["linearized_amplification"].values()) > meta["exponential_amplification"]
    assert decided[True] and decided[False]


@pytest.mark.slow
@pytest.mark.xdist_group("validation-run")
def test_report_opens_with_a_summary_of_the_run(validation):
    out, summary = validation
    report = (out / "report.md").read_text()
    head = report.split("## 1.", 1)[0]
    assert "## Summary" in head and len(head.splitlines()) < 20
    end = max(summary[n]["replay_end_error_m"]["distributed"] for n in NS)
    assert f"{end:.3g}" in head  # the summary's numbers are the run's
    assert f"{summary['1']['thesis_stored']['correction_Nm']:.2f}" in report
    inverse = max(summary[n]["mujoco_inverse_rel"][mm] for n in NS for mm in MASS_MODELS)
    assert f"{inverse:.1e} of the peak" in head
    threshold = summary["meta"]["exponential_amplification"]
    steady = sum(summary[n]["linearized_amplification"][mm] <= threshold for n in NS for mm in MASS_MODELS)
    assert steady >= 3 and "## 6. MuJoCo" in report
    assert f"{steady} of {steady} runs without exponential growth end within the target" in report
    assert "## 7. Open-loop stability" in report
    rate = summary["8"]["linearized_growth_rate_1_s"]["distributed"]
    fitted = summary["8"]["open_loop_growth_rate_1_s"]["mujoco"]["distributed"]
    assert f"{rate:.3f}" in report and f"{fitted:.3g}" in report  # a number per trajectory, from the run
    assert "Trajectory 8: fitted" in report and "it grows exponentially" in report
    for name in ("torques_methods_1.png", "torques_mass_models_8.png", "adams_1.png", "adams_8.png",
                 "replay_error.png", "mujoco_replay_error.png", "open_loop_growth.png"):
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
    import delta_pin.analysis.report as report_module

    results = run_validation([4], progress=False, mujoco=False, workers=1)
    entry = summary(results)["4"]
    assert not any(key.startswith("mujoco") for key in entry)
    assert set(entry["open_loop_growth_rate_1_s"]) == {"pinocchio"}
    assert "not requested" in report_markdown(results, {})
    assert "control" not in summary(results) and results.control is None
    assert "## 8. Closed-loop control" in report_markdown(results, {}) and "Not run" in report_markdown(results, {})
    monkeypatch.setattr(report_module, "mujoco_version", lambda: None)  # as if it were not installed
    report = report_markdown(results, {})
    assert "MuJoCo is not installed" in report and "pip install .[mujoco]" in report


@pytest.mark.slow
def test_exponential_runs_are_replayed_with_a_pd_loop(monkeypatch):
    """A run the plant amplifies beyond the threshold (here: trajectory 1, with the threshold lowered to 1)
    gets a PD replay per mass model, whose idle loop and small end error the summary and the report state."""
    import delta_pin.analysis.validate as validate_module
    from delta_pin.analysis.report import report_markdown

    monkeypatch.setattr(validate_module, "EXPONENTIAL_AMPLIFICATION", 1.0)
    # without the closed-loop control section (half the run): nothing here reads it, and the module's run checks
    # it (test_closed_loop_control_section)
    results = run_validation([1], progress=False, workers=1, control=False)
    entry = summary(results)["1"]
    assert entry["exponential_growth"] and set(entry["mujoco_pd_end_error_m"]) == set(MASS_MODELS)
    for mm in MASS_MODELS:
        assert entry["mujoco_pd_end_error_m"][mm] <= 5e-6 and entry["mujoco_pd_max_torque_Nm"][mm] <= 1e-2
    report = report_markdown(results, {})
    assert "0 of 0 runs without exponential growth" in report and "replayed with a PD loop" in report
    rel = entry["mujoco_pd_max_torque_Nm"]["lumped"] / max(entry["peak_torque_Nm"]["lumped"])
    assert f"{rel:.1e} |" in report  # the table's last column, from the run


@pytest.mark.slow
@pytest.mark.xdist_group("validation-run")
def test_closed_loop_control_section(validation):
    """Section 8 on the run's trajectories 1 and 5 (its references) and the default cycle: the issue's
    bounds, the saturation of pd on the cycle, and the accuracy of the section's plant step against 1e-4 s,
    measured in the run: within 1 % on each controller's maximum error and 2e-5 m at any tick (the coarse RK4
    step and MuJoCo's dry-friction constraint at 1e-3 s; observed 0.03 % and 7e-6 m)."""
    out, summary = validation
    control = summary["control"]
    assert set(control["cases"]) == {"trajectory_1", "trajectory_5", "cycle"}
    assert control["plant_step_s"] == 1e-3 and control["fine_plant_step_s"] == 1e-4
    nominal, mismatch = control["cases"]["trajectory_1"]["nominal"], control["cases"]["trajectory_1"]["mismatch"]
    assert set(nominal) == {"pd", "pd-gravity", "pd-feedforward", "computed-torque"}
    best = max(nominal["computed-torque"]["max_error_m"], nominal["pd-feedforward"]["max_error_m"])
    assert best <= 5e-5 and nominal["pd"]["max_error_m"] >= 10 * best
    assert mismatch["computed-torque"]["max_error_m"] <= 5e-4
    cycle = control["cases"]["cycle"]["mismatch"]
    assert cycle["pd"]["saturated_fraction"] > 0.05 and cycle["computed-torque"]["saturated_fraction"] == 0.0
    for name, acc in control["step_accuracy"].items():
        assert acc["max_error_rel"] <= 0.01 and acc["error_change_m"] <= 2e-5, name
        assert acc["fine_max_error_m"] == pytest.approx(mismatch[name]["max_error_m"], rel=0.01)
    report = (out / "report.md").read_text()
    section = report.split("## 8. Closed-loop control", 1)[1].split("## Plots", 1)[0]
    rel = max(a["max_error_rel"] for a in control["step_accuracy"].values())
    assert f"{100 * rel:.2f} %" in section and f"{nominal['pd']['max_error_m']:.2e}" in section
    assert "**Closed-loop control**" in report.split("## 1.", 1)[0]
    for name in ("control_errors.png", "control_cycle.png"):
        assert (out / name).stat().st_size > 20_000 and f"]({name})" in report


@pytest.mark.slow
def test_validate_an_identified_robot(tmp_path, capsys):
    """``delta-pin validate --params IDENTIFIED.toml``: the robot identified on ADAMS trajectories 1–4, 6, 7 (masses
    and friction, as ``identify`` writes it) validated on held-out trajectory 5. The report names it, the stored
    torques stay the thesis robot's (reproduced to 1e-12 N·m), and its ADAMS RMS is what the identified model
    predicts against ADAMS, computed here independently (``delta_pin.analysis.adams`` and the identification's own
    prediction; 1e-9 relative: the same torques by two routes, observed ~1e-15)."""
    import numpy as np

    from delta_pin import DeltaParams
    from delta_pin.analysis.adams import adams_run, compare_series
    from delta_pin.identify import identify
    from delta_pin.kinematics import JointMotion
    from delta_pin.motion import take

    thesis = DeltaParams()
    runs = {n: adams_run(thesis, n) for n in (1, 2, 3, 4, 6, 7)}
    parts = [take(r.motion, np.flatnonzero(r.smooth)) for r in runs.values()]
    joints = JointMotion(*[np.concatenate([getattr(m, f) for m in parts]) for f in ("p", "v", "a", "q", "qd", "qdd")])
    fit = identify(thesis, joints, np.concatenate([r.tau[r.smooth] for r in runs.values()]), "lumped",
                   rotor=False)  # ADAMS has no rotor: the README's study
    assert any(fit.params.viscous_friction) or any(fit.params.coulomb_friction)
    robot = tmp_path / "IDENTIFIED.toml"
    robot.write_text(fit.params.to_toml(), encoding="utf-8")
    out = tmp_path / "validation"
    code = main(["validate", "--params", str(robot), "--trajectories", "5", "--workers", "1", "--out", str(out),
                 "--quiet"])
    assert code == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    report = (out / "report.md").read_text()
    assert f"Robot: `{robot}`" in report.splitlines()[2] and "reproduced and corrected with the thesis robot" in report
    assert summary["meta"]["robot"] == f"`{robot}`"
    assert DeltaParams.from_toml_text(summary["meta"]["robot_toml"]) == fit.params
    held = adams_run(fit.params, 5)
    expected = compare_series(held.t, held.smooth, held.tau, fit.predict(held.motion)).rms
    got = np.array(summary["5"]["adams_rms_Nm"]["lumped"])
    assert np.max(np.abs(got - expected)) <= 1e-9 * np.max(expected)
    thesis_rms = np.array(summary["5"]["adams_rms_Nm"]["thesis_stored"])
    assert summary["5"]["thesis_stored"]["reproduction_Nm"] <= 1e-12
    assert np.max(np.abs(got - thesis_rms)) > 1e-3  # the identified robot's numbers, not the thesis robot's


@pytest.mark.parametrize("argv, fragment", [
    (["--params", "missing.toml"], "--params"),
    (["--set", "L1=-1"], "L1"),
    (["--set", "nonsense=1"], "nonsense"),
])
def test_validate_refuses_a_bad_robot_in_one_line(tmp_path, capsys, argv, fragment):
    out = tmp_path / "v"
    assert main(["validate", "--out", str(out), "--trajectories", "5", "--quiet", *argv]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1 and not out.exists()


# ---------------------------------------------------------------------------- the table of docs/validation.md
def _docs_validation():
    """``scripts/docs_validation.py`` as a module, and the stored rows of its block (cells, by trajectory)."""
    import importlib.util

    from helpers import REPO_ROOT

    spec = importlib.util.spec_from_file_location("docs_validation", REPO_ROOT / "scripts" / "docs_validation.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    lines = [line for line in script.BLOCK.current().splitlines() if line.startswith("| ") and "---" not in line]
    rows = {cells[0]: cells[1:] for cells in ([c.strip() for c in line.strip("|").split("|")] for line in lines[1:])}
    return script, lines, rows


@pytest.mark.readme
def test_the_docs_validation_table_keeps_its_bounds_and_the_page_quotes_it():
    """The stored table (``python scripts/docs_validation.py``, a whole validation run) meets the bounds the run is
    held to, and the page's summary ("At a glance") quotes its extremes, so no figure of the page is typed in."""
    script, _, rows = _docs_validation()
    assert list(rows) == [str(n) for n in range(1, 9)]
    col = {name: i for i, name in enumerate(("agree", "reproduced", "correction", "adams", "lumped", "replay",
                                             "mujoco_inverse", "mujoco_replay"))}

    def values(key, ns):
        return [float(v) for n in ns for v in rows[str(n)][col[key]].split(" / ")]

    fast, slow, every = range(1, 5), range(5, 9), range(1, 9)
    either_slow = values("adams", slow) + values("lumped", slow)
    assert max(values("agree", every)) <= 1e-9 and max(values("reproduced", every)) <= 1e-12
    assert max(values("adams", fast)) <= 1.5 and max(values("lumped", fast)) <= 3.7
    assert max(either_slow) <= 0.5
    assert max(values("mujoco_inverse", every)) <= 1e-9
    pd = float(rows["8"][col["mujoco_replay"]].split(" with the PD loop")[0])
    assert pd <= 5e-6 and max(values("mujoco_replay", range(1, 8))) <= 5e-6
    page = " ".join(script.BLOCK.read().split())
    corrections = " / ".join(f"{v:.2f}" for v in values("correction", fast))
    quoted = [
        f"at most {max(values('agree', every)):.0e} of the peak torque",
        f"at most {max(values('reproduced', every)):.0e} N·m",
        f"{corrections} N·m on trajectories 1–4, {min(values('correction', slow)):.2f}–"
        f"{max(values('correction', slow)):.2f} N·m on 5–8",
        f"at most {max(values('replay', fast)):.1e} m on trajectories 1–4, {max(values('replay', every)):.1e} m on all",
        f"{min(values('adams', fast)):.2f}–{max(values('adams', fast)):.2f} N·m (ADAMS mass layout), "
        f"{min(values('lumped', fast)):.2f}–{max(values('lumped', fast)):.2f} N·m (lumped)",
        f"{min(either_slow):.2f}–{max(either_slow):.2f} N·m with either",
        f"at most {max(values('mujoco_inverse', every)):.0e} of the peak",
        f"at most {max(values('mujoco_replay', fast)):.1e} m on trajectories 1–4, "
        f"{max(values('mujoco_replay', range(5, 8))):.1e} m on 5–7",
        f"with a PD loop, end error | {pd:.1e} m",
    ]
    for text in quoted:
        assert text in page, text


@pytest.mark.slow
@pytest.mark.readme
@pytest.mark.xdist_group("validation-run")
def test_the_docs_validation_rows_are_this_run_s(validation):
    """The stored rows of all eight trajectories are those of today's run (``python scripts/docs_validation.py``
    rewrites them)."""
    _, summary = validation
    script, lines, _ = _docs_validation()
    assert lines[0] == script.HEADER
    fresh_rows = script.rows(summary)
    assert len(fresh_rows) == 8
    for fresh in fresh_rows:
        assert fresh in lines, f"{fresh}: run python scripts/docs_validation.py"
