"""Contributor pseudonyms (a keyed hash of the device id) and the erasure of a contributor."""

from __future__ import annotations

import hashlib
import hmac
import logging

from sqlalchemy import delete, select, update

from storage.records import ForgetReport
from storage.repository._session import Sessions
from storage.schema import FloorPlanRow, PlanWalkRow, RecordingRow, RoomRow, WalkRow
from w2m_core.errors import InvalidInputError

__all__ = ["Erasure", "pseudonym"]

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


class Erasure(Sessions):
    """Pseudonyms and ``w2m forget``: a contributor's recordings and walks erased, their rooms re-planned."""

    def pseudonymise(self, contributor: str) -> str:
        """The pseudonymous contributor id of a raw device id or name (HMAC-SHA256, hex)."""
        return pseudonym(self._key, contributor)

    def forget_contributor(self, contributor: str, *, pseudonymous: bool = False) -> ForgetReport:
        """Erase a contributor: their recordings (rows and blobs) and walks.

        The rooms they walked are marked for re-planning; plan versions built from their walks are
        flagged ``has_erased_inputs`` and lose the link to the erased walks, and the next plan of the
        room (built from the remaining walks) supersedes them.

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
            keys = tuple(
                s.scalars(
                    select(RoomRow.room_key).where(RoomRow.id.in_(replan_rooms)).order_by(RoomRow.room_key)
                )
            )
        n_blobs = sum(self.blobs.delete(sha) for sha in shas)
        log.info(
            "erased contributor: %d recordings, %d walks, %d rooms to re-plan",
            len(rec_ids),
            len(walk_ids),
            len(keys),
        )
        return ForgetReport(pid, len(rec_ids), len(walk_ids), n_blobs, keys, tuple(plan_ids))
