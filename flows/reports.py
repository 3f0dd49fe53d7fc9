"""What a flow run says it did: its run log (through Prefect's run logger) and its summary artifacts.

Every flow publishes a markdown summary under a fixed key (``ingest-summary``,
``reconstruct-summary``, ``nightly-summary``) and, when files were quarantined, a table of them
(``ingest-quarantine``, ``nightly-quarantine``), so the Prefect UI and API show each run's outcome.
The run log holds the counts, each quarantined file with its reason (a warning), each failure (an
error) and each room re-planned.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from prefect import get_run_logger
from prefect.artifacts import create_markdown_artifact, create_table_artifact

if TYPE_CHECKING:
    from flows.ingest import IngestSummary
    from flows.reconstruct import ReconstructSummary

__all__ = [
    "ingest_lines",
    "log_ingest",
    "log_reconstruct",
    "publish_quarantine",
    "publish_summary",
    "reconstruct_lines",
]


def _code(text: str) -> str:
    """``text`` as a markdown code span whatever backticks it holds (user-supplied names)."""
    return f"`` {text} ``" if "`" in text else f"`{text}`"


def _cell(text: str) -> str:
    """``text`` safe inside a markdown table cell."""
    return text.replace("|", "\\|").replace("\n", " ")


def _section(heading: str, title: str, items: Mapping[str, str], prefix: str = "") -> list[str]:
    """A markdown section of ``items`` (name to why), one bullet each; nothing when there are none."""
    if not items:
        return []
    return [
        "",
        f"{heading} {title}",
        "",
        *(f"- {prefix}{_code(k)}: {_cell(why)}" for k, why in items.items()),
    ]


def ingest_lines(s: IngestSummary, heading: str = "##") -> list[str]:
    """The markdown of an ingest run: its counts, quarantined and failed files (sections at ``heading``)."""
    lines = [
        "| files | ingested | seen before | quarantined | erased on request | failed | seconds |",
        "|---:|---:|---:|---:|---:|---:|---:|",
        f"| {s.n_files} | {s.n_ingested} | {s.n_skipped} | {s.n_quarantined} | {s.n_erased} | {s.n_failed} "
        f"| {s.seconds:.1f} |",
        "",
        f"Inbox {_code(s.inbox)}; rooms with new walks: {len(s.rooms)}; rooms whose changed room.json was "
        f"applied: {len(s.rooms_updated)}.",
    ]
    lines += _section(heading, "Quarantined files (bad data, kept with the reason)", s.quarantined)
    lines += _section(heading, "Failed files (not bad data; re-run after fixing the cause)", s.failed)
    lines += _section(heading, "Warnings (the files landed)", s.warnings, "room ")
    lines += _section(heading, "Inbox entries not read (not regular files)", s.not_read)
    return lines


def reconstruct_lines(s: ReconstructSummary, heading: str = "##") -> list[str]:
    """The markdown of a reconstruct run: its counts, new versions, rejected and failed rooms (sections at ``heading``)."""
    lines = [
        "| rooms changed | re-planned | unchanged | rejected | failed | executor | seconds |",
        "|---:|---:|---:|---:|---:|---|---:|",
        f"| {s.n_rooms} | {s.n_planned} | {s.n_unchanged} | {s.n_rejected} | {s.n_failed} | "
        f"{s.executor} | {s.seconds:.1f} |",
    ]
    if s.versions:
        lines += ["", f"{heading} New plan versions", ""]
        lines += [f"- {_code(key)}: version {v}" for key, v in sorted(s.versions.items())]
    lines += _section(heading, "Rooms whose walks gave no plan", s.rejected)
    lines += _section(
        heading, "Walks left out and quarantined (their rooms planned without them)", s.quarantined
    )
    lines += _section(heading, "Failed rooms (not bad data; the next run retries them)", s.failed)
    return lines


def publish_summary(key: str, title: str, lines: list[str]) -> None:
    """Publish ``lines`` under ``# title`` as the markdown artifact ``key`` of the current run."""
    create_markdown_artifact("\n".join([f"# {title}", "", *lines]) + "\n", key=key, description=title)


def publish_quarantine(key: str, quarantined: Mapping[str, str]) -> None:
    """Publish the quarantined files and their reasons as the table artifact ``key`` (if any)."""
    if quarantined:
        rows: list[dict[str, Any]] = [{"file": url, "reason": why} for url, why in quarantined.items()]
        create_table_artifact(
            rows, key=key, description="files (ingest) and walks (reconstruct) quarantined, with why"
        )


def log_ingest(s: IngestSummary) -> None:
    """The run log of an ingest run: a warning per quarantined file, an error per failed one, the counts."""
    logger = get_run_logger()
    for url, why in s.quarantined.items():
        logger.warning("quarantined %s: %s", url, why)
    for url, why in s.failed.items():
        logger.error("failed %s: %s", url, why)
    if s.n_erased:
        logger.info("%d file(s) not taken in: erased on request (w2m forget)", s.n_erased)
    logger.info(
        "ingest of %s: %d files, %d ingested, %d seen before, %d quarantined, %d failed (%.1f s)",
        s.inbox,
        s.n_files,
        s.n_ingested,
        s.n_skipped,
        s.n_quarantined,
        s.n_failed,
        s.seconds,
    )


def log_reconstruct(s: ReconstructSummary) -> None:
    """The run log of a reconstruct run: each room re-planned, rejected or failed, each walk left out, and the counts."""
    logger = get_run_logger()
    for key, version in sorted(s.versions.items()):
        logger.info("re-planned %s: version %d", key, version)
    for key, why in s.rejected.items():
        logger.warning("rejected %s: %s", key, why)
    for what, why in s.quarantined.items():
        logger.warning("quarantined %s, its room planned without it: %s", what, why)
    for key, why in s.failed.items():
        logger.error("failed %s: %s", key, why)
    logger.info(
        "reconstruct: %d rooms changed, %d re-planned, %d unchanged, %d rejected, %d failed (%s, %.1f s)",
        s.n_rooms,
        s.n_planned,
        s.n_unchanged,
        s.n_rejected,
        s.n_failed,
        s.executor,
        s.seconds,
    )
