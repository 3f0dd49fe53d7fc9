"""The wheel: it holds the migrations and the shipped models, and installed alone it runs the main job.

The wheel is built from the files that deploy/Dockerfile copies (so the image's build context is
enough), then installed with ``--no-deps`` into a fresh virtual environment outside the checkout. That
environment borrows the third-party packages of the checkout's own one through a ``.pth`` line (no
download), and not the checkout's editable walk2map: a ``.pth`` line adds a folder to ``sys.path`` but
runs none of the ``.pth`` files in it. From a folder outside the checkout it runs ``w2m db upgrade``,
``w2m demo`` and ``w2m plans list``.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import sysconfig
import time
import urllib.request
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest
from packaging.requirements import Requirement

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
DOCKERFILE = ROOT / "deploy" / "Dockerfile"
ROOMS = 2

PROBE = """
import json
import flows, storage, w2m_core
from storage.migrate import head_revision, migrations_dir
from storage.models import DEFAULT_MODEL_DIR
print(json.dumps({"flows": flows.__file__, "storage": storage.__file__, "w2m_core": w2m_core.__file__,
                  "migrations": str(migrations_dir()), "models": str(DEFAULT_MODEL_DIR),
                  "head": head_revision()}))
"""


def _build_context_sources() -> list[str]:
    """What deploy/Dockerfile copies to build the wheel (every COPY source but the deployments file)."""
    srcs = [
        src
        for line in DOCKERFILE.read_text().splitlines()
        if line.startswith("COPY ")
        for src in line.split()[1:-1]
    ]
    return [s for s in srcs if s != "deploy"]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel, built from a copy of the Dockerfile's sources (the checkout is left untouched)."""
    src = tmp_path_factory.mktemp("src")
    for name in _build_context_sources():
        if (ROOT / name).is_dir():
            ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.so")
            shutil.copytree(ROOT / name, src / name, ignore=ignore)
        else:
            shutil.copy2(ROOT / name, src / name)
    dist = tmp_path_factory.mktemp("dist")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--wheel-dir",
            str(dist),
            ".",
        ],
        cwd=src,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "deprecat" not in (r.stdout + r.stderr).lower(), r.stdout + r.stderr
    (whl,) = dist.glob("walk2map-*.whl")
    return whl


@pytest.fixture(scope="module")
def venv(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh venv with the wheel alone installed; third-party packages from the checkout's venv."""
    env_dir = tmp_path_factory.mktemp("venv") / "w2m"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env_dir)], check=True, timeout=120)
    py = env_dir / "bin" / "python"
    purelib = Path(
        subprocess.run(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
    )
    (purelib / "zz-checkout-venv-packages.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    r = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    return env_dir


def _env(home: Path) -> dict[str, str]:
    """The environment of the installed commands: nothing of the checkout, every store in ``home``."""
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("W2M_", "PREFECT_", "PYTHON", "VIRTUAL_ENV")) and k != "PYTEST_XDIST_WORKER"
    }
    (home / "db").mkdir(parents=True, exist_ok=True)  # an operator's database URL names a folder that exists
    env.update(
        W2M_DATABASE_URL=f"sqlite:///{home / 'db' / 'walk2map.db'}",
        W2M_BLOB_ROOT=str(home / "blobs"),
        W2M_DATA_DIR=str(home / "data"),
        PREFECT_HOME=str(home / "prefect"),
        PREFECT_SERVER_ANALYTICS_ENABLED="false",
        # the demo's temporary Prefect server sets up its database first: slow on a busy machine
        PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS="180",
        PYTHONNOUSERSITE="1",
        HOME=str(home),
    )
    return env


