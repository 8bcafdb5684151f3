"""The study: determinism across workers, resuming, recovery after a kill, the optional dependencies.

Small instances: one or two variables, a handful of trials, coarse planner grids. 20/15 points: over ten
random L1, L2 designs it takes about 40 % of 40/30's CPU time and plans the designs these studies draw (at 12/10
designs that plan at 40/30 are refused). 20/20 where the command runs (its fewest; about half of 40/30's time).
40/30 for the sustained rate, whose search converges in fewer steps there: at 20/20 it is no faster, at 20/15
slower and one of the four designs is lost. The behaviour under test (sampling, storage, parallel evaluation, the
objectives' bookkeeping) does not depend on the grids: every check compares a study's numbers with themselves
(bit for bit) or with each other, none with a stored value.
"""

from __future__ import annotations

import builtins
import contextlib
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest
from helpers import REPO_ROOT

from delta_pin import InvalidParametersError, MissingDependencyError, SolverOptions
from delta_pin.design import DesignProblem, DesignSpace
from delta_pin.design.parallel import DaskEvaluator, InlineEvaluator, require
from delta_pin.design.search import SEED_MAX, check_storage, open_study, run_study

ROOT = REPO_ROOT
FAST = SolverOptions(n_points=20, n_energy=15)
FAST_20 = SolverOptions(n_points=20, n_energy=20)  # the command's fewest (``--points``, ``--energy-points``)
SUSTAINED_FAST = SolverOptions(n_points=40, n_energy=30)  # the sustained search's quickest (module doc)


def problem(vary=("L1", "L2"), options=FAST) -> DesignProblem:
    return DesignProblem(space=DesignSpace.create(list(vary)), options=options)


def designs(outcome):
    return [(t.number, tuple(round(t.row[n], 15) for n in outcome.variables), t.row["energy_J"])
            for t in outcome.trials]


@pytest.mark.slow
def test_two_dask_workers_give_the_trials_of_one(tmp_path):
    """Same seed and batch size: the same designs, in the same order, with the same metrics. Two batches (3 + 1):
    the first spread unevenly over the two workers, the second drawn from the history the first left."""
    pr = problem()
    one = run_study(pr, "energy", 4, InlineEvaluator(), storage=f"sqlite:///{tmp_path / 'a.db'}", seed=3, batch=3)
    with DaskEvaluator(2) as evaluator:
        assert evaluator.workers == 2
        two = run_study(pr, "energy", 4, evaluator, storage=f"sqlite:///{tmp_path / 'b.db'}", seed=3, batch=3)
    assert designs(one) == designs(two) and len(one.trials) == 4
    assert one.best is not None and one.best.row == two.best.row


@pytest.mark.slow
def test_a_second_run_continues_the_study(tmp_path):
    pr, url = problem(["L1"]), f"sqlite:///{tmp_path / 's.db'}"
    first = run_study(pr, "time", 3, InlineEvaluator(), storage=url, seed=0, batch=3)
    second = run_study(pr, "time", 2, InlineEvaluator(), storage=url, seed=0, batch=2)
    assert len(first.trials) == 3 and len(second.trials) == 5 and second.evaluated == 2
    assert designs(second)[:3] == designs(first)  # earlier trials are kept as they were
    new = {d[1] for d in designs(second)[3:]}
    assert not new & {d[1] for d in designs(first)}  # the resumed sampler does not repeat its first designs
    # the best of a time study is the fastest feasible trial
    assert second.best.value("time") == min(t.value("time") for t in second.feasible)
    # a study made for other settings is refused rather than mixed
    with pytest.raises(InvalidParametersError, match="other settings"):
        run_study(pr, "energy", 1, InlineEvaluator(), storage=url)


@pytest.mark.slow
def test_trials_left_running_are_evaluated_again(tmp_path):
    """A trial asked but never told (its run was killed) is marked failed and its design evaluated first."""
    pr, url = problem(["L1"]), f"sqlite:///{tmp_path / 'k.db'}"
    run_study(pr, "energy", 2, InlineEvaluator(), storage=url, batch=2)
    study = open_study(pr, "energy", url, "design", 0, 2)
    import optuna

    stale = study.ask({"L1": optuna.distributions.FloatDistribution(0.3, 0.9)})
    after = run_study(pr, "energy", 2, InlineEvaluator(), storage=url, batch=2)
    assert len(after.trials) == 4
    assert after.trials[2].row["L1"] == stale.params["L1"]  # re-done first
    states = [t.state for t in study.get_trials(deepcopy=False)]
    assert states.count(optuna.trial.TrialState.FAIL) == 1


