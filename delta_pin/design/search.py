"""The design study: Optuna's samplers, ask-and-tell in batches, evaluations on an evaluator, resumable storage.

* ``objective="energy"`` (energy per cycle [J]), ``"time"`` (minimum cycle time [s]) or ``"sustained"`` (the
  sustained cycle time [s]: the highest rate kept up indefinitely, :func:`~delta_pin.cycle.sustained.sustained_rate`):
  TPE, seeded; ``"pareto"`` (energy per pick at the rate and the sustained cycle time): NSGA-II, seeded. The two
  objectives on the sustained rate evaluate it (:attr:`~delta_pin.design.evaluate.DesignProblem.sustained`).
  Both samplers get the constraints (workspace shortfall [m], rate shortfall [s]; ≤ 0 holds) through
  ``constraints_func``, so infeasible designs rank behind feasible ones by how far they miss. Their objective
  values are a penalty, :data:`PENALTY` × (1 + the summed violation), large and finite (Optuna's samplers need
  numbers).
* **Batches**: ``batch`` trials are asked, evaluated together by the evaluator (in order), then told in
  trial order. The sampler sees the same history whatever evaluates the batch, so for the same seed
  and batch size one worker and many give the same trials (a test checks it).
* **Storage**: any Optuna storage URL (default: an SQLite file); the study's settings (objective,
  variables and bounds, cylinder, task) are stored with it, and a run on a study made for other
  settings is refused. Running again resumes: ``trials`` more are added. The sampler's seed is
  ``seed`` + the number of trials already stored, so a resumed study does not repeat its first
  random designs. Trials left ``RUNNING`` by a killed run are marked failed and their designs
  evaluated first, so no finished trial is lost and no started one is skipped.
* **A run that stops** (an error, Ctrl-C, SIGTERM made a ``KeyboardInterrupt``) settles the storage
  before the exception goes on, with the interrupts held back: the trials it left running are marked
  failed and queued again (the next run evaluates them first), and if no trial of the study has
  finished, a study it created is deleted — and a SQLite file it created removed — so a run that
  fails before its first trial leaves no storage (nor a study that would refuse the next run's
  settings). :func:`check_storage` finds a bad URL, a missing directory or a study made for other
  settings before anything is computed or created.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import interrupts
from ..errors import InvalidParametersError
from .evaluate import DesignProblem, DesignResult
from .parallel import Evaluator, require

OBJECTIVES = ("energy", "time", "sustained", "pareto")
#: The objectives that need each design's sustained rate.
SUSTAINED_OBJECTIVES = ("sustained", "pareto")
#: The row key each single objective minimizes (``pareto``: energy, then the sustained cycle time).
OBJECTIVE_KEYS = {"energy": "energy_J", "time": "cycle_time_s", "sustained": "sustained_cycle_time_s"}
PENALTY = 1e9
"""Objective value of an infeasible trial, × (1 + its summed constraint violation)."""
DEFAULT_BATCH = 4
"""Trials asked and evaluated together."""
STARTUP_TRIALS = 10
"""TPE's random trials before it models the history."""
ROW_ATTR, CONSTRAINTS_ATTR, SETTINGS_ATTR = "row", "constraints", "delta_pin_settings"
SEED_MAX = 2**32 - 1
"""The largest seed the samplers take (NumPy's generators: 0 … 2³² − 1)."""

Progress = Callable[[int, int], None]
"""``progress(done, total)``: trials evaluated in this run so far, of those asked for."""


@dataclass(frozen=True)
class Trial:
    """One finished trial: its number in the study, its design and its metrics (a :meth:`DesignResult.row`)."""

    number: int
    row: dict[str, Any]

    @property
    def feasible(self) -> bool:
        return bool(self.row["feasible"])

    def value(self, objective: str) -> float:
        """The single objective (``energy``, ``time``, ``sustained``) [J or s] of a feasible trial (inf for an
        infeasible one)."""
        if not self.feasible:
            return math.inf
        return float(self.row[OBJECTIVE_KEYS[objective]])


