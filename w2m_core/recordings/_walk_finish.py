"""Parsed walk-file columns to a :class:`~w2m_core.types.Walk`: the contract's checks, merged duplicates.

Both walk readers (CSV, Parquet) end here: values are finite, a walk has two samples or more, time
never goes backwards, and samples that share a timestamp become one at their mean position.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa

from w2m_core.errors import RecordingError
from w2m_core.recordings._columns import _column_to_float, _time_steps
from w2m_core.recordings._walk_geo import _lonlat_to_walk_frame
from w2m_core.recordings._walk_schema import GEO_WALK_COLUMNS, WalkReadReport
from w2m_core.types import Walk


def _finish(
    path: Path,
    table: pa.Table,
    columns: tuple[str, str, str],
    extra: tuple[str, ...],
    where: Callable[[int], str],
    return_report: bool,
) -> Walk | tuple[Walk, WalkReadReport]:
    """The walk (and its report, when ``return_report``) of the ``columns`` of a parsed ``table``."""
    t, x, y = (_column_to_float(path, table.column(c), c, where) for c in columns)
    n_rows = int(t.shape[0])
    for name, a in zip(columns, (t, x, y), strict=True):
        bad = ~np.isfinite(a)
        if bad.any():
            k = int(np.argmax(bad))
            raise RecordingError(f"{path}{where(k)}: {name} is {a[k]}; drop or interpolate that sample")
    anchor = None
    if columns == GEO_WALK_COLUMNS:
        x, y, anchor = _lonlat_to_walk_frame(path, x, y, where)
    if n_rows < 2:
        raise RecordingError(f"{path}: {n_rows} sample(s); a walk needs at least two")
    dt = _time_steps(path, t, where, 3, "sort the file or split the walk")
    xy = np.stack([x, y], axis=1)
    starts = np.flatnonzero(np.r_[True, dt > 0])
    n_dup = n_rows - int(starts.shape[0])
    if n_dup:
        counts = np.diff(np.r_[starts, n_rows]).astype(np.float64)
        xy = np.add.reduceat(xy, starts, axis=0) / counts[:, None]
        t = t[starts]
    if t.shape[0] < 2:
        raise RecordingError(
            f"{path}: all {n_rows} rows share one timestamp ({t[0]:.3f}); a walk needs at least two "
            "distinct times"
        )
    walk = Walk(t, xy)
    if not return_report:
        return walk
    return walk, WalkReadReport(path, n_rows, walk.n_samples, n_dup, extra, anchor)