@pytest.mark.slow
def test_a_killed_run_resumes_without_losing_finished_trials(tmp_path):
    """The command killed (SIGKILL) mid-study: every trial it finished is in the storage, the next run adds
    its own."""
    url = f"sqlite:///{tmp_path / 'kill.db'}"
    argv = [sys.executable, "-m", "delta_pin", "design", "--vary", "L1", "--trials", "40", "--batch", "1",
            "--points", "20", "--energy-points", "20", "--storage", url, "--json"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(argv, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    import optuna

    def finished() -> int:
        try:
            s = optuna.load_study(study_name="design", storage=url)
        except Exception:  # not created yet
            return 0
        return len(s.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))

    def complete_rows() -> int:
        """The COMPLETE trials read straight from the file (read-only, not waiting for the run's lock): polling
        through Optuna would load the study five times a second."""
        try:
            with contextlib.closing(sqlite3.connect(f"file:{tmp_path / 'kill.db'}?mode=ro", uri=True,
                                                    timeout=0.1)) as con:
                return con.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
        except sqlite3.Error:  # no file or tables yet, or locked: ask again
            return 0

    deadline = time.monotonic() + 120
    while complete_rows() < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before it was killed"  # mid-study: 3 of 40 trials done
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = finished()
    assert done >= 3
    after = run_study(problem(["L1"], FAST_20), "energy", 2, InlineEvaluator(), storage=url, batch=2)
    assert len(after.trials) == done + 2


def test_missing_optional_dependencies_name_the_install_command(monkeypatch):
    real = builtins.__import__

    def fake(name, *args, **kwargs):
        if name.split(".")[0] in ("optuna", "distributed"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    for module in ("optuna", "distributed"):
        monkeypatch.delitem(sys.modules, module, raising=False)
        with pytest.raises(MissingDependencyError, match=r'pip install "delta_pin\[design\]"') as info:
            require(module)
        assert info.value.package == module


@pytest.mark.slow
def test_bad_storage_and_scheduler_are_invalid_parameters(tmp_path):
    with pytest.raises(InvalidParametersError, match="storage URL 'nosuchdb://x' rejected"):
        run_study(problem(), "energy", 1, InlineEvaluator(), storage="nosuchdb://x")
    with pytest.raises(InvalidParametersError, match="rejected"):
        run_study(problem(), "energy", 1, InlineEvaluator(), storage="design.db")
    start = time.monotonic()
    # nothing listens on port 9 (discard): refused at once, then retried until the timeout, which is all it costs
    with pytest.raises(InvalidParametersError, match=r"tcp://127\.0\.0\.1:9 within 0\.5 s"):
        DaskEvaluator(scheduler="tcp://127.0.0.1:9", timeout=0.5)
    assert time.monotonic() - start < 30
    with pytest.raises(InvalidParametersError, match="trials must be an integer ≥ 1"):
        run_study(problem(), "energy", 0, InlineEvaluator(), storage=f"sqlite:///{tmp_path / 'x.db'}")


@pytest.mark.slow
def test_pareto_study_keeps_a_front(tmp_path):
    """Energy per pick at the rate against the sustained cycle time: the study evaluates the sustained rate, and
    its front is non-dominated."""
    out = run_study(problem(options=SUSTAINED_FAST), "pareto", 4, InlineEvaluator(),
                    storage=f"sqlite:///{tmp_path / 'p.db'}", batch=4)
    front = out.front()
    assert front, "some trial is feasible"
    assert out.time_key == "sustained"
    assert all(t.row["sustained_cycle_time_s"] >= t.row["cycle_time_s"] for t in out.feasible)
    for t in front:  # no feasible trial beats a front member in both objectives
        assert not any(o.value("energy") < t.value("energy") and o.value("sustained") < t.value("sustained")
                       for o in out.feasible)
    # a front member lost from its place would be beaten: the front holds every non-dominated trial
    dominated = [t for t in out.feasible if t not in front]
    for t in dominated:
        assert any(o.value("energy") <= t.value("energy") and o.value("sustained") <= t.value("sustained")
                   for o in front)


@pytest.mark.slow
def test_a_sustained_study_finds_its_best_by_the_sustained_rate(tmp_path):
    out = run_study(problem(options=SUSTAINED_FAST), "sustained", 4, InlineEvaluator(),
                    storage=f"sqlite:///{tmp_path / 's.db'}", batch=4)
    best = out.best
    assert best is not None
    assert best.value("sustained") == min(t.row["sustained_cycle_time_s"] for t in out.feasible)
    assert best.row["sustained_picks_per_min"] == pytest.approx(60.0 / best.value("sustained"), rel=1e-15)


class Interrupting:
    """Evaluates ``good`` batches in this process, then raises what Ctrl-C (or SIGTERM, made one) raises."""

    workers = 1

    def __init__(self, good: int, error: BaseException | None = None) -> None:
        self.good, self.error = good, error or KeyboardInterrupt()

    def map(self, pr, designs):
        if self.good == 0:
            raise self.error
        self.good -= 1
        return InlineEvaluator().map(pr, designs)


def states(url, name="design"):
    import optuna

    study = optuna.load_study(study_name=name, storage=url)
    return [t.state.name for t in study.get_trials(deepcopy=False)], study


@pytest.mark.parametrize("error", [KeyboardInterrupt(), InvalidParametersError("a design the model refuses")],
                         ids=["interrupt", "error"])
def test_a_run_stopped_before_its_first_trial_leaves_no_storage(tmp_path, error):
    """Issue 26, item 3: no trial finished → the SQLite file this run created is gone, so the next run in that
    folder, with other settings, is not refused."""
    url = f"sqlite:///{tmp_path / 'a.db'}"
    with pytest.raises(type(error)):
        run_study(problem(["L1"]), "energy", 2, Interrupting(0, error), storage=url, batch=2)
    assert list(tmp_path.iterdir()) == []
    check_storage(problem(["L2"]), "time", url)  # other settings: accepted
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_run_stopped_before_its_first_trial_deletes_only_its_own_study(tmp_path):
    """A storage that held another study before: the file and that study stay, the new study goes."""
    url = f"sqlite:///{tmp_path / 'b.db'}"
    run_study(problem(["L1"]), "energy", 1, InlineEvaluator(), storage=url, study_name="other", batch=1)
    with pytest.raises(KeyboardInterrupt):
        run_study(problem(["L2"]), "energy", 2, Interrupting(0), storage=url, batch=2)
    import optuna

    assert [s.study_name for s in optuna.get_all_study_summaries(url)] == ["other"]
    assert states(url, "other")[0] == ["COMPLETE"]


@pytest.mark.slow
def test_an_interrupted_study_leaves_no_running_trial_and_resumes(tmp_path):
    """Interrupted in its second batch: the first batch's trials are kept, the second's are failed and queued
    again (none left RUNNING), and the next run evaluates their designs first."""
    pr, url = problem(["L1"]), f"sqlite:///{tmp_path / 'c.db'}"
    with pytest.raises(KeyboardInterrupt):
        run_study(pr, "energy", 4, Interrupting(1), storage=url, batch=2)
    left, study = states(url)
    assert left == ["COMPLETE", "COMPLETE", "FAIL", "FAIL", "WAITING", "WAITING"]
    failed = [t.params for t in study.get_trials(deepcopy=False) if t.state.name == "FAIL"]
    after = run_study(pr, "energy", 2, InlineEvaluator(), storage=url, batch=2)
    assert [t.row["L1"] for t in after.trials[2:]] == [p["L1"] for p in failed]
    assert states(url)[0] == ["COMPLETE", "COMPLETE", "FAIL", "FAIL", "COMPLETE", "COMPLETE"]


def test_seeds_outside_numpy_s_range_are_refused_before_any_storage(tmp_path):
    url = f"sqlite:///{tmp_path / 'd.db'}"
    for seed in (-1, SEED_MAX + 1, 1.5, True):
        with pytest.raises(InvalidParametersError, match=r"seed must be an integer in \[0, 4294967295\]"):
            run_study(problem(["L1"]), "energy", 1, Interrupting(0), storage=url, seed=seed)
        with pytest.raises(InvalidParametersError, match="seed must be"):
            check_storage(problem(["L1"]), "energy", url, seed=seed)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_the_largest_seed_resumes(tmp_path):
    """The resumed sampler's seed (seed + trials stored) wraps within NumPy's range instead of failing."""
    pr, url = problem(["L1"]), f"sqlite:///{tmp_path / 'e.db'}"
    run_study(pr, "energy", 1, InlineEvaluator(), storage=url, seed=SEED_MAX, batch=1)
    assert len(run_study(pr, "energy", 1, InlineEvaluator(), storage=url, seed=SEED_MAX, batch=1).trials) == 2


def test_check_storage_creates_nothing_and_names_what_is_wrong(tmp_path):
    url = f"sqlite:///{tmp_path / 'f.db'}"
    check_storage(problem(), "energy", url)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(InvalidParametersError, match=r"no such directory .*nodir"):
        check_storage(problem(), "energy", f"sqlite:///{tmp_path / 'nodir' / 'x.db'}")
    with pytest.raises(InvalidParametersError, match="rejected"):
        check_storage(problem(), "energy", "design.db")
    with pytest.raises(InvalidParametersError, match="unknown objective"):
        check_storage(problem(), "speed", url)
    open_study(problem(["L1"]), "energy", url, "design", 0, 2)  # a study (no trial needed) for one setting
    check_storage(problem(["L1"]), "energy", url)  # the same settings resume
    with pytest.raises(InvalidParametersError) as info:
        check_storage(problem(["L2"]), "energy", url)
    message = str(info.value)
    assert "was made for other settings (bounds differ)" in message
    assert "to start a new study, give it another name (--study NAME) or another storage (--storage URL)" in message