@dataclass(frozen=True)
class StudyOutcome:
    """What a run of the study leaves: every finished trial of the study (this run's and earlier ones).

    Attributes:
        objective: ``energy``, ``time``, ``sustained`` or ``pareto``; variables: the varied names.
        trials: every COMPLETE trial in trial order; evaluated: how many this run evaluated.
        seconds: wall time of this run's evaluations [s].
    """

    objective: str
    variables: tuple[str, ...]
    trials: tuple[Trial, ...]
    evaluated: int
    seconds: float
    study_name: str = ""
    storage: str = ""
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def feasible(self) -> list[Trial]:
        return [t for t in self.trials if t.feasible]

    @property
    def designs_per_s(self) -> float:
        """This run's evaluations per second of wall time [1/s] (0 if it evaluated none)."""
        return self.evaluated / self.seconds if self.seconds > 0.0 else 0.0

    @property
    def best(self) -> Trial | None:
        """The feasible trial of least energy (``energy``, ``pareto``), least minimum cycle time (``time``) or least
        sustained cycle time (``sustained``); ties: the earliest. None without a feasible trial."""
        key = "energy" if self.objective == "pareto" else self.objective
        feasible = self.feasible
        return min(feasible, key=lambda t: (t.value(key), t.number)) if feasible else None

    @property
    def closest(self) -> Trial | None:
        """The infeasible trial that misses least (least summed violation), or None."""
        bad = [t for t in self.trials if not t.feasible]
        return min(bad, key=lambda t: (_violation(t.row), t.number)) if bad else None

    @property
    def time_key(self) -> str:
        """The time a Pareto front trades against energy: ``sustained`` when the trials have it, else ``time``
        (the minimum cycle time)."""
        return "sustained" if self.objective in SUSTAINED_OBJECTIVES else "time"

    def front(self) -> list[Trial]:
        """The feasible trials no other feasible trial beats in both energy and :attr:`time_key`, by time."""
        key = self.time_key
        pts = [(t.value("energy"), t.value(key), t) for t in self.feasible]
        out = [t for e, c, t in pts
               if not any((e2 <= e and c2 <= c) and (e2 < e or c2 < c) for e2, c2, _ in pts)]
        return sorted(out, key=lambda t: (t.value(key), t.number))


def _violation(row: dict[str, Any]) -> float:
    return max(0.0, float(row["workspace_shortfall_m"])) + max(0.0, float(row["rate_shortfall_s"]))


def for_objective(problem: DesignProblem, objective: str) -> DesignProblem:
    """``problem`` with :attr:`~delta_pin.design.evaluate.DesignProblem.sustained` set iff ``objective`` needs it."""
    _check_objective(objective)
    wanted = objective in SUSTAINED_OBJECTIVES
    return problem if problem.sustained == wanted else dataclasses.replace(problem, sustained=wanted)


def settings_of(problem: DesignProblem, objective: str) -> dict[str, Any]:
    """What a study is for (JSON values): a resumed run must match it."""
    return {"objective": objective,
            "bounds": {b.name: [b.low, b.high] for b in problem.space.bounds},
            "mass_scaling": problem.space.mass_scaling, "cylinder_m": [problem.diameter, problem.height],
            "payload_kg": problem.payload, "picks_per_min": problem.picks_per_min,
            "min_dexterity": problem.min_dexterity, "params": problem.params.as_dict(),
            "motor": problem.motor.as_dict(),
            "options": {"n_points": problem.options.n_points, "n_energy": problem.options.n_energy,
                        "margin": problem.options.margin, "mass_model": problem.options.mass_model}}


def _constraints(trial: Any) -> Sequence[float]:
    return tuple(trial.user_attrs.get(CONSTRAINTS_ATTR, (0.0, 0.0)))


def _values(result: DesignResult, objective: str) -> list[float]:
    if not result.feasible:
        penalty = PENALTY * (1.0 + _violation(result.row()))
        return [penalty, penalty] if objective == "pareto" else [penalty]
    row = result.row()
    if objective == "pareto":
        return [float(row["energy_J"]), float(row["sustained_cycle_time_s"])]
    return [float(row[OBJECTIVE_KEYS[objective]])]


def _json_row(row: dict[str, Any]) -> dict[str, Any]:
    """The row with plain JSON values (Optuna stores user attributes as JSON)."""
    return json.loads(json.dumps(row))


