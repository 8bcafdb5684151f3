"""Evaluating batches of designs: in this process, or on Dask distributed (the optional extra ``design``).

An evaluator maps :func:`~delta_pin.design.evaluate.evaluate_design` over a batch and returns the
results in the batch's order, so the study's history does not depend on which worker finished first.

* :class:`InlineEvaluator`: one after the other, here.
* :class:`DaskEvaluator`: on a Dask cluster — by default a ``LocalCluster`` of ``workers`` processes
  with one thread each (the numerics release no GIL worth sharing; processes scale), started and
  closed by the evaluator, without a dashboard (no port left open); or, with ``scheduler``, an
  existing cluster's scheduler address (``tcp://host:8786``), so a study outgrows one machine without
  changing code. The problem is sent to every worker once (``scatter``), then only the designs move.
  Before any work the existing cluster's workers are asked which ``delta_pin`` they import: none within
  ``timeout``, one without it or with another version is refused, naming the worker (without the check
  the first batch would end in a traceback from the worker's unpickling, or mix two versions' numbers).

**Interrupts.** Ctrl-C (SIGINT, to the whole process group from a terminal) or SIGTERM at any moment
leaves no process and no semaphore behind: the LocalCluster starts and closes with both signals held
back (:func:`delta_pin.interrupts.deferred`; delivered as soon as it is up, or closed), and its threads and worker
processes are started with both blocked, so only this process reacts — by closing the cluster, whose
workers then stop cleanly instead of dying mid-start with a traceback each.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from multiprocessing import resource_tracker
from types import ModuleType, TracebackType
from typing import Any, Protocol

from .. import interrupts
from ..errors import InvalidParametersError, MissingDependencyError
from .evaluate import DesignProblem, DesignResult, evaluate_design

INSTALL = 'pip install "delta_pin[design]"'
"""What installs the optional extra (Optuna and Dask distributed)."""
CONNECT_TIMEOUT_S = 10.0
"""How long to wait for an existing scheduler before giving up [s]."""


def require(module: str) -> ModuleType:
    """Import an optional dependency of the design extra, or raise :class:`MissingDependencyError` naming it.

    Args:
        module: ``"optuna"`` or ``"distributed"``.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(
            f"the design study needs {module} ({exc.msg}); install it with: {INSTALL}", module, INSTALL) from None


class Evaluator(Protocol):
    """Evaluates batches of designs for a study; ``workers`` is how many run at once."""

    workers: int

    def map(self, problem: DesignProblem, designs: Sequence[dict[str, float]]) -> list[DesignResult]:
        """The results of ``designs`` (each name → SI value), in order."""
        ...


class InlineEvaluator:
    """Evaluates each design in turn, in the calling process."""

    workers = 1

    def map(self, problem: DesignProblem, designs: Sequence[dict[str, float]]) -> list[DesignResult]:
        return [evaluate_design(problem, d) for d in designs]

    def __enter__(self) -> InlineEvaluator:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        return None

    def close(self) -> None:
        return None


