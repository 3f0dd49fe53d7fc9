"""Recordings (raw uploads, kept in the blob store under their sha256) and the walks read from them."""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence
from typing import Any

from sqlalchemy import and_, exists, or_, select, update
from sqlalchemy.exc import DBAPIError, IntegrityError
from sqlalchemy.orm import Session

from storage.blobs import StoredBlob, sha256_hex
from storage.inbox import clean_text
from storage.records import RecordingInfo, RecordingStatus, StoredWalk
from storage.repository._erasure import erased_contributor, erased_hashes, pseudonym
from storage.repository._rooms import find_room, rows_of_room
from storage.repository._rows import jsonable_extra, recording_info, stored_walk, walk_row
from storage.repository._session import Sessions
from storage.schema import RecordingRow, RoomRow, WalkRow
from w2m_core.errors import ErasedDataError, InvalidInputError
from w2m_core.types import Walk, WalkFrame

__all__ = ["Recordings"]


def _retry_duplicate_upload(exc: DBAPIError, attempt: int, last: bool) -> bool:
    """Retry an upload that another writer stored at the same time (a unique sha256), until the last."""
    return isinstance(exc, IntegrityError) and not last


class Recordings(Sessions):
    """Uploads in, with their walk or their error, in one transaction; recordings and walks out."""

    def ingest_recording(
        self,
        room_key: str,
        data: bytes | StoredBlob,
        *,
        format: str,
        contributor: str,
        walk: Walk | None = None,
        error: str | None = None,
        trim_start_s: float | None = None,
        trim_end_s: float | None = None,
        odometry: dict[str, Any] | None = None,
        frame: WalkFrame = WalkFrame(),
        run_token: str | None = None,
    ) -> tuple[RecordingInfo, StoredWalk | None]:
        """Keep an upload and its walk together, in one transaction: both or neither.

        The bytes go to the blob store under their sha256 and a row to ``recordings`` (``data`` may
        be a :class:`~storage.blobs.StoredBlob` already put there, for bytes too large to hold);
        ``contributor`` is the raw device id or name, of which only the keyed hash is stored. Give
        ``walk`` for a recording that was read (stored as walk 0 with ``frame``, what the recording says
        of its frame: north-up, geo anchor; its ``to_room`` is kept until
        :meth:`~storage.repository.Repository.save_plan` places it), or ``error`` for
        one that could not be (it is kept quarantined with the error, made one printable line of at
        most 1000 characters that every database stores: :func:`storage.inbox.clean_text`; its bytes
        are kept too). Bytes
        seen before return the first recording (``created=False``) and its walk; an accepted
        recording whose walk is missing (an interrupted older run) gets ``walk`` now. ``run_token``
        (at most 32 characters) names the calling run: a row this run stored before (a retry of its
        own task), or a requeued row whose new outcome it stores, also comes back ``created=True``,
        so that two runs at once each count only their own.

        Raises
        ------
        InvalidInputError
            Both or neither of ``walk`` and ``error``, or an unknown room.
        ErasedDataError
            The bytes, or the contributor, were erased (``w2m forget``); nothing is stored.
        """
        if (walk is None) == (error is None):
            raise InvalidInputError("give either the walk of the recording or the error that stopped it")
        error = None if error is None else clean_text(error)
        pseudonym_id = pseudonym(self._key, contributor)
        if isinstance(data, StoredBlob):
            sha, size_bytes = data.sha256, data.size_bytes
        else:
            sha, size_bytes = sha256_hex(data), len(data)
        try:
            with self._read() as s:  # erased bytes or contributors never reach the blob store again
                _refuse_erased(s, sha, pseudonym_id)
        except ErasedDataError:
            if isinstance(data, StoredBlob):
                self._drop_unnamed_blob(sha)
            raise
        if not isinstance(data, StoredBlob):
            self.blobs.put(data)
        odo = jsonable_extra(odometry or {})

        def write(s: Session) -> tuple[RecordingInfo, StoredWalk | None]:
            _refuse_erased(s, sha, pseudonym_id)  # again: a forget may have committed meanwhile
            room = find_room(s, room_key)
            rec = s.scalars(select(RecordingRow).where(RecordingRow.sha256 == sha)).one_or_none()
            created = rec is None or (run_token is not None and rec.ingest_run == run_token)
            if rec is None:
                rec = RecordingRow(
                    sha256=sha,
                    room_id=room.id,
                    format=format,
                    size_bytes=size_bytes,
                    contributor_id=pseudonym_id,
                    status="accepted" if walk is not None else "quarantined",
                    error=error,
                    ingest_run=run_token,
                )
                s.add(rec)
                s.flush()
            if rec.requeued_at is not None:  # sent back by w2m requeue: this reading is its outcome
                rec.status = "accepted" if walk is not None else "quarantined"
                rec.error = error
                rec.requeued_at = None
                rec.ingest_run, created = run_token, True
                s.flush()
            key = s.scalar(select(RoomRow.room_key).where(RoomRow.id == rec.room_id)) or room_key
            info = recording_info(rec, key, created=created)
            if rec.status != "accepted":
                return info, None
            row = s.scalars(
                select(WalkRow).where(WalkRow.recording_id == rec.id).order_by(WalkRow.walk_index)
            ).first()
            if row is None and walk is not None:  # this run completes what an interrupted one began
                row = walk_row(rec, 0, walk, trim_start_s, trim_end_s, odo, frame)
                rec.ingest_run = run_token
                s.add(row)
                s.flush()
                info = recording_info(rec, key, created=True)
            return info, None if row is None else stored_walk(row, key)

        try:
            return self._run_in_transaction(
                write, retry_if=_retry_duplicate_upload, gave_up="could not store the recording"
            )
        except ErasedDataError:  # the bytes were put just before a forget committed
            self._drop_unnamed_blob(sha)
            raise

    def _drop_unnamed_blob(self, sha: str) -> None:
        """Remove blob ``sha`` unless a recording row names it."""
        with self._read() as s:
            named = s.scalar(select(RecordingRow.id).where(RecordingRow.sha256 == sha)) is not None
        if not named:
            self.blobs.delete(sha)

    def quarantine_recording(self, recording_id: int, error: str) -> None:
        """Mark a recording quarantined with the error that put it there (made storable: :func:`storage.inbox.clean_text`)."""
        error = clean_text(error)
        with self._write() as s:
            n = s.execute(
                update(RecordingRow)
                .where(RecordingRow.id == recording_id)
                .values(status="quarantined", error=error)
            ).rowcount  # type: ignore[attr-defined]
            if n != 1:
                raise InvalidInputError(f"no recording {recording_id}")

    def processed_recordings(self, sha256s: Sequence[str]) -> dict[str, RecordingStatus]:
        """Of the given content hashes, those whose recording is fully processed, with its status.

        Processed means quarantined (and not requeued), or accepted with at least one stored walk. A
        recording that was stored but whose walk was not (a run killed between the two) is not
        processed, so a re-run finishes it; nor is a requeued one (:meth:`requeue_quarantined`).
        """
        out: dict[str, RecordingStatus] = {}
        has_walk = exists().where(WalkRow.recording_id == RecordingRow.id)
        uniq = sorted(set(sha256s))
        with self._read() as s:
            for k in range(0, len(uniq), 500):
                chunk = uniq[k : k + 500]
                rows = s.execute(
                    select(RecordingRow.sha256, RecordingRow.status).where(
                        RecordingRow.sha256.in_(chunk),
                        or_(
                            and_(RecordingRow.status == "quarantined", RecordingRow.requeued_at.is_(None)),
                            has_walk,
                        ),
                    )
                ).all()
                for sha, status in rows:
                    out[sha] = "quarantined" if status == "quarantined" else "accepted"
        return out

    def requeue_quarantined(
        self, room_key: str | None = None, name: str | None = None, reason: str | None = None
    ) -> list[RecordingInfo]:
        """Send quarantined recordings back to be read again by the next ingest; returns them.

        Selects the quarantined recordings of ``room_key`` (all rooms when ``None``) whose error
        contains ``name`` (a file name: the error names the file) and ``reason`` (any part of the
        reason), each a plain substring. Their rows and bytes stay; the next ingest of an inbox that
        still holds a file with the same bytes reads it again and stores the outcome in the same row.
        """
        q = (
            select(RecordingRow, RoomRow.room_key)
            .join(RoomRow, RoomRow.id == RecordingRow.room_id)
            .where(RecordingRow.status == "quarantined")
        )
        if room_key is not None:
            q = q.where(RoomRow.room_key == room_key)
        for text in (name, reason):
            if text:
                q = q.where(RecordingRow.error.contains(text, autoescape=True))
        with self._write() as s:
            rows = s.execute(q.order_by(RecordingRow.id)).all()
            now = dt.datetime.now(dt.UTC)
            for rec, _ in rows:
                rec.requeued_at = now
            return [recording_info(rec, key) for rec, key in rows]

    def quarantined_recordings(self) -> list[RecordingInfo]:
        """Every quarantined recording with its error, oldest first."""
        with self._read() as s:
            rows = s.execute(
                select(RecordingRow, RoomRow.room_key)
                .join(RoomRow, RoomRow.id == RecordingRow.room_id)
                .where(RecordingRow.status == "quarantined")
                .order_by(RecordingRow.id)
            ).all()
            return [recording_info(r, k) for r, k in rows]

    def get_recording(self, recording_id: int) -> RecordingInfo:
        """The recording ``recording_id``."""
        with self._read() as s:
            row = s.execute(
                select(RecordingRow, RoomRow.room_key)
                .join(RoomRow, RoomRow.id == RecordingRow.room_id)
                .where(RecordingRow.id == recording_id)
            ).one_or_none()
            if row is None:
                raise InvalidInputError(f"no recording {recording_id}")
            return recording_info(row[0], row[1])

    def recordings_of_room(self, room_key: str) -> list[RecordingInfo]:
        """The room's recordings, oldest first."""
        with self._read() as s:
            rows = rows_of_room(s, room_key, RecordingRow, RecordingRow.id)
            return [recording_info(r, room_key) for r in rows]

    def recording_bytes(self, recording_id: int) -> bytes:
        """The raw bytes of a recording, from the blob store."""
        return self.blobs.get(self.get_recording(recording_id).sha256)

    def walks_of_room(self, room_key: str) -> list[StoredWalk]:
        """The room's walks (of accepted recordings), in the order they were stored."""
        return self.walks_of_rooms([room_key])[room_key]

    def walks_of_rooms(self, room_keys: Sequence[str]) -> dict[str, list[StoredWalk]]:
        """:meth:`walks_of_room` of many rooms in one query: each room key to its walks.

        Raises
        ------
        InvalidInputError
            Some of the rooms are not in the database (the message names them).
        """
        keys = list(dict.fromkeys(room_keys))
        out: dict[str, list[StoredWalk]] = {k: [] for k in keys}
        if not keys:
            return out
        with self._read() as s:
            known = dict(
                s.execute(select(RoomRow.id, RoomRow.room_key).where(RoomRow.room_key.in_(keys))).all()
            )
            missing = sorted(set(keys) - set(known.values()))
            if missing:
                which = f"room {missing[0]!r}" if len(missing) == 1 else f"rooms {missing}"
                raise InvalidInputError(
                    f"no {which} in the database; rooms come in with their recordings (w2m ingest INBOX), and w2m plans list shows the stored ones"
                )
            rows = s.scalars(
                select(WalkRow)
                .join(RecordingRow, RecordingRow.id == WalkRow.recording_id)
                .where(WalkRow.room_id.in_(list(known)), RecordingRow.status == "accepted")
                .order_by(WalkRow.id)
            )
            for r in rows:
                key = known[r.room_id]
                out[key].append(stored_walk(r, key))
        return out


def _refuse_erased(s: Session, sha: str, contributor_id: str) -> None:
    if erased_hashes(s, [sha]):
        raise ErasedDataError(
            f"recording {sha[:12]}... was erased on request (w2m forget); it is not taken in again"
        )
    if erased_contributor(s, contributor_id):
        raise ErasedDataError(
            f"contributor {contributor_id[:12]}... was erased on request (w2m forget); their uploads are not taken in"
        )