def check_seed(seed: object) -> int:
    """``seed`` if it is an integer the samplers take (0 … :data:`SEED_MAX`), else :class:`InvalidParametersError`."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
        raise InvalidParametersError(f"seed must be an integer in [0, {SEED_MAX}] (NumPy's seeds), got {seed!r}",
                                     "seed", seed)
    return seed


def sqlite_file(storage: str) -> Path | None:
    """The database file of a ``sqlite:///PATH`` storage URL (relative to the current directory, as SQLite
    opens it); None for another kind of storage, an in-memory database or a URL that does not parse."""
    try:
        from sqlalchemy.engine import make_url  # Optuna's own dependency

        url = make_url(storage)
    except Exception:  # SQLAlchemy raises several kinds for a malformed URL; open_study names it
        return None
    if url.get_backend_name() != "sqlite" or url.database in (None, "", ":memory:"):
        return None
    return Path(url.database)


def _storage(storage: str) -> Any:
    """Optuna's RDB storage of a URL, or :class:`InvalidParametersError` saying why it is rejected."""
    optuna = require("optuna")
    if "://" not in storage:
        raise InvalidParametersError(f"storage URL {storage!r} rejected: expected e.g. sqlite:///design.db",
                                     "storage", storage)
    try:
        return optuna.storages.RDBStorage(storage)
    except Exception as exc:  # Optuna and SQLAlchemy raise many kinds for a bad URL: all mean "rejected"
        raise InvalidParametersError(f"storage URL {storage!r} rejected: {' '.join(str(exc).split())[:200]}",
                                     "storage", storage) from None


def _check_settings(store: Any, problem: DesignProblem, objective: str, storage: str, study_name: str) -> bool:
    """Whether ``study_name`` exists in ``store``; :class:`InvalidParametersError` if it was made for other
    settings, saying how to start a new study instead."""
    existing = [s for s in store.get_all_studies() if s.study_name == study_name]
    if not existing:
        return False
    stored = existing[0].user_attrs.get(SETTINGS_ATTR)
    wanted = _json_row(settings_of(problem, objective))
    if stored is not None and stored != wanted:
        diff = sorted(k for k in wanted if wanted.get(k) != stored.get(k))
        raise InvalidParametersError(
            f"study {study_name!r} in {storage} was made for other settings ({', '.join(diff)} differ); to start a "
            "new study, give it another name (--study NAME) or another storage (--storage URL)", "study", study_name)
    return True


def _check_objective(objective: str) -> None:
    if objective not in OBJECTIVES:
        raise InvalidParametersError(f"unknown objective {objective!r}; expected one of {', '.join(OBJECTIVES)}",
                                     "objective", objective)


def check_storage(problem: DesignProblem, objective: str, storage: str, study_name: str = "design",
                  seed: int = 0) -> None:
    """What :func:`run_study` would refuse about its study, found before anything is computed and without
    creating anything: the objective, the seed, a SQLite file's directory, and — when the storage already
    exists — its URL and the settings of a study of that name.

    Raises:
        MissingDependencyError: Optuna is not installed.
        InvalidParametersError: as :func:`open_study`, or a SQLite file in a directory that does not exist.
    """
    require("optuna")
    _check_objective(objective)
    check_seed(seed)
    if "://" not in storage:
        _storage(storage)  # raises, naming the URL
    try:
        from sqlalchemy.engine import make_url  # Optuna's own dependency

        dialect: Any = make_url(storage).get_dialect()  # the URL and its database kind; no connection
        (getattr(dialect, "import_dbapi", None) or dialect.dbapi)()  # its driver (SQLAlchemy 2; 1.4: dbapi)
    except Exception as exc:  # SQLAlchemy raises several kinds for a malformed URL or an unknown kind
        raise InvalidParametersError(f"storage URL {storage!r} rejected: {' '.join(str(exc).split())[:200]}",
                                     "storage", storage) from None
    file = sqlite_file(storage)
    if file is None:
        return  # a server's database: opening it may create its tables, so it is opened by the run only
    if file.is_dir():
        raise InvalidParametersError(f"storage URL {storage!r}: {file} is a directory, not a database file", "storage",
                                     storage)
    if not file.exists():
        folder = file.parent
        if not folder.is_dir():
            raise InvalidParametersError(f"storage URL {storage!r}: no such directory {folder}", "storage", storage)
        try:  # os.access says yes to root even on a read-only file system: try it
            with tempfile.TemporaryFile(dir=folder):
                pass
        except OSError as exc:
            raise InvalidParametersError(f"storage URL {storage!r}: cannot write in {folder}: {exc.strerror}",
                                         "storage", storage) from None
        return
    with interrupts.deferred():  # reading only, but an interrupt inside SQLAlchemy gets logged with a traceback
        store = _storage(storage)
        try:
            _check_settings(store, problem, objective, storage, study_name)
        finally:
            store.engine.dispose()


