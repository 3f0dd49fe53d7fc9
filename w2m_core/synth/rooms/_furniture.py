"""Furniture blocks on a footprint: against walls or as islands, keeping the free space sound.

Blocks of the catalogue's kinds are placed one at a time at random fitting positions (summed-area
tables find every position at once) until a drawn fraction of the interior is covered. A block never
enters a door's clearance zone, an island keeps ``island_gap_m`` of free space around it, and a
placement is undone when the free space would split or get a new sliver thinner than
``min_passage_m``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from w2m_core.grid import FOUR_CONNECTED
from w2m_core.synth.rooms._params import FURNITURE_CATALOGUE, BoolArray, Cells, FamilyParams, IntArray


def _integral(a: BoolArray) -> IntArray:
    s = np.zeros((a.shape[0] + 1, a.shape[1] + 1), dtype=np.int64)
    np.cumsum(np.cumsum(a, axis=0, dtype=np.int64), axis=1, out=s[1:, 1:])
    return s


def _window_sum(s: IntArray, h: int, w: int) -> IntArray:
    """Sum of every h x w window of the array whose integral image is ``s``: (H-h+1, W-w+1)."""
    return np.asarray(s[h:, w:] - s[:-h, w:] - s[h:, :-w] + s[:-h, :-w])


class _Furnisher:
    """Incremental furniture placement on a padded crop ``p`` (interior), keeping free space sound."""

    def __init__(self, p: BoolArray, clear: BoolArray, cells: Cells) -> None:
        self.p = p
        self.out = ~p
        self.clear = clear
        self.cells = cells
        self.furn = np.zeros_like(p)
        self.k = max(1, cells.passage)
        self.base_slivers = self._slivers(p)
        self._refresh()
        out_i = self.out.astype(np.int64)
        self.row_cum = np.zeros((p.shape[0], p.shape[1] + 1), dtype=np.int64)
        np.cumsum(out_i, axis=1, out=self.row_cum[:, 1:])
        self.col_cum = np.zeros((p.shape[0] + 1, p.shape[1]), dtype=np.int64)
        np.cumsum(out_i, axis=0, out=self.col_cum[1:])

    def _refresh(self) -> None:
        self.s_occ = _integral(self.out | self.furn | self.clear)
        self.s_occ2 = _integral(self.out | self.furn)

    def _slivers(self, free: BoolArray) -> BoolArray:
        """Free cells that no k x k block of free cells covers."""
        k = self.k
        if k <= 1:
            return np.zeros_like(free)
        full = _window_sum(_integral(free), k, k) == k * k  # (H-k+1, W-k+1), top-left corners
        padded = np.zeros((free.shape[0] + k - 1, free.shape[1] + k - 1), dtype=bool)
        padded[k - 1 : k - 1 + full.shape[0], k - 1 : k - 1 + full.shape[1]] = full
        covered = _window_sum(_integral(padded), k, k) > 0
        return free & ~covered

    def _wall_candidates(self, a: int, d: int) -> list[tuple[int, int, int, int, IntArray]]:
        """Top-left corners where an a (along the wall) x d (depth) block backs fully onto a wall."""
        hh, ww = self.p.shape
        out: list[tuple[int, int, int, int, IntArray]] = []
        # Against a horizontal wall: d rows x a columns, the row below or above all outside.
        if d <= hh and a <= ww:
            fit = _window_sum(self.s_occ, d, a) == 0
            ors = self.row_cum[:, a:] - self.row_cum[:, :-a]  # (H, W-a+1) outside cells in a row window
            back = np.zeros_like(fit)
            back[1:] |= ors[: hh - d] == a
            back[:-1] |= ors[d:] == a
            idx = np.flatnonzero(fit & back)
            if idx.size:
                out.append((d, a, fit.shape[0], fit.shape[1], idx))
        # Against a vertical wall: a rows x d columns, the column left or right all outside.
        if a <= hh and d <= ww:
            fit = _window_sum(self.s_occ, a, d) == 0
            ocs = self.col_cum[a:, :] - self.col_cum[:-a, :]  # (H-a+1, W)
            back = np.zeros_like(fit)
            back[:, 1:] |= ocs[:, : ww - d] == a
            back[:, :-1] |= ocs[:, d:] == a
            idx = np.flatnonzero(fit & back)
            if idx.size:
                out.append((a, d, fit.shape[0], fit.shape[1], idx))
        return out

    def _island_candidates(self, h: int, w: int) -> list[tuple[int, int, int, int, IntArray]]:
        g = self.cells.island_gap
        hh, ww = self.p.shape
        if h + 2 * g > hh or w + 2 * g > ww:
            return []
        fit2 = _window_sum(self.s_occ2, h + 2 * g, w + 2 * g) == 0
        fit = _window_sum(self.s_occ, h, w) == 0
        ok = fit2 & fit[g : g + fit2.shape[0], g : g + fit2.shape[1]]
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return []
        # Shift the (expanded) window corners to block corners: +g rows and columns.
        ii, jj = np.divmod(idx, fit2.shape[1])
        return [(h, w, fit.shape[0], fit.shape[1], (ii + g) * fit.shape[1] + (jj + g))]

    def try_place(self, rng: np.random.Generator, a: int, d: int, island: bool) -> int:
        """Place one block; return its cell count (0 when nothing fits or the free space would break)."""
        if island:
            h, w = (d, a) if rng.random() < 0.5 else (a, d)
            cands = self._island_candidates(h, w)
        else:
            cands = self._wall_candidates(a, d)
        total = sum(int(c[4].size) for c in cands)
        if total == 0:
            return 0
        r = int(rng.integers(total))
        for bh, bw, _, fw, idx in cands:
            if r < idx.size:
                h, w = bh, bw
                i, j = divmod(int(idx[r]), fw)
                break
            r -= int(idx.size)
        self.furn[i : i + h, j : j + w] = True
        if not self._free_ok():
            self.furn[i : i + h, j : j + w] = False
            return 0
        self._refresh()
        return h * w

    def _free_ok(self) -> bool:
        free = self.p & ~self.furn
        _, n = ndimage.label(free, structure=FOUR_CONNECTED)
        if n != 1:
            return False
        return not bool(np.any(self._slivers(free) & ~self.base_slivers))


def furnish_crop(
    rng: np.random.Generator,
    p: BoolArray,
    clear: BoolArray,
    fam: FamilyParams,
    cells: Cells,
    max_attempts: int,
) -> BoolArray | None:
    """Furniture mask on a padded crop, or None when the fraction range was not reached."""
    n_int = int(p.sum())
    lo, hi = fam.furniture_fraction_range
    min_cells, max_cells = math.ceil(lo * n_int - 1e-9), math.floor(hi * n_int + 1e-9)
    if min_cells > max_cells:
        return None
    target = rng.uniform(lo, hi) * n_int
    f = _Furnisher(p, clear, cells)
    fw = np.asarray(fam.furniture_weights, dtype=np.float64)
    fw = fw / fw.sum()
    c = cells.cell_size_m
    count = 0
    for _ in range(max_attempts):
        if count >= target:
            break
        kind = FURNITURE_CATALOGUE[int(rng.choice(fw.size, p=fw))]
        a = max(1, round(rng.uniform(*kind.length_range_m) / c))
        d = max(1, round(rng.uniform(*kind.depth_range_m) / c))
        if count + a * d > max_cells:
            continue
        island = bool(rng.random() >= kind.wall_prob)
        count += f.try_place(rng, a, d, island)
    if count < min_cells:
        return None
    return f.furn
