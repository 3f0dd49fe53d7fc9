"""The ``nightly`` flow: ingest the inbox, then re-plan every room with new evidence, and publish a summary.

The summary (files ingested, quarantined and why, failed, rooms re-planned, versions written, time
per stage) is returned and published as Prefect artifacts (``nightly-summary`` as markdown, and
``nightly-quarantine`` as a table when files were quarantined). The run fails, after publishing,
when any file or room failed for a reason other than bad data (for example the database stayed away
through every retry), so that operators see it.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

from prefect import flow, get_run_logger

from flows.batches import DEFAULT_WORKERS
from flows.ingest import IngestSummary, ingest
from flows.reconstruct import Executor, PoolChoice, ReconstructSummary, reconstruct
from flows.reports import ingest_lines, publish_quarantine, publish_summary, reconstruct_lines
from flows.run_health import record_and_sweep
from w2m_core.recordings import ReadLimits


class NightlyFailedError(RuntimeError):
    """Some files or rooms failed for reasons other than bad data; ``summary`` says what did land."""

    def __init__(self, message: str, summary: NightlySummary | None = None) -> None:
        super().__init__(message)
        self.summary = summary

    def __reduce__(self) -> tuple[type[NightlyFailedError], tuple[str, NightlySummary | None]]:
        return (type(self), (str(self), self.summary))


@dataclass(frozen=True, slots=True)
class NightlySummary:
    """One nightly run: its two stages and the total time."""

    ingest: IngestSummary
    reconstruct: ReconstructSummary
    seconds: float

    def as_dict(self) -> dict[str, Any]:
        """A JSON-able copy."""
        return asdict(self)

    def lines(self) -> list[str]:
        """The summary's markdown lines: the total, then each stage as its own run reports it."""
        r = self.reconstruct
        return [
            f"Plan versions written: {len(r.versions)}; total time {self.seconds:.1f} s.",
            "",
            "## Ingest",
            "",
            *ingest_lines(self.ingest, heading="###"),
            "",
            "## Reconstruct",
            "",
            *reconstruct_lines(r, heading="###"),
        ]


@flow(name="nightly")
def nightly(
    inbox: str | None = None,
    database_url: str | None = None,
    blob_root: str | None = None,
    batch_size: int = 16,
    executor: Executor = "threads",
    n_workers: int = DEFAULT_WORKERS,
    model_dir: str | None = None,
    limits: ReadLimits | None = None,
    pool: PoolChoice = "auto",
) -> NightlySummary:
    """Ingest ``inbox`` (default ``W2M_INBOX``) within ``limits``, then reconstruct the rooms whose evidence changed (see the two flows; ``pool``: where the threads executor plans)."""
    record_and_sweep()  # runs left RUNNING by a killed process: Crashed
    t0 = time.perf_counter()
    got = ingest(inbox, database_url, blob_root, limits=limits)
    done = reconstruct(database_url, blob_root, batch_size, executor, n_workers, model_dir, pool=pool)
    summary = NightlySummary(got, done, time.perf_counter() - t0)
    publish_summary("nightly-summary", "walk2map nightly run", summary.lines())
    publish_quarantine("nightly-quarantine", {**got.quarantined, **done.quarantined})
    get_run_logger().info(
        "nightly: %d files ingested, %d quarantined, %d plan versions written (%.1f s)",
        got.n_ingested,
        got.n_quarantined,
        len(done.versions),
        summary.seconds,
    )
    if got.n_failed or done.n_failed:
        raise NightlyFailedError(
            f"{got.n_failed} files and {done.n_failed} rooms failed: "
            + "; ".join([*got.failed.values(), *done.failed.values()])[:2000],
            summary,
        )
    return summary
