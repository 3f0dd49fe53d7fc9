"""walk2map IMU tables (CSV, gzipped CSV, Parquet): round trips, schema rules, located errors, sniffing, fuzz."""

from __future__ import annotations

import contextlib
import dataclasses
import gzip
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.common import line_edits, mutate_lines
from tests.core.recordings.helpers import recording_error, write_recording
from w2m_core.errors import InvalidInputError, RecordingError, RecordingNotFoundError, W2MError
from w2m_core.odometry import pdr_walk
from w2m_core.recordings import (
    IMU_COLUMNS,
    IMU_REQUIRED_COLUMNS,
    ImuTableReport,
    is_imu_table,
    read_android_log,
    read_imu_table,
    sniff_recording_kind,
    trim_imu,
    validate_imu,
    write_imu_table,
)
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Waypoints

ILC = Path(__file__).resolve().parents[4] / "shared" / "data" / "ilc-site1"
ILC_LOG = ILC / "F1" / "path_data_files" / "5dd9e7d4c5b77e0006b17345.txt.gz"

G = 9.80665
HEAD = "t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps"
HEAD_Q = HEAD + ",q_x,q_y,q_z,q_w"
GOOD = (
    "# exported by: some app\n"
    "# phone_model: Pixel 7\n"
    "# start_time_s: 1600000000.0\n"
    "# SiteName: lab\n"
    "\n"
    f"{HEAD},mag_x_uT,mag_y_uT,mag_z_uT,q_x,q_y,q_z,q_w,note\n"
    "1600000000.00,0.1,0.2,9.8,0.01,0.02,0.03,20,0,-40,0,0,0,1,a\n"
    "1600000000.02,0.0,0.1,9.7,0.01,0.02,0.03,,,,0,0,0.6,0.8,b\n"
    "1600000000.04,0.2,0.1,9.9,0.01,0.02,0.03,21,1,-41,nan,nan,nan,nan,c\n"
    "1600000000.06,0.3,0.0,9.6,0.01,0.02,0.03,,,,,,,,d\n"
)


def _log(n: int = 60, seed: int = 0, mag_every: int = 2, rv_every: int = 3) -> ImuLog:
    """A random log: acc and gyro at every time, the magnetometer and rotation vector at lower rates."""
    rng = np.random.default_rng(seed)
    t = 1.6e9 + np.cumsum(rng.uniform(0.001, 0.03, n))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    empty_q = SensorSeries.empty(4)
    return ImuLog(
        accelerometer=SensorSeries(t, rng.normal(0.0, 1.0, (n, 3)) / 3.0 + [0, 0, G]),
        gyroscope=SensorSeries(t, rng.normal(0.0, 0.5, (n, 3)) / 7.0),
        magnetometer=SensorSeries(t[::mag_every], rng.normal(0.0, 30.0, (n, 3))[::mag_every])
        if mag_every
        else SensorSeries.empty(3),
        rotation_vector=SensorSeries(t[::rv_every], q[::rv_every]) if rv_every else empty_q,
        waypoints=Waypoints(np.zeros(0), np.zeros((0, 2))),
        report=AndroidLogReport(Path("synthetic.txt"), 0, {}, {}, {}, 0, 0),
        start_time_s=1.6e9,
        end_time_s=1.6e9 + 2.5,
        phone_model="Acme One",
        header={"Brand": "Acme", "APILevel": "33"},
    )


def _csv(tmp_path: Path, text: str | bytes, name: str = "imu.csv") -> Path:
    return write_recording(tmp_path, text, name)


def _error(path: Path, where: str | None = None) -> str:
    return recording_error(read_imu_table, path, where)


def _assert_same(a: SensorSeries, b: SensorSeries, atol: float = 0.0) -> None:
    np.testing.assert_array_equal(a.t_s, b.t_s)
    np.testing.assert_allclose(a.values, b.values, rtol=0.0, atol=atol)
    assert a.values.shape == b.values.shape


