"""Worker counts (issue 26, item 2): every parallelism option is capped by the CPUs this process may use.

``design --workers 1000`` on a 2-core machine used to start ~330 processes; now it, and ``validate
--workers``, is refused in one line naming the value, the limit and why, before anything starts (the
CPU count is made 2 here, whatever the machine running the test has, and the real one is checked too).
"""

from __future__ import annotations

import os

import pytest

from delta_pin.cli import main
from delta_pin.commands import _parallel
from delta_pin.commands._parallel import available_cpus, check_workers
from delta_pin.commands._usage import UsageError


@pytest.fixture
def two_cpus(monkeypatch, tmp_path):
    monkeypatch.setattr(_parallel, "available_cpus", lambda: 2)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def refused(capsys, folder, argv) -> str:
    code = main(argv)
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert list(folder.iterdir()) == []  # no output, no storage, no temporary file
    return err.strip()


def test_the_cpu_count_is_this_process_s():
    expected = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert available_cpus() == expected >= 1


def test_the_helper_refuses_above_the_cpus_and_the_tasks(monkeypatch):
    monkeypatch.setattr(_parallel, "available_cpus", lambda: 4)
    assert check_workers("--workers", None) is None
    assert [check_workers("--workers", n) for n in (1, 4)] == [1, 4]
    assert check_workers("--workers", 3, tasks=3) == 3
    for value, tasks, cluster, message in [
        (0, None, None, "--workers must be at least 1, got 0"),
        (-5, None, None, "--workers must be at least 1, got -5"),
        (5, None, None, "--workers 5: at most 4, the CPUs available to this process"),
        (5, None, "--scheduler", "--workers 5: at most 4, the CPUs available to this process; for more, name a "
                                 "cluster with --scheduler"),
        (4, 3, None, "--workers 4: at most 3, one per task of this run"),
        (6, 10, None, "--workers 6: at most 4, the CPUs available to this process"),
    ]:
        with pytest.raises(UsageError) as info:
            check_workers("--workers", value, tasks=tasks, cluster=cluster)
        assert str(info.value) == message


@pytest.mark.parametrize("workers", ["3", "1000"])
def test_design_refuses_more_workers_than_cpus(capsys, two_cpus, workers):
    line = refused(capsys, two_cpus, ["design", "--trials", "1", "--workers", workers, "-o", "d.csv"])
    assert line == (f"delta-pin: error: --workers {workers}: at most 2, the CPUs available to this process; for "
                    "more, name a cluster with --scheduler")


def test_design_refuses_more_workers_than_this_machine_has(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    line = refused(capsys, tmp_path, ["design", "--trials", "1", "--workers", str(available_cpus() + 1)])
    assert f"at most {available_cpus()}, the CPUs available to this process" in line


def test_validate_refuses_more_workers_than_cpus_or_tasks(capsys, two_cpus, monkeypatch):
    line = refused(capsys, two_cpus, ["validate", "--out", "v", "--trajectories", "1-8", "--workers", "3"])
    assert line == "delta-pin: error: --workers 3: at most 2, the CPUs available to this process"
    monkeypatch.setattr(_parallel, "available_cpus", lambda: 64)
    line = refused(capsys, two_cpus, ["validate", "--out", "v", "--trajectories", "1", "--workers", "5"])
    assert line == "delta-pin: error: --workers 5: at most 4, one per task of this run"