def _open(problem: DesignProblem, objective: str, storage: str, study_name: str, seed: int,
          batch: int) -> tuple[Any, Any, bool]:
    """:func:`open_study`'s study, its storage object, and whether this call created the study."""
    optuna = require("optuna")
    _check_objective(objective)
    check_seed(seed)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)  # constraints_func, multivariate
    store = _storage(storage)
    directions = ["minimize", "minimize"] if objective == "pareto" else ["minimize"]
    existed = _check_settings(store, problem, objective, storage, study_name)
    done = len(store.get_all_trials(store.get_study_id_from_name(study_name), deepcopy=False)) if existed else 0
    sampler_seed = (seed + done) % (SEED_MAX + 1)  # a resumed study's draws start elsewhere, within the range
    if objective == "pareto":
        sampler = optuna.samplers.NSGAIISampler(seed=sampler_seed, population_size=max(4, 2 * batch),
                                                constraints_func=_constraints)
    else:
        sampler = optuna.samplers.TPESampler(seed=sampler_seed, n_startup_trials=STARTUP_TRIALS, multivariate=True,
                                             constraints_func=_constraints)
    study = optuna.create_study(storage=store, study_name=study_name, directions=directions, sampler=sampler,
                                load_if_exists=True)
    if not existed:
        study.set_user_attr(SETTINGS_ATTR, _json_row(settings_of(problem, objective)))
    return study, store, not existed


def open_study(problem: DesignProblem, objective: str, storage: str, study_name: str, seed: int,
               batch: int) -> Any:
    """Create or load the study ``study_name`` in ``storage`` with its seeded sampler.

    Raises:
        MissingDependencyError: Optuna is not installed.
        InvalidParametersError: an unknown objective, a seed outside 0 … :data:`SEED_MAX`, a storage URL
            Optuna rejects, a stored study made for other settings.
    """
    return _open(problem, objective, storage, study_name, seed, batch)[0]


def _recover(study: Any, store: Any) -> list[dict[str, float]]:
    """Mark trials a killed run left RUNNING as failed; their designs, to be evaluated first."""
    optuna = require("optuna")
    state = optuna.trial.TrialState
    study_id = store.get_study_id_from_name(study.study_name)
    redo = []
    for t in study.get_trials(deepcopy=False, states=(state.RUNNING,)):
        store.set_trial_state_values(store.get_trial_id_from_study_id_trial_number(study_id, t.number), state.FAIL)
        if t.params:
            redo.append(dict(t.params))
    return redo