# ---------------------------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("name", ["imu.csv", "imu.csv.gz", "imu.parquet", "IMU.CSV.GZ"])
def test_round_trip(tmp_path: Path, name: str) -> None:
    log = _log()
    p = write_imu_table(log, tmp_path / name)
    back, report = read_imu_table(p, return_report=True)
    _assert_same(back.accelerometer, log.accelerometer)
    _assert_same(back.gyroscope, log.gyroscope)
    _assert_same(back.magnetometer, log.magnetometer)
    _assert_same(back.rotation_vector, log.rotation_vector, atol=1e-15)  # renormalised on reading
    assert (back.phone_model, back.start_time_s, back.end_time_s) == ("Acme One", 1.6e9, 1.6e9 + 2.5)
    assert dict(back.header) == {"Brand": "Acme", "APILevel": "33"}
    assert back.waypoints.n_points == 0
    assert back.accelerometer_uncalibrated is None
    assert report == ImuTableReport(
        path=p,
        file_format="parquet" if name.endswith("parquet") else "csv",
        n_rows=60,
        n_samples=60,
        n_duplicates_merged=0,
        optional_groups=("magnetometer", "rotation_vector"),
        n_empty_rows=report.n_empty_rows,
        extra_columns=(),
        n_comment_lines=0 if name.endswith("parquet") else 5,
    )
    assert dict(report.n_empty_rows) == {"magnetometer": 30, "rotation_vector": 40}
    assert dict(back.report.rows_by_type) == {
        "TYPE_ACCELEROMETER": 60,
        "TYPE_GYROSCOPE": 60,
        "TYPE_MAGNETIC_FIELD": 30,
        "TYPE_ROTATION_VECTOR": 20,
    }
    assert back.path == p
    assert not list(tmp_path.glob(".*tmp*")), "temporary file left behind"


def test_csv_writer_layout(tmp_path: Path) -> None:
    t = np.array([0.0, 0.5])
    log = ImuLog(
        accelerometer=SensorSeries(t, [[-0.0, 1.0, 9.5], [0.25, 2.0, 9.75]]),
        gyroscope=SensorSeries(t, np.zeros((2, 3))),
        magnetometer=SensorSeries.empty(3),
        rotation_vector=SensorSeries(t[1:], [[0.0, 0.0, 0.0, 1.0]]),
        waypoints=Waypoints(np.zeros(0), np.zeros((0, 2))),
        report=AndroidLogReport(Path("x.txt"), 0, {}, {}, {}, 0, 0),
        header={"bad key": "dropped", "k": "multi\nline"},
    )
    p = write_imu_table(log, tmp_path / "w.csv")
    assert p.read_text().splitlines() == [
        "# k: multi line",
        HEAD_Q,
        "0,0,1,9.5,0,0,0,,,,",
        "0.5,0.25,2,9.75,0,0,0,0,0,0,1",
    ]
    table = pq.read_table(write_imu_table(log, tmp_path / "w.parquet"))
    assert table.column_names == HEAD_Q.split(",")
    assert all(f.type == pa.float64() for f in table.schema)
    assert table.column("q_w").to_pylist() == [None, 1.0]


def test_optional_groups_absent_give_empty_series(tmp_path: Path) -> None:
    p = _csv(tmp_path, f"{HEAD}\n0,0,0,9.8,0,0,0\n1,0,0,9.8,0,0,0\n")
    log, report = read_imu_table(p, return_report=True)
    assert log.magnetometer.values.shape == (0, 3)
    assert log.rotation_vector.values.shape == (0, 4)
    assert log.accelerometer.n_samples == 2
    assert report.optional_groups == ()
    assert dict(report.n_empty_rows) == {}
    assert dict(log.report.rows_by_type) == {"TYPE_ACCELEROMETER": 2, "TYPE_GYROSCOPE": 2}
    back = read_imu_table(write_imu_table(_log(mag_every=0, rv_every=0), tmp_path / "w.parquet"))
    assert back.magnetometer.n_samples == 0 and back.rotation_vector.values.shape == (0, 4)
    assert pq.read_schema(tmp_path / "w.parquet").names == list(IMU_REQUIRED_COLUMNS)


# ---------------------------------------------------------------------------------------------- tolerated


