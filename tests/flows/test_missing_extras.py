"""Without the ``postgres`` or ``dask`` extra: a one-line error naming it, no traceback."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from flows.reconstruct import _task_runner
from storage.extras import MissingExtraError


def test_db_upgrade_on_postgres_without_psycopg(w2m_env: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "psycopg", None)
    monkeypatch.setenv("W2M_DATABASE_URL", "postgresql+psycopg://w2m@127.0.0.1:1/w2m")
    r = CliRunner().invoke(app, ["db", "upgrade"])
    assert r.exit_code == 2, r.output
    assert "pip install 'walk2map[postgres]'" in r.output and "Traceback" not in r.output


def test_dask_executor_without_the_dask_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "prefect_dask", None)
    monkeypatch.setitem(sys.modules, "prefect_dask.task_runners", None)
    with pytest.raises(MissingExtraError, match=r"--executor dask.*pip install 'walk2map\[dask\]'"):
        _task_runner("dask", 2)
    assert _task_runner("threads", 2) is not None  # threads need no extra


@pytest.mark.usefixtures("prefect_api")
def test_reconstruct_on_dask_without_the_extra_says_so_before_any_work(
    w2m_env: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "prefect_dask", None)
    monkeypatch.setitem(sys.modules, "prefect_dask.task_runners", None)
    r = CliRunner().invoke(app, ["reconstruct", "--executor", "dask"])  # an empty database: no work
    assert r.exit_code == 2, r.output
    assert "pip install 'walk2map[dask]'" in r.output
