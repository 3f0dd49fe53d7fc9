"""The columns of a walk file, the report of a read, and the check of a header's columns."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from w2m_core.errors import RecordingError
from w2m_core.geo import GeoAnchor
from w2m_core.recordings._columns import _check_named_once

WALK_COLUMNS: tuple[str, str, str] = ("t_s", "x_m", "y_m")
"""The required columns of a walk file, in the order writers use."""
GEO_WALK_COLUMNS: tuple[str, str, str] = ("t_s", "lon_deg", "lat_deg")
"""The columns of a georeferenced walk file (WGS84 degrees instead of local metres)."""


@dataclass(frozen=True, slots=True)
class WalkReadReport:
    """What a walk reader found in a file.

    Attributes
    ----------
    path : the file read.
    n_rows : data rows in the file.
    n_samples : samples in the returned walk (``n_rows - n_duplicates_merged``).
    n_duplicates_merged : rows dropped because they shared their timestamp with the row before;
        each group of equal timestamps became one sample at the group's mean position.
    extra_columns : columns other than the three read, in file order; they were ignored.
    anchor : for a file of ``lon_deg, lat_deg``, the WGS84 position of the walk frame's origin (its
        first sample); the frame has x east and y north. ``None`` for local metres.
    """

    path: Path
    n_rows: int
    n_samples: int
    n_duplicates_merged: int
    extra_columns: tuple[str, ...]
    anchor: GeoAnchor | None = None


def _check_columns(path: Path, names: list[str], where: str) -> tuple[tuple[str, str, str], tuple[str, ...]]:
    """The three columns to read (local metres, else lon/lat) and the extra columns.

    Raises
    ------
    RecordingError
        A required column is missing or appears twice.
    """
    columns = WALK_COLUMNS
    if not {"x_m", "y_m"} <= set(names) and {"lon_deg", "lat_deg"} <= set(names):
        columns = GEO_WALK_COLUMNS
    missing = [c for c in columns if c not in names]
    if missing:
        raise RecordingError(
            f"{path}{where}: missing column(s) {', '.join(missing)}; the header must name "
            f"t_s,x_m,y_m (or t_s,lon_deg,lat_deg for a georeferenced walk; found: {','.join(names) or 'nothing'})"
        )
    _check_named_once(path, names, columns, where)
    return columns, tuple(n for n in names if n not in columns)
