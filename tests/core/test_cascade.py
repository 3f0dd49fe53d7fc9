"""The cascade on untrained (random but seeded) networks: shapes, invariants, batching."""

import numpy as np
import pytest
import torch
from shapely.geometry import Point

from tests.common import furnished_room, rectangle_loop
from w2m_core.cascade import CascadeModels, cascade_method, door_cell_maps, furniture_input, run_cascade
from w2m_core.errors import InvalidInputError
from w2m_core.grid import segments_from_cells, transform_grid
from w2m_core.nn import DoorGCN, UNet
from w2m_core.pipeline import plan_many, prepare_walk
from w2m_core.training import augment_maps
from w2m_core.types import Cell, Seg


@pytest.fixture(scope="module")
def models() -> CascadeModels:
    torch.manual_seed(0)
    return CascadeModels(UNet(1, 2, width=4), DoorGCN(), UNet(4, 2, width=4), "test-random").eval()


def _idm_batch() -> np.ndarray:
    return np.stack([prepare_walk(rectangle_loop(w, h)).idm for w, h in ((4, 3), (5, 2), (3, 3))])


def test_cascade_returns_valid_grids_and_probabilities(models: CascadeModels) -> None:
    out = run_cascade(models, _idm_batch())
    assert len(out) == 3
    for grid, conf in out:
        h, v = segments_from_cells(grid.cells)
        assert np.array_equal(h != Seg.NONE, grid.seg_h != Seg.NONE)  # doors only on walls
        assert np.array_equal(v != Seg.NONE, grid.seg_v != Seg.NONE)
        assert grid.interior.any()
        assert conf.interior_prob.shape == (64, 64) and conf.door_prob_h.shape == (65, 64)
        assert np.all(conf.furniture_prob[~grid.interior] == 0)


def test_batch_equals_one_by_one(models: CascadeModels) -> None:
    idm = _idm_batch()
    batch = run_cascade(models, idm)
    for b in range(len(idm)):
        (single,) = run_cascade(models, idm[b : b + 1])
        assert np.array_equal(single[0].cells, batch[b][0].cells)
        assert np.array_equal(single[0].seg_h, batch[b][0].seg_h)
        assert np.allclose(single[1].interior_prob, batch[b][1].interior_prob, atol=1e-5)


def test_cascade_as_pipeline_method(models: CascadeModels) -> None:
    plans = plan_many(
        [[rectangle_loop(4, 3)], [rectangle_loop(6, 2)]], cascade_method(models, batch_size=1), "test"
    )
    assert [p.model_version for p in plans] == ["test", "test"]
    assert all(p.confidence is not None for p in plans)


def test_cascade_rejects_bad_shapes(models: CascadeModels) -> None:
    with pytest.raises(InvalidInputError, match="expected"):
        run_cascade(models, np.zeros((2, 32, 32)))


def test_door_cell_maps_mark_cells_beside_doors() -> None:
    g = furnished_room()
    h_map, v_map = door_cell_maps(g.door_h, g.door_v)
    assert v_map.sum() == 0
    # the door h[24, 26:30] bounds cells (23, 26:30) below and (24, 26:30) above
    assert np.array_equal(
        np.argwhere(h_map), [[23, j] for j in range(26, 30)] + [[24, j] for j in range(26, 30)]
    )


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("flip", [False, True])
def test_augmentation_keeps_door_channels_consistent(k: int, flip: bool) -> None:
    g = furnished_room()
    idm = np.zeros((64, 64), np.float32)
    x = torch.from_numpy(furniture_input(idm, g.interior, g.door_h, g.door_v)[None])
    y = torch.from_numpy((g.cells == Cell.FURN).astype(np.int64)[None])
    xa, ya, _ = augment_maps(x, y, None, k, flip, swap=(2, 3))
    # the augmented input must be the input of some rotated / mirrored room with the same labels
    matches = []
    for kk in range(4):
        t = transform_grid(g, kk, flip)
        ref = furniture_input(idm, t.interior, t.door_h, t.door_v)
        if np.array_equal(ref, xa[0].numpy()) and np.array_equal(t.cells == Cell.FURN, ya[0].numpy() == 1):
            matches.append(kk)
    assert len(matches) == 1


def test_endpoint_doors_put_a_door_where_the_walk_starts(models: CascadeModels) -> None:
    from w2m_core.cascade import CascadeParams
    from w2m_core.grid import door_segments

    prep = prepare_walk(rectangle_loop(4, 3))
    start = prep.walk_grid.xy_m[[0, -1]][None]
    (plain,) = run_cascade(models, prep.idm[None], CascadeParams(), endpoints_m=start)
    (with_ends,) = run_cascade(
        models, prep.idm[None], CascadeParams(endpoint_door_radius_m=1.0), endpoints_m=start
    )
    near = [d for d in door_segments(with_ends[0]) if d.distance(Point(start[0, 0])) <= 1.0]
    assert near, "a door near the walk's start"
    assert len(door_segments(with_ends[0])) >= len(door_segments(plain[0]))
