"""Doors on the straight wall runs of a footprint, with a clearance zone inside each.

One to three doors (the family's ``n_doors_weights``) of ``door_width_range_m``, on wall runs long
enough for the door and ``door_corner_gap_m`` on both sides, at least ``door_spacing_m`` from each
other; in front of every door (inside) a zone ``door_clearance_depth_m`` deep stays free of furniture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from w2m_core.synth.rooms._masks import crop, pad1, runs
from w2m_core.synth.rooms._params import BoolArray, Cells, FamilyParams, IntArray
from w2m_core.synth.rooms._shapes import draw_int


@dataclass(frozen=True, slots=True)
class _Edges:
    """Straight wall runs of a padded crop: orientation (0 = horizontal), line, start, stop, inward."""

    orient: IntArray
    line: IntArray
    start: IntArray
    stop: IntArray
    inward: IntArray


def wall_edges(p: BoolArray) -> _Edges:
    """The straight wall runs of the padded crop ``p`` (interior cells True)."""
    parts: list[tuple[int, int, IntArray, IntArray, IntArray]] = []
    for orient, inward, b in (
        (0, +1, p[1:] & ~p[:-1]),  # interior above horizontal line i + 1
        (0, -1, p[:-1] & ~p[1:]),
        (1, +1, (p[:, 1:] & ~p[:, :-1]).T),  # interior right of vertical line j + 1
        (1, -1, (p[:, :-1] & ~p[:, 1:]).T),
    ):
        rows, s, e = runs(b)
        parts.append((orient, inward, rows + 1, s, e))
    return _Edges(
        orient=np.concatenate([np.full(x[2].size, x[0], dtype=np.int64) for x in parts]),
        line=np.concatenate([x[2] for x in parts]),
        start=np.concatenate([x[3] for x in parts]),
        stop=np.concatenate([x[4] for x in parts]),
        inward=np.concatenate([np.full(x[2].size, x[1], dtype=np.int64) for x in parts]),
    )


def place_doors(
    rng: np.random.Generator, p: BoolArray, fam: FamilyParams, cells: Cells
) -> tuple[BoolArray, BoolArray, BoolArray] | None:
    """Doors on a padded crop: (door_h (H+1, W), door_v (H, W+1), clearance (H, W)), None to redraw."""
    hh, ww = p.shape
    edges = wall_edges(p)
    length = edges.stop - edges.start
    g = cells.corner_gap
    door_h = np.zeros((hh + 1, ww), dtype=bool)
    door_v = np.zeros((hh, ww + 1), dtype=bool)
    clear = np.zeros((hh, ww), dtype=bool)
    nw = np.asarray(fam.n_doors_weights, dtype=np.float64)
    n_doors = int(rng.choice(3, p=nw / nw.sum())) + 1
    placed = 0
    for _ in range(4 * n_doors):
        if placed == n_doors:
            break
        width = draw_int(rng, cells.door_min, cells.door_max)
        slack = length - 2 * g - width + 1
        ok = np.flatnonzero(slack > 0)
        if ok.size == 0:
            continue
        e = int(ok[rng.choice(ok.size, p=slack[ok] / slack[ok].sum())])
        o = int(edges.start[e]) + g + int(rng.integers(int(slack[e])))
        line, inward = int(edges.line[e]), int(edges.inward[e])
        lo, hi = max(0, o - cells.spacing), o + width + cells.spacing
        if edges.orient[e] == 0:
            if door_h[line, lo:hi].any():
                continue
            door_h[line, o : o + width] = True
            r0, r1 = (line, line + cells.clearance) if inward > 0 else (line - cells.clearance, line)
            clear[max(0, r0) : r1, o : o + width] = True
        else:
            if door_v[lo:hi, line].any():
                continue
            door_v[o : o + width, line] = True
            c0, c1 = (line, line + cells.clearance) if inward > 0 else (line - cells.clearance, line)
            clear[o : o + width, max(0, c0) : c1] = True
        placed += 1
    if placed == 0:
        return None
    return door_h, door_v, clear & p


def longest_wall_cells(interior: BoolArray) -> int:
    """The longest straight wall run of an interior mask, in cells."""
    e = wall_edges(pad1(crop(interior)))
    return int((e.stop - e.start).max())
