"""Contributor pseudonyms (a keyed hash of the device id) and the erasure of a contributor."""

from __future__ import annotations

import hashlib
import hmac
import logging
from collections.abc import Sequence

from sqlalchemy import delete, select, update
from sqlalchemy.orm import Session

from storage.records import ForgetReport
from storage.repository._blob_sweep import DEFAULT_GRACE_S, BlobSweeper
from storage.schema import (
    ErasedContributorRow,
    ErasedRecordingRow,
    FloorPlanRow,
    PlanWalkRow,
    RecordingRow,
    RoomRow,
    WalkRow,
)
from w2m_core.errors import InvalidInputError

__all__ = ["Erasure", "erased_contributor", "erased_hashes", "pseudonym"]

log = logging.getLogger(__name__)


def pseudonym(key: bytes, contributor: str) -> str:
    """The pseudonymous contributor id of a raw device id or name: HMAC-SHA256 under ``key``, hex.

    Raises
    ------
    InvalidInputError
        ``contributor`` is empty.
    """
    if not contributor:
        raise InvalidInputError("the contributor id is empty")
    return hmac.new(key, contributor.encode("utf-8"), hashlib.sha256).hexdigest()


def erased_hashes(s: Session, sha256s: Sequence[str]) -> set[str]:
    """Of ``sha256s``, those of erased recordings (tombstones)."""
    uniq = sorted(set(sha256s))
    out: set[str] = set()
    for k in range(0, len(uniq), 500):
        chunk = uniq[k : k + 500]
        out |= set(s.scalars(select(ErasedRecordingRow.sha256).where(ErasedRecordingRow.sha256.in_(chunk))))
    return out


def erased_contributor(s: Session, contributor_id: str) -> bool:
    """Whether the pseudonymous contributor ``contributor_id`` was erased."""
    return s.get(ErasedContributorRow, contributor_id) is not None


class Erasure(BlobSweeper):
    """Pseudonyms and ``w2m forget``: a contributor's recordings and walks erased, their rooms re-planned.

    Erasure lasts: each erased recording's content hash and the contributor's pseudonym are kept as
    tombstones (no personal data), so ingest never takes those files, or that contributor's later
    uploads, in again; and the blob store is swept of what the erasure leaves behind.
    """

    def erased_recordings(self, sha256s: Sequence[str]) -> set[str]:
        """Of the given content hashes, those of recordings that were erased (ingest skips them)."""
        with self._read() as s:
            return erased_hashes(s, sha256s)

    def is_erased_contributor(self, contributor: str) -> bool:
        """Whether the contributor (raw device id or name) was erased (ingest skips their uploads)."""
        with self._read() as s:
            return erased_contributor(s, self.pseudonymise(contributor))

    def pseudonymise(self, contributor: str) -> str:
        """The pseudonymous contributor id of a raw device id or name (HMAC-SHA256, hex)."""
        return pseudonym(self._key, contributor)

    def forget_contributor(self, contributor: str, *, pseudonymous: bool = False) -> ForgetReport:
        """Erase a contributor: their recordings (rows and blobs) and walks.

        The rooms they walked are marked for re-planning; plan versions built from their walks are
        flagged ``has_erased_inputs`` and lose the link to the erased walks, and the next plan of the
        room (built from the remaining walks) supersedes them. Tombstones of the recordings' hashes
        and of the contributor are written in the same transaction, and the blob store is swept
        afterwards (:meth:`sweep_blobs`), so bytes whose removal a crash interrupted go on the next
        sweep.

        Parameters
        ----------
        contributor : the raw device id or name, or with ``pseudonymous=True`` the contributor id.
        """
        pid = contributor if pseudonymous else self.pseudonymise(contributor)
        with self._write() as s:
            recs = s.execute(
                select(RecordingRow.id, RecordingRow.sha256).where(RecordingRow.contributor_id == pid)
            ).all()
            rec_ids = [r[0] for r in recs]
            shas = [r[1] for r in recs]
            walk_ids = list(s.scalars(select(WalkRow.id).where(WalkRow.recording_id.in_(rec_ids))).all())
            plan_ids = sorted(
                set(s.scalars(select(PlanWalkRow.plan_id).where(PlanWalkRow.walk_id.in_(walk_ids))).all())
            )
            if plan_ids:
                s.execute(
                    update(FloorPlanRow).where(FloorPlanRow.id.in_(plan_ids)).values(has_erased_inputs=True)
                )
            replan_rooms = sorted(
                set(s.scalars(select(FloorPlanRow.room_id).where(FloorPlanRow.id.in_(plan_ids))).all())
            )
            if replan_rooms:
                s.execute(update(RoomRow).where(RoomRow.id.in_(replan_rooms)).values(needs_replan=True))
            s.execute(update(PlanWalkRow).where(PlanWalkRow.walk_id.in_(walk_ids)).values(walk_id=None))
            s.execute(delete(WalkRow).where(WalkRow.id.in_(walk_ids)))
            s.execute(delete(RecordingRow).where(RecordingRow.id.in_(rec_ids)))
            known = erased_hashes(s, shas)
            s.add_all(ErasedRecordingRow(sha256=sha) for sha in sorted(set(shas) - known))
            if not erased_contributor(s, pid):
                s.add(ErasedContributorRow(contributor_id=pid))
            keys = tuple(
                s.scalars(
                    select(RoomRow.room_key).where(RoomRow.id.in_(replan_rooms)).order_by(RoomRow.room_key)
                )
            )
        n_blobs = sum(self.blobs.delete(sha) for sha in shas)
        sweep = self.sweep_blobs(DEFAULT_GRACE_S)
        log.info(
            "erased contributor: %d recordings, %d walks, %d rooms to re-plan",
            len(rec_ids),
            len(walk_ids),
            len(keys),
        )
        return ForgetReport(
            pid, len(rec_ids), len(walk_ids), n_blobs, keys, tuple(plan_ids), len(sweep.removed)
        )
