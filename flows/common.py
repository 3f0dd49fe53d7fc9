"""What the flows share: the repository of a run, the retry rule, and the run summaries."""

from __future__ import annotations

import functools
import logging
import os
import time
import weakref
from collections.abc import Callable, Sequence
from typing import Any, ParamSpec, TypeVar

from prefect import Task, task
from prefect.client.schemas.objects import State, TaskRun
from sqlalchemy.exc import DataError, DBAPIError, IntegrityError, NotSupportedError, ProgrammingError

from storage.repository import Repository
from storage.settings import StorageSettings
from w2m_core.errors import InvalidInputError, StorageError, StorageSettingsError, W2MError

log = logging.getLogger(__name__)

RETRY_DELAYS_S = [1.0, 2.0, 4.0]
"""Waits between the attempts of a task that hit a transient failure (database busy or away, I/O)."""


INBOX_ENV = "W2M_INBOX"


def resolve_inbox(inbox: str | None) -> str:
    """The inbox of a run: the parameter, else ``W2M_INBOX``.

    Raises
    ------
    InvalidInputError
        Neither is set.
    """
    value = inbox or os.environ.get(INBOX_ENV)
    if not value:
        raise InvalidInputError(f"no inbox given; pass one or set {INBOX_ENV} on the worker")
    return value


def settings_for(database_url: str | None, blob_root: str | None) -> StorageSettings:
    """The storage settings of a run: the flow's parameters where given, else the environment."""
    kwargs: dict[str, Any] = {}
    if database_url:
        kwargs["database_url"] = database_url
    if blob_root:
        kwargs["blob_root"] = blob_root
    return StorageSettings(**kwargs)


@functools.lru_cache(maxsize=8)
def _repository(database_url: str, blob_root: str, key: bytes, create_folder: bool) -> Repository:
    from storage.blobs import LocalBlobStore
    from storage.engine import check_connection, make_engine
    from storage.migrate import ensure_schema

    engine = make_engine(database_url, create_folder=create_folder)
    check_connection(engine, delays_s=())  # the task around it retries; a failure names the database
    ensure_schema(engine)
    repo = Repository(engine, LocalBlobStore(blob_root), key)
    _MADE.add(repo)
    return repo


_MADE: weakref.WeakSet[Repository] = weakref.WeakSet()
"""The repositories made and not yet collected (those the cache dropped go when unused)."""


def forget_repositories() -> None:
    """Close this process's shared repositories (their engines' pools); the next tasks open new ones.

    For a process that drops or replaces a database it has used (a benchmark that starts each run on
    a fresh database): a cached engine would go on with the old schema or the deleted file.
    """
    _repository.cache_clear()
    for repo in list(_MADE):
        repo.engine.dispose()
    _MADE.clear()


def repository(settings: StorageSettings) -> Repository:
    """One repository (engine and pool) per process and database, shared by the tasks it runs."""
    return _repository(
        settings.resolved_database_url(),
        str(settings.resolved_blob_root()),
        settings.contributor_key_bytes(),
        settings.uses_default_database,
    )


def is_transient(exc: BaseException | None) -> bool:
    """Whether a failure is worth another attempt: the database or the file system, not the data.

    Our own errors say what they are: only :class:`StorageError` is transient, but not its
    :class:`~w2m_core.errors.StorageSettingsError` (settings that name storage that is not there); a
    walk2map error that also is an ``OSError`` (a recording file that is not there, erased data) is not. A database error
    about the data or the statement (``DataError``: a NUL byte or a value too long for PostgreSQL;
    ``IntegrityError``; ``ProgrammingError``; ``NotSupportedError``) fails the same way every time, so
    it is not transient either; the others (a connection lost, a lock, a serialization failure) are.
    """
    if isinstance(exc, W2MError):
        return isinstance(exc, StorageError) and not isinstance(exc, StorageSettingsError)
    if isinstance(exc, (DataError, IntegrityError, ProgrammingError, NotSupportedError)):
        return False
    return isinstance(exc, (DBAPIError, OSError, TimeoutError))


def retry_transient(task: Task[..., Any], task_run: TaskRun, state: State[Any]) -> bool:
    """Prefect ``retry_condition_fn``: retry transient failures only (bad data is never retried)."""
    try:
        state.result()
    except BaseException as exc:
        retry = is_transient(exc)
        log.warning(
            "%s failed (%s: %s); %s",
            task_run.name,
            type(exc).__name__,
            exc,
            "retrying" if retry else "not retried",
        )
        return retry
    return False


P = ParamSpec("P")
R = TypeVar("R")


T = TypeVar("T")


def lanes(items: Sequence[T], n: int) -> list[list[T]]:
    """``items`` dealt round-robin into at most ``n`` lanes, one task each (every lane non-empty).

    A flow's work in a few lanes makes a few task runs, not one per item: each task run costs the
    Prefect server tens of milliseconds of CPU (docs/benchmarks.md, throughput, sixth pass).

    >>> lanes(["a", "b", "c"], 2)
    [['a', 'c'], ['b']]
    """
    return [list(items[k::n]) for k in range(min(n, len(items)))]


def call_retrying(fn: Callable[[], R], what: str) -> R:
    """``fn()``, called again after each transient failure (:func:`is_transient`), as a task is.

    It waits :data:`RETRY_DELAYS_S` between the attempts; the last attempt's error, or the first
    that is not transient, is raised. ``what`` names the work in the warnings.
    """
    for delay in RETRY_DELAYS_S:
        try:
            return fn()
        except Exception as exc:
            if not is_transient(exc):
                raise
            log.warning("%s failed (%s: %s); retrying in %g s", what, type(exc).__name__, exc, delay)
            time.sleep(delay)
    return fn()


def retrying_task(name: str, task_run_name: str | None = None) -> Callable[[Callable[P, R]], Task[P, R]]:
    """A Prefect task retried on transient failures, never on bad data.

    Retries follow :func:`retry_transient`, waiting :data:`RETRY_DELAYS_S` between attempts.
    """
    return task(
        name=name,
        task_run_name=task_run_name,
        retries=len(RETRY_DELAYS_S),
        retry_delay_seconds=RETRY_DELAYS_S,
        retry_condition_fn=retry_transient,
    )
