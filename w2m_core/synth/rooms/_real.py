"""Footprint masks from real room polygons (for the ``real`` family)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

from w2m_core.grid import largest_component
from w2m_core.synth.rooms._masks import crop
from w2m_core.synth.rooms._params import BoolArray, RoomGenParams
from w2m_core.synth.rooms._shapes import dihedral


def footprint_to_mask(poly: Polygon, cell_size_m: float) -> BoolArray:
    """Rasterise a metric polygon on cells of its own bounding box (cell centres inside)."""
    minx, miny, maxx, maxy = poly.bounds
    w = max(1, round((maxx - minx) / cell_size_m))
    h = max(1, round((maxy - miny) / cell_size_m))
    xs = minx + (np.arange(w) + 0.5) * cell_size_m
    ys = miny + (np.arange(h) + 0.5) * cell_size_m
    xx, yy = np.meshgrid(xs, ys)
    return np.asarray(shapely.contains_xy(poly, xx, yy), dtype=bool)


def draw_real_mask(
    rng: np.random.Generator,
    footprints: Sequence[Polygon],
    params: RoomGenParams,
    cell_size_m: float,
    max_side_cells: int,
) -> BoolArray | None:
    """A drawn footprint's mask, cropped, turned and mirrored as ``params`` says; None to redraw."""
    poly = footprints[int(rng.integers(len(footprints)))]
    if not isinstance(poly, Polygon) or poly.is_empty:
        return None
    m = largest_component(footprint_to_mask(poly, cell_size_m))
    if not m.any():
        return None
    m = crop(m)
    k = int(rng.integers(4)) if params.real_random_rotation else 0
    flip = bool(rng.integers(2)) if params.real_random_mirror else False
    m = dihedral(m, k, flip)
    if max(m.shape) > max_side_cells:
        return None
    return m
