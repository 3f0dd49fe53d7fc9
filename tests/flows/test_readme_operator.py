"""The README's operator sequence, run verbatim in bash against a local Prefect server on loopback.

The block under ``<!-- operator-sequence -->`` in README.md is extracted and run as it stands, from
the checkout, with only its documented knobs set (``W2M_HOME``, ``W2M_INBOX``, ``PREFECT_PORT``) and
``PATH`` stripped of the venv, so the README cannot drift from what works.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import make_inbox

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
MARKER = "<!-- operator-sequence -->"


def operator_block(readme: str) -> str:
    """The shell block right after the marker in ``readme``."""
    m = re.search(re.escape(MARKER) + r"\s*```sh\n(.*?)```", readme, re.S)
    assert m is not None, f"README.md has no ```sh block after {MARKER}"
    return m.group(1)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_the_block_is_found_and_sets_what_the_worker_needs() -> None:
    block = operator_block((REPO / "README.md").read_text())
    for var in ("PREFECT_API_URL", "W2M_DATABASE_URL", "W2M_BLOB_ROOT", "W2M_INBOX", "PATH"):
        assert re.search(rf"^export {var}=", block, re.M), var
    assert "127.0.0.1" in block and "0.0.0.0" not in block  # loopback only


def test_readme_operator_sequence_runs_verbatim_and_lands_plans(tmp_path: Path) -> None:
    block = operator_block((REPO / "README.md").read_text())
    home = tmp_path / "ops"
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1, "room-b": 2}, broken={"empty.csv": "room-b"})
    venv_bin = str(Path(sys.executable).parent)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("W2M_", "PREFECT_"))}
    env |= {
        "HOME": str(tmp_path / "home"),
        "W2M_HOME": str(home),
        "W2M_INBOX": str(inbox),
        "PREFECT_PORT": str(_free_port()),
        "PATH": os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep) if p != venv_bin),
    }
    script = tmp_path / "operator.sh"
    script.write_text("set -euo pipefail\n" + block)
    proc = subprocess.Popen(
        ["bash", str(script)],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        out, _ = proc.communicate(timeout=420)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        pytest.fail(f"the README block did not finish:\n{out[-4000:]}")
    finally:  # the server outlives a failed block: stop it as its last line would
        stop = {**env, "PATH": venv_bin + os.pathsep + env["PATH"], "PREFECT_HOME": str(home / "prefect")}
        subprocess.run(["prefect", "server", "stop"], env=stop, capture_output=True, timeout=60)
    assert proc.returncode == 0, out[-6000:]
    assert "telemetry" not in out.lower(), out[-4000:]

    with Repository.open(
        StorageSettings(database_url=f"sqlite:///{home / 'plans.db'}", blob_root=home / "blobs")
    ) as repo:
        assert repo.counts() == {
            "rooms": 2,
            "recordings": 4,
            "quarantined": 1,
            "walks": 3,
            "plan_versions": 2,
        }
        (q,) = repo.quarantined_recordings()
        assert q.room_key == "room-b" and "empty" in (q.error or "")
    assert any((home / "blobs").rglob("*")), "raw files under W2M_BLOB_ROOT"
    listed = out[out.rindex("nightly/nightly") :]
    assert "room-a" in listed and "room-b" in listed  # w2m plans list shows both rooms
