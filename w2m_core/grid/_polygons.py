"""Conversions between DFPG labels and shapely geometry (footprint, furniture, doors)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon, box
from shapely.geometry.base import BaseGeometry

from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid._dfpg import cell_centres_m, make_grid, wall_masks
from w2m_core.types import Cell, FloorPlanGrid, RigidTransform

FOUR_CONNECTED = ndimage.generate_binary_structure(2, 1)


def largest_component(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The largest 4-connected component of a mask (all False for an empty mask).

    Ties go to the component with the lowest label (first in row-major order).
    """
    labels, n = ndimage.label(np.asarray(mask, dtype=bool), structure=FOUR_CONNECTED)
    if n == 0:
        return np.zeros_like(mask, dtype=bool)
    sizes = np.bincount(labels.ravel())[1:]
    return np.asarray(labels == (int(np.argmax(sizes)) + 1))


def mask_to_polygons(mask: NDArray[np.bool_], cell_size_m: float = 0.25) -> MultiPolygon:
    """The exact union of the squares of the set cells, grid-frame metres.

    Parameters
    ----------
    mask : (n, n) bool.
    cell_size_m : side of a cell, metres.

    Returns
    -------
    MultiPolygon; empty for an empty mask. Parts that touch only at a corner are separate polygons.

    Examples
    --------
    >>> import numpy as np
    >>> mask_to_polygons(np.zeros((2, 2), bool)).is_empty
    True
    >>> mask_to_polygons(np.ones((2, 2), bool), 0.5).area
    1.0
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise InvalidInputError(f"mask has shape {m.shape}, expected (n, n)")
    if not m.any():
        return MultiPolygon()
    c = float(cell_size_m)
    padded = np.pad(m, ((0, 0), (1, 1))).astype(np.int8)
    d = np.diff(padded, axis=1)
    starts_i, starts_j = np.nonzero(d == 1)
    _, ends_j = np.nonzero(d == -1)
    boxes = shapely.box(starts_j * c, starts_i * c, ends_j * c, (starts_i + 1) * c)
    union = shapely.union_all(boxes)
    parts = sorted(_polygons_of(union), key=lambda p: (p.bounds[1], p.bounds[0]))
    return MultiPolygon(_clean_all(parts))


def _polygons_of(geom: BaseGeometry) -> list[Polygon]:
    if isinstance(geom, Polygon):
        return [geom]
    if isinstance(geom, MultiPolygon):
        return list(geom.geoms)
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon)]


def _clean_all(polys: list[Polygon]) -> list[Polygon]:
    """Drop collinear vertices and orient exteriors counter-clockwise (shapely's convention).

    Each GEOS step runs once on all the polygons; a polygon that would not stay one is kept as it is.
    """
    arr = np.asarray(polys, dtype=object)
    out = shapely.simplify(shapely.set_precision(arr, 1e-9), 0.0)
    ok = shapely.get_type_id(out) == shapely.GeometryType.POLYGON
    arr[ok] = shapely.orient_polygons(out[ok])
    done: list[Polygon] = arr.tolist()
    return done


def footprint_polygon(grid: FloorPlanGrid) -> Polygon:
    """The room footprint: the largest interior component with its holes filled, grid-frame metres.

    Raises
    ------
    EmptyGeometryError
        If the grid has no interior cell.
    """
    interior = largest_component(grid.interior)
    if not interior.any():
        raise EmptyGeometryError("the grid has no interior cell, so there is no footprint")
    filled = ndimage.binary_fill_holes(interior, structure=FOUR_CONNECTED)
    polys = mask_to_polygons(filled, grid.cell_size_m)
    return max(polys.geoms, key=lambda p: p.area)


def polygons_to_mask(geom: BaseGeometry, n_cells: int = 64, cell_size_m: float = 0.25) -> NDArray[np.bool_]:
    """Rasterise polygons: the cells whose centre lies inside ``geom`` (grid-frame metres).

    Returns
    -------
    (n, n) bool.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> int(polygons_to_mask(box(0, 0, 1, 0.5), 8, 0.25).sum())
    8
    """
    out = np.zeros((n_cells, n_cells), dtype=bool)
    if geom is None or geom.is_empty:
        return out
    # only the cells whose centres lie within the bounds can be inside
    x0, y0, x1, y1 = geom.bounds
    j0, i0 = (max(0, math.floor(v / cell_size_m - 0.5)) for v in (x0, y0))
    j1, i1 = (min(n_cells, math.ceil(v / cell_size_m + 0.5)) for v in (x1, y1))
    if j1 <= j0 or i1 <= i0:
        return out
    centres = cell_centres_m(n_cells, cell_size_m)[i0:i1, j0:j1]
    out[i0:i1, j0:j1] = shapely.contains_xy(geom, centres[..., 0], centres[..., 1])
    return out


def _runs(a: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """Maximal runs of True along the last axis: (row, start, stop) with stop exclusive."""
    pad = np.pad(np.asarray(a, dtype=np.int8), ((0, 0), (1, 1)))
    d = np.diff(pad, axis=1)
    rows, starts = np.nonzero(d == 1)
    _, stops = np.nonzero(d == -1)
    return rows, starts, stops


def door_segments(grid: FloorPlanGrid) -> list[LineString]:
    """One straight line per maximal straight run of door segments, grid-frame metres.

    Horizontal runs come first (by row, then column), then vertical runs (by column, then row).
    """
    c = grid.cell_size_m
    out: list[LineString] = []
    rows, starts, stops = _runs(grid.door_h)
    for i, j0, j1 in zip(rows, starts, stops, strict=True):
        out.append(LineString([(j0 * c, i * c), (j1 * c, i * c)]))
    cols, starts, stops = _runs(grid.door_v.T)
    for j, i0, i1 in zip(cols, starts, stops, strict=True):
        out.append(LineString([(j * c, i0 * c), (j * c, i1 * c)]))
    return out


def segment_lines(
    mask_h: NDArray[np.bool_], mask_v: NDArray[np.bool_], cell_size_m: float = 0.25
) -> list[LineString]:
    """Every set unit segment as its own 2-point line, grid-frame metres (horizontal first)."""
    c = cell_size_m
    hi, hj = np.nonzero(mask_h)
    vi, vj = np.nonzero(mask_v)
    lines = [LineString([(j * c, i * c), ((j + 1) * c, i * c)]) for i, j in zip(hi, hj, strict=True)]
    lines += [LineString([(j * c, i * c), (j * c, (i + 1) * c)]) for i, j in zip(vi, vj, strict=True)]
    return lines


def lines_to_door_masks(
    lines: Sequence[LineString], n_cells: int = 64, cell_size_m: float = 0.25, tol_m: float = 0.05
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """The grid segments lying on the given door lines.

    A horizontal (vertical) grid segment is taken when its midpoint is within ``tol_m`` of a line
    that is more horizontal (vertical) than not.

    Returns
    -------
    door_h : (n+1, n) bool.   door_v : (n, n+1) bool.
    """
    n, c = n_cells, cell_size_m
    door_h = np.zeros((n + 1, n), dtype=bool)
    door_v = np.zeros((n, n + 1), dtype=bool)
    if not lines:
        return door_h, door_v
    ii, jj = np.meshgrid(np.arange(n + 1), np.arange(n), indexing="ij")
    mid_h = shapely.points((jj + 0.5) * c, ii * c)
    ii, jj = np.meshgrid(np.arange(n), np.arange(n + 1), indexing="ij")
    mid_v = shapely.points(jj * c, (ii + 0.5) * c)
    for line in lines:
        if line.is_empty:
            continue
        (x0, y0), (x1, y1) = line.coords[0], line.coords[-1]
        if abs(x1 - x0) >= abs(y1 - y0):
            door_h |= shapely.distance(mid_h, line) <= tol_m
        else:
            door_v |= shapely.distance(mid_v, line) <= tol_m
    return door_h, door_v


def bounds_of_mask(mask: NDArray[np.bool_], cell_size_m: float = 0.25) -> Polygon:
    """Axis-aligned bounding box of the set cells, grid-frame metres (empty polygon if none)."""
    ii, jj = np.nonzero(mask)
    if ii.size == 0:
        return Polygon()
    c = cell_size_m
    return box(jj.min() * c, ii.min() * c, (jj.max() + 1) * c, (ii.max() + 1) * c)


def features_to_grid(
    footprint: BaseGeometry,
    doors: Sequence[LineString],
    furniture: BaseGeometry,
    transform: RigidTransform,
    n_cells: int = 64,
    cell_size_m: float = 0.25,
    door_tol_m: float = 0.15,
) -> FloorPlanGrid:
    """Rasterise walk-frame plan geometry onto a grid reached through ``transform``.

    Cells are set by centre containment; a door takes the wall segments whose midpoints lie within
    ``door_tol_m`` of it (a tolerance, since a rotated door need not lie on grid lines).
    """
    fwd = transform.shapely_coefficients()
    fp = polygons_to_mask(affinity.affine_transform(footprint, fwd), n_cells, cell_size_m)
    furn = polygons_to_mask(affinity.affine_transform(furniture, fwd), n_cells, cell_size_m) & fp
    cells = np.where(furn, Cell.FURN, np.where(fp, Cell.IN, Cell.OUT)).astype(np.uint8)
    wall_h, wall_v = wall_masks(fp)
    door_h, door_v = lines_to_door_masks(
        [affinity.affine_transform(d, fwd) for d in doors], n_cells, cell_size_m, door_tol_m
    )
    return make_grid(cells, door_h & wall_h, door_v & wall_v, cell_size_m)
