"""Reading IMU tables from Parquet: the schema's names and metadata, then the known columns."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from w2m_core.errors import RecordingError
from w2m_core.recordings._file_io import _check_file
from w2m_core.recordings._imu_finish import _finish, _to_float
from w2m_core.recordings._imu_header import _header_fields
from w2m_core.recordings._imu_schema import _EXPECTED, IMU_REQUIRED_COLUMNS, ImuTableReport, _check_columns
from w2m_core.types import ImuLog


def _parquet_names(path: Path) -> tuple[list[str], dict[bytes, bytes]]:
    """The column names and the key-value metadata of a Parquet file's schema."""
    _check_file(path, "IMU table", "an")
    if path.stat().st_size == 0:
        raise RecordingError(f"{path}: the file is empty; expected a Parquet table with {_EXPECTED}")
    try:
        schema = pq.read_schema(path)
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise RecordingError(f"{path}: not a readable Parquet file ({exc})") from exc
    return list(schema.names), dict(schema.metadata or {})


def _read_parquet(path: Path) -> tuple[ImuLog, ImuTableReport]:
    """The log and report of a Parquet IMU table."""
    names, metadata = _parquet_names(path)
    groups, extra = _check_columns(path, names, "")
    wanted = [*IMU_REQUIRED_COLUMNS, *(c for g in groups for c in g.columns)]
    try:
        table = pq.read_table(path, columns=wanted)
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise RecordingError(f"{path}: cannot read the IMU columns ({exc})") from exc

    def where(row: int) -> str:
        return f" row {row + 1}"

    optional = {c for g in groups for c in g.columns}
    columns = {c: _to_float(path, table.column(c), c, where, c in optional) for c in wanted}
    pairs = []
    for k, v in metadata.items():
        key = k.decode("utf-8", errors="replace")
        if key.startswith("ARROW:") or key == "pandas":
            continue
        pairs.append((key, v.decode("utf-8", errors="replace"), f" metadata {key!r}"))
    meta = _header_fields(path, pairs)
    n = int(table.num_rows)
    return _finish(path, columns, groups, where, meta, n, 0, 0, extra, "parquet")
