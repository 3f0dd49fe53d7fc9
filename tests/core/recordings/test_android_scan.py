"""The compiled scanner of Android logs: it reads what the vectorised reader reads, bit for bit, and
declines (leaves to that reader) every file that reader rejects, sorts or repairs."""

from __future__ import annotations

import gzip
import shutil
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.common import IMU_SERIES, line_edits, mutate_lines
from tests.core.recordings.test_android import GOOD, ILC
from w2m_core.errors import W2MError
from w2m_core.recordings import _android
from w2m_core.recordings._android_names import _NAMES
from w2m_core.types import ImuLog

needs_scanner = pytest.mark.skipif(
    _android._android_scan is None, reason="the compiled scanner is not built (no C compiler at install)"
)


def _bits(a: np.ndarray) -> tuple[tuple[int, ...], bytes]:
    return a.shape, np.ascontiguousarray(a).tobytes()


def _assert_same(a: ImuLog, b: ImuLog) -> None:
    """Every array bit for bit (so -0.0 and 0.0 differ), every count, header and report field."""
    for name in IMU_SERIES:
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert _bits(x.t_s) == _bits(y.t_s), name
            assert _bits(x.values) == _bits(y.values), name
    assert _bits(a.waypoints.t_s) == _bits(b.waypoints.t_s)
    assert _bits(a.waypoints.xy_m) == _bits(b.waypoints.xy_m)
    for f in ("path", "n_lines", "n_header_lines", "n_blank_lines"):
        assert getattr(a.report, f) == getattr(b.report, f), f
    for f in ("rows_by_type", "skipped_by_type", "n_sorted_by_type"):
        assert list(getattr(a.report, f).items()) == list(getattr(b.report, f).items()), f
    assert (a.start_time_s, a.end_time_s, a.phone_model) == (b.start_time_s, b.end_time_s, b.phone_model)
    assert list(a.header.items()) == list(b.header.items())


def _both(data: bytes, path: Path = Path("log.txt")) -> tuple[ImuLog | None, ImuLog | None]:
    """(compiled, vectorised) readings of ``data``; ``None`` where one declines or rejects."""
    compiled = _android._read_compiled(path, data)
    try:
        vectorised: ImuLog | None = _android._read_vectorised(path, data, "error")
    except W2MError:
        vectorised = None
    return compiled, vectorised


def _agree(data: bytes) -> str:
    """Check the contract on one file: what the compiled scanner accepts, the vectorised reader reads
    to the same bits. Returns what happened."""
    compiled, vectorised = _both(data)
    if compiled is None:
        return "declined" if vectorised is not None else "rejected"
    assert vectorised is not None, "the compiled scanner accepted a file the vectorised reader rejects"
    _assert_same(compiled, vectorised)
    return "same"


# ---------------------------------------------------------------------------------------------- build


def test_scanner_is_built_where_a_compiler_is() -> None:
    cc = (sysconfig.get_config_var("CC") or "cc").split()[0]
    if shutil.which(cc) is None:
        pytest.skip(f"no C compiler ({cc}) on PATH: the vectorised reader reads every file")
    assert _android._android_scan is not None, "reinstall the package (make venv) to build the scanner"


# ---------------------------------------------------------------------------------------------- accepted


@needs_scanner
@pytest.mark.parametrize(
    "case",
    [
        "good",
        "crlf",
        "no_final_newline",
        "control_byte_in_skipped_line",
        "exponents_and_long_numbers",
        "negative_zero",
    ],
)
def test_accepted_files_read_the_same(case: str) -> None:
    text = GOOD.encode()
    if case == "crlf":
        text = text.replace(b"\n", b"\r\n")
    elif case == "no_final_newline":
        text = text.rstrip(b"\n")
    elif case == "control_byte_in_skipped_line":
        text += b"1574561388000\tTYPE_BLUE\t\x05\t41:42:96:FA:4B:2C\t-100\n"
    elif case == "exponents_and_long_numbers":  # the strtod path and Clinger's fast path
        text += (
            b"1574561388001\tTYPE_ACCELEROMETER\t1e5\t-2.5E-3\t123456789012345678901234567890\t2\n"
            b"1574561388002\tTYPE_ACCELEROMETER\t0.1e23\t9007199254740993\t4.9e-324\n"
            b"1574561388003\tTYPE_ACCELEROMETER\t007\t0.00000000000000000000000000123\t1E+2\n"
        )
    elif case == "negative_zero":
        text += b"1574561388001\tTYPE_ACCELEROMETER\t-0\t-0.0\t0\t2\n"
    compiled, vectorised = _both(text)
    assert compiled is not None and vectorised is not None
    _assert_same(compiled, vectorised)


@needs_scanner
def test_known_values() -> None:
    log = _android._read_compiled(Path("log.txt"), GOOD.encode())
    assert log is not None
    assert log.accelerometer.t_s.tolist() == [1574561333.507, 1574561333.527, 1574561333.547]
    assert log.accelerometer.values[0].tolist() == [-0.5994415, 0.50276184, 14.433563]
    assert log.gyroscope_uncalibrated is not None
    assert log.gyroscope_uncalibrated.values[0, 4] == -6.2561035e-4
    assert log.waypoints.xy_m.tolist() == [[193.66296, 27.809504], [183.60065, 26.284172]]
    assert dict(log.report.skipped_by_type) == {"TYPE_WIFI": 1, "TYPE_BEACON": 1, "TYPE_MADE_UP": 1}
    assert (log.report.n_lines, log.report.n_header_lines, log.report.n_blank_lines) == (17, 4, 1)
    assert log.phone_model == "OPPO PBCM10"
    q = log.rotation_vector.values[0]
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    assert q[:3] == pytest.approx([0.04106704, -0.0028044132, -0.56300366], rel=1e-15)
    assert not log.accelerometer.values.flags.writeable


