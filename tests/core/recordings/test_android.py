"""Android sensor logs: parsing, counts, line-precise errors, a real-data regression and a fuzz test."""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.common import line_edits, mutate_lines
from tests.core.recordings.helpers import recording_error, write_recording
from w2m_core.errors import RecordingNotFoundError, W2MError
from w2m_core.recordings import read_android_log
from w2m_core.types import ImuLog

ILC = Path(__file__).resolve().parents[4] / "shared" / "data" / "ilc-site1"

GOOD = (
    "#\tstartTime:1574561333380\n"
    "#\tBrand:OPPO\tModel:PBCM10\tAndroidName:8.1.0\tAPILevel:27\t\n"
    "#\ttype:1\tname:BMI160 Accelerometer\tvendor:BOSCH\n"
    "1574561333388\tTYPE_WAYPOINT\t193.66296\t27.809504\n"
    "1574561333507\tTYPE_ACCELEROMETER\t-0.5994415\t0.50276184\t14.433563\t2\n"
    "1574561333507\tTYPE_MAGNETIC_FIELD\t-32.504272\t8.306885\t-45.716858\t3\n"
    "1574561333507\tTYPE_GYROSCOPE\t0.555603\t-0.07220459\t0.020202637\t3\n"
    "1574561333507\tTYPE_ROTATION_VECTOR\t0.04106704\t-0.0028044132\t-0.56300366\t3\n"
    "1574561333507\tTYPE_GYROSCOPE_UNCALIBRATED\t0.43\t-0.09\t0.04\t-0.0015\t-6.2561035E-4\t-1.373291E-4\t3\n"
    "1574561333510\tTYPE_WIFI\tssid\t3e:ef:c6:35:84:f6\t-60\t2412\t1574561333000\n"
    "1574561333511\tTYPE_BEACON\tuuid\t0\t0\t-56\t-67\t3.69\tE0:78:A3:3D:4C:ED\t1574561333999\n"
    "1574561333512\tTYPE_MADE_UP\t1\n"
    "\n"
    "1574561333527\tTYPE_ACCELEROMETER\t-0.44082642\t-0.22148132\t13.841583\t2\n"
    "1574561333547\tTYPE_ACCELEROMETER\t-0.57369995\t-0.43278503\t14.28392\t2\n"
    "1574561387293\tTYPE_WAYPOINT\t183.60065\t26.284172\n"
    "#\tendTime:1574561388416\n"
)


def _write(tmp_path: Path, text: str | bytes, name: str = "log.txt") -> Path:
    return write_recording(tmp_path, text, name)


def _error(path: Path, line: int | None) -> str:
    return recording_error(read_android_log, path, None if line is None else f"line {line}")


# ---------------------------------------------------------------------------------------------- parsing


