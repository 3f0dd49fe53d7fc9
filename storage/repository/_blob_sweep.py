"""The blob store against the rows: orphan blobs found and removed, missing blobs reported."""

from __future__ import annotations

import logging
import time

from sqlalchemy import select

from storage.records import BlobSweep
from storage.repository._session import Sessions
from storage.schema import ErasedRecordingRow, RecordingRow

__all__ = ["DEFAULT_GRACE_S", "BlobSweeper"]

log = logging.getLogger(__name__)

DEFAULT_GRACE_S = 3600.0
"""How old (seconds since written) an orphan blob must be before a sweep removes it: ingest writes
the bytes just before it commits their row, so a younger orphan may be a recording on its way in.
The blobs of erased recordings are removed whatever their age."""

_CHUNK = 500


class BlobSweeper(Sessions):
    """The sweep of the blob store (``w2m db check``, and after every ``w2m forget``)."""

    def sweep_blobs(self, grace_s: float = DEFAULT_GRACE_S, *, dry_run: bool = False) -> BlobSweep:
        """Compare the blob store with the recording rows; remove orphans (unless ``dry_run``).

        An orphan is a blob no recording row names. It is removed when its bytes were erased (a
        tombstone in ``erased_recordings``) or when it is older than ``grace_s``. Recordings whose
        blob is gone are reported as ``missing``.

        Parameters
        ----------
        grace_s : seconds; younger orphans are kept (see :data:`DEFAULT_GRACE_S`).
        dry_run : report only.
        """
        now_s = time.time()
        stored = dict(self.blobs.iter_blobs())
        shas = sorted(stored)
        referenced: set[str] = set()
        erased: set[str] = set()
        with self._read() as s:
            for k in range(0, len(shas), _CHUNK):
                chunk = shas[k : k + _CHUNK]
                referenced |= set(
                    s.scalars(select(RecordingRow.sha256).where(RecordingRow.sha256.in_(chunk)))
                )
                erased |= set(
                    s.scalars(select(ErasedRecordingRow.sha256).where(ErasedRecordingRow.sha256.in_(chunk)))
                )
            rows = s.execute(select(RecordingRow.id, RecordingRow.sha256).order_by(RecordingRow.id)).all()
        missing = tuple(int(rid) for rid, sha in rows if sha not in stored and not self.blobs.exists(sha))
        orphans = [sha for sha in shas if sha not in referenced]
        due = [sha for sha in orphans if sha in erased or now_s - stored[sha] >= grace_s]
        young = tuple(sha for sha in orphans if sha not in set(due))
        removed = () if dry_run else tuple(sha for sha in due if self.blobs.delete(sha))
        if orphans or missing:
            log.warning(
                "blob store: %d orphan blob(s) (%d removed, %d too young), %d recording(s) missing their blob",
                len(orphans),
                len(removed),
                len(young),
                len(missing),
            )
        return BlobSweep(len(shas), len(referenced), tuple(orphans), removed, young, missing, dry_run)
