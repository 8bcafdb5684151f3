"""How many local worker processes a command may start: no more than the CPUs this process may use.

Every parallelism option of the command line (``design --workers``, ``validate --workers``) goes
through :func:`check_workers` before anything starts, so a count the machine cannot run (a worker is a
busy process: more than one per CPU only multiplies the memory and the start-up, and a thousand of them
bring the machine down) is refused in one line naming the value, the limit and why. A cluster named by
address (``design --scheduler``) is not this machine's to count.
"""

from __future__ import annotations

import contextlib
import os

from ._usage import UsageError


def available_cpus() -> int:
    """The CPUs this process may run on: its affinity mask where the system has one (a container or
    ``taskset`` may allow fewer than the machine has), else the machine's count."""
    affinity = getattr(os, "sched_getaffinity", None)
    if affinity is not None:
        with contextlib.suppress(OSError):
            return max(1, len(affinity(0)))
    return max(1, os.cpu_count() or 1)


def check_workers(option: str, value: int | None, *, tasks: int | None = None,
                  cluster: str | None = None) -> int | None:
    """A count of local worker processes (None: not given): at least 1, at most :func:`available_cpus`
    and, with ``tasks``, at most one per task; else :class:`UsageError` naming the value, the limit and why.

    Args:
        option: the option as the user writes it (``"--workers"``).
        tasks: how many tasks the run has (None: no such limit).
        cluster: the option that names a cluster instead (``"--scheduler"``), offered in the refusal.
    """
    if value is None:
        return None
    if value < 1:
        raise UsageError(f"{option} must be at least 1, got {value}")
    cpus = available_cpus()
    if tasks is not None and value > tasks and tasks <= cpus:
        raise UsageError(f"{option} {value}: at most {tasks}, one per task of this run")
    if value > cpus:
        more = f"; for more, name a cluster with {cluster}" if cluster else ""
        raise UsageError(f"{option} {value}: at most {cpus}, the CPUs available to this process{more}")
    return value
