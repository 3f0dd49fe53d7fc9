"""Footprint shapes: rectangles, L, T, U, Z, notches and closets in a bounding box, and the family's draw."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.synth.rooms._masks import room_mask_is_valid
from w2m_core.synth.rooms._params import ROOM_SHAPES, BoolArray, Cells, FamilyParams, RoomShape

__all__ = ["generate_shape"]


def _shape_min_dims(shape: RoomShape, s: int) -> tuple[int, int]:
    """(width, height) in cells of the smallest bounding box of ``shape`` in its canonical pose."""
    return {
        "rect": (s, s),
        "L": (2 * s, 2 * s),
        "T": (3 * s, 2 * s),
        "U": (3 * s, 2 * s),
        "Z": (3 * s, 2 * s + 1),
        "notch": (3 * s, 2 * s),
        "closet": (2 * s, 2 * s),
    }[shape]


def draw_int(rng: np.random.Generator, lo: int, hi: int) -> int:
    """An integer uniform in [lo, hi] (inclusive); ``lo`` when the range is empty."""
    return lo if hi <= lo else int(rng.integers(lo, hi + 1))


def _canonical_shape(rng: np.random.Generator, shape: RoomShape, w: int, h: int, s: int) -> BoolArray:
    """``shape`` in its canonical pose (cuts at the top / right), mask of shape (h, w), rows = y."""
    m = np.ones((h, w), dtype=bool)
    if shape == "L":
        cw, ch = draw_int(rng, s, w - s), draw_int(rng, s, h - s)
        m[h - ch :, w - cw :] = False
    elif shape == "T":
        tb = draw_int(rng, s, h - s)  # bar thickness (the bar runs along the top)
        ws = draw_int(rng, s, w - 2 * s)  # stem width
        left = draw_int(rng, s, w - s - ws)
        m[: h - tb, :left] = False
        m[: h - tb, left + ws :] = False
    elif shape == "U":
        wn = draw_int(rng, s, w - 2 * s)
        left = draw_int(rng, s, w - s - wn)
        dn = draw_int(rng, max(s, h // 2), h - s)
        m[h - dn :, left : left + wn] = False
    elif shape == "Z":
        a1 = draw_int(rng, s, w - 2 * s)
        a2 = draw_int(rng, s, w - s - a1)
        b1 = draw_int(rng, s + 1, h - s)
        b2 = draw_int(rng, max(s, h - b1 + 1), h - s)
        m[h - b1 :, :a1] = False
        m[:b2, w - a2 :] = False
    elif shape == "notch":
        wn = draw_int(rng, s, min(w - 2 * s, 2 * s + 2))
        left = draw_int(rng, s, w - s - wn)
        dn = draw_int(rng, s, min(h - s, s + 2))
        m[h - dn :, left : left + wn] = False
    elif shape == "closet":
        dc = draw_int(rng, s, min(h - s, s + 2))
        wc = draw_int(rng, s, min(w - s, 2 * s + 2))
        offsets = [0, w - wc, *range(s, w - wc - s + 1)]
        left = offsets[int(rng.integers(len(offsets)))]
        m[h - dc :, :] = False
        m[h - dc :, left : left + wc] = True
    return m


def dihedral(m: BoolArray, k_rot90: int, flip: bool) -> BoolArray:
    """The mask turned by ``k_rot90`` quarter turns, then mirrored left-right when ``flip``."""
    out = np.rot90(m, k_rot90)
    return np.ascontiguousarray(out[:, ::-1] if flip else out)


def generate_shape(
    rng: np.random.Generator,
    shape: RoomShape,
    width_cells: int,
    height_cells: int,
    min_side_cells: int = 4,
    max_tries: int = 20,
) -> NDArray[np.bool_]:
    """A random footprint of a named Manhattan shape filling a ``height x width`` bounding box.

    Parameters
    ----------
    rng : random generator (all draws come from it).
    shape : "rect", "L", "T", "U", "Z", "notch" (a small rectangular cut in one side) or "closet"
        (a small rectangle protruding from one side).
    width_cells, height_cells : bounding box, cells (columns, rows).
    min_side_cells : shortest wall side and row / column run, cells.
    max_tries : redraws of the cut sizes before giving up.

    Returns
    -------
    (height_cells, width_cells) bool, rows along y; the shape touches all four sides of the box and
    is in a random orientation (rotation by a multiple of 90 degrees and mirror) that fits the box.

    Raises
    ------
    InvalidInputError
        If the box is too small for the shape (for example an L needs ``2 s x 2 s`` cells).
    """
    if shape not in ROOM_SHAPES:
        raise InvalidInputError(f"shape={shape!r}; use one of {ROOM_SHAPES}")
    s, w, h = int(min_side_cells), int(width_cells), int(height_cells)
    if s < 1:
        raise InvalidInputError(f"min_side_cells={min_side_cells}; it must be >= 1")
    mw, mh = _shape_min_dims(shape, s)
    poses = [k for k, (cw, ch) in enumerate(((w, h), (h, w))) if cw >= mw and ch >= mh]
    if not poses:
        raise InvalidInputError(
            f"a {width_cells} x {height_cells} cell box is too small for a {shape!r} room with sides of "
            f"{s} cells; it needs at least {mw} x {mh} (or {mh} x {mw})"
        )
    for _ in range(max_tries):
        swap = poses[int(rng.integers(len(poses)))]
        cw, ch = (h, w) if swap else (w, h)
        m = _canonical_shape(rng, shape, cw, ch, s)
        k = 2 * int(rng.integers(2)) + swap  # odd quarter turns swap the box's sides
        out = dihedral(m, k, bool(rng.integers(2)))
        if room_mask_is_valid(out, s):
            return out
    raise InvalidInputError(
        f"could not draw a valid {shape!r} room in a {w} x {h} box after {max_tries} tries"
    )


def _add_notch(rng: np.random.Generator, m: BoolArray, s: int) -> BoolArray:
    """Cut one more small rectangular notch into a side of the bounding box, if that stays valid."""
    h, w = m.shape
    for _ in range(4):
        out = m.copy()
        side = int(rng.integers(4))
        along, across = (w, h) if side < 2 else (h, w)
        if along < 3 * s or across < 2 * s:
            continue
        wn = draw_int(rng, s, min(along - 2 * s, 2 * s + 2))
        dn = draw_int(rng, s, min(across - s, s + 2))
        o = draw_int(rng, 0, along - wn)
        if side == 0:
            out[h - dn :, o : o + wn] = False
        elif side == 1:
            out[:dn, o : o + wn] = False
        elif side == 2:
            out[o : o + wn, w - dn :] = False
        else:
            out[o : o + wn, :dn] = False
        if room_mask_is_valid(out, s):
            return out
    return m


def draw_synthetic_mask(
    rng: np.random.Generator,
    fam: FamilyParams,
    cells: Cells,
    max_side_cells: int,
    shape: RoomShape | None,
) -> BoolArray | None:
    """A footprint mask of the family's size distribution (bounding-box sized), or None to redraw."""
    c, s = cells.cell_size_m, cells.min_side
    lo_a, hi_a = fam.bbox_area_range_m2
    area_m2 = float(
        np.clip(
            fam.bbox_area_median_m2 * math.exp(fam.bbox_area_sigma_log * rng.standard_normal()), lo_a, hi_a
        )
    )
    aspect = math.exp(rng.uniform(0.0, math.log(fam.aspect_max)))
    w_m, h_m = math.sqrt(area_m2 * aspect), math.sqrt(area_m2 / aspect)
    if rng.random() < 0.5:
        w_m, h_m = h_m, w_m
    min_box = max(s, math.ceil(fam.min_bbox_side_m / c - 1e-9))
    w = int(np.clip(round(w_m / c), min_box, max_side_cells))
    h = int(np.clip(round(h_m / c), min_box, max_side_cells))
    if shape is None:
        weights = np.array(fam.shape_weights, dtype=np.float64)
        for k, name in enumerate(ROOM_SHAPES):
            mw, mh = _shape_min_dims(name, s)
            if not ((w >= mw and h >= mh) or (h >= mw and w >= mh)):
                weights[k] = 0.0
        if not weights.sum() > 0:
            return None
        chosen: RoomShape = ROOM_SHAPES[int(rng.choice(len(ROOM_SHAPES), p=weights / weights.sum()))]
    else:
        chosen = shape
        mw, mh = _shape_min_dims(shape, s)
        if mw > max_side_cells or mh > max_side_cells:
            raise InvalidInputError(
                f"a {shape!r} room needs a {mw} x {mh} cell box; the grid allows {max_side_cells}"
            )
        if not ((w >= mw and h >= mh) or (h >= mw and w >= mh)):
            w, h = (max(w, mw), max(h, mh)) if w >= h else (max(w, mh), max(h, mw))
    try:
        m = generate_shape(rng, chosen, w, h, s)
    except InvalidInputError:
        return None
    if fam.extra_feature_prob > 0 and rng.random() < fam.extra_feature_prob:
        m = _add_notch(rng, m, s)
    area = float(m.sum()) * c * c
    if not fam.area_range_m2[0] <= area <= fam.area_range_m2[1]:
        return None
    return m
