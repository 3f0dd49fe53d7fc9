"""Furniture: pieces along the walls and free-standing ones, leaving passages and doors free.

Rules (this generator's own):

* a coverage target is drawn uniformly in 14-35 % of the floor; pieces are added until it is met
  (never beyond 35 %); a layout under 10 % is drawn again;
* 65 % of the attempts place a wall piece: cabinet (0.5-1.2 m long, 0.45-0.65 m deep), shelf
  (0.7-2.0 x 0.40-0.50 m), desk (1.0-1.8 x 0.60-0.80 m) or sideboard (1.2-2.4 x 0.50-0.65 m), its
  back 0-4 cm from a wall run; 35 % of them are pushed into a convex corner;
* 35 % place a free-standing table: rectangular 0.8-2.0 m x 0.6-1.1 m (15 % of them at a random
  angle, the others axis-aligned) or round (0.8-1.2 m across), at least 0.6 m from every wall;
* pieces keep at least 0.6 m from each other, except wall pieces on the same run, which may touch
  (35 % of the wall pieces are put right next to an earlier one, making runs of cabinets);
* nothing enters the 1 m deep zone (0.2 m wider than the door on each side) in front of a door;
* a piece is kept only if a 0.6 m wide body still reaches every door and at least 92 % of the
  walkable floor from the first door (a grid check).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon

from .doors import Door
from .grid import FloorGrid
from .rooms import convex_corner, wall_edges

WALL_KINDS: dict[str, tuple[float, float, float, float]] = {
    # kind: (min length, max length, min depth, max depth), metres
    "cabinet": (0.5, 1.2, 0.45, 0.65),
    "shelf": (0.7, 2.0, 0.40, 0.50),
    "desk": (1.0, 1.8, 0.60, 0.80),
    "sideboard": (1.2, 2.4, 0.50, 0.65),
}
WALL_KIND_PROBS: tuple[float, ...] = (0.35, 0.25, 0.25, 0.15)
WALL_PIECE_PROB = 0.65
MIN_GAP_M = 0.6
MIN_FRACTION = 0.10
MAX_FRACTION = 0.35
STAND_OFF_M = 0.4


@dataclass(frozen=True)
class Piece:
    """One furniture piece.

    Attributes
    ----------
    polygon : Polygon
        Its outline, metres.
    kind : str
        cabinet, shelf, desk, sideboard, table or round_table.
    edge_index : int
        Wall run it stands against, or -1 for a free-standing piece.
    front_xy : numpy.ndarray
        Unit normal from the wall into the room (zero for free-standing pieces).
    along_m : tuple of float
        Start and end of a wall piece along its wall run, metres from the run's start.
    """

    polygon: Polygon
    kind: str
    edge_index: int
    front_xy: np.ndarray
    along_m: tuple[float, float] = (0.0, 0.0)

    def visit_points(self) -> np.ndarray:
        """Candidate places (``(k, 2)`` metres) where a person stands to use the piece."""
        c = np.asarray(self.polygon.centroid.coords[0])
        if self.edge_index >= 0:
            minx, miny, maxx, maxy = self.polygon.bounds
            half_depth_m = 0.5 * abs(np.dot([maxx - minx, maxy - miny], self.front_xy))
            along = np.array([-self.front_xy[1], self.front_xy[0]])
            half_len_m = 0.5 * abs(np.dot([maxx - minx, maxy - miny], along))
            front = c + self.front_xy * (half_depth_m + STAND_OFF_M)
            return np.array([front + along * f * half_len_m for f in (-0.5, 0.0, 0.5)])
        out = []
        for angle in np.arange(4) * 0.5 * np.pi:
            d = np.array([np.cos(angle), np.sin(angle)])
            reach_m = max(np.dot(np.asarray(self.polygon.exterior.coords) - c, d))
            out.append(c + d * (reach_m + STAND_OFF_M))
        return np.array(out)


def _wall_piece(rng: np.random.Generator, footprint: Polygon, anchor: Piece | None = None) -> Piece | None:
    """Draw one piece standing against a wall run (next to ``anchor`` when one is given)."""
    edges = wall_edges(footprint)
    lengths_m = np.array([np.hypot(*(p1 - p0)) for p0, p1 in edges])
    if anchor is not None:
        i = anchor.edge_index
    else:
        i = int(rng.choice(len(edges), p=lengths_m / lengths_m.sum()))
    p0, p1 = edges[i]
    kind = str(rng.choice(list(WALL_KINDS), p=WALL_KIND_PROBS))
    lo_m, hi_m, dlo_m, dhi_m = WALL_KINDS[kind]
    if lengths_m[i] < lo_m:
        return None
    length_m = float(np.floor(rng.uniform(lo_m, min(hi_m, lengths_m[i])) * 100.0) / 100.0)
    depth_m = float(np.round(rng.uniform(dlo_m, dhi_m), 2))
    along = (p1 - p0) / lengths_m[i]
    inward = np.array([-along[1], along[0]])
    slack_m = max(float(lengths_m[i]) - length_m, 0.0)
    corners = [e for e, v in ((0, p0), (1, p1)) if convex_corner(footprint, v)]
    if anchor is not None:
        after = rng.random() < 0.5
        offset_m = anchor.along_m[1] if after else anchor.along_m[0] - length_m
        gap_m = 0.0
        if offset_m < 0.0 or offset_m > slack_m:
            return None
    elif corners and rng.random() < 0.35:
        offset_m = 0.0 if rng.choice(corners) == 0 else slack_m
        gap_m = 0.0
    else:
        offset_m = float(np.floor(rng.uniform(0.0, slack_m) * 100.0) / 100.0)
        gap_m = float(np.round(rng.uniform(0.0, 0.04), 2))
    a = p0 + along * offset_m + inward * gap_m
    b = a + along * length_m
    poly = Polygon([a, b, b + inward * depth_m, a + inward * depth_m])
    along_m = (float(offset_m), float(offset_m + length_m))
    return Piece(polygon=poly, kind=kind, edge_index=i, front_xy=inward, along_m=along_m)


def _free_piece(rng: np.random.Generator, footprint: Polygon) -> Piece | None:
    """Draw one free-standing table somewhere on the open floor."""
    inner = footprint.buffer(-MIN_GAP_M, join_style="mitre")
    if inner.is_empty:
        return None
    minx, miny, maxx, maxy = inner.bounds
    centre = np.array([rng.uniform(minx, maxx), rng.uniform(miny, maxy)])
    if rng.random() < 0.25:
        kind = "round_table"
        poly = Point(centre).buffer(0.5 * rng.uniform(0.8, 1.2), quad_segs=5)
    else:
        kind = "table"
        length_m = rng.uniform(0.8, 2.0)
        width_m = rng.uniform(0.6, min(1.1, length_m))
        poly = shapely.geometry.box(-length_m / 2, -width_m / 2, length_m / 2, width_m / 2)
        angle_deg = rng.uniform(0.0, 180.0) if rng.random() < 0.15 else 90.0 * rng.integers(2)
        poly = affinity.translate(affinity.rotate(poly, angle_deg, origin=(0, 0)), *centre)
    if not inner.contains(poly):
        return None
    return Piece(polygon=poly, kind=kind, edge_index=-1, front_xy=np.zeros(2))


def _fits(piece: Piece, pieces: list[Piece], footprint: Polygon, keep_out: Polygon) -> bool:
    """Geometric rules: inside the room, off the door zones, gaps to the other pieces."""
    poly = piece.polygon
    if not footprint.buffer(1e-6).contains(poly) or poly.intersects(keep_out):
        return False
    for other in pieces:
        gap_m = poly.distance(other.polygon)
        if gap_m >= MIN_GAP_M:
            continue
        same_run = piece.edge_index >= 0 and piece.edge_index == other.edge_index
        touching = gap_m < 0.02 and poly.intersection(other.polygon).area < 1e-6
        if not (same_run and touching):
            return False
    return True


def _reachable(grid: FloorGrid, doors: list[Door]) -> bool:
    """Every door corridor and 92 % of the walkable floor in one component."""
    main = grid.main_component()
    for door in doors:
        corridor = grid.rasterize(door.zone(0.7, shrink_m=0.15)) & grid.walkable
        if not main[corridor].any():
            return False
    return bool(main.sum() >= 0.92 * grid.walkable.sum())


def _layout(
    rng: np.random.Generator, footprint: Polygon, doors: list[Door], max_attempts: int
) -> list[Piece]:
    """One furniture layout attempt."""
    area_m2 = footprint.area
    target_m2 = rng.uniform(0.14, 0.35) * area_m2
    keep_out = shapely.union_all([d.zone(1.0, side_margin_m=0.2) for d in doors])
    grid = FloorGrid(footprint, doors, [], body_radius_m=0.5 * MIN_GAP_M)
    pieces: list[Piece] = []
    covered_m2 = 0.0
    for _ in range(max_attempts):
        if covered_m2 >= target_m2:
            break
        if rng.random() < WALL_PIECE_PROB:
            on_wall = [p for p in pieces if p.edge_index >= 0]
            anchor = on_wall[int(rng.integers(len(on_wall)))] if on_wall else None
            piece = _wall_piece(rng, footprint, anchor if rng.random() < 0.35 else None)
        else:
            piece = _free_piece(rng, footprint)
        if piece is None or covered_m2 + piece.polygon.area > MAX_FRACTION * area_m2:
            continue
        if not _fits(piece, pieces, footprint, keep_out):
            continue
        before = grid.furniture.copy()
        grid.add_furniture(grid.rasterize(piece.polygon))
        if not _reachable(grid, doors):
            grid.furniture = before
            grid.update()
            continue
        pieces.append(piece)
        covered_m2 += piece.polygon.area
    return pieces


def sample_furniture(
    rng: np.random.Generator,
    footprint: Polygon,
    doors: list[Door],
    max_layouts: int = 6,
    max_attempts: int = 80,
) -> list[Piece]:
    """Furnish a room.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random source.
    footprint : Polygon
        Room footprint.
    doors : list of Door
        Doors to keep free.
    max_layouts : int
        Layouts drawn before giving up on reaching 10 % coverage.
    max_attempts : int
        Piece placements tried per layout.

    Returns
    -------
    list of Piece
        Pieces covering 10-35 % of the floor, clipped to the footprint.
    """
    for _ in range(max_layouts):
        pieces = _layout(rng, footprint, doors, max_attempts)
        fraction = sum(p.polygon.area for p in pieces) / footprint.area
        if MIN_FRACTION <= fraction <= MAX_FRACTION:
            return [
                Piece(p.polygon.intersection(footprint), p.kind, p.edge_index, p.front_xy, p.along_m)
                for p in pieces
            ]
    raise RuntimeError("no furniture layout reaches 10 % coverage")