def test_wheel_holds_migrations_and_shipped_models(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    versions = sorted((ROOT / "migrations" / "versions").glob("[0-9]*.py"))
    assert versions
    for f in (ROOT / "migrations" / "env.py", ROOT / "migrations" / "script.py.mako", *versions):
        assert f"storage/migrations/{f.relative_to(ROOT / 'migrations').as_posix()}" in names, f.name
    for model_dir in ("cascade-v1", "cascade-v2"):
        shipped = sorted((ROOT / "w2m_core" / "weights" / model_dir).glob("*.pt"))
        assert shipped and (ROOT / "w2m_core" / "weights" / model_dir / "card.json").is_file()
        for f in (*shipped, ROOT / "w2m_core" / "weights" / model_dir / "card.json"):
            assert f"w2m_core/weights/{model_dir}/{f.name}" in names, f.name
    for f in sorted((ROOT / "flows" / "viewer" / "static").iterdir()):  # the viewer's page
        assert f"flows/viewer/static/{f.name}" in names, f.name
    assert not any(n.endswith("alembic.ini") for n in names)  # not needed at run time
    (meta_name,) = [n for n in names if n.endswith(".dist-info/METADATA")]
    meta = Parser().parsestr(zipfile.ZipFile(wheel).read(meta_name).decode())
    assert meta["Requires-Python"] == ">=3.11" and meta["License-Expression"] == "MIT"
    requires = [Requirement(r) for r in meta.get_all("Requires-Dist") or []]
    (torch,) = [r for r in requires if r.name == "torch"]
    assert torch.marker is None and "==" not in str(torch.specifier)  # a range; our pin: constraints.txt
    # a SQLite-only installation pulls in neither PostgreSQL nor Dask
    for r in requires:
        if r.name in ("psycopg", "dask", "distributed", "prefect-dask"):
            assert r.marker is not None and "extra" in str(r.marker), r
        if r.marker is None:  # every dependency bounded above
            assert any(spec.operator in ("<", "<=", "==", "~=") for spec in r.specifier), r
    assert {"postgres", "dask", "dev"} <= set(meta.get_all("Provides-Extra") or [])


def test_installed_wheel_runs_outside_the_checkout(venv: Path, tmp_path: Path) -> None:
    home = tmp_path / "home"
    work = tmp_path / "work"
    work.mkdir()
    env = _env(home)
    py, w2m = venv / "bin" / "python", venv / "bin" / "w2m"

    def run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
        r = subprocess.run(args, cwd=work, env=env, capture_output=True, text=True, timeout=timeout)
        assert r.returncode == 0, f"{args}: status {r.returncode}\n{r.stdout}\n{r.stderr}"
        return r

    where = json.loads(run(str(py), "-c", PROBE).stdout.strip().splitlines()[-1])
    for key in ("flows", "storage", "w2m_core", "migrations", "models"):
        path = Path(where[key]).resolve()
        assert path.is_relative_to(venv.resolve()), f"{key} comes from {path}, not the wheel's venv"
        assert not path.is_relative_to(ROOT), f"{key} comes from the checkout: {path}"
    assert (Path(where["migrations"]) / "env.py").is_file()

    up = run(str(w2m), "db", "upgrade")
    assert f"database at schema {where['head']} (was empty)" in up.stdout
    assert (home / "db" / "walk2map.db").is_file()

    out = work / "demo-out"
    demo = run(str(w2m), "demo", "--out", str(out), "--rooms", str(ROOMS), timeout=600)
    rooms = [f"room-{k:02d}-complex" for k in range(ROOMS)]  # no ILC sample beside an installed package
    assert "stored plans" in demo.stdout and "FROM current_floor_plans" in demo.stdout, demo.stdout
    assert sorted(p.stem for p in (out / "plans").glob("*.png")) == rooms
    assert any((home / "blobs").rglob("*"))  # W2M_BLOB_ROOT honoured

    listed = run(str(w2m), "plans", "list")
    assert "current plans" in listed.stdout
    for room in rooms:
        assert room in listed.stdout, listed.stdout

    # the viewer serves its page and the plans from the installed package
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    server = subprocess.Popen(
        [str(w2m), "serve", "--port", str(port)],
        cwd=work,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2) as r:
                    page = r.read().decode()
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        assert "walk2map" in page
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/rooms", timeout=10) as r:
            served = [room["room_key"] for room in json.loads(r.read())["rooms"]]
        assert served == rooms
    finally:
        server.terminate()
        server.wait(timeout=30)
