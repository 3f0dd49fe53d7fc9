"""``w2m ingest``, ``w2m reconstruct``, ``w2m nightly`` and ``w2m plans ...``: the operator's commands.

The three flow commands run the Prefect flows in this process (against ``PREFECT_API_URL`` when set,
otherwise a temporary local Prefect server that Prefect starts and stops). Exit status: 0 on success,
2 on bad input (a one-line error naming it), 1 when a run failed for another reason (for example the
database stayed away through every retry).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table
from rich.text import Text

from flows.batches import DEFAULT_WORKERS
from flows.cli_common import check_output_file, exit_code, progress_bar
from flows.cli_common import console as _out
from flows.cli_common import fail as _fail
from flows.planning import POOL_CHOICES, PROCESS_MIN_BATCHES
from w2m_core.errors import PlanNotFoundError, W2MError

plans_app = typer.Typer(
    no_args_is_help=True, rich_markup_mode=None, help="Stored floor plans: list, show, export."
)


Counter = Callable[[], tuple[int, int | None]]
"""Progress of a stage as (done, total or None when unknown), read from the database while the flow runs."""


def _ingest_counter() -> Counter:
    """Recordings stored so far; the total of new files is known only to the flow (it hashes them)."""
    from storage.repository import Repository

    repo = Repository.open()
    before = repo.counts()["recordings"]
    return lambda: (repo.counts()["recordings"] - before, None)


def _reconstruct_counter() -> Counter:
    from flows.reconstruct import PARAM_HASH, model_version
    from storage.repository import Repository

    repo = Repository.open()
    version = model_version()
    before = repo.counts()["plan_versions"]

    def count() -> tuple[int, int]:
        done = repo.counts()["plan_versions"] - before
        return done, done + len(repo.rooms_to_replan(version, PARAM_HASH))

    return count


def _run(fn: Any, *args: Any, bars: Sequence[tuple[str, Callable[[], Counter]]] = (), **kwargs: Any) -> Any:
    """Run a flow with progress bars read from the database; bad input exits 2, other failures 1."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["result"] = fn(*args, **kwargs)
        except BaseException as exc:
            box["error"] = exc

    try:
        counters = [(label, make()) for label, make in bars]
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    worker = threading.Thread(target=target, name=f"w2m-{fn.name}", daemon=True)
    with progress_bar() as bar:
        tasks = [bar.add_task(label, total=None) for label, _ in counters]
        worker.start()
        while worker.is_alive():
            worker.join(timeout=0.5)
            for t, (_, count) in zip(tasks, counters, strict=True):
                with contextlib.suppress(Exception):  # a busy database only delays the bar
                    done, total = count()
                    bar.update(t, completed=done, total=None if total is None else max(total, done))
    err = box.get("error")
    from flows.nightly import NightlyFailedError  # loaded already: the flows ran

    if isinstance(err, NightlyFailedError):  # its summary was published: print it too, then exit 1
        _print_nightly(err.summary)
        _fail(str(err), code=1)
    if isinstance(err, W2MError):
        _fail(str(err), exit_code(err))
    if err is not None:
        _fail(f"{fn.name} failed: {type(err).__name__}: {err}", code=1)
    return box["result"]


def _run_planning(
    fn: Any,
    *args: Any,
    batch_size: int,
    executor: str,
    workers: int,
    pool: str,
    bars: Sequence[tuple[str, Callable[[], Counter]]],
) -> Any:
    """:func:`_run` for a flow that plans rooms: ``--executor`` and ``--pool`` checked, the batch options passed on."""
    if executor not in ("threads", "processes", "dask"):
        _fail(f"--executor {executor!r}: use threads, processes or dask")
    if pool not in POOL_CHOICES:
        _fail(f"--pool {pool!r}: use threads, processes or auto")
    if batch_size < 1 or workers < 1:
        _fail(f"--batch-size {batch_size} --workers {workers}: both must be at least 1")
    return _run(fn, *args, batch_size=batch_size, executor=executor, n_workers=workers, pool=pool, bars=bars)


