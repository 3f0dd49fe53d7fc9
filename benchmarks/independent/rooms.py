"""Manhattan room footprints: unions of one to three axis-aligned rectangles.

Shape rules (this generator's own):

* the family (number of rectangles) is drawn first, 1 : 2 : 3 with probabilities 0.40 : 0.35 : 0.25;
* a target area is drawn from a triangular law on [7, 41] m^2 with mode 29 m^2 (median ~26.8 m^2);
* the main rectangle gets most of that area (all of it for a plain rectangle), aspect ratio 1-2.2;
* every further rectangle is glued on the *outside* of a wall run of the current union, either flush
  with one end of that run (an L step) or at least 1.5 m away from both ends (a T / U / bump), and it
  never spans the whole run (that would just make a bigger rectangle);
* coordinates are snapped to 5 cm; a shape is kept only when, after merging collinear vertices,
  every wall run is 1.5-10 m, the area is 7-41 m^2, it has no hole and it fits in 14 x 14 m.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Polygon, box
from shapely.geometry.polygon import orient

FAMILY_SIZES: tuple[int, ...] = (1, 2, 3)
FAMILY_PROBS: tuple[float, ...] = (0.40, 0.35, 0.25)
MIN_SIDE_M = 1.5
MAX_SIDE_M = 10.0
MIN_AREA_M2 = 7.0
MAX_AREA_M2 = 41.0
MAX_EXTENT_M = 14.0
SNAP_M = 0.05


def _snap_m(value_m: float) -> float:
    """Round a length to the 5 cm construction grid."""
    return float(np.round(value_m / SNAP_M) * SNAP_M)


def ring_vertices(poly: Polygon) -> np.ndarray:
    """Counter-clockwise exterior vertices without repeats or collinear points.

    Parameters
    ----------
    poly : Polygon
        An axis-aligned (Manhattan) polygon.

    Returns
    -------
    numpy.ndarray
        ``(n, 2)`` vertex coordinates in metres, open ring (first vertex not repeated).
    """
    xy_m = np.asarray(orient(poly, 1.0).exterior.coords)[:-1]
    changed = True
    while changed and len(xy_m) > 3:
        changed = False
        prev_m = np.roll(xy_m, 1, axis=0)
        next_m = np.roll(xy_m, -1, axis=0)
        d_in = xy_m - prev_m
        d_out = next_m - xy_m
        cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
        short = np.hypot(d_in[:, 0], d_in[:, 1]) < 1e-9
        drop = (np.abs(cross) < 1e-9) | short
        if drop.any():
            xy_m = xy_m[~drop]
            changed = True
    return xy_m


def wall_edges(poly: Polygon) -> list[tuple[np.ndarray, np.ndarray]]:
    """Straight wall runs of a footprint, counter-clockwise.

    Parameters
    ----------
    poly : Polygon
        The room footprint.

    Returns
    -------
    list of (numpy.ndarray, numpy.ndarray)
        ``(start_xy_m, end_xy_m)`` of each maximal straight wall run; the interior is on the left.
    """
    xy_m = ring_vertices(poly)
    return [(xy_m[i].copy(), xy_m[(i + 1) % len(xy_m)].copy()) for i in range(len(xy_m))]


def convex_corner(poly: Polygon, vertex_xy_m: np.ndarray) -> bool:
    """Whether a footprint vertex is a convex (90 degree interior angle) corner."""
    xy_m = ring_vertices(poly)
    i = int(np.argmin(np.hypot(*(xy_m - vertex_xy_m).T)))
    d_in = xy_m[i] - xy_m[i - 1]
    d_out = xy_m[(i + 1) % len(xy_m)] - xy_m[i]
    return bool(d_in[0] * d_out[1] - d_in[1] * d_out[0] > 0.0)


def _valid(poly: Polygon) -> bool:
    """Check the footprint rules (sides, area, extent, simplicity)."""
    if not isinstance(poly, Polygon) or not poly.is_valid or len(poly.interiors) > 0:
        return False
    if not MIN_AREA_M2 <= poly.area <= MAX_AREA_M2:
        return False
    minx, miny, maxx, maxy = poly.bounds
    if maxx - minx > MAX_EXTENT_M or maxy - miny > MAX_EXTENT_M:
        return False
    for p0, p1 in wall_edges(poly):
        length_m = float(np.hypot(*(p1 - p0)))
        if not MIN_SIDE_M - 1e-6 <= length_m <= MAX_SIDE_M + 1e-6:
            return False
    return True


def _main_rect(rng: np.random.Generator, area_m2: float) -> Polygon:
    """Main rectangle of a given area with a random aspect ratio, lower-left corner at the origin."""
    aspect = float(np.exp(rng.uniform(0.0, np.log(2.2))))
    w_m = _snap_m(np.sqrt(area_m2 * aspect))
    h_m = _snap_m(area_m2 / max(w_m, SNAP_M))
    if rng.random() < 0.5:
        w_m, h_m = h_m, w_m
    return box(0.0, 0.0, w_m, h_m)


def _extension(rng: np.random.Generator, poly: Polygon, area_m2: float) -> Polygon | None:
    """Glue a rectangle of about ``area_m2`` on the outside of one wall run of ``poly``."""
    edges = [(p0, p1) for p0, p1 in wall_edges(poly) if np.hypot(*(p1 - p0)) >= 2 * MIN_SIDE_M]
    if not edges:
        return None
    lengths_m = np.array([np.hypot(*(p1 - p0)) for p0, p1 in edges])
    p0, p1 = edges[int(rng.choice(len(edges), p=lengths_m / lengths_m.sum()))]
    edge_m = float(np.hypot(*(p1 - p0)))
    along = (p1 - p0) / edge_m
    outward = np.array([along[1], -along[0]])
    aspect = float(np.exp(rng.uniform(np.log(0.5), np.log(2.5))))
    w_m = float(np.clip(_snap_m(np.sqrt(area_m2 * aspect)), MIN_SIDE_M, edge_m - MIN_SIDE_M))
    d_m = float(np.clip(_snap_m(area_m2 / w_m), MIN_SIDE_M, 6.0))
    slack_m = edge_m - w_m
    choices = ["start", "end"] + (["middle"] if slack_m >= 2 * MIN_SIDE_M else [])
    where = str(rng.choice(choices))
    if where == "start":
        offset_m = 0.0
    elif where == "end":
        offset_m = slack_m
    else:
        offset_m = _snap_m(rng.uniform(MIN_SIDE_M, slack_m - MIN_SIDE_M))
    a = p0 + along * offset_m
    b = a + along * w_m
    rect = Polygon([a, b, b + outward * d_m, a + outward * d_m])
    merged = shapely.union(poly, rect)
    if not isinstance(merged, Polygon):
        return None
    if abs(merged.area - poly.area - rect.area) > 1e-6:  # overlaps the room: not an extension
        return None
    return Polygon(np.round(np.asarray(merged.exterior.coords) / SNAP_M) * SNAP_M)


def sample_footprint(rng: np.random.Generator, max_tries: int = 500) -> tuple[Polygon, int]:
    """Draw one room footprint.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random source.
    max_tries : int
        Shapes drawn before giving up.

    Returns
    -------
    (Polygon, int)
        The footprint (counter-clockwise, lower-left of its bounding box at the origin) and the
        number of rectangles it is made of.
    """
    n_rects = int(rng.choice(FAMILY_SIZES, p=FAMILY_PROBS))
    for _ in range(max_tries):
        area_m2 = float(rng.triangular(MIN_AREA_M2, 29.0, MAX_AREA_M2))
        if n_rects == 1:
            shares = [1.0]
        elif n_rects == 2:
            main = rng.uniform(0.55, 0.80)
            shares = [main, 1.0 - main]
        else:
            main = rng.uniform(0.45, 0.65)
            split = rng.uniform(0.35, 0.65)
            shares = [main, (1.0 - main) * split, (1.0 - main) * (1.0 - split)]
        poly: Polygon | None = _main_rect(rng, area_m2 * shares[0])
        for share in shares[1:]:
            poly = _extension(rng, poly, area_m2 * share) if poly is not None else None
        if poly is None or not _valid(poly):
            continue
        minx, miny, _, _ = poly.bounds
        poly = affinity.translate(poly, -minx, -miny)
        return orient(Polygon(ring_vertices(poly)), 1.0), n_rects
    raise RuntimeError(f"no valid {n_rects}-rectangle footprint in {max_tries} tries")
