"""The ``ingest`` flow: new recordings from an inbox into the database, one walk each.

For every file of the inbox (layout: :mod:`storage.inbox`) whose content hash is not yet processed:
read it, validate it, trim a phone log's standing-still start and end, turn it into a walk (dead
reckoning for IMU logs), and store the raw bytes, the recording and its walk in one transaction. A
file that cannot be read is stored *quarantined* with its error (its bytes are kept); it never stops
the batch. A file seen before (same bytes) is skipped. Transient failures (the database busy or away,
I/O) are retried, room by room; bad data is not. The rooms are dealt into one lane per thread, a
task each (:func:`ingest_lane`), so that an inbox of many rooms makes a few task runs, not one per room.

Every file is read within :class:`~w2m_core.recordings.ReadLimits` (bytes after decompression, rows,
duration, side-car size and nesting), checked while streaming it, before it is parsed; a file over a
limit is quarantined naming the limit. A file whose folder or name cannot be stored (not UTF-8, a
room key over 200 characters) is quarantined too, in a room of its own (:func:`storage.inbox.stored_room_key`).
A ``room.json`` that cannot be used is ignored with a warning (``IngestSummary.warnings``): the
room's recordings still land, without its site, building or anchor. docs/operations.md, "Limits and
error classes", lists them.
"""

from __future__ import annotations

import functools
import time
import uuid
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

from prefect import flow, get_run_logger, task
from prefect.task_runners import ThreadPoolTaskRunner

from flows.common import call_retrying, lanes, repository, resolve_inbox, retrying_task, settings_for
from flows.reports import ingest_lines, log_ingest, publish_quarantine, publish_summary
from flows.run_health import record_and_sweep
from storage.blobs import StoredBlob
from storage.inbox import (
    ANONYMOUS,
    InboxFile,
    RoomMeta,
    clean_text,
    file_sha256,
    file_size,
    local_copy,
    name_problem,
    open_file,
    read_contributor,
    read_room_meta,
    room_key_problem,
    scan_inbox_entries,
    stored_room_key,
)
from storage.repository import Repository
from storage.settings import StorageSettings
from w2m_core.errors import ErasedDataError, RecordingError, StorageError, W2MError
from w2m_core.odometry import read_recording
from w2m_core.recordings import (
    DEFAULT_READ_LIMITS,
    ReadLimits,
    RecordingTooLargeError,
    TrimParams,
    check_recording_limits,
    check_walk_limits,
    size_text,
)

Outcome = Literal["ingested", "quarantined", "skipped", "erased", "failed"]


@dataclass(frozen=True, slots=True)
class FileResult:
    """What became of one inbox file.

    ``url`` and ``room_key`` are printable (:func:`storage.inbox.clean_text`); ``warning`` says why
    the room's ``room.json`` was ignored.
    """

    url: str
    room_key: str
    outcome: Outcome
    recording_id: int | None = None
    walk_id: int | None = None
    error: str | None = None
    trimmed_s: float | None = None
    warning: str | None = None


@dataclass(frozen=True, slots=True)
class IngestSummary:
    """One ingest run: counts, the quarantined and failed files with their reasons, and time.

    ``erased`` are the files not taken in because their bytes or their contributor were erased on
    request (``w2m forget``); they are counted apart from the files seen before. ``warnings`` are the
    ``room.json`` files that were ignored (their room's recordings landed without them), by room.
    ``not_read`` are inbox entries that are not regular files (symbolic links, pipes), by URL, with why.
    """

    inbox: str
    n_files: int
    n_ingested: int
    n_quarantined: int
    n_skipped: int
    n_failed: int
    seconds: float
    quarantined: dict[str, str] = field(default_factory=dict)
    failed: dict[str, str] = field(default_factory=dict)
    rooms: tuple[str, ...] = ()
    n_erased: int = 0
    erased: tuple[str, ...] = ()
    warnings: dict[str, str] = field(default_factory=dict)
    rooms_updated: tuple[str, ...] = ()
    not_read: dict[str, str] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """A JSON-able copy."""
        return asdict(self)


def _label(room_key: str) -> str:
    """The room key as reports show it: itself when it is usable, else made printable."""
    return room_key if room_key_problem(room_key) is None else clean_text(room_key)


def _format(fmt: str, name: str) -> str:
    if fmt != "walk":
        return fmt
    return "walk-parquet" if name.lower().endswith(".parquet") else "walk-csv"


def _guess_format(name: str) -> str:
    low = name.lower()
    if low.endswith((".txt", ".txt.gz")):
        return "android-log"
    if low.endswith(".parquet"):
        return "walk-parquet"
    return "walk-csv" if low.endswith((".csv", ".csv.gz")) else "unknown"


