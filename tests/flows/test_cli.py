"""The w2m command line, run through typer's runner (same process, real files)."""

import json
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point
from typer.testing import CliRunner

from flows.cli import app
from tests.common import rectangle_loop
from w2m_core.planfile import read_plan_geojson
from w2m_core.recordings import write_walk_csv
from w2m_core.types import Walk

runner = CliRunner()


def _walk_file(path: Path, walk: Walk | None = None) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_walk_csv(walk or rectangle_loop(4.0, 3.0), path)
    return path


def test_plan_writes_geojson_and_png(tmp_path: Path) -> None:
    walk = _walk_file(tmp_path / "walk.csv")
    out, png = tmp_path / "plan.geojson", tmp_path / "plan.png"
    r = runner.invoke(app, ["plan", str(walk), "--out", str(out), "--png", str(png)])
    assert r.exit_code == 0, r.output
    fc = json.loads(out.read_text())
    assert fc["type"] == "FeatureCollection"
    assert {"model_version", "cell_size_m", "n_walks"} <= set(fc["properties"])
    kinds = [f["properties"]["kind"] for f in fc["features"]]
    assert kinds.count("footprint") == 1
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    plan = read_plan_geojson(out)
    assert plan.footprint.contains(Point(2.0, 1.5))
    assert plan.footprint.area > 12.0  # the walked 4 x 3 m rectangle is inside


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("", "empty"),
        ("t_s,x_m,y_m\n0,1,1\n", "at least two"),
        ("t_s,x_m,y_m\n0,1,1\n1,nan,1\n2,1,1\n", "line 3"),
        ("t_s,x_m,y_m\n0,1,1\n2,1,1\n1,1,1\n", "backwards"),
        ("t_s,x_m\n0,1\n1,2\n", "y_m"),
    ],
    ids=["empty", "one-sample", "nan", "unsorted", "missing-column"],
)
def test_plan_bad_input_is_one_line_and_status_2(tmp_path: Path, content: str, message: str) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    r = runner.invoke(app, ["plan", str(bad), "--out", str(tmp_path / "p.geojson")])
    assert r.exit_code == 2
    assert "bad.csv" in r.output and message in r.output
    assert not (tmp_path / "p.geojson").exists()


def test_plan_walk_larger_than_grid(tmp_path: Path) -> None:
    t = np.arange(0, 30, 0.1)
    walk = _walk_file(tmp_path / "long.csv", Walk(t, np.c_[t, np.zeros_like(t)]))
    r = runner.invoke(app, ["plan", str(walk), "--out", str(tmp_path / "p.geojson")])
    assert r.exit_code == 2
    assert "long.csv" in r.output and "grid holds" in r.output


def test_plan_missing_file(tmp_path: Path) -> None:
    r = runner.invoke(app, ["plan", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "p.geojson")])
    assert r.exit_code == 2 and "no such file" in r.output


@pytest.mark.parametrize("pool", ["auto", "processes"])
def test_plan_many_skips_a_bad_room_and_plans_the_others(tmp_path: Path, pool: str) -> None:
    rooms = tmp_path / "rooms"
    _walk_file(rooms / "a" / "walk.csv")
    _walk_file(rooms / "b.csv", rectangle_loop(5.0, 2.0))
    (rooms / "c").mkdir()
    (rooms / "c" / "walk.csv").write_text("t_s,x_m,y_m\n0,0,0\n")
    out = tmp_path / "out"
    r = runner.invoke(app, ["plan-many", str(rooms), "--out", str(out), "--batch", "1", "--pool", pool])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.glob("*.geojson")) == ["a.geojson", "b.geojson"]
    assert "skipped room c" in r.output
    assert "c" in json.loads((out / "failed.json").read_text())


def test_plan_many_on_processes_says_why_the_models_cannot_be_loaded(tmp_path: Path) -> None:
    rooms = tmp_path / "rooms"
    _walk_file(rooms / "a.csv")
    empty = tmp_path / "no-models"
    empty.mkdir()
    args = ["plan-many", str(rooms), "--out", str(tmp_path / "out"), "--method", "cascade"]
    r = runner.invoke(app, [*args, "--models", str(empty), "--pool", "processes"])
    assert r.exit_code == 2, r.output
    assert "no-models" in r.output and "Traceback" not in r.output
    r = runner.invoke(app, [*args, "--pool", "gpu"])
    assert r.exit_code == 2 and "--pool 'gpu'" in r.output


