"""Engines for the two backends.

SQLite (the embedded default): WAL journal, a 30 s busy timeout, foreign keys on, and write
transactions opened with ``BEGIN IMMEDIATE`` so two writers queue instead of failing. PostgreSQL:
``postgresql+psycopg`` (psycopg 3) with pre-ping, a 10 s connect timeout, TCP keepalives and a TCP
user timeout (``POSTGRES_CONNECT_ARGS``), so that a server that vanishes without closing the
connection (a network partition, a dropped NAT entry) fails the query within about a minute, and the
flows' retries take over, instead of hanging it forever.
"""

from __future__ import annotations

import sqlite3
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import URL, Connection, make_url
from sqlalchemy.exc import ArgumentError, InterfaceError, OperationalError

from storage.extras import import_extra
from w2m_core.errors import DatabaseUnavailableError, StorageError, StorageSettingsError

__all__ = ["CONNECT_RETRY_DELAYS_S", "WRITE", "check_connection", "make_engine", "normalise_url"]

WRITE = {"w2m_write": True}
"""Execution options of a connection that writes (``BEGIN IMMEDIATE`` on SQLite)."""

SQLITE_BUSY_TIMEOUT_MS = 30_000

POSTGRES_CONNECT_ARGS: dict[str, int] = {
    "connect_timeout": 10,  # s
    "keepalives": 1,
    "keepalives_idle": 30,  # s of silence before the first probe
    "keepalives_interval": 10,  # s between probes
    "keepalives_count": 3,
    "tcp_user_timeout": 60_000,  # ms that sent data may stay unacknowledged
}
"""libpq connection parameters for every PostgreSQL engine (overridable with ``connect_args``)."""


def normalise_url(url: str | URL) -> URL:
    """The URL with the psycopg 3 driver for PostgreSQL; rejects backends other than the two.

    Raises
    ------
    StorageError
        The URL cannot be parsed or names an unsupported backend.
    """
    try:
        u = make_url(url)
    except ArgumentError as exc:
        raise StorageError(f"W2M_DATABASE_URL {url!r} is not a database URL ({exc})") from exc
    if u.get_backend_name() == "postgresql":
        u = u.set(drivername="postgresql+psycopg")  # psycopg 3, whatever the URL named
    elif u.get_backend_name() != "sqlite":
        raise StorageError(
            f"database backend {u.get_backend_name()!r} is not supported; use sqlite:///PATH or "
            "postgresql+psycopg://USER@HOST/DB"
        )
    return u


def _sqlite_connect(dbapi_conn: sqlite3.Connection, _record: Any) -> None:
    dbapi_conn.isolation_level = None  # we emit BEGIN ourselves
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
    cur.execute("PRAGMA foreign_keys=ON")
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.close()


def _sqlite_begin(conn: Connection) -> None:
    write = conn.get_execution_options().get("w2m_write", False)
    conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")


def make_engine(url: str | URL, *, create_folder: bool = False, **kwargs: Any) -> Engine:
    """An engine for ``url`` with the backend's settings (see the module docstring).

    A SQLite file's folder is created when missing only with ``create_folder`` (the default database
    in the data directory); a URL someone wrote that names a missing folder is refused, since a typo
    would otherwise start an empty database beside the real one. Extra keyword arguments go to
    :func:`sqlalchemy.create_engine`.

    Raises
    ------
    StorageError
        The URL cannot be parsed or names an unsupported backend.
    StorageSettingsError
        The URL names a SQLite file in a folder that does not exist (without ``create_folder``).
    storage.extras.MissingExtraError
        A PostgreSQL URL without psycopg installed (``pip install 'walk2map[postgres]'``).
    """
    u = normalise_url(url)
    if u.get_backend_name() == "sqlite":
        if u.database and u.database != ":memory:":
            folder = Path(u.database).expanduser().parent
            if create_folder:
                try:
                    folder.mkdir(parents=True, exist_ok=True)
                except OSError as exc:
                    raise StorageError(
                        f"cannot create the database folder {folder} ({exc}); set W2M_DATA_DIR"
                    ) from exc
            elif not folder.is_dir():
                raise StorageSettingsError(
                    f"the folder {folder} of the SQLite database {u.database} does not exist; create it "
                    "(mkdir -p) or correct W2M_DATABASE_URL"
                )
        kwargs.setdefault(
            "connect_args", {"check_same_thread": False, "timeout": SQLITE_BUSY_TIMEOUT_MS / 1000}
        )
        engine = create_engine(u, **kwargs)
        event.listen(engine, "connect", _sqlite_connect)
        event.listen(engine, "begin", _sqlite_begin)
        return engine
    import_extra("psycopg", "postgres")  # the driver, without which SQLAlchemy raises a bare ImportError
    kwargs.setdefault("pool_pre_ping", True)
    kwargs.setdefault("connect_args", dict(POSTGRES_CONNECT_ARGS))
    return create_engine(u, **kwargs)


CONNECT_RETRY_DELAYS_S = (1.0, 2.0, 4.0)
"""Waits between the attempts to reach the database before a command gives up (seven seconds in all)."""


def check_connection(engine: Engine, delays_s: Sequence[float] | None = None) -> None:
    """Reach the database of ``engine``, retrying after each of ``delays_s``.

    ``delays_s`` are seconds; the default is :data:`CONNECT_RETRY_DELAYS_S`.

    Raises
    ------
    DatabaseUnavailableError
        Every attempt failed; the message names the URL (its password hidden) and the last reason.
    """
    delays_s = CONNECT_RETRY_DELAYS_S if delays_s is None else delays_s
    last: OperationalError | InterfaceError | None = None
    for k in range(len(delays_s) + 1):
        try:
            with engine.connect():
                return
        except (OperationalError, InterfaceError) as exc:
            last = exc
            if k < len(delays_s):
                time.sleep(delays_s[k])
    reason = str(getattr(last, "orig", None) or last).strip().splitlines()[0] if last is not None else ""
    raise DatabaseUnavailableError(
        f"cannot reach the database {engine.url.render_as_string(hide_password=True)} after "
        f"{len(delays_s) + 1} attempts ({reason}); check W2M_DATABASE_URL and that the server is running"
    ) from last