# ---------------------------------------------------------------------------------------------- declined


@needs_scanner
@pytest.mark.parametrize(
    ("case", "extra"),
    [
        ("time_backwards", b"1574561333000\tTYPE_ACCELEROMETER\t1\t2\t3\n"),
        ("not_a_number", b"1574561388000\tTYPE_GYROSCOPE\t1\tx\t3\n"),
        ("plus_sign", b"1574561388000\tTYPE_GYROSCOPE\t+1\t2\t3\n"),
        ("bare_point", b"1574561388000\tTYPE_GYROSCOPE\t.5\t2\t3\n"),
        ("not_finite", b"1574561388000\tTYPE_GYROSCOPE\t1e400\t2\t3\n"),
        ("too_few_values", b"1574561388000\tTYPE_GYROSCOPE\t1\t2\n"),
        ("no_tab", b"1574561388000 TYPE_GYROSCOPE 1 2 3\n"),
        ("nul_in_number", b"1574561388000\tTYPE_GYROSCOPE\t1\x00\t2\t3\n"),
    ],
)
def test_declined_files_go_to_the_vectorised_reader(case: str, extra: bytes) -> None:
    data = GOOD.encode() + extra
    assert _android._read_compiled(Path("log.txt"), data) is None, case
    if case in ("plus_sign", "bare_point"):  # Arrow reads these: the vectorised reader does
        assert _android._read_vectorised(Path("log.txt"), data, "error").gyroscope.n_samples == 2
    else:
        with pytest.raises(W2MError):
            _android._read_vectorised(Path("log.txt"), data, "error")


@needs_scanner
def test_no_imu_rows_is_declined() -> None:
    assert _android._read_compiled(Path("log.txt"), b"1\tTYPE_WAYPOINT\t1\t2\n") is None


# ---------------------------------------------------------------------------------------------- agreement


_LINES = GOOD.splitlines(keepends=True)
_NUMBERS = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.integers(-(10**25), 10**25).map(str),
    st.sampled_from(
        ["-0", "0.0", "007", "1.", ".5", "+1", "1e", "1E-400", "1e308", "nan", "inf", "4.9e-324"]
    ),
    st.from_regex(r"-?[0-9]{1,22}(\.[0-9]{1,22})?([eE][-+]?[0-9]{1,3})?", fullmatch=True),
)


@needs_scanner
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(
            st.integers(1574561333000, 1574561333100),
            st.sampled_from([*_NAMES[:8], "TYPE_WIFI", "TYPE_OTHER"]),
            st.lists(_NUMBERS, min_size=1, max_size=7),
        ),
        min_size=1,
        max_size=25,
    ),
    st.sampled_from(["\n", "\r\n"]),
)
def test_generated_logs_agree(rows: list[tuple[int, str, list[str]]], newline: str) -> None:
    text = newline.join("\t".join([str(t), name, *values]) for t, name, values in rows)
    _agree(text.encode())


@needs_scanner
@settings(max_examples=200, deadline=None)
@given(line_edits(len(_LINES), 80, [b"\t", b"\n", b"-", b"E", b".", b"#", b"\r", b"\x00"]))
def test_mutated_logs_agree(edits: list[tuple[int, int, str, bytes]]) -> None:
    _agree(b"".join(mutate_lines([ln.encode() for ln in _LINES], edits)))


@needs_scanner
def test_ilc_recordings_agree() -> None:
    files = sorted(ILC.rglob("*.txt.gz"))
    if not files:
        pytest.skip(f"the ILC site-1 recordings are missing ({ILC}); see ../shared/data/ilc-site1/README.md")
    outcomes = [_agree(gzip.decompress(f.read_bytes())) for f in files]
    assert outcomes == ["same"] * len(files)


@needs_scanner
def test_threads_read_the_same(tmp_path: Path) -> None:
    """The scanner runs without the GIL and the reader keeps per-thread buffers: eight reads at once,
    of two different files, each equal to its single-threaded reading."""
    from concurrent.futures import ThreadPoolExecutor

    big = GOOD + "".join(
        f"{1574561388000 + k}\tTYPE_ACCELEROMETER\t{k * 0.001:.4f}\t-{k * 0.002:.5f}\t9.81\t3\n"
        for k in range(20_000)
    )
    paths = [tmp_path / "a.txt", tmp_path / "b.txt"]
    paths[0].write_text(GOOD)
    paths[1].write_text(big)
    alone = [_android.read_android_log(p) for p in paths]
    with ThreadPoolExecutor(max_workers=4) as pool:
        logs = list(pool.map(_android.read_android_log, paths * 4))
    for k, log in enumerate(logs):
        _assert_same(log, alone[k % 2])
    assert alone[1].accelerometer.n_samples == 20_003