def _counts_table(title: str, columns: Sequence[str], counts: Sequence[int], seconds: float) -> Table:
    """One row of right-aligned counts under ``columns``, then the run's seconds."""
    t = Table(title=title)
    for col in (*columns, "seconds"):
        t.add_column(col, justify="right")
    t.add_row(*(str(v) for v in counts), f"{seconds:.1f}")
    return t


def ingest_summary_table(s: Any) -> Table:
    """The ingest summary as a rich table."""
    columns = ("files", "ingested", "seen before", "quarantined", "erased on request", "failed")
    counts = (s.n_files, s.n_ingested, s.n_skipped, s.n_quarantined, s.n_erased, s.n_failed)
    return _counts_table(f"ingest {s.inbox}", columns, counts, s.seconds)


def reconstruct_summary_table(s: Any) -> Table:
    """The reconstruct summary as a rich table."""
    columns = ("rooms", "re-planned", "unchanged", "rejected", "failed")
    counts = (s.n_rooms, s.n_planned, s.n_unchanged, s.n_rejected, s.n_failed)
    return _counts_table(f"reconstruct ({s.executor})", columns, counts, s.seconds)


def print_problems(
    quarantined: dict[str, str],
    rejected: dict[str, str],
    failed: dict[str, str],
    warnings: dict[str, str] | None = None,
    not_read: dict[str, str] | None = None,
) -> None:
    """One line per quarantined file, rejected room, failure, warning and entry not read, with its reason."""
    for key, why in (warnings or {}).items():
        _out.print(f"warning, room {key}: {why}", markup=False, highlight=False, soft_wrap=True)
    for url, why in (not_read or {}).items():
        _out.print(f"warning, {url}: {why}", markup=False, highlight=False, soft_wrap=True)
    for url, why in quarantined.items():
        _out.print(f"quarantined {url}: {why}", markup=False, highlight=False, soft_wrap=True)
    for key, why in rejected.items():
        _out.print(f"rejected room {key}: {why}", markup=False, highlight=False, soft_wrap=True)
    for what, why in failed.items():
        _out.print(f"failed {what}: {why}", markup=False, highlight=False, soft_wrap=True)


def ingest_cmd(
    inbox: Annotated[
        str, typer.Argument(metavar="INBOX", help="inbox folder (or fsspec URL): INBOX/<room>/<recording>")
    ],
) -> None:
    """Ingest the inbox's new recordings (read, validate, trim, walk; bad files quarantined)."""
    from flows.ingest import ingest

    s = _run(ingest, inbox, bars=[("storing new recordings", _ingest_counter)])
    _out.print(ingest_summary_table(s))
    print_problems(s.quarantined, {}, s.failed, s.warnings, s.not_read)
    if s.n_failed:
        raise typer.Exit(1)


def requeue_cmd(
    inbox: Annotated[
        str, typer.Argument(metavar="INBOX", help="the inbox that holds the files (or fsspec URL)")
    ],
    room: Annotated[str | None, typer.Option(help="only this room's quarantined files")] = None,
    file: Annotated[str | None, typer.Option(help="only files whose name (or path) contains this")] = None,
    reason: Annotated[
        str | None, typer.Option(help="only files quarantined for a reason containing this")
    ] = None,
    all_: Annotated[
        bool, typer.Option("--all", help="every quarantined file (when no filter is given)")
    ] = False,
) -> None:
    """Read quarantined files again (after a fix in walk2map or in the file's room.json), then ingest INBOX.

    The files must still be in the inbox with the same bytes; a file fixed by hand has new bytes and
    is simply new to the next ingest. Quarantined files that are not in the inbox stay quarantined.
    """
    from flows.ingest import ingest
    from storage.repository import Repository

    if room is None and file is None and reason is None and not all_:
        _fail("say which quarantined files to read again: --room, --file, --reason, or --all")
    try:
        with Repository.open() as repo:
            sent = repo.requeue_quarantined(room, file, reason)
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    _out.print(
        f"{len(sent)} quarantined recording(s) sent back to be read again", markup=False, highlight=False
    )
    if not sent:
        return
    s = _run(ingest, inbox, bars=[("storing new recordings", _ingest_counter)])
    _out.print(ingest_summary_table(s))
    print_problems(s.quarantined, {}, s.failed, s.warnings, s.not_read)
    with Repository.open() as repo:
        still = sum(1 for rec in sent if repo.get_recording(rec.recording_id).status == "quarantined")
    _out.print(
        f"read again: {len(sent) - still} now accepted, {still} still quarantined "
        "(bad again, or not in the inbox: they are read when the file comes back)",
        markup=False,
        highlight=False,
    )
    if s.n_failed:
        raise typer.Exit(1)


