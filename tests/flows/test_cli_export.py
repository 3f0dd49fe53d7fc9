"""``w2m export imdf`` and ``w2m export gpkg``: the files, the rooms left out, and the one-line errors (status 2)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from storage.repository import Repository
from storage.settings import get_settings
from tests.storage.helpers import box_plan, ingest_walk
from tests.storage.imdf_rules import check_archive
from tests.storage.test_imdf import stock_building
from w2m_core.geo import Georeference

pyogrio = pytest.importorskip("pyogrio", reason="pyogrio (GDAL) writes and reads the GeoPackage")
runner = CliRunner()


def _stock(repo: Repository) -> None:
    """HB in site campus (rooms a, b exported; c, d left out), HB in site other (o1), Annex (no georeference)."""
    stock_building(repo)
    repo.ensure_room("o1", Georeference(8.55, 47.38), site="other", building="HB")
    repo.ensure_room("plain", site="campus", building="Annex")
    for key in ("o1", "plain"):
        repo.save_plan(key, box_plan(), walk_ids=[ingest_walk(repo, key)], param_hash="p")


@pytest.fixture
def stocked(w2m_env: Path) -> None:
    with Repository.open() as repo:
        _stock(repo)


def _one_line_error(stderr: str, *parts: str) -> None:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("w2m: error: "), stderr
    for part in parts:
        assert part in lines[0], (part, lines[0])


@pytest.mark.usefixtures("stocked")
def test_imdf_writes_a_valid_archive_and_lists_the_rooms_left_out(tmp_path: Path) -> None:
    out = tmp_path / "HB.imdf.zip"
    r = runner.invoke(app, ["export", "imdf", "--building", "HB", "--site", "campus", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "2 unit, 3 opening, 2 fixture" in r.stdout and "2 room(s) left out" in r.stdout
    assert "w2m: left out room c: no georeference" in r.stderr
    assert "w2m: left out room d: no plan yet" in r.stderr
    assert [v.file for v in check_archive(out)] == ["venue.geojson"]  # no postal address was given
    assert "no venue address" in r.stderr and "IMDF does not allow" in r.stderr

    full = tmp_path / "HB-with-address.imdf.zip"
    args = ["--address", "Rämistrasse 101", "--locality", "Zürich", "--country", "CH", "--province", "CH-ZH"]
    r = runner.invoke(
        app, ["export", "imdf", "--building", "HB", "--site", "campus", "--out", str(full), *args]
    )
    assert r.exit_code == 0, r.output
    assert check_archive(full) == [] and "no venue address" not in r.stderr


@pytest.mark.usefixtures("stocked")
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--address", "Rämistrasse 101", "--country", "CH"], "go together"),
        (["--address", "Rämistrasse 101", "--locality", "Zürich", "--country", "ch"], "ISO 3166-1"),
    ],
    ids=["partial", "bad-country"],
)
def test_a_partial_or_malformed_venue_address_is_bad_input(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "HB.imdf.zip"
    r = runner.invoke(
        app, ["export", "imdf", "--building", "HB", "--site", "campus", "--out", str(out), *args]
    )
    assert r.exit_code == 2, r.output
    _one_line_error(r.stderr, message)
    assert not out.exists()


@pytest.mark.usefixtures("stocked")
def test_gpkg_writes_one_layer_per_kind(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "HB.gpkg"
    r = runner.invoke(app, ["export", "gpkg", "--building", "HB", "--site", "campus", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "2 units, 3 doors, 2 furniture, 11 walls" in r.stdout
    assert [str(name) for name, _ in pyogrio.list_layers(out)] == ["units", "doors", "furniture", "walls"]
    assert pyogrio.read_info(out, layer="doors")["crs"] == "EPSG:4326"


@pytest.mark.usefixtures("stocked")
@pytest.mark.parametrize("fmt", ["imdf", "gpkg"])
def test_an_unknown_or_ambiguous_building_is_bad_input(tmp_path: Path, fmt: str) -> None:
    out = tmp_path / ("x.zip" if fmt == "imdf" else "x.gpkg")
    r = runner.invoke(app, ["export", fmt, "--building", "Nope", "--out", str(out)])
    assert r.exit_code == 2
    _one_line_error(r.stderr, "no building 'Nope'", "'Annex' (site 'campus')", "'HB' (site 'other')")
    r = runner.invoke(app, ["export", fmt, "--building", "HB", "--out", str(out)])
    assert r.exit_code == 2
    _one_line_error(r.stderr, "'HB' is in several sites ('campus', 'other')", "--site")
    r = runner.invoke(app, ["export", fmt, "--building", "Annex", "--site", "other", "--out", str(out)])
    assert r.exit_code == 2
    _one_line_error(r.stderr, "no building 'Annex' in site 'other'")
    assert not out.exists()
    r = runner.invoke(app, ["export", fmt, "--building", "HB", "--site", "other", "--out", str(out)])
    assert r.exit_code == 0 and out.exists() and "0 room(s) left out" in r.stdout


@pytest.mark.usefixtures("stocked")
@pytest.mark.parametrize("fmt", ["imdf", "gpkg"])
def test_a_building_with_no_georeferenced_plan_is_refused(tmp_path: Path, fmt: str) -> None:
    out = tmp_path / ("x.zip" if fmt == "imdf" else "x.gpkg")
    r = runner.invoke(app, ["export", fmt, "--building", "Annex", "--out", str(out)])
    assert r.exit_code == 2
    _one_line_error(r.stderr, "'Annex'", "nothing to export", "plain: no georeference")
    assert not out.exists()


@pytest.mark.usefixtures("stocked")
@pytest.mark.parametrize("fmt", ["imdf", "gpkg"])
def test_an_out_that_is_a_folder_or_of_the_wrong_kind_is_refused(tmp_path: Path, fmt: str) -> None:
    r = runner.invoke(app, ["export", fmt, "--building", "HB", "--site", "campus", "--out", str(tmp_path)])
    assert r.exit_code == 2
    _one_line_error(r.stderr, f"--out {tmp_path} is a folder")
    r = runner.invoke(
        app, ["export", fmt, "--building", "HB", "--site", "campus", "--out", str(tmp_path / "x.txt")]
    )
    assert r.exit_code == 2
    _one_line_error(r.stderr, "must end in")


def test_the_database_itself_is_never_overwritten(
    tmp_path: Path, w2m_env: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    db = tmp_path / "plans.zip"  # a SQLite database that an IMDF --out could name
    monkeypatch.setenv("W2M_DATABASE_URL", f"sqlite:///{db}")
    get_settings.cache_clear()
    with Repository.open() as repo:
        stock_building(repo)
    before = db.read_bytes()
    r = runner.invoke(app, ["export", "imdf", "--building", "HB", "--out", str(tmp_path / "." / "plans.zip")])
    assert r.exit_code == 2
    _one_line_error(r.stderr, "is the plan database itself")
    assert db.read_bytes() == before


@pytest.mark.usefixtures("stocked")
def test_an_unknown_venue_category_is_bad_input(tmp_path: Path) -> None:
    out = tmp_path / "x.zip"
    r = runner.invoke(
        app,
        [
            "export",
            "imdf",
            "--building",
            "HB",
            "--site",
            "campus",
            "--out",
            str(out),
            "--venue-category",
            "x",
        ],
    )
    assert r.exit_code == 2
    _one_line_error(r.stderr, "venue category 'x'", "university")
    assert not out.exists()
