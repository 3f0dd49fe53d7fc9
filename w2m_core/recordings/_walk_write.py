"""Writing walks as CSV (plain or gzipped) and Parquet files, each written atomically."""

from __future__ import annotations

import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from w2m_core.recordings._file_io import _write_atomically, _write_csv
from w2m_core.recordings._walk_schema import WALK_COLUMNS
from w2m_core.types import Walk

PathLike = str | os.PathLike[str]


def _walk_table(walk: Walk) -> pa.Table:
    """The float64 columns ``t_s, x_m, y_m`` of a walk."""
    # ``+ 0.0`` turns -0.0 into 0.0 so files do not show "-0".
    return pa.table(
        {
            "t_s": pa.array(walk.t_s + 0.0, pa.float64()),
            "x_m": pa.array(walk.xy_m[:, 0] + 0.0, pa.float64()),
            "y_m": pa.array(walk.xy_m[:, 1] + 0.0, pa.float64()),
        }
    )


def write_walk_csv(walk: Walk, path: PathLike) -> Path:
    """Write a walk CSV with header ``t_s,x_m,y_m`` (gzipped when the name ends in ``.gz``).

    Numbers are written with the shortest representation that reads back to the same float64, so a
    write/read round trip is exact. The file is written to a temporary name and renamed into place.

    Parameters
    ----------
    walk : the walk; ``t_s`` (n,) seconds, ``xy_m`` (n, 2) metres.
    path : the file to write; its folder must exist.

    Returns
    -------
    The path written.
    """
    p = Path(path)
    table = _walk_table(walk)
    gz = p.name.lower().endswith(".gz")
    header = (",".join(WALK_COLUMNS) + "\n").encode()
    return _write_atomically(p, lambda tmp: _write_csv(tmp, table, header, gz))


def write_walk_parquet(walk: Walk, path: PathLike) -> Path:
    """Write a walk as a Parquet table with float64 columns ``t_s, x_m, y_m``, atomically.

    Parameters
    ----------
    walk : the walk; ``t_s`` (n,) seconds, ``xy_m`` (n, 2) metres.
    path : the file to write (any suffix); its folder must exist.

    Returns
    -------
    ``path``, written.
    """
    p = Path(path)
    table = _walk_table(walk)
    return _write_atomically(p, lambda tmp: pq.write_table(table, tmp))