def ingest_room(
    files: list[InboxFile],
    settings: StorageSettings,
    trim_imu: bool = True,
    limits: ReadLimits = DEFAULT_READ_LIMITS,
    run_token: str | None = None,
) -> list[FileResult]:
    """Ingest one room's new files in name order (so its walks are numbered the same on every run)."""
    return [ingest_file(f, settings, trim_imu, limits, run_token) for f in files]


@task(name="ingest-rooms", task_run_name="ingest {label} (+{n_more} rooms)")
def ingest_lane(
    rooms: list[tuple[str, list[InboxFile]]],
    settings: StorageSettings,
    trim_imu: bool = True,
    limits: ReadLimits = DEFAULT_READ_LIMITS,
    run_token: str | None = None,
    n_more: int = 0,
    label: str = "",
) -> list[FileResult]:
    """:func:`ingest_room` of each room of a lane in turn; a room that fails is reported, the next goes on.

    A transient failure (the database or the blob store busy or away) starts the room again, as a
    task's retry would (:func:`flows.common.call_retrying`: waits 1, 2, 4 s); the files already
    stored come back as they are (:meth:`~storage.repository.Repository.ingest_recording` is
    idempotent) and still count as this run's (``run_token``). A room that still fails has its files
    reported ``failed``. ``label`` is the lane's first room key as the run's task names show it
    (printable), ``n_more`` the number of its other rooms.
    """
    out: list[FileResult] = []
    for key, files in rooms:
        try:
            out += call_retrying(
                functools.partial(ingest_room, files, settings, trim_imu, limits, run_token),
                f"ingest {_label(key)}",
            )
        except Exception as exc:
            why = clean_text(f"{type(exc).__name__}: {exc}")
            out += [FileResult(clean_text(f.url), _label(key), "failed", error=why) for f in files]
    return out


def _read(
    repo: Repository, file: InboxFile, trim_imu: bool, limits: ReadLimits, url: str
) -> tuple[str, Any, str | None]:
    """The file's contributor, its read recording, and why its room.json was ignored (or None).

    A file larger than ``limits.max_decompressed_bytes`` on disk is refused before it is opened.

    Raises
    ------
    W2MError
        The file is bad (it is quarantined); :class:`StorageError` and other errors are not caught.
    """
    contributor = read_contributor(file, limits)
    if repo.is_erased_contributor(contributor):
        return contributor, None, None
    why = room_key_problem(file.room_key) or name_problem(file.name)
    if why is not None:
        raise RecordingError(f"{url}: {why}; the file is kept quarantined")
    n_bytes, limit = file_size(file), limits.max_decompressed_bytes
    if n_bytes > limit:
        raise RecordingTooLargeError(
            f"{url}: {n_bytes} bytes, more than {size_text(limit)} (ReadLimits.max_decompressed_bytes); "
            "split the recording into shorter walks (one visit of the room each) and upload them again"
        )
    warning = None
    try:
        meta = read_room_meta(file, limits)
    except StorageError:
        raise
    except RecordingError as exc:  # the room's recordings still land, without what room.json says
        warning, meta = clean_text(f"ignored: {exc}"), RoomMeta()
    repo.ensure_room(file.room_key, meta.georef, site=meta.site, building=meta.building)
    with local_copy(file) as path:
        check_recording_limits(path, limits)
        rec = read_recording(path, trim=TrimParams() if trim_imu else None, trim_trajectory=False)
        check_walk_limits(rec.walk, path, limits)
    return contributor, rec, warning


def ingest_file(
    file: InboxFile,
    settings: StorageSettings,
    trim_imu: bool = True,
    limits: ReadLimits = DEFAULT_READ_LIMITS,
    run_token: str | None = None,
) -> FileResult:
    """Read, validate, trim and convert one file within ``limits``, and store it (quarantined when it is bad).

    The outcome is this run's (``run_token``, :meth:`~storage.repository.Repository.ingest_recording`):
    a file another run stored meanwhile is "skipped". The file is never held whole in memory: it is
    parsed from its path (a local copy, streamed, for a remote inbox) and streamed into the blob store.
    """
    repo = repository(settings)
    url, label = clean_text(file.url), _label(file.room_key)
    error: str | None = None
    warning: str | None = None
    contributor = ANONYMOUS
    rec: Any = None
    try:
        contributor, rec, warning = _read(repo, file, trim_imu, limits, url)
        if rec is None:
            return FileResult(url, label, "erased", error="its contributor was erased")
    except StorageError:
        raise
    except W2MError as exc:
        msg = clean_text(str(exc))
        error = clean_text(
            f"{type(exc).__name__}: {msg if clean_text(file.name) in msg else f'{url}: {msg}'}"
        )
    with open_file(file) as fh:  # the bytes, a chunk at a time; a forget meanwhile takes them out again
        blob = repo.blobs.put_stream(fh)
    try:
        result = _store(repo, file, blob, contributor, rec, error, run_token)
    except ErasedDataError as exc:  # a forget committed while this file was read
        return FileResult(url, label, "erased", error=str(exc))
    return replace(result, url=url, room_key=label, warning=warning)


