"""Walk files (CSV, gzipped CSV, Parquet): round trips, tolerated variations and line-precise errors."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from tests.core.recordings.helpers import recording_error
from w2m_core.errors import InvalidInputError, RecordingError, W2MError
from w2m_core.recordings import (
    RecordingNotFoundError,
    WalkReadReport,
    read_walk,
    read_walk_csv,
    read_walk_parquet,
    write_walk,
    write_walk_csv,
    write_walk_parquet,
)
from w2m_core.types import Walk


def _walk(n: int = 50, seed: int = 0) -> Walk:
    rng = np.random.default_rng(seed)
    t = 1.6e9 + np.cumsum(rng.uniform(0.001, 0.1, n))  # Unix seconds with sub-ms parts
    xy = rng.normal(0.0, 3.0, (n, 2)) / 3.0  # awkward floats, e.g. thirds
    return Walk(t, xy)


def _csv(tmp_path: Path, text: str, name: str = "walk.csv") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _error(path: Path) -> str:
    return recording_error(read_walk, path)


# ---------------------------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("name", ["walk.csv", "walk.csv.gz", "walk.parquet", "WALK.CSV.GZ"])
def test_round_trip_is_exact(tmp_path: Path, name: str) -> None:
    walk = _walk()
    p = write_walk(walk, tmp_path / name)
    back, report = read_walk(p, return_report=True)
    np.testing.assert_array_equal(back.t_s, walk.t_s)
    np.testing.assert_array_equal(back.xy_m, walk.xy_m)
    assert report == WalkReadReport(p, walk.n_samples, walk.n_samples, 0, ())


def test_csv_writer_header_and_no_negative_zero(tmp_path: Path) -> None:
    p = write_walk_csv(Walk(np.array([0.0, 1.5]), np.array([[-0.0, 1.0], [2.0, -0.0]])), tmp_path / "w.csv")
    assert p.read_text().splitlines() == ["t_s,x_m,y_m", "0,0,1", "1.5,2,0"]
    assert not list(tmp_path.glob(".*tmp*")), "temporary file left behind"


def test_gzipped_csv_is_really_gzipped(tmp_path: Path) -> None:
    p = write_walk_csv(_walk(5), tmp_path / "w.csv.gz")
    with gzip.open(p, "rt") as fh:
        assert fh.readline().strip() == "t_s,x_m,y_m"


def test_parquet_writer_columns(tmp_path: Path) -> None:
    p = write_walk_parquet(_walk(5), tmp_path / "w.parquet")
    table = pq.read_table(p)
    assert table.column_names == ["t_s", "x_m", "y_m"]
    assert all(f.type == pa.float64() for f in table.schema)


def test_specific_readers_are_the_dispatched_ones(tmp_path: Path) -> None:
    walk = _walk(5)
    a = read_walk_csv(write_walk_csv(walk, tmp_path / "w.csv"))
    b = read_walk_parquet(write_walk_parquet(walk, tmp_path / "w.parquet"))
    np.testing.assert_array_equal(a.xy_m, b.xy_m)


# ---------------------------------------------------------------------------------------------- tolerated


def test_column_order_extra_columns_spaces_and_blank_lines(tmp_path: Path) -> None:
    p = _csv(tmp_path, "note, y_m ,t_s,x_m\nstart,2, 0 ,1\n\nmid, 3,1.5,4\nend,-1,3,0\n")
    walk, report = read_walk_csv(p, return_report=True)
    np.testing.assert_array_equal(walk.t_s, [0.0, 1.5, 3.0])
    np.testing.assert_array_equal(walk.xy_m, [[1.0, 2.0], [4.0, 3.0], [0.0, -1.0]])
    assert report.extra_columns == ("note",)
    assert report.n_rows == 3


def test_utf8_bom_and_crlf(tmp_path: Path) -> None:
    p = tmp_path / "w.csv"
    p.write_bytes(b"\xef\xbb\xbft_s,x_m,y_m\r\n0,0,0\r\n1,1,1\r\n")
    np.testing.assert_array_equal(read_walk(p).t_s, [0.0, 1.0])


def test_duplicate_timestamps_are_merged_at_the_mean(tmp_path: Path) -> None:
    p = _csv(tmp_path, "t_s,x_m,y_m\n0,0,0\n1,1,0\n1,3,2\n1,2,4\n2,5,5\n")
    walk, report = read_walk_csv(p, return_report=True)
    np.testing.assert_array_equal(walk.t_s, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(walk.xy_m, [[0, 0], [2, 2], [5, 5]])
    assert (report.n_rows, report.n_samples, report.n_duplicates_merged) == (5, 3, 2)


def test_parquet_integer_string_and_timestamp_columns(tmp_path: Path) -> None:
    p = tmp_path / "w.parquet"
    t = pa.array([0, 500, 1500], pa.timestamp("ms"))
    pq.write_table(
        pa.table({"t_s": t, "x_m": pa.array([1, 2, 3]), "y_m": ["0.5", "1", "2"], "k": [1, 2, 3]}), p
    )
    walk, report = read_walk_parquet(p, return_report=True)
    np.testing.assert_allclose(walk.t_s, [0.0, 0.5, 1.5])
    np.testing.assert_array_equal(walk.xy_m, [[1, 0.5], [2, 1], [3, 2]])
    assert report.extra_columns == ("k",)


# ---------------------------------------------------------------------------------------------- errors


def test_missing_file_is_both_recording_error_and_file_not_found(tmp_path: Path) -> None:
    p = tmp_path / "nope.csv"
    with pytest.raises(RecordingNotFoundError) as info:
        read_walk(p)
    assert isinstance(info.value, FileNotFoundError)
    assert isinstance(info.value, RecordingError)
    assert isinstance(info.value, InvalidInputError | W2MError)
    assert str(p) in str(info.value)
    with pytest.raises(FileNotFoundError):
        read_walk_parquet(tmp_path / "nope.parquet")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "empty"),
        ("\n\n", "empty"),
        ("t_s,x_m,y_m\n", "0 sample"),
        ("t_s,x_m,y_m\n0,0,0\n", "1 sample"),
        ("t_s,x_m,y_m\n2,0,0\n2,1,1\n", "share one timestamp"),
        ("t,x,y\n0,0,0\n1,1,1\n", "line 1: missing column(s) t_s, x_m, y_m"),
        ("t_s,x_m,z\n0,0,0\n1,1,1\n", "line 1: missing column(s) y_m"),
        ("t_s,x_m,y_m,t_s\n0,0,0,0\n1,1,1,1\n", "line 1: column(s) t_s appear more than once"),
        ("t_s,x_m,y_m\n0,0,0\n1,1,1\n2,abc,1\n", "line 4: x_m is 'abc', not a number"),
        ("t_s,x_m,y_m\n0,0,0\n\n\n1,,1\n", "line 5: x_m is '', not a number"),
        ("t_s,x_m,y_m\n0,0,0\n1,1,nan\n", "line 3: y_m is nan"),
        ("t_s,x_m,y_m\n0,0,0\ninf,1,1\n", "line 3: t_s is inf"),
        ("t_s,x_m,y_m\n0,0,0\n1,-inf,1\n", "line 3: x_m is -inf"),
        ("t_s,x_m,y_m\n0,0,0\n2,1,1\n1.5,2,2\n", "line 4: t_s goes backwards (1.500 after 2.000)"),
        ("t_s,x_m,y_m\n0,0,0\n1,1,1,9\n", "line 3: 4 value(s) but the header names 3 columns"),
        ("t_s,x_m,y_m\n0,0,0\n1,1\n", "line 3: 2 value(s)"),
    ],
)
def test_csv_errors_name_file_and_line(tmp_path: Path, text: str, expected: str) -> None:
    assert expected in _error(_csv(tmp_path, text))


def test_quoted_newline_counts_lines_correctly(tmp_path: Path) -> None:
    p = _csv(tmp_path, 't_s,x_m,y_m,note\n0,0,0,"two\nlines"\n1,1,1,x\n0.5,2,2,y\n')
    assert "line 5: t_s goes backwards" in _error(p)


def test_error_deep_in_a_large_file_is_located(tmp_path: Path) -> None:
    n = 20000
    rows = [f"{k},{k % 7},{k % 5}" for k in range(n)]
    rows[12345] = "12345,1,oops"
    p = _csv(tmp_path, "t_s,x_m,y_m\n" + "\n".join(rows) + "\n")
    assert "line 12347: y_m is 'oops'" in _error(p)


def test_corrupt_gzip(tmp_path: Path) -> None:
    p = tmp_path / "w.csv.gz"
    p.write_bytes(b"not gzip at all")
    _error(p)


def test_unsupported_suffix(tmp_path: Path) -> None:
    p = _csv(tmp_path, "t_s,x_m,y_m\n0,0,0\n1,1,1\n", name="walk.txt")
    assert "unsupported" in _error(p)
    with pytest.raises(RecordingError):
        write_walk(_walk(3), tmp_path / "walk.json")


def _parquet(tmp_path: Path, table: pa.Table) -> Path:
    p = tmp_path / "w.parquet"
    pq.write_table(table, p)
    return p


@pytest.mark.parametrize(
    ("columns", "expected"),
    [
        ({"t_s": [0.0, 1.0], "x_m": [0.0, 1.0]}, "missing column(s) y_m"),
        ({"t_s": [0.0, 1.0, 2.0], "x_m": [0.0, None, 1.0], "y_m": [0.0, 1.0, 2.0]}, "row 2: x_m is missing"),
        ({"t_s": [0.0, 1.0, 2.0], "x_m": ["0", "1", "b"], "y_m": [0.0, 1.0, 2.0]}, "row 3: x_m is 'b'"),
        (
            {"t_s": [0.0, 2.0, 1.0], "x_m": [0.0, 1.0, 1.0], "y_m": [0.0, 1.0, 2.0]},
            "row 3: t_s goes backwards",
        ),
        ({"t_s": [0.0, 1.0], "x_m": [0.0, float("nan")], "y_m": [0.0, 1.0]}, "row 2: x_m is nan"),
        ({"t_s": [0.0], "x_m": [0.0], "y_m": [0.0]}, "1 sample"),
        ({"t_s": [0.0, 1.0], "x_m": [True, False], "y_m": [0.0, 1.0]}, "expected numbers"),
    ],
)
def test_parquet_errors_name_file_and_row(
    tmp_path: Path, columns: dict[str, list[object]], expected: str
) -> None:
    assert expected in _error(_parquet(tmp_path, pa.table(columns)))


@pytest.mark.parametrize("content", [b"", b"this is not parquet"])
def test_not_a_parquet_file(tmp_path: Path, content: bytes) -> None:
    p = tmp_path / "w.parquet"
    p.write_bytes(content)
    _error(p)


# --------------------------------------------------------------------------------------------------
# georeferenced walks (lon_deg, lat_deg)

ZURICH = (8.5417, 47.3769)


def _geo_csv(
    tmp_path: Path, xy_m: np.ndarray, name: str = "geo.csv", anchor: tuple[float, float] = ZURICH
) -> Path:
    from w2m_core.geo import GeoAnchor, local_m_to_lonlat

    lonlat = local_m_to_lonlat(GeoAnchor(*anchor), xy_m)
    rows = "".join(f"{0.5 * k},{float(lo)!r},{float(la)!r}\n" for k, (lo, la) in enumerate(lonlat))
    return _csv(tmp_path, "t_s,lon_deg,lat_deg\n" + rows, name)


def test_lonlat_walk_is_read_into_metres_east_and_north_of_its_first_fix(tmp_path: Path) -> None:
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [0.0, 4.0]])
    walk, report = read_walk(_geo_csv(tmp_path, xy), return_report=True)
    np.testing.assert_allclose(walk.xy_m, xy, atol=1e-6)  # a round trip through WGS84
    assert report.anchor is not None
    assert (report.anchor.lon_deg, report.anchor.lat_deg) == pytest.approx(ZURICH, abs=1e-12)
    assert report.extra_columns == ()


def test_lonlat_parquet_and_local_metres_win(tmp_path: Path) -> None:
    from w2m_core.geo import GeoAnchor, local_m_to_lonlat

    xy = np.array([[1.0, 2.0], [4.0, 2.0], [4.0, 6.0]])
    lonlat = local_m_to_lonlat(GeoAnchor(*ZURICH), xy)
    p = tmp_path / "geo.parquet"
    pq.write_table(pa.table({"t_s": [0.0, 1.0, 2.0], "lon_deg": lonlat[:, 0], "lat_deg": lonlat[:, 1]}), p)
    walk, report = read_walk(p, return_report=True)
    np.testing.assert_allclose(walk.xy_m, xy - xy[0], atol=1e-6)  # the origin is the first fix
    assert report.anchor is not None and report.anchor.lon_deg == pytest.approx(lonlat[0, 0])
    # a file with both pairs is read in its local metres; lon/lat are extra columns
    both = tmp_path / "both.csv"
    both.write_text("t_s,x_m,y_m,lon_deg,lat_deg\n0,0,0,8.5,47.3\n1,1,0,8.6,47.3\n")
    walk2, report2 = read_walk(both, return_report=True)
    assert report2.anchor is None and report2.extra_columns == ("lon_deg", "lat_deg")
    np.testing.assert_allclose(walk2.xy_m, [[0, 0], [1, 0]])


@pytest.mark.parametrize(
    ("body", "match"),
    [
        (
            "t_s,lon_deg,lat_deg\n0,8.5,47.3\n1,8.5,147.3\n",
            r"geo\.csv line 3: \(lon_deg, lat_deg\) = \(8\.5, 147\.3\).*swapped",
        ),
        ("t_s,lon_deg,lat_deg\n0,8.5,47.3\n1,200,47.3\n", r"line 3: .*not a WGS84"),
        ("t_s,lon_deg\n0,8.5\n1,8.6\n", r"missing column\(s\) x_m, y_m.*t_s,lon_deg,lat_deg"),
        ("t_s,lon_deg,lat_deg\n0,8.5,47.3\n1,8.5,north\n", r"line 3: lat_deg is 'north', not a number"),
    ],
)
def test_bad_lonlat_walks_name_the_line(tmp_path: Path, body: str, match: str) -> None:
    p = _csv(tmp_path, body, "geo.csv")
    with pytest.raises(RecordingError, match=match):
        read_walk(p)
