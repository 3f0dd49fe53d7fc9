"""Real room footprints from the shop polygons of the Indoor Location Competition 2.0 sample maps.

Each ``<floor>/geojson_map.json`` holds the floor outline (the first feature, skipped) and the
shop / unit polygons in WGS84 lon/lat. Every polygon is projected to metres with a local transverse
Mercator projection centred on it, turned to its own axes (the length-weighted dominant edge
orientation modulo 90 degrees), kept when it is rectilinear (every edge longer than a few
centimetres within ``max_edge_angle_deg`` of an axis), snapped to the grid's cells and kept when it
is a valid room (one piece, sides >= ``min_side_m``, a wall long enough for a door, fitting the grid
with its margin). Doors and furniture are added later by :func:`w2m_core.synth.rooms.generate_room`
with ``family="real"``.

Nothing is cached on disk; loading the five floors of the sample takes a fraction of a second.

References
----------
Indoor Location Competition 2.0 sample data, github.com/location-competition/indoor-location-competition-20
(MIT licence).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyproj
import shapely
from numpy.typing import NDArray
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon, shape

from w2m_core.errors import DataNotFoundError, InvalidInputError
from w2m_core.grid import largest_component, mask_to_polygons
from w2m_core.params import GridParams
from w2m_core.synth.rooms import RoomGenParams, room_mask_is_valid
from w2m_core.synth.rooms._doors import longest_wall_cells
from w2m_core.synth.rooms._masks import crop
from w2m_core.synth.rooms._real import footprint_to_mask

__all__ = [
    "DEFAULT_ILC_ROOT",
    "is_rectilinear",
    "load_ilc_footprints",
    "lonlat_polygon_to_local_m",
    "rotate_to_own_axes",
    "snap_footprint_to_cells",
]

DEFAULT_ILC_ROOT = Path(__file__).resolve().parents[3] / "shared" / "data" / "ilc-site1"
"""The sample's folder, resolved relative to the repository (``<repo>/../shared/data/ilc-site1``)."""


def _local_transformer(lon0_deg: float, lat0_deg: float) -> pyproj.Transformer:
    """WGS84 lon/lat (degrees) to a transverse Mercator plane centred on (lon0, lat0), metres."""
    return pyproj.Transformer.from_pipeline(
        "+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad "
        f"+step +proj=tmerc +lat_0={lat0_deg!r} +lon_0={lon0_deg!r} +k_0=1 +x_0=0 +y_0=0 +ellps=WGS84"
    )


def lonlat_polygon_to_local_m(poly_lonlat: Polygon) -> Polygon:
    """Project a WGS84 lon/lat polygon to metres in a local frame centred on it.

    The projection is a transverse Mercator (scale 1) whose origin is the polygon's centroid in
    lon/lat, so x points east and y north and distortion is negligible at room scale (below 1e-9
    relative within a few hundred metres).

    Parameters
    ----------
    poly_lonlat : polygon with (longitude, latitude) coordinates in degrees (holes kept).

    Returns
    -------
    Polygon in metres, its centroid near (0, 0).

    Raises
    ------
    InvalidInputError
        If the polygon is empty or its coordinates are not longitudes / latitudes.
    """
    if not isinstance(poly_lonlat, Polygon) or poly_lonlat.is_empty:
        raise InvalidInputError("expected a non-empty shapely Polygon of (lon, lat) degrees")
    minx, miny, maxx, maxy = poly_lonlat.bounds
    if not (-180.0 <= minx <= maxx <= 180.0 and -90.0 <= miny <= maxy <= 90.0):
        raise InvalidInputError(
            f"polygon bounds {poly_lonlat.bounds} are not lon/lat degrees; pass WGS84 (longitude, latitude)"
        )
    c = poly_lonlat.centroid
    tr = _local_transformer(float(c.x), float(c.y))

    def project(ring: NDArray[np.float64]) -> NDArray[np.float64]:
        x, y = tr.transform(ring[:, 0], ring[:, 1])
        return np.column_stack([x, y])

    shell = project(np.asarray(poly_lonlat.exterior.coords, dtype=np.float64)[:, :2])
    holes = [project(np.asarray(r.coords, dtype=np.float64)[:, :2]) for r in poly_lonlat.interiors]
    return Polygon(shell, holes)