def _store(
    repo: Repository,
    file: InboxFile,
    data: StoredBlob,
    contributor: str,
    rec: Any,
    error: str | None,
    run_token: str | None = None,
) -> FileResult:
    """Store a read file with its walk, or quarantined with its error ("skipped": another run did)."""
    if error is not None:
        room_key = stored_room_key(file.room_key)
        repo.ensure_room(room_key)
        info, _ = repo.ingest_recording(
            room_key,
            data,
            format=_guess_format(file.name),
            contributor=contributor,
            error=error,
            run_token=run_token,
        )
        if not info.created:
            return FileResult(file.url, file.room_key, "skipped", info.recording_id)
        return FileResult(file.url, file.room_key, "quarantined", info.recording_id, error=info.error)
    cut = rec.trim
    odometry: dict[str, Any] = {
        "kind": rec.kind,
        "source": file.name,
        "warnings": list(rec.validation.warnings),
        "rate_hz": dict(rec.validation.rate_hz),
    }
    if cut is not None:
        odometry["trimmed_start_s"] = cut.trimmed_start_s
        odometry["trimmed_end_s"] = cut.trimmed_end_s
    info, walk = repo.ingest_recording(
        file.room_key,
        data,
        format=_format(rec.format, file.name),
        contributor=contributor,
        walk=rec.walk,
        frame=rec.frame,
        trim_start_s=None if cut is None else cut.t_start_s,
        trim_end_s=None if cut is None else cut.t_end_s,
        odometry=odometry,
        run_token=run_token,
    )
    if not info.created:  # another run stored these bytes meanwhile
        return FileResult(file.url, file.room_key, "skipped", info.recording_id)
    if info.status == "quarantined":  # the same bytes were quarantined under another name
        return FileResult(file.url, file.room_key, "quarantined", info.recording_id, error=info.error)
    # "ingested" also when an earlier attempt of this run's task committed before its connection broke
    return FileResult(
        file.url,
        file.room_key,
        "ingested",
        info.recording_id,
        None if walk is None else walk.walk_id,
        trimmed_s=None if cut is None else cut.trimmed_s,
    )


@retrying_task("refresh-room-meta")
def refresh_room_meta(
    files: list[InboxFile], settings: StorageSettings, limits: ReadLimits = DEFAULT_READ_LIMITS
) -> tuple[tuple[str, ...], dict[str, str]]:
    """Apply a changed ``room.json`` to its stored room even when no new file arrived with it.

    ``files`` are inbox files of rooms with nothing new this run (one per room is read). A room whose
    ``room.json`` names another site, building or anchor than the stored room is updated (a new
    anchor marks it for re-planning, so its WGS84 geometry follows). Returns the rooms updated and,
    per room, why its ``room.json`` was ignored.
    """
    repo = repository(settings)
    updated: list[str] = []
    ignored: dict[str, str] = {}
    known = {r.room_key: r for r in repo.rooms()} if files else {}  # one query
    for file in {f.room_key: f for f in files}.values():
        if room_key_problem(file.room_key) is not None:
            continue
        stored = known.get(file.room_key)
        if stored is None:
            continue
        try:
            meta = read_room_meta(file, limits)
        except StorageError:
            raise
        except RecordingError as exc:
            ignored[_label(file.room_key)] = clean_text(f"ignored: {exc}")
            continue
        now = (stored.site, stored.building, stored.anchor_lon_deg, stored.anchor_lat_deg, stored.heading_deg)
        geo = meta.georef
        wanted = (
            meta.site if meta.site is not None else stored.site,
            meta.building if meta.building is not None else stored.building,
            *(
                (geo.anchor_lon_deg, geo.anchor_lat_deg, geo.heading_deg)
                if geo is not None
                else (stored.anchor_lon_deg, stored.anchor_lat_deg, stored.heading_deg)
            ),
        )
        if wanted != now:
            repo.ensure_room(file.room_key, geo, site=meta.site, building=meta.building)
            updated.append(_label(file.room_key))
    return tuple(sorted(updated)), ignored


@retrying_task("find-new-files")
def find_new_files(
    inbox: str, settings: StorageSettings
) -> tuple[list[InboxFile], list[InboxFile], list[InboxFile], dict[str, str]]:
    """The inbox's files split into (new, seen before, erased), by content hash, and the entries not read.

    Seen before: processed by an earlier run, or a copy of another file of this inbox (the first
    copy, in room and name order, is the new one). Erased: bytes that ``w2m forget`` erased, which
    are never taken in again.
    """
    files, not_read = scan_inbox_entries(inbox)
    hashes = {f.url: file_sha256(f) for f in files}
    repo = repository(settings)
    done = set(repo.processed_recordings(list(hashes.values())))
    erased = repo.erased_recordings(list(hashes.values()))
    new: list[InboxFile] = []
    seen: list[InboxFile] = []
    gone: list[InboxFile] = []
    for f in files:
        h = hashes[f.url]
        (gone if h in erased else seen if h in done else new).append(f)
        done.add(h)
    return new, seen, gone, not_read


