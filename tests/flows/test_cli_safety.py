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