def run_study(problem: DesignProblem, objective: str, trials: int, evaluator: Evaluator, *, storage: str,
              study_name: str = "design", seed: int = 0, batch: int = DEFAULT_BATCH,
              progress: Progress | None = None) -> StudyOutcome:
    """Add ``trials`` evaluated trials to the study (creating it if needed) and return all its trials.

    Args:
        problem: what stays fixed (its ``sustained`` set here for the objectives that need it); objective:
            ``energy``, ``time``, ``sustained`` or ``pareto``.
        trials: trials to add (≥ 1); evaluator: evaluates each batch (:mod:`delta_pin.design.parallel`).
        storage: an Optuna storage URL (``sqlite:///design.db``, ``postgresql://…``); study_name: its name.
        seed: the sampler's seed; batch: trials per batch (≥ 1).
        progress: ``progress(done, trials)`` after each batch.

    Raises:
        InvalidParametersError: trials or batch < 1, and what :func:`open_study` raises.
        MissingDependencyError: Optuna is not installed.
    """
    for name, value in (("trials", trials), ("batch", batch)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise InvalidParametersError(f"{name} must be an integer ≥ 1, got {value!r}", name, value)
    problem = for_objective(problem, objective)
    optuna = require("optuna")
    file = sqlite_file(storage)
    fresh = file is not None and not file.exists()  # this run creates the file: it may remove it again
    study, store, created, first = None, None, False, 0
    # the storage is written with the interrupts held back, so that one stops the run between transactions,
    # never inside one (SQLAlchemy would log the torn cursor); the evaluations are what an interrupt stops
    try:
        with interrupts.deferred():
            study, store, created = _open(problem, objective, storage, study_name, seed, batch)
            first = len(study.get_trials(deepcopy=False))  # the trials this run makes are numbered from here
            for params in _recover(study, store):
                study.enqueue_trial(params, skip_if_exists=False)
        distributions = {b.name: optuna.distributions.FloatDistribution(b.low, b.high) for b in problem.space.bounds}
        done, seconds = 0, 0.0
        if progress is not None:
            progress(0, trials)
        while done < trials:
            with interrupts.deferred():
                asked = [study.ask(distributions) for _ in range(min(batch, trials - done))]
            designs = [{n: float(t.params[n]) for n in problem.space.names} for t in asked]
            start = time.perf_counter()
            results = evaluator.map(problem, designs)
            seconds += time.perf_counter() - start
            with interrupts.deferred():
                for trial, result in zip(asked, results, strict=True):
                    row = _json_row(result.row())
                    trial.set_user_attr(ROW_ATTR, row)
                    trial.set_user_attr(CONSTRAINTS_ATTR, list(result.constraints))
                    study.tell(trial, _values(result, objective))
            done += len(asked)
            if progress is not None:
                progress(done, trials)
        with interrupts.deferred():
            return outcome(study, objective, problem.space.names, done, seconds, storage)
    except BaseException:
        with interrupts.deferred():
            _settle(store, storage, study_name, first, created, file if fresh else None)
        raise


def _settle(store: Any, storage: str, study_name: str, first: int, created: bool, fresh_file: Path | None) -> None:
    """After a run stopped: its trials still running → failed and queued again (their designs come first
    next time); no finished trial in the study → the study deleted if this run created it, or the SQLite
    file removed if this run created that.

    Works on a new connection (the run's may have been interrupted mid-transaction) and never raises: the
    exception that stopped the run is the one to report, and what this could not settle, the next run's
    recovery does (:func:`_recover`). A study it cannot read counts as finished: nothing that might hold a
    result is deleted.
    """
    optuna = require("optuna")
    state = optuna.trial.TrialState
    if store is not None:
        with contextlib.suppress(Exception):
            store.engine.dispose()
    if fresh_file is not None and not fresh_file.exists():
        return  # stopped before the storage was made
    finished = True
    with contextlib.suppress(Exception):
        again = optuna.storages.RDBStorage(storage)
        try:
            study = optuna.load_study(study_name=study_name, storage=again)
        except KeyError:  # stopped before the study was made
            finished = False
        else:
            trials = study.get_trials(deepcopy=False)
            finished = any(t.state == state.COMPLETE for t in trials)
            for t in trials:
                if t.number >= first and t.state == state.RUNNING:
                    study.tell(t.number, state=state.FAIL)
                    if t.params:
                        study.enqueue_trial(dict(t.params), skip_if_exists=False)
        finally:
            again.engine.dispose()  # no connection left open on a file about to go
    if finished:
        return
    with contextlib.suppress(Exception):
        if fresh_file is not None:
            for path in (fresh_file, *(fresh_file.with_name(fresh_file.name + x) for x in ("-journal", "-wal"))):
                path.unlink(missing_ok=True)
        elif created:
            optuna.delete_study(study_name=study_name, storage=storage)


def outcome(study: Any, objective: str, variables: tuple[str, ...], evaluated: int = 0, seconds: float = 0.0,
            storage: str = "") -> StudyOutcome:
    """The :class:`StudyOutcome` of a study as stored (COMPLETE trials with their rows)."""
    optuna = require("optuna")
    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    rows = tuple(Trial(t.number, dict(t.user_attrs[ROW_ATTR])) for t in complete if ROW_ATTR in t.user_attrs)
    return StudyOutcome(objective, variables, rows, evaluated, seconds, study.study_name, storage,
                        dict(study.user_attrs.get(SETTINGS_ATTR, {})))
