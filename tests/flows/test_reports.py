"""Flow runs say what they did: run logs and summary artifacts, read back from the Prefect server."""

from __future__ import annotations

from pathlib import Path
from uuid import UUID

import pytest

from flows.ingest import IngestSummary
from flows.nightly import nightly
from flows.reconstruct import ReconstructSummary
from flows.reports import ingest_lines, reconstruct_lines
from tests.flows.helpers import make_inbox


def _summary(**kw: object) -> IngestSummary:
    base: dict[str, object] = {
        "inbox": "/in",
        "n_files": 3,
        "n_ingested": 1,
        "n_quarantined": 1,
        "n_skipped": 0,
        "n_failed": 1,
        "seconds": 0.5,
    }
    return IngestSummary(**{**base, **kw})  # type: ignore[arg-type]


def test_ingest_lines_count_and_name_every_bad_file() -> None:
    s = _summary(quarantined={"/in/a`b|c.csv": "bad | header\nline 2"}, failed={"/in/x.csv": "OSError: gone"})
    md = "\n".join(ingest_lines(s))
    assert "| 3 | 1 | 0 | 1 | 0 | 1 | 0.5 |" in md
    assert "- `` /in/a`b|c.csv ``: bad \\| header line 2" in md  # a backtick in a name stays a code span
    assert "## Failed files" in md and "- `/in/x.csv`: OSError: gone" in md
    assert "###" in "\n".join(ingest_lines(s, heading="###"))


def test_reconstruct_lines_list_new_versions_in_room_order() -> None:
    s = ReconstructSummary(3, 2, 0, 1, 0, "threads", 1.0, {"b": 2, "a": 1}, {"c": "WalkTooLargeError: big"})
    md = "\n".join(reconstruct_lines(s))
    assert md.index("- `a`: version 1") < md.index("- `b`: version 2")
    assert "## Rooms whose walks gave no plan" in md and "- `c`: WalkTooLargeError: big" in md
    assert "## Failed rooms" not in md


@pytest.mark.usefixtures("prefect_api")
def test_nightly_logs_and_artifacts_reach_the_server(tmp_path: Path, w2m_env: Path) -> None:
    from prefect import get_client
    from prefect.client.schemas.filters import (
        ArtifactFilter,
        ArtifactFilterFlowRunId,
        FlowRunFilter,
        FlowRunFilterParentFlowRunId,
        LogFilter,
        LogFilterFlowRunId,
    )
    from prefect.logging.handlers import APILogWorker

    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1, "room-b": 1}, broken={"empty.csv": "room-b"})
    state = nightly(str(inbox), return_state=True)
    assert state.is_completed()
    root = state.state_details.flow_run_id
    assert isinstance(root, UUID)
    APILogWorker.drain_all(timeout=30)  # the run's logs are sent in batches: send them now
    with get_client(sync_client=True) as client:
        children = client.read_flow_runs(
            flow_run_filter=FlowRunFilter(parent_flow_run_id=FlowRunFilterParentFlowRunId(any_=[root]))
        )
        runs = {root, *(r.id for r in children)}
        names = {r.name: r.flow_id for r in children}
        assert len(children) >= 2, names  # ingest and reconstruct ran as subflows of this nightly
        logs = client.read_logs(log_filter=LogFilter(flow_run_id=LogFilterFlowRunId(any_=list(runs))))
        artifacts = client.read_artifacts(
            artifact_filter=ArtifactFilter(flow_run_id=ArtifactFilterFlowRunId(any_=list(runs)))
        )
    messages = [(log.level, log.message) for log in logs]
    bad = str(inbox / "room-b" / "empty.csv")
    warnings = [m for level, m in messages if level == 30 and m.startswith("quarantined")]
    assert len(warnings) == 1 and bad in warnings[0] and "empty" in warnings[0]
    assert any("2 files ingested, 1 quarantined, 2 plan versions written" in m for _, m in messages)
    assert any(m.startswith("re-planned room-a: version 1") for _, m in messages)
    assert any("3 files, 2 ingested, 0 seen before, 1 quarantined, 0 failed" in m for _, m in messages)

    by_key = {a.key: a for a in artifacts}
    assert {"ingest-summary", "ingest-quarantine", "reconstruct-summary", "nightly-summary"} <= set(by_key)
    assert {"nightly-quarantine"} <= set(by_key)
    ingest_md = str(by_key["ingest-summary"].data)
    assert "| 3 | 2 | 0 | 1 | 0 | 0 |" in ingest_md and bad in ingest_md
    assert "- `room-a`: version 1" in str(by_key["reconstruct-summary"].data)
    assert "Plan versions written: 2" in str(by_key["nightly-summary"].data)
    assert bad in str(by_key["ingest-quarantine"].data)
