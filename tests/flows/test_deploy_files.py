"""deploy/: the Prefect deployments, the worker image and the compose file are consistent and portable."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from prefect import Flow
from prefect.flows import load_flow_from_entrypoint

DEPLOY = Path(__file__).resolve().parents[2] / "deploy"


def _yaml(name: str) -> dict:  # type: ignore[type-arg]
    return yaml.safe_load((DEPLOY / name).read_text())


def test_prefect_yaml_deployments_are_portable() -> None:
    cfg = _yaml("prefect.yaml")
    assert cfg["pull"] == []  # the worker runs the installed package: nothing of this machine baked in
    assert (
        "/work" not in (DEPLOY / "prefect.yaml").read_text()
        and "/home" not in (DEPLOY / "prefect.yaml").read_text()
    )
    by_name = {f"{d['entrypoint'].split(':')[1]}/{d['name']}": d for d in cfg["deployments"]}
    assert set(by_name) == {"ingest/inbox", "reconstruct/changed-rooms", "nightly/nightly"}
    for full, d in by_name.items():
        flow = load_flow_from_entrypoint(d["entrypoint"])
        assert isinstance(flow, Flow) and flow.name == full.split("/")[0]
        assert d["work_pool"]["name"] == "w2m-pool"
        assert not re.search(r"\.py:", d["entrypoint"])  # a module path, not a file of this checkout
    (sched,) = by_name["nightly/nightly"]["schedules"]
    assert sched["cron"] == "0 2 * * *" and sched["timezone"]


def test_compose_file_wires_database_server_and_worker() -> None:
    compose = _yaml("docker-compose.yml")
    services = compose["services"]
    assert {"db", "prefect-server", "migrate", "deployments", "worker"} <= set(services)
    assert services["db"]["image"].startswith("postgis/postgis:")
    env = services["worker"]["environment"]
    assert (
        env["W2M_DATABASE_URL"].startswith("postgresql+psycopg://") and "@db:5432/" in env["W2M_DATABASE_URL"]
    )
    assert env["PREFECT_API_URL"] == "http://prefect-server:4200/api"
    build = services["migrate"]["build"]
    dockerfile = (DEPLOY / build["context"] / build["dockerfile"]).resolve()
    assert dockerfile == DEPLOY / "Dockerfile"
    root = (DEPLOY / build["context"]).resolve()
    for line in dockerfile.read_text().splitlines():
        if line.startswith("COPY "):
            for src in line.split()[1:-1]:
                assert (root / src).exists(), f"the Dockerfile copies {src}, which is not in the repository"
    assert "--pool w2m-pool" in " ".join(_yaml_cmd(dockerfile))
    assert "deploy/prefect.yaml" in " ".join(services["deployments"]["command"])


def _yaml_cmd(dockerfile: Path) -> list[str]:
    (cmd,) = [ln for ln in dockerfile.read_text().splitlines() if ln.startswith("CMD ")]
    return yaml.safe_load(cmd[4:])  # type: ignore[no-any-return]


def _compose() -> list[str] | None:
    """The Compose client here: the ``docker compose`` plugin, else ``docker-compose`` (1.29+)."""
    if (
        shutil.which("docker")
        and subprocess.run(["docker", "compose", "version"], capture_output=True).returncode == 0
    ):
        return ["docker", "compose"]
    return ["docker-compose"] if shutil.which("docker-compose") else None


@pytest.mark.skipif(_compose() is None, reason="no Docker Compose client on this machine")
def test_docker_compose_config_validates(tmp_path: Path) -> None:
    cmd = _compose()
    assert cmd is not None
    env = {**os.environ, "W2M_DB_PASSWORD": "x", "W2M_CONTRIBUTOR_KEY": "y" * 32}
    r = subprocess.run(
        [*cmd, "-f", str(DEPLOY / "docker-compose.yml"), "config", "-q"],
        env=env,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    # and the check can fail: a misspelt key is rejected
    bad = tmp_path / "docker-compose.yml"
    bad.write_text((DEPLOY / "docker-compose.yml").read_text().replace("depends_on:", "depend_on:", 1))
    r = subprocess.run([*cmd, "-f", str(bad), "config", "-q"], env=env, capture_output=True, text=True)
    assert r.returncode != 0