EXECUTOR_HELP = (
    "threads (the batches' tasks here) or dask (W2M_DASK_ADDRESS or a local cluster);"
    " processes: threads with --pool processes"
)
WORKERS_HELP = "planning threads or processes (the cores shared among them), or local Dask worker processes"
POOL_HELP = (
    "where the threads executor plans: threads, processes,"
    f" or auto (processes from {PROCESS_MIN_BATCHES} batches and 2 workers on)"
)


def reconstruct_cmd(
    batch_size: Annotated[int, typer.Option(help="rooms per cascade batch")] = 16,
    executor: Annotated[str, typer.Option(help=EXECUTOR_HELP)] = "threads",
    workers: Annotated[int, typer.Option(help=WORKERS_HELP)] = DEFAULT_WORKERS,
    pool: Annotated[str, typer.Option(metavar="KIND", help=POOL_HELP)] = "auto",
) -> None:
    """Plan every room whose evidence changed since its current plan."""
    from flows.reconstruct import reconstruct

    bars = [("re-planning rooms", _reconstruct_counter)]
    s = _run_planning(
        reconstruct, batch_size=batch_size, executor=executor, workers=workers, pool=pool, bars=bars
    )
    _out.print(reconstruct_summary_table(s))
    print_problems(s.quarantined, s.rejected, s.failed)
    if s.n_failed:
        raise typer.Exit(1)


def nightly_cmd(
    inbox: Annotated[str, typer.Argument(metavar="INBOX", help="inbox folder (or fsspec URL)")],
    batch_size: Annotated[int, typer.Option(help="rooms per cascade batch")] = 16,
    executor: Annotated[str, typer.Option(help=EXECUTOR_HELP)] = "threads",
    workers: Annotated[int, typer.Option(help=WORKERS_HELP)] = DEFAULT_WORKERS,
    pool: Annotated[str, typer.Option(metavar="KIND", help=POOL_HELP)] = "auto",
) -> None:
    """Ingest, then reconstruct: what the scheduled nightly deployment runs."""
    from flows.nightly import nightly

    bars = [("storing new recordings", _ingest_counter), ("re-planning rooms", _reconstruct_counter)]
    s = _run_planning(
        nightly, inbox, batch_size=batch_size, executor=executor, workers=workers, pool=pool, bars=bars
    )
    _print_nightly(s)


def _print_nightly(s: Any) -> None:
    """A nightly run's two summaries and its problems (also when the run failed)."""
    if s is None:
        return
    _out.print(ingest_summary_table(s.ingest))
    _out.print(reconstruct_summary_table(s.reconstruct))
    print_problems(
        {**s.ingest.quarantined, **s.reconstruct.quarantined},
        s.reconstruct.rejected,
        {**s.ingest.failed, **s.reconstruct.failed},
        s.ingest.warnings,
        s.ingest.not_read,
    )


