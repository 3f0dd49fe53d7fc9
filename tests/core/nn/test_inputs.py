"""The walk's extra input maps: ends, dwell and passes on hand-made walks with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.grid import walk_idm
from w2m_core.nn import (
    N_WALK_CHANNELS,
    WalkChannelParams,
    fuse_walk_channels,
    room_walk_maps,
    walk_channels,
    walk_time_channels,
)
from w2m_core.params import GridParams
from w2m_core.types import Walk


def _walk(xy: list[tuple[float, float]], t: list[float]) -> Walk:
    return Walk(np.asarray(t, float), np.asarray(xy, float))


def test_the_first_map_is_the_papers_inverse_distance_map() -> None:
    w = _walk([(4.1, 4.1), (6.1, 4.1), (6.1, 9.1)], [0.0, 2.0, 7.0])
    maps = walk_channels(w)
    assert maps.shape == (N_WALK_CHANNELS, 64, 64) and maps.dtype == np.float32
    assert np.array_equal(maps[0], walk_idm(w))
    assert maps.min() >= 0.0 and maps.max() <= 1.0


def test_the_ends_map_peaks_at_the_first_and_last_sample_only() -> None:
    """Ends at the cell centres (4.125, 4.125) and (6.125, 9.125): value exp(0) = 1 there, and the
    Gaussian of 0.25 m one cell (0.25 m) away: exp(-1/2)."""
    w = _walk([(4.125, 4.125), (6.125, 4.125), (6.125, 9.125)], [0.0, 2.0, 7.0])
    ends = walk_channels(w)[1]
    assert ends[16, 16] == pytest.approx(1.0) and ends[36, 24] == pytest.approx(1.0)
    assert ends[16, 17] == pytest.approx(np.exp(-0.5), rel=1e-6)
    assert ends[16, 24] == pytest.approx(0.0, abs=1e-12)  # the corner the walk turned at is no end


def test_dwell_is_the_time_spent_in_each_cell() -> None:
    """Samples 1 s apart: 4 s standing in cell (10, 10), then 1 s steps through (10, 11) and (10, 12).

    Each sample holds half the gap before and after it: cell (10, 10) holds samples at 0..4 s,
    0.5 + 1 + 1 + 1 + 1 = 4.5 s; (10, 11) the sample at 5 s: 1 s; (10, 12) the last: 0.5 s.
    """
    xy = [(2.6, 2.6)] * 5 + [(2.85, 2.6), (3.1, 2.6)]
    w = _walk(xy, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    dwell = walk_channels(w, params=WalkChannelParams(dwell_cap_s=9.0))[2]
    assert dwell[10, 10] == pytest.approx(4.5 / 9.0)
    assert dwell[10, 11] == pytest.approx(1.0 / 9.0) and dwell[10, 12] == pytest.approx(0.5 / 9.0)
    assert dwell.sum() == pytest.approx(6.0 / 9.0)  # the whole walk's 6 s
    capped = walk_channels(w, params=WalkChannelParams(dwell_cap_s=2.0))[2]
    assert capped[10, 10] == 1.0


def test_passes_count_each_separate_entry_into_a_cell() -> None:
    """Back and forth three times through cell (20, 20): three entries; the turning cells once each."""
    x = [4.6, 5.1, 5.6, 5.1, 4.6, 5.1, 5.6]
    w = _walk([(v, 5.1) for v in x], list(range(7)))
    passes = walk_channels(w, params=WalkChannelParams(passes_cap=4))[3]
    assert passes[20, 20] == pytest.approx(3 / 4)
    assert passes[20, 18] == pytest.approx(2 / 4) and passes[20, 22] == pytest.approx(2 / 4)
    assert np.count_nonzero(passes) == 3


def test_samples_off_the_grid_add_nothing_and_parameters_are_checked() -> None:
    w = _walk([(-1.0, 5.0), (5.0, 5.0)], [0.0, 1.0])
    maps = walk_channels(w)
    assert maps[2].sum() == pytest.approx(0.5 / 5.0)  # only the sample on the grid
    with pytest.raises(InvalidInputError, match="end_sigma_m"):
        WalkChannelParams(end_sigma_m=0.0)


def test_the_time_channels_are_the_maps_after_the_inverse_distance() -> None:
    w = _walk([(4.1, 4.1), (6.1, 4.1), (6.1, 9.1)], [0.0, 2.0, 7.0])
    assert np.array_equal(walk_time_channels(w), walk_channels(w)[1:])


def test_fused_walk_channels_are_the_cellwise_maximum() -> None:
    """Two walks crossing the room: every fused map is the larger reading of the two, cell by cell."""
    a = walk_channels(_walk([(4.1, 4.1), (12.1, 4.1)], [0.0, 8.0]))
    b = walk_channels(_walk([(8.1, 1.1), (8.1, 12.1)], [0.0, 11.0]))
    fused = fuse_walk_channels(np.stack([a, b]))
    assert np.array_equal(fused, np.maximum(a, b))
    assert fused[1, 16, 16] == pytest.approx(a[1, 16, 16]) and fused[1, 48, 32] == pytest.approx(b[1, 48, 32])
    with pytest.raises(InvalidInputError, match="expected"):
        fuse_walk_channels(a)


def test_room_walk_maps_keep_the_rooms_fused_map_and_fuse_the_rest() -> None:
    a = _walk([(4.1, 4.1), (12.1, 4.1)], [0.0, 8.0])
    b = _walk([(8.1, 1.1), (8.1, 12.1)], [0.0, 11.0])
    idm = np.maximum(walk_idm(a), walk_idm(b))
    maps = room_walk_maps(idm, [a, b], GridParams())
    assert np.array_equal(maps[0], idm)
    assert np.array_equal(maps[1:], np.maximum(walk_time_channels(a), walk_time_channels(b)))