class DaskEvaluator:
    """Evaluates batches on Dask distributed; a context manager (or call :meth:`close`).

    Args:
        workers: processes of the LocalCluster it starts (≥ 1; ignored with ``scheduler``).
        scheduler: the address of an existing scheduler; None starts a LocalCluster.
        timeout: seconds to wait for that scheduler [s].

    Raises:
        MissingDependencyError: Dask distributed is not installed.
        InvalidParametersError: workers < 1, or the scheduler does not answer within ``timeout`` (the
            address in the message).
    """

    def __init__(self, workers: int = 2, scheduler: str | None = None, timeout: float = CONNECT_TIMEOUT_S) -> None:
        distributed = require("distributed")
        self._cluster: Any = None
        self._client: Any = None
        self.address = scheduler
        if scheduler is None:
            if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
                raise InvalidParametersError(f"workers must be an integer ≥ 1, got {workers!r}", "workers", workers)
            try:
                self._start(distributed, workers)
            except BaseException:  # an interrupt delivered on leaving the start: the cluster is up, close it
                self.close()
                raise
        else:
            try:
                self._client = distributed.Client(scheduler, timeout=timeout, set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise InvalidParametersError(
                    f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s ({type(exc).__name__})",
                    "scheduler", scheduler) from None
            except ValueError as exc:
                raise InvalidParametersError(f"bad Dask scheduler address {scheduler!r}: {exc}", "scheduler",
                                             scheduler) from None
            try:
                check_workers(self._client, scheduler, timeout)
            except BaseException:
                self.close()
                raise
        info = self._client.scheduler_info()
        self.workers = max(1, len(info.get("workers", {})))
        self._problem: tuple[DesignProblem, Any] | None = None

    def _start(self, distributed: ModuleType, workers: int) -> None:
        """The LocalCluster and its client, started with the interrupts held back and blocked (module doc)."""
        # the workers inherit the environment: one BLAS thread each, so N processes use N cores
        env = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
        # multiprocessing's resource tracker, started on first need, unblocks both signals in the thread that
        # starts it (it blocks them around its spawn, then unblocks rather than restores): start it here, first
        resource_tracker.ensure_running()
        with interrupts.deferred(block=True):
            # without a dashboard the scheduler still serves its health routes over HTTP, by default on port
            # 8787, and a second study on the machine then warns in four lines that the port is taken
            self._cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                     host="127.0.0.1", dashboard_address=None, silence_logs=40,
                                                     scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                                     env=env)
            self._client = distributed.Client(self._cluster, set_as_default=False)

    def map(self, problem: DesignProblem, designs: Sequence[dict[str, float]]) -> list[DesignResult]:
        if self._problem is None or self._problem[0] != problem:
            self._problem = (problem, self._client.scatter(problem, broadcast=True))
        futures = self._client.map(evaluate_design, [self._problem[1]] * len(designs), list(designs), pure=False)
        results: list[DesignResult] = self._client.gather(futures)
        return results

    def close(self) -> None:
        """Close the client, and the LocalCluster it started (its worker processes end and are joined), with
        the interrupts held back: a second Ctrl-C does not leave the workers half-closed."""
        with interrupts.deferred():
            if self._client is not None:
                self._client.close()
                self._client = None
            if self._cluster is not None:
                self._cluster.close()
                self._cluster = None

    def __enter__(self) -> DaskEvaluator:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close()


# evaluated on each worker by the builtin eval: a probe defined in this package could not even be unpickled on a
# worker that lacks it, which is the case the probe is for
_PROBE = "__import__('delta_pin').__version__"


def check_workers(client: Any, scheduler: str, timeout: float) -> None:
    """Wait up to ``timeout`` [s] for a worker of ``scheduler``, then check that every registered worker imports
    this version of ``delta_pin``.

    Raises:
        InvalidParametersError: no worker registered within ``timeout`` (the address in the message).
        MissingDependencyError: a worker cannot import ``delta_pin``, or imports another version (the worker's
            address and what it has in the message).
    """
    # the package's version from the loaded package (always loaded before its submodules): importing it from here
    # would make the design layer depend on everything the package's root imports
    version_here = sys.modules[__name__.partition(".")[0]].__version__
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise InvalidParametersError(f"the Dask scheduler at {scheduler} has no worker after {timeout:g} s; start "
                                     f"one with: dask worker {scheduler}", "scheduler", scheduler) from None
    found = client.run(eval, _PROBE, on_error="return")
    install = "install the same delta_pin (with the design extra) on every worker"
    for worker, version in sorted(found.items()):
        if isinstance(version, BaseException):
            raise MissingDependencyError(
                f"the Dask worker {worker} cannot import delta_pin ({type(version).__name__}: {version}); {install}",
                "delta_pin", install) from None
        if version != version_here:
            raise MissingDependencyError(
                f"the Dask worker {worker} has delta_pin {version}, this process {version_here}; {install}",
                "delta_pin", install, found_version=str(version))


def make_evaluator(workers: int = 1, scheduler: str | None = None) -> InlineEvaluator | DaskEvaluator:
    """The evaluator of the command's ``--workers N`` / ``--scheduler ADDRESS``: N = 1 without a scheduler
    runs in-process, anything else on Dask."""
    if scheduler is None and workers == 1:
        return InlineEvaluator()
    return DaskEvaluator(workers, scheduler)