def test_plan_many_reports_a_walk_with_a_far_outlier_and_plans_the_rest(tmp_path: Path) -> None:
    """One finite sample at 1e308 m: that room is skipped with a typed error, the batch goes on."""
    rooms = tmp_path / "rooms"
    _walk_file(rooms / "a.csv")
    loop = rectangle_loop(4.0, 3.0)
    xy = loop.xy_m.copy()
    xy[10] = (1e308, 0.0)
    _walk_file(rooms / "spike.csv", Walk(loop.t_s, xy))
    out = tmp_path / "out"
    r = runner.invoke(app, ["plan-many", str(rooms), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert [p.name for p in out.glob("*.geojson")] == ["a.geojson"]
    assert "outlying samples" in json.loads((out / "failed.json").read_text())["spike"]


def test_data_make_then_eval(tmp_path: Path) -> None:
    data = tmp_path / "ds"
    r = runner.invoke(
        app,
        [
            "data",
            "make",
            "--family",
            "simple",
            "--n",
            "30",
            "--seed",
            "1",
            "--out",
            str(data),
            "--workers",
            "1",
        ],
    )
    assert r.exit_code == 0, r.output
    assert json.loads((data / "manifest.json").read_text())["splits"]["test"]["n_samples"] == 3
    md = tmp_path / "table.md"
    r = runner.invoke(
        app, ["eval", "--data", str(data), "--split", "test", "--method", "heuristic", "--markdown", str(md)]
    )
    assert r.exit_code == 0, r.output
    assert "interior" in r.output and "| Doors |" in md.read_text()


def test_eval_plan_files_against_themselves_scores_one(tmp_path: Path) -> None:
    walk = _walk_file(tmp_path / "w.csv")
    (tmp_path / "pred").mkdir()
    (tmp_path / "truth").mkdir()
    for d in ("pred", "truth"):
        assert (
            runner.invoke(app, ["plan", str(walk), "--out", str(tmp_path / d / "r.geojson")]).exit_code == 0
        )
    md = tmp_path / "t.md"
    r = runner.invoke(
        app,
        ["eval", "--pred", str(tmp_path / "pred"), "--truth", str(tmp_path / "truth"), "--markdown", str(md)],
    )
    assert r.exit_code == 0, r.output
    assert "| Interior | 1.000 | 1.000 | 1.000 |" in md.read_text()


def test_data_make_rejects_unknown_family(tmp_path: Path) -> None:
    r = runner.invoke(app, ["data", "make", "--family", "castle", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "castle" in r.output


ILC = Path(__file__).resolve().parents[3] / "shared" / "data" / "ilc-site1"


@pytest.mark.skipif(not ILC.is_dir(), reason=f"real recordings not found at {ILC}")
def test_odometry_of_a_real_android_log(tmp_path: Path) -> None:
    rec = sorted((ILC / "F2" / "path_data_files").glob("*.txt.gz"))[0]
    out = tmp_path / "walk.csv"
    r = runner.invoke(app, ["odometry", str(rec), "--out", str(out)])
    assert r.exit_code == 0, r.output
    header, *rows = out.read_text().splitlines()
    assert header == "t_s,x_m,y_m"
    assert len(rows) > 10
    t0 = float(rows[0].split(",")[0])
    assert 1.5e9 < t0 < 1.6e9  # the recording's own clock (Unix seconds, November 2019)


def test_odometry_of_a_broken_log_names_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "broken.txt"
    bad.write_text("#\tstartTime:1574568595000\n1574568595017\tTYPE_ACCELEROMETER\t0.1\t9.8\n")
    r = runner.invoke(app, ["odometry", str(bad), "--out", str(tmp_path / "w.csv")])
    assert r.exit_code == 2
    assert "broken.txt" in r.output and "line 2" in r.output


def test_plan_and_plan_many_fuse_several_walks_of_a_room(tmp_path: Path) -> None:
    first = rectangle_loop(4.0, 3.0)
    a = np.deg2rad(90.0)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    second = Walk(first.t_s, first.xy_m @ rot.T + np.array([10.0, -4.0]))  # the same loop in another frame
    w1, w2 = _walk_file(tmp_path / "room" / "w1.csv", first), _walk_file(tmp_path / "room" / "w2.csv", second)
    out = tmp_path / "plan.geojson"
    r = runner.invoke(app, ["plan", str(w1), str(w2), "--out", str(out)])
    assert r.exit_code == 0, r.output
    plan = read_plan_geojson(out)
    assert plan.n_walks == 2 and plan.footprint.contains(Point(2.0, 1.5))  # in the first walk's frame
    r = runner.invoke(app, ["plan-many", str(tmp_path), "--out", str(tmp_path / "many")])
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "many" / "room.geojson").read_text())["properties"]["n_walks"] == 2


def test_plan_fuses_lonlat_trajectories_through_their_georeference(tmp_path: Path) -> None:
    """The U of a loop fits it two ways; given as lon/lat, ``w2m plan`` and ``plan-many`` fuse it."""
    from w2m_core.geo import GeoAnchor, local_m_to_lonlat

    loop = rectangle_loop(6.0, 3.0)
    k = int(loop.n_samples * 15 / 18)
    room = tmp_path / "rooms" / "geo"
    room.mkdir(parents=True)
    for name, w in (("a-loop", loop), ("b-u", Walk(loop.t_s[:k], loop.xy_m[:k]))):
        lonlat = local_m_to_lonlat(GeoAnchor(8.5417, 47.3769), w.xy_m).tolist()
        rows = "".join(f"{t!r},{lo!r},{la!r}\n" for t, (lo, la) in zip(w.t_s.tolist(), lonlat, strict=True))
        (room / f"{name}.csv").write_text("t_s,lon_deg,lat_deg\n" + rows)
    out = tmp_path / "plan.geojson"
    r = runner.invoke(app, ["plan", str(room / "a-loop.csv"), str(room / "b-u.csv"), "--out", str(out)])
    assert r.exit_code == 0, r.output
    props = json.loads(out.read_text())["properties"]
    assert props["n_walks"] == 2 and props["walks_not_fused"] == []
    r = runner.invoke(app, ["plan-many", str(tmp_path / "rooms"), "--out", str(tmp_path / "many")])
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "many" / "geo.geojson").read_text())["properties"]["walks_not_fused"] == []
