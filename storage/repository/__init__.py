"""The repository: the core's typed objects in and out, SQL inside; ``flows/`` never writes SQL.

:class:`Repository` composes one part per concern: rooms (:mod:`._rooms`), recordings and their walks
(:mod:`._recordings`), saving plan versions (:mod:`._plans`), loading them (:mod:`._plan_reads`) and
erasure with pseudonyms (:mod:`._erasure`), on the sessions and the one retry loop of
:mod:`._session`; :mod:`._rows` converts rows to records and back.

Versioning rules
----------------
- :meth:`Repository.save_plan` writes a new version (1, 2, 3 ...) of a room's plan only when the set of
  walks, the model version or the parameter hash differs from the current (newest) version; the same
  inputs again write nothing and return the current version (``created=False``).
- Old versions stay. Each plan (its row, doors, furniture, walk links and grids) is written in one
  transaction, so a crash leaves either the whole plan or nothing.
- Concurrent writers of one room: the room row is locked (``SELECT ... FOR UPDATE``) on PostgreSQL, and
  SQLite write transactions start with ``BEGIN IMMEDIATE``; on top of that a unique constraint on
  ``(room_id, version)`` with a retry turns any remaining race into the next version, never an error.

Frames
------
A plan comes from the core in the frame of its first walk; it is stored in the room frame (through that
walk's ``to_room`` transform) and comes back in the room frame. Georeferenced rooms also get WGS84
geometry (see :mod:`storage.geo`).
"""

from __future__ import annotations

from storage.blobs import LocalBlobStore
from storage.engine import check_connection, make_engine
from storage.migrate import ensure_schema
from storage.repository._catalogue import Catalogue
from storage.repository._erasure import Erasure
from storage.repository._plan_reads import PlanReader
from storage.repository._plans import PlanWriter, hash_params, mean_confidence
from storage.repository._recordings import Recordings
from storage.repository._rooms import Rooms
from storage.settings import StorageSettings, get_settings

__all__ = ["Repository", "hash_params", "mean_confidence"]


class Repository(Rooms, Catalogue, Recordings, PlanWriter, PlanReader, Erasure):
    """Rooms, recordings, walks and floor-plan versions in one database and a blob store.

    Parameters
    ----------
    engine : a SQLAlchemy engine (:func:`storage.engine.make_engine`); its schema must be at head
        (:meth:`open` upgrades an empty database).
    blobs : where raw uploads go.
    contributor_key : the secret of the keyed hash that turns device ids into contributor ids.
    max_retries : attempts of a write that loses a race before giving up.
    """

    @classmethod
    def open(cls, settings: StorageSettings | None = None, *, upgrade_empty: bool = True) -> Repository:
        """The repository of the settings (default: from the environment), its schema checked.

        An empty database is upgraded to the newest schema (``upgrade_empty``); one that is behind
        raises :class:`~w2m_core.errors.StorageError` asking for ``w2m db upgrade``; one that cannot be
        reached through the retries (:func:`storage.engine.check_connection`) raises
        :class:`~w2m_core.errors.DatabaseUnavailableError`.
        """
        s = settings or get_settings()
        engine = make_engine(s.resolved_database_url(), create_folder=s.uses_default_database)
        check_connection(engine)  # a database that stays away: one clear error after the retries
        if upgrade_empty:
            ensure_schema(engine)
        return cls(engine, LocalBlobStore(s.resolved_blob_root()), s.contributor_key_bytes())

    def close(self) -> None:
        """Release the engine's connections."""
        self.engine.dispose()

    def __enter__(self) -> Repository:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