INGEST_THREADS = 4
"""Threads of the ingest flow, one lane of rooms each."""


@flow(name="ingest", task_runner=ThreadPoolTaskRunner(max_workers=INGEST_THREADS))
def ingest(
    inbox: str | None = None,
    database_url: str | None = None,
    blob_root: str | None = None,
    trim_imu: bool = True,
    limits: ReadLimits | None = None,
) -> IngestSummary:
    """Ingest the new recordings of ``inbox`` (a folder or fsspec URL; see :mod:`storage.inbox`).

    ``inbox`` defaults to ``W2M_INBOX``.
    ``database_url`` and ``blob_root`` default to ``W2M_DATABASE_URL`` and ``W2M_BLOB_ROOT``. Phone
    logs are trimmed to their walking part (``trim_imu``); trajectories are kept whole (trimming by
    speed cut the approach to doors in our measurements, docs/benchmarks.md). A file over ``limits``
    (default :data:`~w2m_core.recordings.DEFAULT_READ_LIMITS`) is quarantined naming the limit.
    """
    record_and_sweep()  # runs left RUNNING by a killed process: Crashed
    t0 = time.perf_counter()
    inbox = resolve_inbox(inbox)
    settings = settings_for(database_url, blob_root)
    new, seen, gone, strangers = find_new_files(inbox, settings)
    get_run_logger().info(
        "inbox %s: %d new files, %d seen before, %d erased on request", inbox, len(new), len(seen), len(gone)
    )
    for url, why in strangers.items():
        get_run_logger().warning("%s: %s", url, why)
    by_room: dict[str, list[InboxFile]] = {}
    for f in new:
        by_room.setdefault(f.room_key, []).append(f)
    lim = limits or DEFAULT_READ_LIMITS
    unchanged_rooms = [f for f in [*seen, *gone] if f.room_key not in by_room]
    rooms_updated, meta_ignored = refresh_room_meta(unchanged_rooms, settings, lim)
    for key in rooms_updated:
        get_run_logger().info("room %s: its changed room.json was applied", key)
    token = uuid.uuid4().hex  # what this run stores carries it: the summary counts only this run's work
    # the rooms in one lane per thread: a few task runs, not one per room
    dealt = lanes(list(by_room.items()), INGEST_THREADS)
    futures = [
        ingest_lane.submit(lane, settings, trim_imu, lim, token, len(lane) - 1, _label(lane[0][0]))
        for lane in dealt
    ]
    results = [FileResult(clean_text(f.url), _label(f.room_key), "skipped") for f in seen]
    results += [
        FileResult(clean_text(f.url), _label(f.room_key), "erased", error="its bytes were erased")
        for f in gone
    ]
    for lane, fut in zip(dealt, futures, strict=True):
        fut.wait()
        if fut.state.is_completed():
            results.extend(fut.result())
        else:  # the lane's task itself failed (not one of its rooms): report its files and go on
            exc = fut.state.result(raise_on_failure=False)
            why = clean_text(f"{type(exc).__name__}: {exc}")
            results.extend(
                FileResult(clean_text(f.url), _label(key), "failed", error=why)
                for key, fs in lane
                for f in fs
            )
    warnings = {**meta_ignored, **{r.room_key: r.warning for r in results if r.warning is not None}}
    for key, why in warnings.items():
        get_run_logger().warning("room %s: %s", key, why)
    summary = IngestSummary(
        inbox=inbox,
        n_files=len(results),
        n_ingested=sum(r.outcome == "ingested" for r in results),
        n_quarantined=sum(r.outcome == "quarantined" for r in results),
        n_skipped=sum(r.outcome == "skipped" for r in results),
        n_failed=sum(r.outcome == "failed" for r in results),
        seconds=time.perf_counter() - t0,
        quarantined={r.url: r.error or "" for r in results if r.outcome == "quarantined"},
        failed={r.url: r.error or "" for r in results if r.outcome == "failed"},
        rooms=tuple(sorted({r.room_key for r in results if r.outcome == "ingested"})),
        n_erased=sum(r.outcome == "erased" for r in results),
        erased=tuple(r.url for r in results if r.outcome == "erased"),
        warnings=warnings,
        rooms_updated=rooms_updated,
        not_read=strangers,
    )
    log_ingest(summary)
    publish_summary("ingest-summary", "walk2map ingest run", ingest_lines(summary))
    publish_quarantine("ingest-quarantine", summary.quarantined)
    return summary