@pytest.mark.parametrize("name", ["log.txt", "log.txt.gz"])
def test_reads_every_kept_type(tmp_path: Path, name: str) -> None:
    log = read_android_log(_write(tmp_path, GOOD, name))
    assert isinstance(log, ImuLog)
    np.testing.assert_allclose(log.accelerometer.t_s, [1574561333.507, 1574561333.527, 1574561333.547])
    np.testing.assert_allclose(log.accelerometer.values[0], [-0.5994415, 0.50276184, 14.433563])
    assert log.gyroscope.values.shape == (1, 3)
    assert log.magnetometer.values.shape == (1, 3)
    q = log.rotation_vector.values
    assert q.shape == (1, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    np.testing.assert_allclose(q[0, :3], [0.04106704, -0.0028044132, -0.56300366])
    assert log.gyroscope_uncalibrated is not None
    np.testing.assert_allclose(log.gyroscope_uncalibrated.values[0, 4], -6.2561035e-4)
    assert log.accelerometer_uncalibrated is None
    assert log.magnetometer_uncalibrated is None
    np.testing.assert_allclose(log.waypoints.xy_m, [[193.66296, 27.809504], [183.60065, 26.284172]])
    assert log.start_time_s == pytest.approx(1574561333.380)
    assert log.end_time_s == pytest.approx(1574561388.416)
    assert log.phone_model == "OPPO PBCM10"
    assert log.header["APILevel"] == "27"
    assert "name" not in log.header  # sensor descriptions are not header pairs
    r = log.report
    assert dict(r.skipped_by_type) == {"TYPE_WIFI": 1, "TYPE_BEACON": 1, "TYPE_MADE_UP": 1}
    assert r.rows_by_type["TYPE_ACCELEROMETER"] == 3
    assert r.rows_by_type["TYPE_WAYPOINT"] == 2
    assert (r.n_header_lines, r.n_blank_lines, r.n_lines) == (4, 1, 17)
    assert dict(r.n_sorted_by_type) == {}


def test_crlf_and_no_final_newline(tmp_path: Path) -> None:
    text = GOOD.replace("\n", "\r\n").rstrip("\r\n")
    log = read_android_log(_write(tmp_path, text))
    assert log.accelerometer.n_samples == 3
    assert log.end_time_s == pytest.approx(1574561388.416)
    np.testing.assert_allclose(log.waypoints.xy_m[-1], [183.60065, 26.284172])


def test_extra_values_are_ignored(tmp_path: Path) -> None:
    log = read_android_log(_write(tmp_path, "1000\tTYPE_ACCELEROMETER\t1\t2\t3\t4\t5\t6\n"))
    np.testing.assert_array_equal(log.accelerometer.values, [[1.0, 2.0, 3.0]])


def test_backwards_time_sorted_and_counted(tmp_path: Path) -> None:
    text = (
        "1000\tTYPE_ACCELEROMETER\t1\t0\t0\n"
        "1040\tTYPE_ACCELEROMETER\t3\t0\t0\n"
        "1020\tTYPE_ACCELEROMETER\t2\t0\t0\n"
        "1010\tTYPE_GYROSCOPE\t0\t0\t0\n"
    )
    p = _write(tmp_path, text)
    msg = _error(p, 3)
    assert "backwards" in msg
    log = read_android_log(p, on_backwards="sort")
    np.testing.assert_array_equal(log.accelerometer.values[:, 0], [1.0, 2.0, 3.0])
    assert dict(log.report.n_sorted_by_type) == {"TYPE_ACCELEROMETER": 2}


# ---------------------------------------------------------------------------------------------- errors


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(RecordingNotFoundError, match="no such"):
        read_android_log(tmp_path / "nope.txt")
    with pytest.raises(FileNotFoundError):
        read_android_log(tmp_path / "nope.txt")


@pytest.mark.parametrize(
    ("text", "line", "what"),
    [
        ("1000\tTYPE_ACCELEROMETER\t1\t2\t3\n1020\tTYPE_ACCELEROMETER\t1\t2\n", 2, "truncated"),
        ("1000\tTYPE_ACCELEROMETER\t1\t2\t3\n1020\tTYPE_GYROSCOPE\t1\tx2\t3\n", 2, "'x2' is not a number"),
        ("1000\tTYPE_ACCELEROMETER\t1\t2\t3\n10a0\tTYPE_ACCELEROMETER\t1\t2\t3\n", 2, "unix_ms"),
        ("1000\tTYPE_ACCELEROMETER\t1\t\t3\n", 1, "not a number"),
        ("#\th\n1000\tTYPE_ACCELEROMETER\t1\tnan\t3\n", 2, "not a finite number"),
        ("1000\tTYPE_ACCELEROMETER\t1\t2\t3\n1020\n", 2, "has no tab"),
        ("1000\tTYPE_WAYPOINT\t1\t2\n", None, "no accelerometer"),
        ("#\tstartTime:1\n1000\tTYPE_WIFI\ta\tb\n", None, "no accelerometer"),
        ("", None, "empty"),
        ("\n\n  \n", None, "empty"),
    ],
)
def test_bad_files(tmp_path: Path, text: str, line: int | None, what: str) -> None:
    assert what in _error(_write(tmp_path, text), line)


def test_not_gzip_despite_suffix(tmp_path: Path) -> None:
    p = tmp_path / "log.txt.gz"
    p.write_bytes(GOOD.encode())
    assert "not gzipped" in _error(p, None)
    p.write_bytes(b"\x1f\x8b\x08\x00garbage")
    assert "gzip" in _error(p, None)


# ---------------------------------------------------------------------------------------------- fuzz

_LINES = GOOD.splitlines(keepends=True)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=400))
def test_fuzz_random_bytes(tmp_path: Path, data: bytes) -> None:
    p = _write(tmp_path, data, "fuzz.txt")
    with contextlib.suppress(W2MError):
        read_android_log(p)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(line_edits(len(_LINES), 80, [b"\t", b"\n", b"-", b"E", b".", b"#", b"\r"]))
def test_fuzz_mutated_lines(tmp_path: Path, edits: list[tuple[int, int, str, bytes]]) -> None:
    lines = mutate_lines([ln.encode() for ln in _LINES], edits)
    p = _write(tmp_path, b"".join(lines), "fuzz.txt")
    try:
        log = read_android_log(p, on_backwards="sort")
    except W2MError:
        return
    for s in (log.accelerometer, log.gyroscope, log.magnetometer, log.rotation_vector):
        assert np.all(np.isfinite(s.values))
        assert np.all(np.diff(s.t_s) >= 0)


# ---------------------------------------------------------------------------------------------- real data


def test_ilc_recording_regression() -> None:
    p = ILC / "F1" / "path_data_files" / "5dd9e7d4c5b77e0006b17345.txt.gz"
    if not p.exists():
        pytest.skip(f"the ILC site-1 sample is missing ({p}); see ../shared/data/ilc-site1/README.md")
    log = read_android_log(p)
    rows = log.report.rows_by_type
    for name in (
        "TYPE_ACCELEROMETER",
        "TYPE_GYROSCOPE",
        "TYPE_MAGNETIC_FIELD",
        "TYPE_ROTATION_VECTOR",
        "TYPE_ACCELEROMETER_UNCALIBRATED",
        "TYPE_GYROSCOPE_UNCALIBRATED",
        "TYPE_MAGNETIC_FIELD_UNCALIBRATED",
    ):
        assert rows[name] == 2757, name
    assert log.waypoints.n_points == 8
    assert dict(log.report.skipped_by_type) == {
        "TYPE_WIFI": 9404,
        "TYPE_BEACON": 382,
        "TYPE_BLUE": 1480,
        "TYPE_BLU4": 1480,
        "TYPE_DIST1": 1,
        "TYPE_DIST2": 1,
        "TYPE_SENSOR_MAGNETIC_FIELD_ACCURACY_CHANGED": 1,
    }
    assert log.accelerometer.rate_hz == pytest.approx(50.0, rel=0.02)
    assert log.phone_model == "OPPO PBCM10"
    assert log.start_time_s == pytest.approx(1574561333.380)
    np.testing.assert_allclose(log.waypoints.xy_m[0], [193.66296, 27.809504])
    assert log.accelerometer_uncalibrated is not None
    assert log.accelerometer_uncalibrated.values.shape == (2757, 6)
