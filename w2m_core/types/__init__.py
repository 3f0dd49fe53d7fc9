"""Typed, validated containers shared by every stage.

Conventions
-----------
*Grid frame.* A floor-plan grid of ``n x n`` cells of side ``c`` metres covers ``[0, n c] x [0, n c]``
with x to the right and y up. Cell ``(i, j)`` (row ``i``, column ``j``) covers
``x in [j c, (j+1) c]``, ``y in [i c, (i+1) c]``. Horizontal segment ``h[i, j]`` (array shape
``(n+1, n)``) lies on ``y = i c`` from ``x = j c`` to ``(j+1) c``, between cells ``(i-1, j)`` below and
``(i, j)`` above. Vertical segment ``v[i, j]`` (shape ``(n, n+1)``) lies on ``x = j c`` from
``y = i c`` to ``(i+1) c``, between cells ``(i, j-1)`` on the left and ``(i, j)`` on the right.

*Walk frame.* The frame a walk was recorded in (metres, any origin, any rotation). A
:class:`RigidTransform` maps walk-frame points into the grid frame and back.
"""

from __future__ import annotations

from w2m_core.types._arrays import readonly_array
from w2m_core.types._frame import FramedWalk, WalkFrame, framed
from w2m_core.types._geo import GeoAnchor, check_lonlat
from w2m_core.types._grid import Cell, CellConfidence, FloorPlanGrid, Seg
from w2m_core.types._imu import AndroidLogReport, ImuLog, SensorSeries, Waypoints
from w2m_core.types._method import Method, MethodResult, Orient, PreparedRoom, method_orient
from w2m_core.types._plan import Plan
from w2m_core.types._registration import RoomRegistration
from w2m_core.types._transform import RigidTransform
from w2m_core.types._walk import Walk

__all__ = [
    "AndroidLogReport",
    "Cell",
    "CellConfidence",
    "FloorPlanGrid",
    "FramedWalk",
    "GeoAnchor",
    "ImuLog",
    "Method",
    "MethodResult",
    "Orient",
    "Plan",
    "PreparedRoom",
    "RigidTransform",
    "RoomRegistration",
    "Seg",
    "SensorSeries",
    "Walk",
    "WalkFrame",
    "Waypoints",
    "check_lonlat",
    "framed",
    "method_orient",
    "readonly_array",
]
