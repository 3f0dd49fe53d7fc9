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

from prefect import flow
from prefect.artifacts import create_markdown_artifact, create_table_artifact

from flows.batches import DEFAULT_WORKERS
from flows.ingest import IngestSummary, ingest
from flows.reconstruct import Executor, ReconstructSummary, reconstruct


class NightlyFailedError(RuntimeError):
    """Some files or rooms failed for reasons other than bad data (see the summary)."""


@dataclass(frozen=True, slots=True)
class NightlySummary:
    """One nightly run: its two stages and the total time."""

    ingest: IngestSummary
    reconstruct: ReconstructSummary
    seconds: float

    def as_dict(self) -> dict[str, Any]:
        """A JSON-able copy."""
        return asdict(self)

    def to_markdown(self) -> str:
        """The summary as the markdown of the ``nightly-summary`` artifact."""
        i, r = self.ingest, self.reconstruct
        lines = [
            "# walk2map nightly run",
            "",
            "| stage | items | done | unchanged | bad data | failed | seconds |",
            "|---|---:|---:|---:|---:|---:|---:|",
            f"| ingest | {i.n_files} files | {i.n_ingested} ingested | {i.n_skipped} seen before | "
            f"{i.n_quarantined} quarantined | {i.n_failed} | {i.seconds:.1f} |",
            f"| reconstruct | {r.n_rooms} rooms | {r.n_planned} re-planned | {r.n_unchanged} | "
            f"{r.n_rejected} rejected | {r.n_failed} | {r.seconds:.1f} |",
            "",
            f"Plan versions written: {len(r.versions)}; total time {self.seconds:.1f} s.",
        ]
        if i.quarantined:
            lines += ["", "## Quarantined files", ""]
            lines += [f"- `{url}`: {why}" for url, why in i.quarantined.items()]
        if r.rejected:
            lines += ["", "## Rooms whose walks gave no plan", ""]
            lines += [f"- `{key}`: {why}" for key, why in r.rejected.items()]
        if i.failed or r.failed:
            lines += ["", "## Failures (not bad data; re-run after fixing the cause)", ""]
            lines += [f"- file `{url}`: {why}" for url, why in i.failed.items()]
            lines += [f"- room `{key}`: {why}" for key, why in r.failed.items()]
        if r.versions:
            lines += ["", "## New plan versions", ""]
            lines += [f"- {key}: version {v}" for key, v in sorted(r.versions.items())]
        return "\n".join(lines) + "\n"


@flow(name="nightly")
def nightly(
    inbox: str | None = None,
    database_url: str | None = None,
    blob_root: str | None = None,
    batch_size: int = 16,
    executor: Executor = "threads",
    n_workers: int = DEFAULT_WORKERS,
    model_dir: str | None = None,
) -> NightlySummary:
    """Ingest ``inbox`` (default ``W2M_INBOX``), then reconstruct the rooms whose evidence changed (see the two flows)."""
    t0 = time.perf_counter()
    got = ingest(inbox, database_url, blob_root)
    done = reconstruct(database_url, blob_root, batch_size, executor, n_workers, model_dir)
    summary = NightlySummary(got, done, time.perf_counter() - t0)
    create_markdown_artifact(summary.to_markdown(), key="nightly-summary", description="walk2map nightly run")
    if got.quarantined:
        create_table_artifact(
            [{"file": url, "reason": why} for url, why in got.quarantined.items()],
            key="nightly-quarantine",
            description="files quarantined by the ingest stage",
        )
    if got.n_failed or done.n_failed:
        raise NightlyFailedError(
            f"{got.n_failed} files and {done.n_failed} rooms failed: "
            + "; ".join([*got.failed.values(), *done.failed.values()])[:2000]
        )
    return summary