@plans_app.command("list")
def plans_list(
    history: Annotated[str | None, typer.Option(help="show every version of this room instead")] = None,
) -> None:
    """The current plan of every room (or one room's versions with --history ROOM)."""
    from storage.repository import Repository

    try:
        with Repository.open() as repo:
            rows = repo.plan_history(history) if history else repo.current_plans()
            fused = repo.fused_walk_counts([r.plan_id for r in rows])
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    t = Table(title="plan versions" if history else "current plans")
    labels = [Text(r.room_key + (" (erased inputs)" if r.has_erased_inputs else "")) for r in rows]
    for col in (
        "room",
        "version",
        "created (UTC)",
        "walks fused",
        "area m²",
        "doors",
        "furniture m²",
        "confidence",
        "model",
    ):
        if col == "room":  # a room key is shown whole (up to 60 characters, then folded), never as markup
            width = min(60, max((len(label) for label in labels), default=4))
            t.add_column(col, min_width=width, overflow="fold")
        else:
            t.add_column(col, justify="left" if col in ("model", "created (UTC)") else "right")
    for label, r in zip(labels, rows, strict=True):
        t.add_row(
            label,
            str(r.version),
            r.created_at.strftime("%Y-%m-%d %H:%M"),
            f"{fused[r.plan_id]} / {r.n_walks}",
            f"{r.area_m2:.1f}",
            str(r.n_doors),
            f"{r.furniture_area_m2:.1f}",
            f"{r.mean_confidence:.2f}",
            r.model_version,
        )
    _out.print(t)


def _load(room: str, version: int | None) -> tuple[Any, Any, Any]:
    from storage.repository import Repository

    with Repository.open() as repo:
        info = repo.get_room(room)
        stored = repo.plan_version(room, version) if version is not None else repo.current_plan(room)
        if stored is None:
            raise PlanNotFoundError(f"room {room!r} has no plan yet; run `w2m reconstruct` first")
        walks = repo.walks_of_room(room)
    return info, stored, walks


@plans_app.command("show")
def plans_show(
    room: Annotated[str, typer.Argument(metavar="ROOM", help="room key")],
    version: Annotated[int | None, typer.Option(help="plan version (default: the current one)")] = None,
) -> None:
    """One plan version: its summary, doors and furniture."""
    try:
        info, stored, _ = _load(room, version)
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    s, plan = stored.summary, stored.plan
    _out.print(
        f"{room} version {s.version} ({s.model_version}), {s.n_walks} walk(s), created {s.created_at:%Y-%m-%d %H:%M} UTC"
        + (", built from erased walks" if s.has_erased_inputs else ""),
        markup=False,
        highlight=False,
    )
    _out.print(
        f"footprint {s.area_m2:.1f} m² (confidence {plan.footprint_confidence:.2f}); {s.n_doors} door(s); "
        f"furniture {s.furniture_area_m2:.1f} m²; georeferenced: {'yes' if info.is_georeferenced else 'no'}",
        markup=False,
        highlight=False,
    )
    for k, (d, c) in enumerate(zip(plan.doors, plan.door_confidences, strict=True)):
        (x0, y0), (x1, y1) = d.coords[0], d.coords[-1]
        _out.print(
            f"  door {k}: ({x0:.2f}, {y0:.2f}) - ({x1:.2f}, {y1:.2f}) m, {d.length:.2f} m wide, confidence {c:.2f}",
            markup=False,
            highlight=False,
        )


@plans_app.command("export")
def plans_export(
    room: Annotated[str, typer.Argument(metavar="ROOM", help="room key")],
    out: Annotated[Path, typer.Option(help="plan GeoJSON to write")],
    version: Annotated[int | None, typer.Option(help="plan version (default: the current one)")] = None,
    crs: Annotated[
        str,
        typer.Option(
            help="auto (WGS84 where the room is georeferenced, else local room metres), local or EPSG:4326"
        ),
    ] = "auto",
    png: Annotated[Path | None, typer.Option(help="also draw the plan to this PNG")] = None,
) -> None:
    """Write a stored plan as GeoJSON (WGS84, or room metres marked as a local CRS) and, optionally, a PNG."""
    from storage.exports import export_crs, write_plan_png, write_stored_geojson

    check_output_file(out)
    if png is not None:
        check_output_file(png, [out], "--png")
    try:
        info, stored, walks = _load(room, version)
        target = export_crs(info, crs)
        write_stored_geojson(stored, info, out, target)
        if png is not None:
            write_plan_png(stored, walks, png, room=info)
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    frame = (
        "WGS84 lon/lat, EPSG:4326"
        if target == "EPSG:4326"
        else "local room metres, a local engineering CRS"
        + ("" if info.is_georeferenced else "; the room has no georeference")
    )
    _out.print(f"wrote {out} ({frame})" + (f" and {png}" if png else ""), markup=False, highlight=False)