def test_comments_empty_cells_and_extra_columns(tmp_path: Path) -> None:
    log, report = read_imu_table(_csv(tmp_path, GOOD), return_report=True)
    np.testing.assert_array_equal(log.accelerometer.values[:, 2], [9.8, 9.7, 9.9, 9.6])
    np.testing.assert_array_equal(log.magnetometer.t_s, [1600000000.0, 1600000000.04])
    np.testing.assert_array_equal(log.magnetometer.values, [[20, 0, -40], [21, 1, -41]])
    np.testing.assert_allclose(log.rotation_vector.values, [[0, 0, 0, 1], [0, 0, 0.6, 0.8]])
    assert log.phone_model == "Pixel 7"
    assert log.start_time_s == 1600000000.0 and log.end_time_s is None
    assert dict(log.header) == {"SiteName": "lab"}  # "# exported by: ..." is a free-form comment
    assert report.extra_columns == ("note",)
    assert dict(report.n_empty_rows) == {"magnetometer": 2, "rotation_vector": 2}
    assert (report.n_comment_lines, log.report.n_header_lines, log.report.n_blank_lines) == (4, 4, 1)
    assert log.report.n_lines == 10


def test_order_spaces_bom_crlf_blank_lines(tmp_path: Path) -> None:
    cols = HEAD.split(",")[::-1]
    text = " , ".join(cols) + "\r\n" + "0, 0 ,0,9.8,0,0,0\r\n\r\n" + "0,0,0,9.8,0,0,1\r\n"
    p = _csv(tmp_path, b"\xef\xbb\xbf" + text.encode())
    log = read_imu_table(p)
    np.testing.assert_array_equal(log.accelerometer.t_s, [0.0, 1.0])  # t_s is the last column here
    np.testing.assert_array_equal(log.accelerometer.values, [[0, 0, 9.8], [0, 0, 9.8]])


