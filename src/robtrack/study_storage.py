"""A tuning study's storage (``study.db``) checked before it is trusted, and bound to its
``study.json``.

``robtrack tune`` keeps its study in Optuna's SQLite storage so that it resumes after a kill.
That file is an input like any other: it may be damaged (truncated, garbage, a folder, a FIFO),
foreign (another program's Optuna study) or edited. So:

- :func:`check_storage_file` opens nothing that is not a regular file starting with SQLite's
  header and passing SQLite's own ``quick_check`` (read-only, before Optuna sees it);
- :func:`storage_digest` is a SHA-256 over the settings and every completed trial (number,
  parameters with their distributions, values, user attributes), which ``study.json`` records
  after every round (``storage``); a resume trusts ``study.db`` only when ``study.json`` vouches
  for its trials (:func:`check_binding`);
- :func:`robtrack.tuning.checked_overrides` rebuilds a trial's scenario keys from its Optuna
  parameters, each checked to be one of the law's declared tunables, within its range: what
  reaches ``tuned.yaml`` is never a key or value the storage made up.

The study is worked on in memory (:func:`working_copy`) and written back to ``study.db`` once
per round (:meth:`StoredStudy.persist`): one transaction per round, as rows of Optuna's own
models, where Optuna's storage commits every parameter, attribute and constraint after looking
it up (898 commits for 24 trials; 36–47 ms of CPU a trial against 3–8 ms).

Every refusal is an :class:`robtrack.errors.InputError` (exit 2) naming the file, never quoting
it. What is out of scope (docs/security.md): a user who rewrites both files consistently can
forge a study; robtrack has no secret to sign them with.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robtrack.errors import InputError

#: the first 16 bytes of every SQLite 3 database file
SQLITE_HEADER = b"SQLite format 3\x00"
#: the study's name inside its storage
STUDY_NAME = "robtrack"


class UntrustedStudyError(InputError):
    """study.db holds what its study.json does not vouch for (or is not robtrack's study)."""


def check_storage_file(db: Path) -> None:
    """Refuse a ``study.db`` that is not a sound SQLite database (an absent or empty file is a
    new study). Opens it read-only and without blocking."""
    try:
        info = os.lstat(db)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise InputError(f"{db}: cannot read the study's storage ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{db}: the study's storage is not a regular file; nothing was changed")
    if info.st_size == 0:
        return
    try:
        fd = os.open(db, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOFOLLOW", 0))
        with os.fdopen(fd, "rb") as f:
            header = f.read(len(SQLITE_HEADER))
    except OSError as exc:
        raise InputError(f"{db}: cannot read the study's storage ({exc.strerror})") from None
    if header != SQLITE_HEADER:
        raise InputError(f"{db}: not an SQLite database (a tuning study's storage); "
                         "nothing was changed")  # fmt: skip
    import sqlite3

    try:
        with sqlite3.connect(f"{db.as_uri()}?mode=ro", uri=True, timeout=5.0) as connection:
            result = connection.execute("PRAGMA quick_check").fetchall()
        connection.close()
    except sqlite3.Error:
        raise InputError(f"{db}: a damaged SQLite database; nothing was changed") from None
    if result != [("ok",)]:
        raise InputError(f"{db}: a damaged SQLite database (SQLite's quick_check fails); "
                         "nothing was changed")  # fmt: skip


def open_study(db: Path, directions: list[str], sampler: Any) -> Any:
    """The Optuna study ``robtrack`` in ``db`` (created when absent), refusing a storage that
    Optuna cannot open or that holds any other study."""
    import optuna

    check_storage_file(db)
    # a storage this call creates has this Optuna's schema: its compatibility check (0.12 s,
    # paid by each of the report's 340 studies) can only pass; a study that exists is checked
    fresh = not db.exists() or db.stat().st_size == 0
    url = f"sqlite:///{db}"
    try:
        # one storage object for both calls: each RDBStorage set-up checks the schema (about
        # half a second)
        storage = optuna.storages.RDBStorage(url, skip_compatibility_check=fresh)
        names = optuna.study.get_all_study_names(storage=storage)
        if any(name != STUDY_NAME for name in names):
            raise UntrustedStudyError(f"{db}: holds a study robtrack did not create; "
                                      "nothing was changed (tune into another folder)")  # fmt: skip
        return optuna.create_study(storage=storage, study_name=STUDY_NAME,
                                   directions=directions, sampler=sampler,
                                   load_if_exists=True)  # fmt: skip
    except InputError:
        raise
    except Exception as exc:  # sqlalchemy's and Optuna's errors quote SQL and URLs: not shown
        from robtrack.errors import DiskFullError, disk_full_path

        if disk_full_path(exc) is not None:
            raise DiskFullError(str(db)) from None
        raise InputError(f"{db}: not a tuning study robtrack can open "
                         f"({type(exc).__name__}); nothing was changed") from None  # fmt: skip


def working_copy(stored: Any, sampler: Any) -> Any:
    """An in-memory study holding ``stored``'s attributes and trials, numbered as there.

    ``stored`` must hold finished trials only (:func:`retire_unfinished` first): a queued or
    running trial there would be a number the copy reuses."""
    import optuna

    memory = optuna.create_study(storage=optuna.storages.InMemoryStorage(),
                                 directions=stored.directions, sampler=sampler,
                                 study_name=STUDY_NAME)  # fmt: skip
    for key, value in stored.user_attrs.items():
        memory.set_user_attr(key, value)
    trials = sorted(stored.get_trials(deepcopy=False), key=lambda t: t.number)
    if any(not t.state.is_finished() for t in trials):
        raise ValueError("working_copy: the stored study holds unfinished trials")
    memory.add_trials([_without_pickles(t) for t in trials])
    if [t.number for t in memory.get_trials(deepcopy=False)] != [t.number for t in trials]:
        raise ValueError("working_copy: the stored trials are not numbered 0, 1, …")
    return memory


#: the system attributes in which Optuna's CMA-ES keeps its optimizer pickled (plain, separable,
#: with margin): never read back from a file
PICKLED_PREFIXES = ("cma:", "sepcma:", "cmawm:")


def _without_pickles(trial: Any) -> Any:
    """``trial`` without the system attributes CMA-ES would unpickle: study.db is an input, and
    a pickle from it would run whatever it was made to (study.json's digest vouches for the
    trials, not for who wrote both files). A resumed CMA-ES study so starts its optimizer again
    from the best feasible trial."""
    import copy

    kept = {k: v for k, v in trial.system_attrs.items() if not k.startswith(PICKLED_PREFIXES)}
    if len(kept) == len(trial.system_attrs):
        return trial
    clean = copy.copy(trial)
    clean.system_attrs = kept
    return clean


def retire_unfinished(stored: Any) -> int:
    """Mark every queued or running trial of ``stored`` failed (a killed process left it; the
    tuning queues what it still needs in its working copy); returns how many."""
    import optuna

    state = optuna.trial.TrialState
    unfinished = stored.get_trials(deepcopy=False, states=(state.WAITING, state.RUNNING))
    for trial in unfinished:
        stored._storage.set_trial_state_values(trial._trial_id, state=state.FAIL)
    return len(unfinished)


class StoredStudy:
    """The study in ``study.db`` as the tuning writes it: the Optuna study, and how many trials
    it holds (counted once; then by what :meth:`persist` added, rather than read back)."""

    def __init__(self, study: Any) -> None:
        self.study = study
        self.held = len(study.get_trials(deepcopy=False))

    def persist(self, trials: Sequence[Any]) -> int:
        """Write the finished ``trials`` (a working copy's, by number) the storage does not
        hold yet, up to the first unfinished one (a queued trial is asked, and numbered, in
        order, so what a round finished is a prefix); returns how many were written. A kill
        mid-round loses that round's trials only: the stored ones stay numbered as the copy
        numbered them."""
        new = []
        for trial in trials[self.held :]:
            if not trial.state.is_finished():
                break
            new.append(trial)
        if new:
            _add_finished(self.study, new)
            self.held += len(new)
        return len(new)


@dataclass(frozen=True)
class Snapshot:
    """A study's trials as a round left them (Optuna's finished trials do not change)."""

    #: every trial, by number (the finished ones a prefix but for queued ones)
    trials: list[Any]
    #: the completed trials, by number
    complete: list[Any]
    #: the Pareto front (a two-objective study; else empty)
    best_trials: list[Any]
    sampler: str

    @classmethod
    def of(cls, study: Any) -> Snapshot:
        import optuna

        front = list(study.best_trials) if len(study.directions) > 1 else []
        trials = sorted(study.get_trials(deepcopy=False), key=lambda t: t.number)
        complete = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
        return cls(trials, complete, front, type(study.sampler).__name__)


class RoundWriter:
    """Writes a study's rounds to disk on one thread while the next round runs (the storage's
    transaction, then the outputs that vouch for it), so the workers do not wait on them. One
    write at a time, in round order; leaving the ``with`` waits for the last, and a failed write
    raises on the next submit or there."""

    def __init__(self) -> None:
        from concurrent.futures import ThreadPoolExecutor

        self._pool = ThreadPoolExecutor(1, thread_name_prefix="robtrack-study-writer")
        self.last: Any = None

    def submit(self, write: Callable[[], dict[str, Any]]) -> None:
        if self.last is not None:
            self.last.result()
        self.last = self._pool.submit(write)

    def __enter__(self) -> RoundWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        # an interrupted study still completes the write under way: study.db and study.json
        # stay a pair a resume trusts
        self._pool.shutdown(wait=True)
        if exc[0] is None and self.last is not None:
            self.last.result()


def _add_finished(stored: Any, trials: Sequence[Any]) -> None:
    """Add finished ``trials`` to ``stored``'s SQLite storage in one transaction, as rows of
    Optuna's own models, numbered as they are. Optuna's ``add_trial`` writes the same rows but
    looks each parameter and attribute up first (a parameter's lookup scans the study's earlier
    ones), about 50 statements and 36–47 ms of CPU a trial, which the workers of a 2-core
    machine miss; these trials come from the working copy, where Optuna already checked them."""
    from optuna.distributions import distribution_to_json
    from optuna.storages._rdb import models
    from optuna.storages._rdb.storage import _create_scoped_session

    backend = getattr(stored._storage, "_backend", stored._storage)  # under the cache
    with _create_scoped_session(backend.scoped_session) as session:
        rows = [models.TrialModel(number=t.number, study_id=stored._study_id, state=t.state,
                                  datetime_start=t.datetime_start,
                                  datetime_complete=t.datetime_complete)
                for t in trials]  # fmt: skip
        session.add_all(rows)
        session.flush()  # the rows' trial ids
        for trial, row in zip(trials, rows, strict=True):
            tid = row.trial_id
            for name, value in trial.params.items():
                distribution = trial.distributions[name]
                session.add(models.TrialParamModel(
                    trial_id=tid, param_name=name,
                    param_value=distribution.to_internal_repr(value),
                    distribution_json=distribution_to_json(distribution)))  # fmt: skip
            for objective, value in enumerate(trial.values or []):
                stored_value, kind = models.TrialValueModel.value_to_stored_repr(value)
                session.add(models.TrialValueModel(
                    trial_id=tid, objective=objective, value=stored_value,
                    value_type=kind))  # fmt: skip
            for step, value in trial.intermediate_values.items():
                stored_value, kind = (
                    models.TrialIntermediateValueModel.intermediate_value_to_stored_repr(value)
                )
                session.add(models.TrialIntermediateValueModel(
                    trial_id=tid, step=step, intermediate_value=stored_value,
                    intermediate_value_type=kind))  # fmt: skip
            for model, attrs in (
                (models.TrialUserAttributeModel, trial.user_attrs),
                (models.TrialSystemAttributeModel, trial.system_attrs),
            ):
                for key, value in attrs.items():
                    session.add(model(trial_id=tid, key=key, value_json=json.dumps(value)))


def _trial_record(trial: Any) -> dict[str, Any]:
    from optuna.distributions import distribution_to_json

    return {
        "number": trial.number,
        "params": {k: trial.params[k] for k in sorted(trial.params)},
        "distributions": {
            k: distribution_to_json(trial.distributions[k]) for k in sorted(trial.distributions)
        },
        "values": list(trial.values or []),
        "user_attrs": trial.user_attrs,
    }


def storage_digest(settings: dict[str, Any], trials: Sequence[Any]) -> str:
    """SHA-256 over the study's settings and ``trials`` (completed, in number order)."""
    text = json.dumps({"settings": settings, "trials": [_trial_record(t) for t in trials]},
                      sort_keys=True, allow_nan=True, default=str)  # fmt: skip
    return hashlib.sha256(text.encode()).hexdigest()


def binding(settings: dict[str, Any], complete: Sequence[Any]) -> dict[str, Any]:
    """study.json's ``storage`` entry for a study whose completed trials are ``complete``."""
    ordered = sorted(complete, key=lambda t: t.number)
    return {"trials": len(ordered), "sha256": storage_digest(settings, ordered)}


def check_binding(db: Path, record: Path, study: Any, settings: dict[str, Any],
                  slack: int) -> None:  # fmt: skip
    """Refuse to resume ``study`` (stored in ``db``) unless ``record`` (study.json) vouches for
    it: the settings recorded in the storage, and the storage's completed trials, the first
    ``storage.trials`` of which must have the recorded digest. At most ``slack`` completed
    trials may follow them (a kill between a round's tells and its study.json)."""
    import optuna

    complete = sorted(study.get_trials(deepcopy=False,
                                       states=(optuna.trial.TrialState.COMPLETE,)),
                      key=lambda t: t.number)  # fmt: skip
    stored = study.user_attrs.get("settings")
    if stored is None:
        if study.get_trials(deepcopy=False):
            raise UntrustedStudyError(f"{db}: its trials have no settings record (not a study "
                                      "robtrack wrote, or an edited one); nothing was changed "
                                      "(tune into another folder)")  # fmt: skip
        return
    if stored != settings:
        return  # the caller tells of other settings (OtherStudyError)
    if not complete:
        return
    vouched = _read_record(record, db)
    entry = vouched.get("storage") if isinstance(vouched, dict) else None
    if (not isinstance(entry, dict) or not isinstance(entry.get("trials"), int)
            or not isinstance(entry.get("sha256"), str)):  # fmt: skip
        raise UntrustedStudyError(f"{record}: does not vouch for the trials of {db.name} (no "
                                  "storage digest); nothing was changed (tune into another "
                                  "folder)")  # fmt: skip
    count = entry["trials"]
    if (vouched.get("settings") != settings or not 0 <= count <= len(complete)
            or len(complete) - count > slack
            or storage_digest(settings, complete[:count]) != entry["sha256"]):  # fmt: skip
        raise UntrustedStudyError(f"{db}: its trials are not the ones {record.name} vouches "
                                  "for (edited or foreign); nothing was changed (tune into "
                                  "another folder)")  # fmt: skip


def _read_record(record: Path, db: Path) -> Any:
    from robtrack.files import read_regular_file

    if not os.path.lexists(record):
        raise UntrustedStudyError(f"{db}: has trials but no {record.name} beside it to vouch "
                                  "for them; nothing was changed (tune into another "
                                  "folder)")  # fmt: skip
    text = read_regular_file(record, 64_000_000)
    try:
        return json.loads(text)
    except ValueError:
        raise InputError(f"{record}: not JSON; nothing was changed") from None
