"""The command line never overwrites an input, never hangs on a pipe, and names a folder given as a file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from tests.common import rectangle_loop
from w2m_core.recordings import write_walk_csv

runner = CliRunner()


@pytest.fixture
def walk(tmp_path: Path) -> Path:
    path = tmp_path / "walk.csv"
    write_walk_csv(rectangle_loop(4.0, 3.0), path)
    return path


def _refused(args: list[str], *message: str) -> None:
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    line = r.stderr.strip()
    assert line.startswith("w2m: error: ") and "\n" not in line, r.output
    for part in message:
        assert part in line, (part, line)


def test_plan_never_writes_over_its_input(walk: Path) -> None:
    before = walk.read_bytes()
    _refused(["plan", str(walk), "--out", str(walk)], "is one of the inputs")
    _refused(["plan", str(walk), "--out", str(walk.with_suffix(".geojson")), "--png", str(walk)], "--png")
    assert walk.read_bytes() == before


def test_an_out_that_is_a_folder_is_named(walk: Path, tmp_path: Path) -> None:
    _refused(["plan", str(walk), "--out", str(tmp_path)], "is a folder", "name the file to write")
    _refused(["odometry", str(walk), "--out", str(tmp_path)], "is a folder")


def test_a_pipe_as_input_or_output_is_refused_without_hanging(walk: Path, tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    _refused(["plan", str(fifo), "--out", str(tmp_path / "p.geojson")], "not a regular file")
    _refused(["plan", str(walk), "--out", str(fifo)], "not a regular file")
    _refused(["odometry", str(fifo), "--out", str(tmp_path / "w.csv")], "not a regular file")
    _refused(["plan", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "p.geojson")], "no such file")


def test_a_database_url_naming_a_missing_folder_is_refused_not_created(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from storage.settings import get_settings

    typo = tmp_path / "dta" / "walk2map.db"  # the operator meant data/
    monkeypatch.setenv("W2M_DATABASE_URL", f"sqlite:///{typo}")
    monkeypatch.setenv("W2M_DATA_DIR", str(tmp_path / "data"))
    get_settings.cache_clear()
    try:
        for args in (["plans", "list"], ["db", "upgrade"]):
            r = runner.invoke(app, args)
            assert r.exit_code == 1, r.output
            assert f"the folder {typo.parent} of the SQLite database" in r.stderr
            assert "W2M_DATABASE_URL" in r.stderr and "\n" not in r.stderr.strip()
        assert not typo.parent.exists()
        monkeypatch.delenv("W2M_DATABASE_URL")  # the default database's folder is created
        get_settings.cache_clear()
        assert runner.invoke(app, ["db", "upgrade"]).exit_code == 0
        assert (tmp_path / "data" / "walk2map.db").is_file()
    finally:
        get_settings.cache_clear()
