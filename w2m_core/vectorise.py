"""Grid to plan: vectorising a labelled floor-plan grid and scoring each feature's confidence.

The grid (paper Sec. 3.1) is turned into shapely geometry in the frame of the room's first walk: the
footprint polygon, one straight segment per door, furniture polygons clipped to the footprint; each
feature gets a confidence in [0, 1].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from w2m_core.grid import FOUR_CONNECTED, door_segments, footprint_polygon, mask_to_polygons, polygons_to_mask
from w2m_core.types import CellConfidence, FloorPlanGrid, Plan, RigidTransform, RoomRegistration, Walk

__all__ = ["evidence_confidences", "grid_to_plan", "probability_confidences"]


def evidence_confidences(
    grid: FloorPlanGrid,
    idm: NDArray[np.float32],
    doors: list[LineString] | None = None,
    furniture: MultiPolygon | None = None,
) -> tuple[float, tuple[float, ...], tuple[float, ...]]:
    """Feature confidences from walk evidence, for methods without probabilities.

    - footprint: the fraction of free interior cells the walk came within the cut-off of;
    - door: the mean inverse-distance value of the interior cells just inside the door;
    - furniture region: the fraction of the free cells bordering it (4-neighbourhood) that the walk
      came within the cut-off of, i.e. how well the walk encloses it.

    ``doors`` and ``furniture``: the grid's :func:`door_segments` and the
    :func:`mask_to_polygons` of its furniture mask, when already made.

    Returns
    -------
    footprint confidence, door confidences (in :func:`door_segments` order), furniture confidences
    (in :func:`mask_to_polygons` order of the furniture mask).
    """
    seen = idm > 0
    free = grid.free
    fp = float(seen[free].mean()) if free.any() else 0.0
    c = grid.cell_size_m
    door_confs = []
    for line in door_segments(grid) if doors is None else doors:
        (x0, y0), (x1, y1) = line.coords
        inside = _cells_beside(grid, x0, y0, x1, y1, c)
        door_confs.append(float(idm[inside[:, 0], inside[:, 1]].mean()) if inside.size else 0.0)
    furn_confs = []
    furn = mask_to_polygons(grid.furniture, c) if furniture is None else furniture
    for poly in furn.geoms:
        m = polygons_to_mask(poly, grid.n_cells, c)
        ring = ndimage.binary_dilation(m, FOUR_CONNECTED) & ~m & free
        furn_confs.append(float(seen[ring].mean()) if ring.any() else 0.0)
    return fp, tuple(door_confs), tuple(furn_confs)


def _cells_beside(
    grid: FloorPlanGrid, x0: float, y0: float, x1: float, y1: float, c: float
) -> NDArray[np.intp]:
    """Interior cells adjacent to a straight door line."""
    n = grid.n_cells
    if abs(y1 - y0) < abs(x1 - x0):
        i = round(y0 / c)
        js = np.arange(round(min(x0, x1) / c), round(max(x0, x1) / c))
        cand = np.r_[np.c_[np.full_like(js, i - 1), js], np.c_[np.full_like(js, i), js]]
    else:
        j = round(x0 / c)
        is_ = np.arange(round(min(y0, y1) / c), round(max(y0, y1) / c))
        cand = np.r_[np.c_[is_, np.full_like(is_, j - 1)], np.c_[is_, np.full_like(is_, j)]]
    ok = (cand >= 0).all(axis=1) & (cand < n).all(axis=1)
    cand = cand[ok]
    inside: NDArray[np.intp] = cand[grid.interior[cand[:, 0], cand[:, 1]]]
    return inside


def probability_confidences(
    grid: FloorPlanGrid,
    conf: CellConfidence,
    doors: list[LineString] | None = None,
    furniture: MultiPolygon | None = None,
) -> tuple[float, tuple[float, ...], tuple[float, ...]]:
    """Feature confidences as mean probabilities over the feature's cells or segments.

    ``doors`` and ``furniture`` as in :func:`evidence_confidences`.
    """
    interior = grid.interior
    fp = float(conf.interior_prob[interior].mean()) if interior.any() else 0.0
    c = grid.cell_size_m
    door_confs = []
    for line in door_segments(grid) if doors is None else doors:
        (x0, y0), (x1, y1) = line.coords
        if abs(y1 - y0) < abs(x1 - x0):
            i = round(y0 / c)
            j0, j1 = sorted((round(x0 / c), round(x1 / c)))
            door_confs.append(float(conf.door_prob_h[i, j0:j1].mean()))
        else:
            j = round(x0 / c)
            i0, i1 = sorted((round(y0 / c), round(y1 / c)))
            door_confs.append(float(conf.door_prob_v[i0:i1, j].mean()))
    furn = mask_to_polygons(grid.furniture, c) if furniture is None else furniture
    furn_confs = [float(conf.furniture_prob[polygons_to_mask(p, grid.n_cells, c)].mean()) for p in furn.geoms]
    return fp, tuple(door_confs), tuple(furn_confs)


def _affine_all(
    geoms: Sequence[BaseGeometry], m: tuple[float, float, float, float, float, float]
) -> NDArray[np.object_]:
    """``shapely.affinity.affine_transform(g, m)`` of each 2-D geometry, in one pass over them all."""
    a, b, d, e, xoff, yoff = m

    def coords(xy: NDArray[np.float64]) -> NDArray[np.float64]:
        x, y = xy.T
        return np.stack([a * x + b * y + xoff, d * x + e * y + yoff]).T

    out: NDArray[np.object_] = shapely.transform(np.asarray(list(geoms), dtype=object), coords)
    return out


def grid_to_plan(
    grid: FloorPlanGrid,
    transform: RigidTransform,
    idm: NDArray[np.float32],
    model_version: str,
    confidence: CellConfidence | None = None,
    n_walks: int = 1,
    walks_grid: tuple[Walk, ...] = (),
    registration: RoomRegistration | None = None,
) -> Plan:
    """Vectorise a labelled grid into a :class:`~w2m_core.types.Plan` in the walk's frame.

    The footprint is the largest interior component (holes filled); furniture is clipped to it;
    doors are the straight runs of door segments (paper Sec. 3.1). Feature confidences are the mean
    probabilities over each feature (:func:`probability_confidences`) or, for a method without
    probabilities, read from the walk evidence (:func:`evidence_confidences`).

    Parameters
    ----------
    grid : the labelled grid, grid frame.
    transform : the walk frame to the grid frame; the plan goes back through it.
    idm : (n, n) float32, the inverse-distance map the plan was made from.
    model_version : the method and weights that made it.
    confidence : per-cell probabilities on ``grid``, when the method gives them.
    n_walks, walks_grid, registration : the walks that went in (see :class:`~w2m_core.types.Plan`).
    """
    door_lines = door_segments(grid)
    furn_grid = mask_to_polygons(grid.furniture, grid.cell_size_m)
    if confidence is None:
        fp_conf, door_conf, furn_conf = evidence_confidences(grid, idm, door_lines, furn_grid)
    else:
        fp_conf, door_conf, furn_conf = probability_confidences(grid, confidence, door_lines, furn_grid)
    back = transform.shapely_inverse_coefficients()
    footprint = affinity.affine_transform(footprint_polygon(grid), back)
    doors = tuple(_affine_all(door_lines, back).tolist())
    furn_polys: list[Polygon] = []
    confs: list[float] = []
    if furn_grid.geoms:
        clipped_all = shapely.intersection(_affine_all(list(furn_grid.geoms), back), footprint)
        parts: list[Polygon] = []
        for clipped, cf in zip(clipped_all.tolist(), furn_conf, strict=True):
            for part in getattr(clipped, "geoms", [clipped]):
                if isinstance(part, Polygon) and part.area > 1e-9:
                    parts.append(part)
                    confs.append(cf)
        furn_polys = shapely.set_precision(np.asarray(parts, dtype=object), 1e-6).tolist()
    door_list: list[LineString] = list(doors)
    return Plan(
        footprint=footprint,
        doors=tuple(door_list),
        furniture=MultiPolygon(furn_polys),
        footprint_confidence=float(np.clip(fp_conf, 0, 1)),
        door_confidences=tuple(float(np.clip(x, 0, 1)) for x in door_conf),
        furniture_confidences=tuple(float(np.clip(x, 0, 1)) for x in confs),
        grid=grid,
        transform=transform,
        model_version=model_version,
        n_walks=n_walks,
        confidence=confidence,
        walks_grid=walks_grid,
        registration=registration,
    )