def test_duplicate_times_are_merged(tmp_path: Path) -> None:
    text = (
        f"{HEAD_Q}\n"
        "0,1,0,9,0,0,0,0,0,0,1\n"
        "1,2,0,9,0,0,0,0,0,0.6,0.8\n"
        "1,4,0,9,0,0,0,0,0,-0.6,-0.8\n"  # -q: the same orientation
        "1,6,0,9,0,0,0,,,,\n"
        "2,5,0,9,0,0,0,,,,\n"
    )
    log, report = read_imu_table(_csv(tmp_path, text), return_report=True)
    np.testing.assert_array_equal(log.accelerometer.t_s, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(log.accelerometer.values[:, 0], [1.0, 4.0, 5.0])
    np.testing.assert_array_equal(log.rotation_vector.t_s, [0.0, 1.0])
    np.testing.assert_allclose(log.rotation_vector.values[1], [0, 0, 0.6, 0.8], atol=1e-15)
    assert (report.n_rows, report.n_samples, report.n_duplicates_merged) == (5, 3, 2)


def test_parquet_types_nulls_and_metadata(tmp_path: Path) -> None:
    p = tmp_path / "imu.parquet"
    t = pa.array([0, 20, 40], pa.timestamp("ms"))
    cols: dict[str, object] = {"t_s": t, **{c: pa.array([1, 2, 3]) for c in IMU_REQUIRED_COLUMNS[1:]}}
    cols["acc_z_mps2"] = ["9.5", "9.6", " 9.7 "]
    cols.update({c: pa.array([1.0, None, 3.0], pa.float32()) for c in ("mag_x_uT", "mag_y_uT", "mag_z_uT")})
    cols["extra"] = ["a", "b", "c"]
    table = pa.table(cols).replace_schema_metadata({"phone_model": "P", "site": "x"})
    pq.write_table(table, p)
    log, report = read_imu_table(p, return_report=True)
    np.testing.assert_allclose(log.accelerometer.t_s, [0.0, 0.02, 0.04])
    np.testing.assert_array_equal(log.accelerometer.values[:, 2], [9.5, 9.6, 9.7])
    np.testing.assert_array_equal(log.magnetometer.t_s, log.accelerometer.t_s[[0, 2]])
    assert (log.phone_model, dict(log.header)) == ("P", {"site": "x"})
    assert report.extra_columns == ("extra",)
    assert dict(report.n_empty_rows) == {"magnetometer": 1}


def test_existing_stages_work_on_a_table_log(tmp_path: Path) -> None:
    """validate_imu, trim_imu and pdr_walk take a table log as they take an Android log."""
    t = 1.6e9 + np.arange(0.0, 12.0, 0.02)
    moving = (t - t[0] > 2.0) & (t - t[0] < 10.0)
    acc = np.zeros((t.size, 3))
    acc[:, 2] = G + 3.0 * np.sin(2 * np.pi * 2.0 * (t - t[0])) * moving
    rows = "\n".join(
        f"{a!r},0,0,{z!r},0,0,0,0,0,0,1" for a, z in zip(t.tolist(), acc[:, 2].tolist(), strict=True)
    )
    log = read_imu_table(_csv(tmp_path, f"{HEAD_Q}\n{rows}\n"))
    assert validate_imu(log).duration_s == pytest.approx(12.0, abs=0.05)
    trimmed, cut = trim_imu(log)
    assert cut.trimmed_start_s == pytest.approx(2.0, abs=0.3)
    walk = pdr_walk(trimmed)
    assert walk.length_m > 3.0
    np.testing.assert_allclose(walk.xy_m[:, 0], 0.0, atol=1e-9)  # the phone's top points north


def test_accelerometer_in_g_is_caught_by_validate_imu(tmp_path: Path) -> None:
    t = np.arange(0.0, 10.0, 0.02)
    z = 1.0 + 0.3 * np.sin(2 * np.pi * 2.0 * t)  # in g
    rows = "\n".join(f"{a!r},0,0,{b!r},0,0,0" for a, b in zip(t.tolist(), z.tolist(), strict=True))
    p = _csv(tmp_path, f"{HEAD}\n{rows}\n")
    log = read_imu_table(p)  # reading does not judge units
    with pytest.raises(RecordingError, match="in g, not m/s"):
        validate_imu(log)


# ---------------------------------------------------------------------------------------------- errors


def test_missing_file(tmp_path: Path) -> None:
    for name in ("nope.csv", "nope.parquet"):
        with pytest.raises(RecordingNotFoundError) as info:
            read_imu_table(tmp_path / name)
        assert isinstance(info.value, FileNotFoundError)
        assert str(tmp_path / name) in str(info.value)


R = "0,0,0,9.8,0,0,0"  # a good row of the required columns


@pytest.mark.parametrize(
    ("text", "where", "expected"),
    [
        ("", None, "no header line"),
        ("# only: comments\n\n", None, "no header line after 1 comment line"),
        (f"{HEAD}\n", None, "0 row(s)"),
        (f"{HEAD}\n{R}\n", None, "1 row(s)"),
        (f"{HEAD}\n{R}\n{R}\n", None, "share one t_s"),
        ("t_s,x_m,y_m\n0,0,0\n1,1,1\n", "line 1", "missing column(s) acc_x_mps2"),
        (HEAD.replace(",gyr_z_radps", "") + "\n0,0,0,9.8,0,0\n", "line 1", "missing column(s) gyr_z_radps"),
        ("# c\n# d\n" + HEAD.replace("acc_x", "ACC_X") + f"\n{R}\n", "line 3", "case-sensitive"),
        (f"{HEAD},acc_x_mps2\n{R},0\n1{R[1:]},0\n", "line 1", "acc_x_mps2 appear more than once"),
        (f"{HEAD},q_x,q_y,q_z\n{R},0,0,0\n", "line 1", "missing column(s) q_w of the rotation_vector group"),
        (f"{HEAD},mag_x_uT\n{R},1\n", "line 1", "missing column(s) mag_y_uT, mag_z_uT"),
        (f"{HEAD}\n{R}\n1,0,abc,9.8,0,0,0\n", "line 3", "acc_y_mps2 is 'abc', not a number"),
        (f"{HEAD}\n{R}\n\n1,0,0,9.8,,0,0\n", "line 4", "gyr_x_radps is missing"),
        (f"{HEAD}\n{R}\n1,nan,0,9.8,0,0,0\n", "line 3", "acc_x_mps2 is nan"),
        (f"{HEAD}\n{R}\ninf,0,0,9.8,0,0,0\n", "line 3", "t_s is inf"),
        (f"{HEAD}\n{R}\n1,0,0,9.8,0,0,-inf\n", "line 3", "gyr_z_radps is -inf"),
        (f"{HEAD}\n{R}\n2,0,0,9.8,0,0,0\n1,0,0,9.8,0,0,0\n", "line 4", "t_s goes backwards"),
        (f"{HEAD}\n1600000000000,0,0,9.8,0,0,0\n1600000000020{R[1:]}\n", "line 2", "too large for seconds"),
        (f"{HEAD}\n{R}\n1,0,0,9.8,0,0,0\n2,0,0,9.\n", "line 4", "4 value(s) but the header names 7"),
        (f"{HEAD}\n{R}\n1,0,0,9.8,0,0,0,7\n", "line 3", "8 value(s)"),
        (f"{HEAD}\n{R}\n# late comment\n1,0,0,9.8,0,0,0\n", "line 3", "1 value(s)"),
        (f"{HEAD_Q}\n{R},0,0,0,1\n1,0,0,9.8,0,0,0,0,0,0,0.5\n", "line 3", "has norm 0.5"),
        (f"{HEAD_Q}\n{R},0,0,0,0\n1,0,0,9.8,0,0,0,0,0,0,1\n", "line 2", "has norm 0"),
        (f"{HEAD_Q}\n{R},0,0,0,1\n1,0,0,9.8,0,0,0,0,0,0,\n", "line 3", "q_w empty but q_x, q_y, q_z filled"),
        (f"{HEAD_Q}\n{R},0,0,0,1\n1,0,0,9.8,0,0,0,0,nan,0,1\n", "line 3", "q_y empty"),
        (f"{HEAD},mag_x_uT,mag_y_uT,mag_z_uT\n{R},inf,0,0\n1{R[1:]},,,\n", "line 2", "mag_x_uT is inf"),
        (f"{HEAD},mag_x_uT,mag_y_uT,mag_z_uT\n{R},1,2,x\n1{R[1:]},,,\n", "line 2", "mag_z_uT is 'x'"),
        (f"# start_time_s: soon\n{HEAD}\n{R}\n1{R[1:]}\n", "line 1", "start_time_s is 'soon'"),
    ],
)
def test_csv_errors_name_file_and_line(tmp_path: Path, text: str, where: str | None, expected: str) -> None:
    assert expected in _error(_csv(tmp_path, text), where)


def test_late_comment_in_a_number_column_is_located(tmp_path: Path) -> None:
    p = _csv(tmp_path, f"t_s,{HEAD[4:]}\n{R}\n#1,0,0,9.8,0,0,0\n")
    assert "t_s is '#1', not a number" in _error(p, "line 3")


def test_error_deep_in_a_gzipped_file_is_located(tmp_path: Path) -> None:
    rows = [f"{k * 0.01!r},0,0,9.8,0,0,0" for k in range(5000)]
    rows[3210] = "32.1,0,0,9.8,0,zero,0"
    p = _csv(tmp_path, "# a: b\n" + HEAD + "\n" + "\n".join(rows) + "\n", "imu.csv.gz")
    assert "gyr_y_radps is 'zero'" in _error(p, "line 3213")


def test_gzip_problems_and_suffix(tmp_path: Path) -> None:
    good = f"{HEAD}\n{R}\n1{R[1:]}\n".encode()
    p = tmp_path / "plain.csv.gz"
    p.write_bytes(good)
    assert "not gzipped" in _error(p)
    p.write_bytes(gzip.compress(good)[:-12])  # truncated stream
    assert "gzip" in _error(p)
    q = tmp_path / "imu.txt"
    q.write_bytes(good)
    assert "unsupported" in _error(q)


def _parquet(tmp_path: Path, columns: dict[str, list[object]]) -> Path:
    p = tmp_path / "imu.parquet"
    pq.write_table(pa.table(columns), p)
    return p


def _cols(n: int = 3, **override: list[object]) -> dict[str, list[object]]:
    cols: dict[str, list[object]] = {c: [0.0] * n for c in IMU_REQUIRED_COLUMNS}
    cols["t_s"] = [float(k) for k in range(n)]
    cols["acc_z_mps2"] = [9.8] * n
    cols.update(override)
    return cols


@pytest.mark.parametrize(
    ("columns", "where", "expected"),
    [
        ({"t_s": [0.0, 1.0], "acc_x_mps2": [0.0, 1.0]}, None, "missing column(s) acc_y_mps2"),
        (_cols(acc_x_mps2=[0.0, None, 1.0]), "row 2", "acc_x_mps2 is missing"),
        (_cols(gyr_y_radps=["0", "1", "b"]), "row 3", "gyr_y_radps is 'b', not a number"),
        (_cols(t_s=[0.0, 2.0, 1.0]), "row 3", "t_s goes backwards"),
        (_cols(acc_z_mps2=[9.8, float("nan"), 9.8]), "row 2", "acc_z_mps2 is nan"),
        (_cols(1), None, "1 row(s)"),
        (_cols(gyr_x_radps=[True, False, True]), None, "expected numbers"),
        (_cols(q_x=[0.0] * 3, q_y=[0.0] * 3, q_z=[0.0] * 3), None, "missing column(s) q_w"),
        (
            _cols(q_x=[0.0, None, 0.9], q_y=[0.0, None, 0.0], q_z=[0.0, None, 0.0], q_w=[1.0, None, 0.9]),
            "row 3",
            "has norm 1.273",
        ),
        (
            _cols(q_x=[0.0, None, 0.0], q_y=[0.0, 0.0, 0.0], q_z=[0.0, 0.0, 0.0], q_w=[1.0, 1.0, 1.0]),
            "row 2",
            "q_x empty but q_y, q_z, q_w filled",
        ),
        (_cols(t_s=[1.6e18, 1.7e18, 1.8e18]), "row 1", "too large for seconds"),
    ],
)
def test_parquet_errors_name_file_and_row(
    tmp_path: Path, columns: dict[str, list[object]], where: str | None, expected: str
) -> None:
    assert expected in _error(_parquet(tmp_path, columns), where)


@pytest.mark.parametrize("content", [b"", b"this is not parquet", b"PAR1garbagePAR1"])
def test_not_a_parquet_file(tmp_path: Path, content: bytes) -> None:
    p = tmp_path / "imu.parquet"
    p.write_bytes(content)
    _error(p)


def test_writer_rejects_logs_the_table_cannot_hold(tmp_path: Path) -> None:
    log = _log(20)
    t = log.accelerometer.t_s
    shifted = dataclasses.replace(log, gyroscope=SensorSeries(t + 0.001, log.gyroscope.values))
    with pytest.raises(InvalidInputError, match="gyroscope events are not at the accelerometer times"):
        write_imu_table(shifted, tmp_path / "a.csv")
    mag_off = dataclasses.replace(log, magnetometer=SensorSeries(t[:3] + 1e-4, np.ones((3, 3))))
    with pytest.raises(InvalidInputError, match="resample=True"):
        write_imu_table(mag_off, tmp_path / "a.csv")
    no_gyro = dataclasses.replace(log, gyroscope=SensorSeries.empty(3))
    with pytest.raises(InvalidInputError, match="no gyroscope events"):
        write_imu_table(no_gyro, tmp_path / "a.csv")
    nan = dataclasses.replace(log, accelerometer=SensorSeries(t, np.full((20, 3), np.nan)))
    with pytest.raises(InvalidInputError, match="NaN or inf"):
        write_imu_table(nan, tmp_path / "a.csv")
    ms = dataclasses.replace(log, accelerometer=SensorSeries(t * 1000, log.accelerometer.values))
    with pytest.raises(InvalidInputError, match="too large for seconds"):
        write_imu_table(ms, tmp_path / "a.csv")
    with pytest.raises(RecordingError, match="unsupported"):
        write_imu_table(log, tmp_path / "a.json")
    assert not list(tmp_path.iterdir())


def test_writer_resamples_on_request(tmp_path: Path) -> None:
    log = _log(20, rv_every=0)
    t = log.accelerometer.t_s
    gyro_t = np.r_[t[0] - 0.01, 0.5 * (t[1:] + t[:-1])]
    gyro = SensorSeries(gyro_t, np.c_[gyro_t - t[0], np.zeros((20, 2))])  # linear: exact interpolation
    rv_t = 0.5 * (t[[2, 10]] + t[[3, 11]])  # between accelerometer times
    rv = SensorSeries(rv_t, [[0, 0, 0, 1.0], [0, 0, 0, -1.0]])  # the sign flip is undone
    other = dataclasses.replace(log, gyroscope=gyro, rotation_vector=rv)
    back = read_imu_table(write_imu_table(other, tmp_path / "r.parquet", resample=True))
    np.testing.assert_allclose(back.gyroscope.values[:-1, 0], (t - t[0])[:-1], atol=1e-9)
    np.testing.assert_array_equal(back.rotation_vector.t_s, t[3:11])  # empty outside its span
    np.testing.assert_allclose(np.abs(back.rotation_vector.values[:, 3]), 1.0)


# ---------------------------------------------------------------------------------------------- sniffing


ANDROID = "#\tstartTime:1000\n1000\tTYPE_ACCELEROMETER\t0.1\t0.2\t9.8\t3\n"


@pytest.mark.parametrize(
    ("name", "text", "kind"),
    [
        ("w.csv", "t_s,x_m,y_m\n0,0,0\n", "walk"),
        ("w.csv", "\ufeffnote,y_m,x_m,t_s\n", "walk"),
        ("i.csv", GOOD, "imu"),
        ("i.csv.gz", GOOD, "imu"),
        ("i.csv", f"t_s,x_m,y_m,{HEAD[4:]}\n", "imu"),
        ("i.csv", "t_s,acc_x_mps2\n", "imu"),  # incomplete: read_imu_table says what is missing
        ("a.txt", ANDROID, "android"),
        ("a.txt.gz", ANDROID, "android"),
    ],
)
def test_sniff_text(tmp_path: Path, name: str, text: str, kind: str) -> None:
    assert sniff_recording_kind(_csv(tmp_path, text, name)) == kind
    assert is_imu_table(tmp_path / name) == (kind == "imu" and not name.endswith("txt"))


def test_sniff_parquet(tmp_path: Path) -> None:
    walk = tmp_path / "w.parquet"
    pq.write_table(pa.table({"t_s": [0.0], "x_m": [0.0], "y_m": [0.0]}), walk)
    assert sniff_recording_kind(walk) == "walk"
    imu = write_imu_table(_log(5), tmp_path / "i.parquet")
    assert sniff_recording_kind(imu) == "imu"
    assert is_imu_table(imu) and not is_imu_table(walk)


@pytest.mark.parametrize("text", ["a,b,c\n1,2,3\n", "", "# nothing\n\n", "t_s\n0\n"])
def test_sniff_unrecognised(tmp_path: Path, text: str) -> None:
    p = _csv(tmp_path, text, "x.csv")
    with pytest.raises(RecordingError) as info:
        sniff_recording_kind(p)
    msg = str(info.value)
    assert str(p) in msg and "t_s,x_m,y_m" in msg and "acc_x_mps2" in msg, msg
    assert not is_imu_table(p)


def test_sniff_missing_file(tmp_path: Path) -> None:
    with pytest.raises(RecordingNotFoundError):
        sniff_recording_kind(tmp_path / "nope.csv")
    assert not is_imu_table(tmp_path / "nope.csv")


# ---------------------------------------------------------------------------------------------- fuzz

_GOOD_LINES = GOOD.splitlines(keepends=True)


def _check_log(log: ImuLog) -> None:
    for s in (log.accelerometer, log.gyroscope, log.magnetometer, log.rotation_vector):
        assert np.all(np.isfinite(s.values))
        assert np.all(np.diff(s.t_s) > 0)
    np.testing.assert_allclose(np.linalg.norm(log.rotation_vector.values, axis=1), 1.0)
    assert log.accelerometer.n_samples >= 2


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=400), st.sampled_from(["f.csv", "f.csv.gz", "f.parquet"]))
def test_fuzz_random_bytes(tmp_path: Path, data: bytes, name: str) -> None:
    p = tmp_path / name
    p.write_bytes(data)
    with contextlib.suppress(W2MError):
        _check_log(read_imu_table(p))
    with contextlib.suppress(W2MError):
        sniff_recording_kind(p)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    line_edits(len(_GOOD_LINES), 120, [b",", b"\n", b"-", b"e", b".", b"#", b"\r", b'"', b"nan", b"\xff"]),
    st.booleans(),
)
def test_fuzz_mutated_lines(tmp_path: Path, edits: list[tuple[int, int, str, bytes]], gz: bool) -> None:
    lines = mutate_lines([ln.encode() for ln in _GOOD_LINES], edits)
    p = _csv(tmp_path, b"".join(lines), "fuzz.csv.gz" if gz else "fuzz.csv")
    try:
        log = read_imu_table(p)
    except W2MError:
        return
    _check_log(log)