def _edges(poly: Polygon) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lengths (metres) and directions (radians) of every exterior and hole edge."""
    vecs = []
    for ring in (poly.exterior, *poly.interiors):
        xy = np.asarray(ring.coords, dtype=np.float64)[:, :2]
        vecs.append(np.diff(xy, axis=0))
    v = np.concatenate(vecs) if vecs else np.zeros((0, 2))
    return np.hypot(v[:, 0], v[:, 1]), np.arctan2(v[:, 1], v[:, 0])


def _dominant_angle_rad(poly: Polygon) -> float:
    """Length-weighted mean edge direction modulo 90 degrees, in [-pi/4, pi/4)."""
    length, theta = _edges(poly)
    s, c = float(np.sum(length * np.sin(4 * theta))), float(np.sum(length * np.cos(4 * theta)))
    if s == 0.0 and c == 0.0:
        return 0.0
    a = math.atan2(s, c) / 4.0
    return a if a < math.pi / 4 else a - math.pi / 2


def rotate_to_own_axes(poly_m: Polygon) -> tuple[Polygon, float]:
    """Turn a metric polygon so that its dominant edge orientation is axis-aligned.

    The dominant orientation is the length-weighted circular mean of the edge directions modulo
    90 degrees (directions multiplied by 4 on the unit circle), so a rectangle at any angle comes
    out with horizontal and vertical edges.

    Parameters
    ----------
    poly_m : polygon, metres.

    Returns
    -------
    rotated : the polygon turned about its centroid.
    rotation_rad : the counter-clockwise rotation applied, radians, in (-pi/4, pi/4].
    """
    if not isinstance(poly_m, Polygon) or poly_m.is_empty:
        raise InvalidInputError("expected a non-empty shapely Polygon in metres")
    rot = -_dominant_angle_rad(poly_m)
    return affinity.rotate(poly_m, rot, origin="centroid", use_radians=True), rot


def is_rectilinear(poly: Polygon, max_edge_angle_deg: float, *, tiny_edge_m: float = 0.2) -> bool:
    """Whether every edge of a polygon is within ``max_edge_angle_deg`` of the x or y axis.

    Edges shorter than ``tiny_edge_m`` (chamfers, digitising noise; below one 0.25 m cell) are
    ignored, and so are consecutive collinear vertices.

    Parameters
    ----------
    poly : polygon in metres, already turned to its own axes (:func:`rotate_to_own_axes`).
    max_edge_angle_deg : largest allowed deviation from an axis, degrees.
    tiny_edge_m : edges shorter than this are not checked, metres.

    Examples
    --------
    >>> from shapely.geometry import Polygon, box
    >>> is_rectilinear(box(0, 0, 4, 3), 3.0), is_rectilinear(Polygon([(0, 0), (4, 0), (0, 3)]), 3.0)
    (True, False)
    """
    if not 0 <= max_edge_angle_deg < 45:
        raise InvalidInputError(f"max_edge_angle_deg={max_edge_angle_deg}; use a value in [0, 45)")
    if poly.is_empty:
        return False
    length, theta = _edges(poly)
    keep = length >= tiny_edge_m
    if not keep.any():
        return False
    quarter = math.pi / 2
    dev = np.abs((theta[keep] + quarter / 2) % quarter - quarter / 2)
    return bool(np.all(np.degrees(dev) <= max_edge_angle_deg))


def snap_footprint_to_cells(poly_m: Polygon, cell_size_m: float = 0.25) -> NDArray[np.bool_]:
    """Rasterise an axis-aligned metric polygon on cells of its own bounding box.

    The cell grid starts at the polygon's lower-left bounding-box corner; a cell is inside when
    its centre is, so every edge moves to the nearest grid line.

    Returns
    -------
    (h, w) bool, rows along y, the largest 4-connected component only, cropped to its bounding box.
    """
    m = largest_component(footprint_to_mask(poly_m, cell_size_m))
    if not m.any():
        return m
    return crop(m)


def _canonical_key(mask: NDArray[np.bool_]) -> bytes:
    """The same bytes for a mask and its 8 rotations / mirrors."""
    keys = []
    for flip in (False, True):
        m = mask[:, ::-1] if flip else mask
        for k in range(4):
            r = np.rot90(m, k)
            keys.append(bytes(f"{r.shape[0]}x{r.shape[1]}:", "ascii") + np.packbits(r).tobytes())
    return min(keys)


def _lonlat_polygons(path: Path) -> list[Polygon]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        features = data["features"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidInputError(f"{path}: not a GeoJSON FeatureCollection ({exc})") from exc
    out: list[Polygon] = []
    for feature in features[1:]:  # the first feature is the floor outline
        geom_json = feature.get("geometry") if isinstance(feature, dict) else None
        if not geom_json:
            continue
        try:
            geom = shape(geom_json)
        except (ValueError, TypeError, AttributeError, shapely.errors.GEOSException):
            continue
        if isinstance(geom, Polygon):
            out.append(geom)
        elif isinstance(geom, MultiPolygon):
            out.extend(geom.geoms)
    return [p for p in out if not p.is_empty and p.is_valid]


def load_ilc_footprints(
    root: Path = DEFAULT_ILC_ROOT,
    grid: GridParams = GridParams(),
    max_edge_angle_deg: float = 3.0,
    *,
    params: RoomGenParams = RoomGenParams(),
    min_area_m2: float = 2.0,
    deduplicate: bool = True,
) -> list[Polygon]:
    """Rectilinear room footprints from the ILC sample maps, snapped to the grid, in metres.

    Parameters
    ----------
    root : folder with one ``<floor>/geojson_map.json`` per floor (default: the shared sample).
    grid : the grid the rooms must fit (cell size, cells per side, margin).
    max_edge_angle_deg : rectilinearity tolerance after turning each polygon to its own axes, degrees.
    params : generator parameters: ``min_side_m``, ``margin_cells`` and the door width and corner
        gap (a footprint needs one wall long enough for a door).
    min_area_m2 : smallest kept floor area, m2.
    deduplicate : keep one footprint of those that are the same cell mask up to rotation and mirror
        (the basement's parking bays are hundreds of identical rectangles).

    Returns
    -------
    list of Polygon, metres, axis-aligned, vertices on multiples of ``grid.cell_size_m``, lower-left
    bounding-box corner at (0, 0); in file order (floors sorted by name).

    Raises
    ------
    InvalidInputError
        If ``root`` holds no ``*/geojson_map.json`` or a file is not GeoJSON.
    """
    root = Path(root)
    files = sorted(root.glob("*/geojson_map.json"))
    if not files:
        raise DataNotFoundError(
            f"no <floor>/geojson_map.json under {root}; pass root= the ILC sample folder (e.g. shared/data/ilc-site1)"
        )
    c = grid.cell_size_m
    margin = max(grid.margin_cells, params.margin_cells)
    max_side = grid.n_cells - 2 * margin
    min_side = max(1, math.ceil(params.min_side_m / c - 1e-9))
    door_need = math.ceil(params.door_width_range_m[0] / c - 1e-9) + 2 * round(params.door_corner_gap_m / c)
    min_cells = min_area_m2 / (c * c)
    seen: set[bytes] = set()
    out: list[Polygon] = []
    for path in files:
        for poly_ll in _lonlat_polygons(path):
            poly_m, _ = rotate_to_own_axes(lonlat_polygon_to_local_m(Polygon(poly_ll.exterior)))
            if not is_rectilinear(poly_m, max_edge_angle_deg):
                continue
            minx, miny, maxx, maxy = poly_m.bounds
            if max(maxx - minx, maxy - miny) > (max_side + 1) * c:
                continue
            mask = snap_footprint_to_cells(poly_m, c)
            if max(mask.shape) > max_side or mask.sum() < min_cells:
                continue
            if deduplicate:
                # Identical masks share the verdict below, so the first one decides for all.
                key = _canonical_key(mask)
                if key in seen:
                    continue
                seen.add(key)
            if not room_mask_is_valid(mask, min_side) or longest_wall_cells(mask) < door_need:
                continue
            polys = mask_to_polygons(mask, c)
            if len(polys.geoms) != 1:
                continue
            out.append(polys.geoms[0])
    return out
