"""The README's operator sequence against a real local Prefect server (loopback only).

``prefect server start`` -> ``prefect work-pool create`` -> ``prefect deploy --all`` ->
``prefect deployment run 'ingest/inbox'`` -> ``prefect worker start`` (which runs it in a subprocess
of its own, from the installed package, in a folder outside the repository) -> rows in the database.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import make_inbox

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
PREFECT = str(Path(sys.executable).with_name("prefect"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def prefect_server(tmp_path: Path) -> Iterator[dict[str, str]]:
    port = _free_port()
    env = {
        **os.environ,
        "PREFECT_HOME": str(tmp_path / "prefect-home"),
        "PREFECT_API_URL": f"http://127.0.0.1:{port}/api",
        "PREFECT_SERVER_ANALYTICS_ENABLED": "false",
        "PREFECT_UI_ENABLED": "false",
        "PREFECT_API_DATABASE_CONNECTION_URL": f"sqlite+aiosqlite:///{tmp_path / 'prefect.db'}",
    }
    log = open(tmp_path / "server.log", "wb")  # noqa: SIM115
    server = subprocess.Popen(
        [PREFECT, "server", "start", "--host", "127.0.0.1", "--port", str(port)],
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/health", timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if server.poll() is not None or time.monotonic() > deadline:
                pytest.fail(
                    f"the Prefect server did not start: {(tmp_path / 'server.log').read_text()[-2000:]}"
                )
            time.sleep(0.5)
        yield env
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
        log.close()


def _prefect(env: dict[str, str], *args: str, cwd: Path = REPO, timeout: float = 180) -> str:
    r = subprocess.run([PREFECT, *args], env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"prefect {' '.join(args)} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout


def test_deploy_and_run_ingest_and_reconstruct_on_a_real_server(
    prefect_server: dict[str, str], tmp_path: Path
) -> None:
    env = prefect_server
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1, "room-b": 1}, broken={"empty.csv": "room-b"})
    data = tmp_path / "w2m-data"
    worker_env = {**env, "W2M_DATA_DIR": str(data), "W2M_INBOX": str(inbox)}
    for var in ("W2M_DATABASE_URL", "W2M_BLOB_ROOT"):
        worker_env.pop(var, None)

    _prefect(env, "work-pool", "create", "w2m-pool", "--type", "process")
    out = _prefect(env, "--no-prompt", "deploy", "--all", "--prefect-file", "deploy/prefect.yaml")
    assert "ingest/inbox" in out or "inbox" in out
    listed = _prefect(env, "deployment", "ls")
    for name in ("ingest/inbox", "reconstruct/changed-rooms", "nightly/nightly"):
        assert name in listed
    assert "0 2 * * *" in _prefect(env, "deployment", "inspect", "nightly/nightly")
    # A test that runs across 02:00 UTC would otherwise also hand the worker the nightly run the
    # scheduler created: clear the schedule, which deletes its scheduled runs, due ones included.
    _prefect(env, "--no-prompt", "deployment", "schedule", "clear", "nightly/nightly", "-y")

    _prefect(env, "deployment", "run", "ingest/inbox")
    elsewhere = tmp_path / "worker-cwd"  # the worker runs the installed package, not this checkout
    elsewhere.mkdir()
    _prefect(worker_env, "worker", "start", "--pool", "w2m-pool", "--run-once", cwd=elsewhere, timeout=300)

    with Repository.open(StorageSettings(data_dir=data)) as repo:
        counts = repo.counts()
        assert counts == {"rooms": 2, "recordings": 3, "quarantined": 1, "walks": 2, "plan_versions": 0}
        (q,) = repo.quarantined_recordings()
        assert q.room_key == "room-b" and "empty" in (q.error or "")
    runs = json.loads(_prefect(env, "flow-run", "ls", "--flow-name", "ingest", "--output", "json"))
    assert [r["state_type"] for r in runs] == ["COMPLETED"]

    # reconstruct as a deployment run, two batches of one room: planned on worker processes started
    # inside the worker's flow-run process (pool="auto"), as a nightly run of many rooms is
    _prefect(env, "deployment", "run", "reconstruct/changed-rooms", "--param", "batch_size=1")
    _prefect(worker_env, "worker", "start", "--pool", "w2m-pool", "--run-once", cwd=elsewhere, timeout=300)
    with Repository.open(StorageSettings(data_dir=data)) as repo:
        assert repo.counts()["plan_versions"] == 2
    runs = json.loads(_prefect(env, "flow-run", "ls", "--flow-name", "reconstruct", "--output", "json"))
    assert [r["state_type"] for r in runs] == ["COMPLETED"]
    (summary,) = json.loads(_prefect(env, "artifact", "inspect", "reconstruct-summary", "--output", "json"))
    assert "| threads, planning on 2 processes |" in summary["data"]