_PARQUET_BYTES: list[bytes] = []


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), min_size=1, max_size=4))
def test_fuzz_mutated_parquet(tmp_path: Path, edits: list[tuple[int, int]]) -> None:
    if not _PARQUET_BYTES:
        _PARQUET_BYTES.append(write_imu_table(_log(8), tmp_path / "good.parquet").read_bytes())
    data = bytearray(_PARQUET_BYTES[0])
    for pos, byte in edits:
        data[pos % len(data)] = byte
    p = tmp_path / "fuzz.parquet"
    p.write_bytes(bytes(data))
    with contextlib.suppress(W2MError):
        _check_log(read_imu_table(p))


# ---------------------------------------------------------------------------------------------- real data


@pytest.mark.parametrize("name", ["ilc.csv.gz", "ilc.parquet"])
def test_ilc_log_through_the_table_gives_the_same_pdr_walk(tmp_path: Path, name: str) -> None:
    if not ILC_LOG.exists():
        pytest.skip(f"the ILC site-1 sample is missing ({ILC_LOG}); see ../shared/data/ilc-site1/README.md")
    log = read_android_log(ILC_LOG)
    back, report = read_imu_table(write_imu_table(log, tmp_path / name), return_report=True)
    assert report.n_rows == 2757 and report.n_duplicates_merged == 0
    assert dict(back.report.rows_by_type) == {
        k: v for k, v in log.report.rows_by_type.items() if not k.endswith(("_UNCALIBRATED", "WAYPOINT"))
    }
    assert (back.phone_model, back.start_time_s) == ("OPPO PBCM10", log.start_time_s)
    a, b = pdr_walk(log), pdr_walk(back)
    np.testing.assert_array_equal(a.t_s, b.t_s)
    np.testing.assert_allclose(b.xy_m, a.xy_m, rtol=0.0, atol=1e-6)
    assert validate_imu(back).warnings == validate_imu(log).warnings
    assert sniff_recording_kind(ILC_LOG) == "android"
    if name.endswith("parquet"):
        assert pq.read_schema(tmp_path / name).names == list(IMU_COLUMNS)


@pytest.mark.skipif(not ILC_LOG.exists(), reason="ILC data not present (../shared/data/ilc-site1)")
def test_read_recording_dispatches_an_imu_table_to_odometry(tmp_path: Path) -> None:
    from w2m_core.odometry import pdr_walk, read_recording

    log = read_android_log(ILC_LOG)
    table = write_imu_table(log, tmp_path / "walk_imu.csv")
    rec = read_recording(table)
    assert (rec.kind, rec.format) == ("imu", "imu-table")
    expected = pdr_walk(read_imu_table(table))
    np.testing.assert_allclose(rec.walk.xy_m, expected.xy_m)
    assert read_recording(ILC_LOG).format == "android-log"
