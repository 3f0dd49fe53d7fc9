"""``w2m ingest``, ``reconstruct``, ``nightly`` and ``plans list|show|export`` with their exit codes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from tests.flows.helpers import make_inbox

pytestmark = pytest.mark.usefixtures("prefect_api")
runner = CliRunner()


def test_operator_commands_end_to_end(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 2, "room-b": 1}, broken={"garbage.txt": "room-b"})
    (inbox / "room-a" / "room.json").write_text(json.dumps({"anchor_lon_deg": 8.54, "anchor_lat_deg": 47.37}))
    r = runner.invoke(app, ["ingest", str(inbox)])
    assert r.exit_code == 0, r.output
    assert "quarantined" in r.output and "garbage.txt" in r.output
    r = runner.invoke(app, ["reconstruct", "--batch-size", "1"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["plans", "list"])
    assert r.exit_code == 0 and "room-a" in r.output and "room-b" in r.output
    r = runner.invoke(app, ["plans", "show", "room-a"])
    assert r.exit_code == 0 and "version 1" in r.output and "2 walk(s)" in r.output

    out, png = tmp_path / "a.geojson", tmp_path / "a.png"
    r = runner.invoke(
        app, ["plans", "export", "room-a", "--out", str(out), "--png", str(png), "--crs", "EPSG:4326"]
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(out.read_text())
    assert doc["properties"]["crs"] == "EPSG:4326" and doc["properties"]["room_key"] == "room-a"
    (fp,) = [f for f in doc["features"] if f["properties"]["kind"] == "footprint"]
    lon, lat = fp["geometry"]["coordinates"][0][0]
    assert abs(lon - 8.54) < 0.01 and abs(lat - 47.37) < 0.01
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["plans", "show", "no-such-room"],
            "no room 'no-such-room' in the database; rooms come in with their recordings (w2m ingest INBOX)",
        ),
        (["plans", "export", "room-x", "--out", "x.geojson", "--crs", "EPSG:4326"], "no georeference"),
        (["ingest", "/no/such/inbox"], "not a folder"),
        (["reconstruct", "--executor", "spark"], "--executor"),
        (["reconstruct", "--pool", "gpu"], "--pool 'gpu': use threads, processes or auto"),
        (["nightly", "inbox", "--workers", "0"], "--workers 0: both must be at least 1"),
    ],
    ids=["unknown-room", "not-georeferenced", "missing-inbox", "bad-executor", "bad-pool", "no-workers"],
)
def test_bad_input_is_one_line_and_status_2(
    tmp_path: Path, w2m_env: Path, args: list[str], message: str
) -> None:
    if args[:2] == ["plans", "export"]:
        inbox = make_inbox(tmp_path / "inbox", {"room-x": 1})
        assert runner.invoke(app, ["nightly", str(inbox)]).exit_code == 0
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    assert message in r.output


def test_plans_list_shows_room_keys_whole_and_as_typed(tmp_path: Path, w2m_env: Path) -> None:
    long_key = "building-7-floor-2-north-wing-room-0042"
    inbox = make_inbox(tmp_path / "inbox", {long_key: 2, "[red]x": 1})
    assert runner.invoke(app, ["nightly", str(inbox)]).exit_code == 0
    r = runner.invoke(app, ["plans", "list"])
    assert r.exit_code == 0, r.output
    assert long_key in r.output  # not elided by a narrow table
    assert "[red]x" in r.output  # a key is text, never rich markup
    assert re.search(r"\b[12] / 2\b", r.output) and re.search(r"\b1 / 1\b", r.output)  # walks fused / total


def test_plans_export_refuses_a_folder_and_leaves_no_temporary_file(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1})
    assert runner.invoke(app, ["nightly", str(inbox)]).exit_code == 0
    out_dir = tmp_path / "exports"
    out_dir.mkdir()
    r = runner.invoke(app, ["plans", "export", "room-a", "--out", str(out_dir)])
    assert r.exit_code == 2 and "is a folder" in r.stderr, r.output
    r = runner.invoke(
        app, ["plans", "export", "room-a", "--out", str(out_dir / "a.geojson"), "--crs", "EPSG:4326"]
    )
    assert r.exit_code == 2 and "no georeference" in r.stderr, r.output  # refused: no file, no temporary file
    assert list(out_dir.iterdir()) == []
    r = runner.invoke(app, ["plans", "export", "room-a", "--out", str(out_dir / "a.geojson")])
    assert r.exit_code == 0, r.output
    assert [p.name for p in out_dir.iterdir()] == ["a.geojson"]
