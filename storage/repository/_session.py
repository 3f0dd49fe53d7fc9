"""The repository's engine and sessions, and the one retry loop of its write transactions.

Every write goes through :meth:`Sessions._run_in_transaction`: a write transaction (``BEGIN IMMEDIATE``
on SQLite, see :mod:`storage.engine`) tried again, up to ``max_retries`` times, after a failure its
caller's policy calls a lost race (a unique constraint hit by a concurrent writer, a serialization
failure or a deadlock).
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

from sqlalchemy import Engine
from sqlalchemy.exc import DBAPIError, IntegrityError, OperationalError
from sqlalchemy.orm import Session

from storage.blobs import LocalBlobStore
from storage.engine import WRITE
from w2m_core.errors import StorageError

__all__ = ["RetryIf", "Sessions", "database_error", "is_transient"]

T = TypeVar("T")

_RETRY_SQLSTATES = {"40001", "40P01"}  # serialization failure, deadlock

RetryIf = Callable[[DBAPIError, int, bool], bool]
"""A retry policy: ``(error, attempt, last) -> bool``.

``attempt`` counts from 1 and ``last`` says whether it was the last one. True tries again; False
re-raises the error as it is; the policy may also raise another error itself (a ``StorageError``).
"""


def is_transient(exc: DBAPIError) -> bool:
    """Whether a database error may pass on its own (serialization failure, deadlock, locked SQLite)."""
    code = getattr(exc.orig, "sqlstate", None)
    return code in _RETRY_SQLSTATES or "database is locked" in str(exc.orig)


def database_error(exc: DBAPIError) -> StorageError:
    """The :class:`~w2m_core.errors.StorageError` that reports a failed database call."""
    return StorageError(f"the database failed: {exc.orig}")


class Sessions:
    """The engine, the blob store and the contributor key, with read and write sessions.

    Parameters
    ----------
    engine : a SQLAlchemy engine (:func:`storage.engine.make_engine`), its schema at head.
    blobs : where raw uploads go.
    contributor_key : the secret of the keyed hash that turns device ids into contributor ids (at
        least 16 bytes).
    max_retries : attempts of a write that loses a race before giving up.
    """

    def __init__(
        self, engine: Engine, blobs: LocalBlobStore, contributor_key: bytes, *, max_retries: int = 8
    ) -> None:
        if len(contributor_key) < 16:
            raise StorageError("the contributor key must be at least 16 bytes")
        self.engine = engine
        self.blobs = blobs
        self._key = contributor_key
        self.max_retries = max_retries
        self._postgres = engine.dialect.name == "postgresql"

    @contextmanager
    def _read(self) -> Iterator[Session]:
        """A session in a read transaction."""
        with Session(self.engine, expire_on_commit=False) as s, s.begin():
            yield s

    @contextmanager
    def _write(self) -> Iterator[Session]:
        """A session in a write transaction; a database failure that will not pass raises StorageError.

        A transient failure (:func:`is_transient`) is raised as it is, for the caller to retry.
        """
        try:
            with self.engine.connect() as conn:
                conn.execution_options(**WRITE)
                with Session(bind=conn, expire_on_commit=False) as s, s.begin():
                    yield s
        except OperationalError as exc:
            if is_transient(exc):
                raise
            raise database_error(exc) from exc

    def _run_in_transaction(
        self,
        body: Callable[[Session], T],
        *,
        retry_if: RetryIf,
        gave_up: str,
        backoff: bool = False,
    ) -> T:
        """``body`` in a write transaction, tried again after the failures that ``retry_if`` accepts.

        Parameters
        ----------
        body : the work of one attempt, given the session; its result is returned after the commit.
        retry_if : the policy for an ``IntegrityError`` or a transient ``OperationalError``
            (:data:`RetryIf`).
        gave_up : the message of the ``StorageError`` raised when ``max_retries`` attempts all failed
            and were all retried.
        backoff : sleep between attempts, 10 ms doubling up to 1 s, each times a random factor in
            [1, 2) so that racing writers drift apart.

        Raises
        ------
        StorageError
            ``gave_up``, or what ``retry_if`` raises.
        """
        delay_s = 0.01
        for attempt in range(self.max_retries):
            try:
                with self._write() as s:
                    return body(s)
            except (IntegrityError, OperationalError) as exc:
                if not retry_if(exc, attempt + 1, attempt == self.max_retries - 1):
                    raise
            if backoff:
                time.sleep(delay_s * (1 + random.random()))
                delay_s = min(delay_s * 2, 1.0)
        raise StorageError(gave_up)
