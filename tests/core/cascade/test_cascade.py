"""The cascade on untrained (random but seeded) networks: shapes, invariants, batching."""

import itertools

import numpy as np
import pytest
import torch
from shapely.geometry import Point
from torch_geometric.data import Batch  # type: ignore[import-untyped]

from tests.common import furnished_room, rectangle_loop
from w2m_core.cascade import (
    CascadeModels,
    CascadeParams,
    DoorPooling,
    cascade_method,
    door_cell_maps,
    furniture_input,
    pool_door_probabilities,
    run_cascade,
)
from w2m_core.errors import InvalidInputError
from w2m_core.grid import segments_from_cells, transform_grid
from w2m_core.nn import (
    N_END_FEATURES,
    N_NODE_FEATURES,
    N_WALK_CHANNELS,
    DoorGCN,
    UNet,
    n_walks_node_features,
    room_walk_maps,
)
from w2m_core.params import GridParams
from w2m_core.pipeline import plan_many, plan_walks, prepare_walk
from w2m_core.training import augment_maps
from w2m_core.types import Cell, Seg, Walk
from w2m_core.vectorise import grid_to_plan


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
    from w2m_core.grid import door_segments

    prep = prepare_walk(rectangle_loop(4, 3))
    start = prep.walk_grid.xy_m[[0, -1]][None]
    # a threshold the untrained door network never reaches: only the endpoint rule makes doors
    never = 0.999
    plain_params = CascadeParams(door_threshold=never, endpoint_door_radius_m=0.0)
    (plain,) = run_cascade(models, prep.idm[None], plain_params, endpoints_m=start)
    (with_ends,) = run_cascade(
        models,
        prep.idm[None],
        CascadeParams(door_threshold=never, endpoint_door_radius_m=3.0),
        endpoints_m=start,
    )
    assert door_segments(plain[0]) == []
    doors = door_segments(with_ends[0])
    assert len(doors) == 1, "one door, at the walk's start (which is also its end)"
    assert doors[0].length == pytest.approx(1.0)  # normalised to four segments
    # the untrained footprint is ragged: the nearest wall segment (0.45 m) is a one-segment corner
    # step, so the door goes on the nearest straight run instead
    assert doors[0].distance(Point(start[0, 0])) <= 1.0


# ---------------------------------------------------------------- several walks of one room
def _l_walk() -> Walk:
    corners = np.array([[0, 0], [5, 0], [5, 2], [2, 2], [2, 4], [0, 4], [0, 0]], float)
    pts = np.concatenate([np.linspace(a, b, 40, endpoint=False) for a, b in itertools.pairwise(corners)])
    return Walk(np.arange(len(pts)) * 0.1, pts)


def _moved(w: Walk, deg: float, shift: tuple[float, float]) -> Walk:
    t = np.deg2rad(deg)
    r = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    return Walk(w.t_s, w.xy_m @ r.T + np.asarray(shift))


def test_one_walk_plan_is_the_single_walk_cascade(models: CascadeModels) -> None:
    """The pipeline's one-walk path equals the cascade as it was called before several walks."""
    for walk in (rectangle_loop(4, 3), _l_walk()):
        plan = plan_walks([walk], cascade_method(models), "test")
        prep = prepare_walk(walk)
        ((grid, conf),) = run_cascade(models, prep.idm[None], endpoints_m=prep.walk_grid.xy_m[[0, -1]][None])
        ref = grid_to_plan(grid, prep.transform, prep.idm, "test", conf, walks_grid=(prep.walk_grid,))
        for name in ("cells", "seg_h", "seg_v"):
            assert np.array_equal(getattr(plan.grid, name), getattr(ref.grid, name))
        assert plan.confidence is not None and ref.confidence is not None
        for name in ("interior_prob", "furniture_prob", "door_prob_h", "door_prob_v"):
            assert np.array_equal(getattr(plan.confidence, name), getattr(ref.confidence, name))
        assert plan.footprint.equals(ref.footprint) and plan.door_confidences == ref.door_confidences


@pytest.mark.parametrize("pooling", ["max", "mean", "noisy_or", "fused"])
def test_every_pooling_rule_leaves_one_walk_alone(models: CascadeModels, pooling: DoorPooling) -> None:
    idm = _idm_batch()
    plain = run_cascade(models, idm)
    params = CascadeParams(door_pooling=pooling, fused_interior_threshold=0.9)  # not for one walk
    pooled = run_cascade(models, idm, params, walk_idms=[m[None] for m in idm])
    for (g0, c0), (g1, c1) in zip(plain, pooled, strict=True):
        assert np.array_equal(g0.seg_h, g1.seg_h) and np.array_equal(c0.door_prob_v, c1.door_prob_v)


def test_doors_are_pooled_over_the_walks(models: CascadeModels) -> None:
    """Two copies of one walk pool to that walk (max, mean); a blank second walk halves the mean."""
    idm = _idm_batch()[:1]
    ((_, c1),) = run_cascade(models, idm)
    twice = [np.stack([idm[0], idm[0]])]
    for pooling in ("max", "mean"):
        ((_, c2),) = run_cascade(models, idm, CascadeParams(door_pooling=pooling), walk_idms=twice)
        assert np.allclose(c2.door_prob_h, c1.door_prob_h, atol=1e-6)
    blank = np.zeros_like(idm[0])
    ((_, cb),) = run_cascade(
        models, idm, CascadeParams(door_pooling="mean"), walk_idms=[np.stack([idm[0], blank])]
    )
    # the blank walk's own door probabilities, on the same (fused) footprint
    ((_, c0),) = run_cascade(models, idm, CascadeParams(door_pooling="mean"), walk_idms=[blank[None]])
    on = c1.door_prob_h > 0
    assert np.allclose(cb.door_prob_h[on], (c1.door_prob_h[on] + c0.door_prob_h[on]) / 2, atol=1e-5)


class _SpreadWalk(torch.nn.Module):
    """A stand-in footprint network: interior logits that fall off with the distance from the walk."""

    in_channels = 1

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        spread = torch.nn.functional.avg_pool2d(x, 9, stride=1, padding=4)
        return torch.cat([torch.zeros_like(spread), 40.0 * spread - 2.0], dim=1)


def _stand_in(models: CascadeModels, fused: torch.nn.Module | None) -> CascadeModels:
    """The shipped door and furniture networks behind a stand-in footprint network (and fused one)."""
    return CascadeModels(
        _SpreadWalk(),  # type: ignore[arg-type]
        models.doors,
        models.furniture,
        "test",
        footprint_fused=fused,  # type: ignore[arg-type]
    ).eval()


def test_the_fused_interior_threshold_applies_to_several_walks(models: CascadeModels) -> None:
    m = _stand_in(models, _SpreadWalk())
    idm = _idm_batch()[:1]
    ((single, c1),) = run_cascade(m, idm)
    twice = [np.stack([idm[0], idm[0]])]
    # two copies of one walk at the one-walk threshold: the one-walk plan
    ((same, _),) = run_cascade(m, idm, CascadeParams(fused_interior_threshold=0.5), walk_idms=twice)
    assert np.array_equal(same.cells, single.cells) and np.array_equal(same.seg_h, single.seg_h)
    # a higher threshold for several walks: a smaller footprint from the same probabilities
    ((tight, c2),) = run_cascade(m, idm, CascadeParams(fused_interior_threshold=0.9), walk_idms=twice)
    assert 0 < tight.interior.sum() < single.interior.sum()
    assert np.array_equal(c1.interior_prob, c2.interior_prob)


class _Everywhere(torch.nn.Module):
    """A stand-in footprint network that puts every cell inside."""

    in_channels = 1

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.cat([torch.zeros_like(x), torch.full_like(x, 5.0)], dim=1)


def test_rooms_with_several_walks_read_the_fused_footprint_network(models: CascadeModels) -> None:
    """One walk reads ``footprint``, several read ``footprint_fused``; without one, several walks
    read ``footprint`` at ``single_network_fused_threshold``, whatever ``fused_interior_threshold`` says."""
    idm = _idm_batch()[:1]
    twice = [np.stack([idm[0], idm[0]])]
    m = _stand_in(models, _Everywhere())
    ((one, c1),) = run_cascade(m, idm)
    ((two, c2),) = run_cascade(m, idm, walk_idms=twice)
    assert bool(c2.interior_prob.min() > 0.99) and float(c1.interior_prob.min()) < 0.5
    assert two.interior.sum() > one.interior.sum()
    legacy = _stand_in(models, None)
    ((at_07, _),) = run_cascade(legacy, idm, CascadeParams(fused_interior_threshold=0.7), walk_idms=twice)
    ((at_05, _),) = run_cascade(legacy, idm, CascadeParams(fused_interior_threshold=0.5), walk_idms=twice)
    assert np.array_equal(at_05.cells, at_07.cells)
    assert at_07.interior.sum() < one.interior.sum()  # the default 0.6 is tighter than the one-walk 0.5
    # its own threshold: at 0.5, two copies of one walk give the one-walk footprint
    loose = CascadeParams(single_network_fused_threshold=0.5)
    ((same, _),) = run_cascade(legacy, idm, loose, walk_idms=twice)
    assert np.array_equal(same.cells, one.cells)


class _AllDoors(torch.nn.Module):
    """A stand-in door network for several walks that calls every boundary segment a door."""

    n_node_features = n_walks_node_features()

    def forward(self, data: Batch) -> torch.Tensor:
        assert data.x.shape[1] == self.n_node_features  # one graph per room, reading every walk
        n = data.x.shape[0]
        return torch.stack([torch.zeros(n), torch.full((n,), 5.0)], dim=1)


def test_rooms_with_several_walks_read_the_fused_door_network(models: CascadeModels) -> None:
    """In one batch, a one-walk room's doors come from ``doors``, a two-walk room's from ``doors_fused``."""
    idm = _idm_batch()[:2]
    with_fused = CascadeModels(
        models.footprint,
        models.doors,
        models.furniture,
        "test",
        dict(models.temperatures),
        doors_fused=_AllDoors(),  # type: ignore[arg-type]
    )
    walks = [idm[0][None], np.stack([idm[1], idm[1]])]
    (one, c_one), (_, c_two) = run_cascade(with_fused, idm, walk_idms=walks)
    ((plain_one, plain_c),) = run_cascade(models, idm[:1])
    assert np.array_equal(one.seg_h, plain_one.seg_h)
    assert np.array_equal(c_one.door_prob_h, plain_c.door_prob_h)
    on_loop = np.concatenate([(c_two.door_prob_h > 0).ravel(), (c_two.door_prob_v > 0).ravel()])
    probs = np.concatenate([c_two.door_prob_h.ravel(), c_two.door_prob_v.ravel()])[on_loop]
    assert probs.size > 0 and bool(probs.min() > 0.99)
    # without a fused door network the two-walk room reads the single-walk one
    ((_, c_plain_two),) = run_cascade(models, idm[1:], walk_idms=walks[1:])
    assert float(c_plain_two.door_prob_h.max()) < 0.99


def test_pool_door_probabilities_known_values() -> None:
    p = np.array([[0.2, 0.9, 0.0], [0.6, 0.5, 0.0]], np.float32)
    assert np.allclose(pool_door_probabilities(p, "max"), [0.6, 0.9, 0.0])
    assert np.allclose(pool_door_probabilities(p, "mean"), [0.4, 0.7, 0.0])
    assert np.allclose(pool_door_probabilities(p, "noisy_or"), [0.68, 0.95, 0.0])
    assert np.array_equal(pool_door_probabilities(p[:1], "noisy_or"), p[0])  # one walk: unchanged
    with pytest.raises(InvalidInputError, match="nothing to pool"):
        pool_door_probabilities(p, "fused")
    with pytest.raises(InvalidInputError, match="expected"):
        pool_door_probabilities(np.zeros((0, 3), np.float32), "max")


def test_bad_pooling_inputs(models: CascadeModels) -> None:
    with pytest.raises(InvalidInputError, match="door_pooling"):
        CascadeParams(door_pooling="median")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="fused_interior_threshold"):
        CascadeParams(fused_interior_threshold=1.0)
    idm = _idm_batch()
    with pytest.raises(InvalidInputError, match="rooms"):
        run_cascade(models, idm, walk_idms=[m[None] for m in idm[:2]])
    with pytest.raises(InvalidInputError, match=r"walk_idms\[0\]"):
        run_cascade(models, idm, walk_idms=[m for m in idm])


def test_mixed_batch_of_one_and_three_walk_rooms(models: CascadeModels) -> None:
    w, r = _l_walk(), rectangle_loop(5.0, 2.0)
    rooms = [[r], [w, _moved(w, 90.0, (3.0, 4.0)), _moved(w, 200.0, (-2.0, 0.0))], [w]]
    plans = plan_many(rooms, cascade_method(models), "test")
    assert [p.n_walks for p in plans] == [1, 3, 1]
    for k in (0, 2):
        single = plan_walks(rooms[k], cascade_method(models), "test")
        assert np.array_equal(single.grid.cells, plans[k].grid.cells)
        assert np.array_equal(single.grid.seg_h, plans[k].grid.seg_h)
    # the three walks are the same loop: the fused footprint is the one-walk footprint
    inter = plans[1].footprint.intersection(plans[2].footprint).area
    assert inter / plans[1].footprint.union(plans[2].footprint).area > 0.9


def test_wall_snapping_only_moves_walls_inward(models: CascadeModels) -> None:
    """The snapping only moves walls inward (the plan's interior shrinks or stays); it is checked."""
    prep = prepare_walk(rectangle_loop(4, 3))
    ends = prep.walk_grid.xy_m[[0, -1]][None]
    ((plain, _),) = run_cascade(models, prep.idm[None], CascadeParams(), endpoints_m=ends)
    ((snapped, _),) = run_cascade(
        models, prep.idm[None], CascadeParams(snap_walls_to_ends_m=0.75), endpoints_m=ends
    )
    assert snapped.interior.sum() <= plain.interior.sum()  # walls only ever move inward
    with pytest.raises(InvalidInputError, match="snap_walls_to_ends_m"):
        CascadeParams(snap_walls_to_ends_m=-0.1)


def test_endpoint_doors_are_for_one_walk_rooms_unless_asked(models: CascadeModels) -> None:
    from w2m_core.grid import door_segments

    prep = prepare_walk(rectangle_loop(4, 3))
    ends = np.concatenate([prep.walk_grid.xy_m[[0, -1]]] * 2)[None]
    twice = [np.stack([prep.idm, prep.idm])]
    never = CascadeParams(door_threshold=0.999, fused_door_threshold=0.999)
    ((fused, _),) = run_cascade(models, prep.idm[None], never, endpoints_m=ends, walk_idms=twice)
    assert door_segments(fused) == []  # the default radius applies to one-walk rooms only
    asked = CascadeParams(door_threshold=0.999, fused_door_threshold=0.999, fused_endpoint_door_radius_m=3.0)
    ((with_ends, _),) = run_cascade(models, prep.idm[None], asked, endpoints_m=ends, walk_idms=twice)
    assert len(door_segments(with_ends)) == 1


class _ReadsEnds(torch.nn.Module):
    """A stand-in v2 door network: a door wherever a walk end lies within 0.5 m along the wall and 1.5 m across."""

    n_node_features = N_NODE_FEATURES + N_END_FEATURES

    def forward(self, data: Batch) -> torch.Tensor:
        assert data.x.shape[1] == self.n_node_features
        near = (data.x[:, -2] <= 0.25) & (data.x[:, -1] <= 0.75)  # 0.5 m and 1.5 m / END_REACH_M
        return torch.stack([torch.zeros(len(near)), torch.where(near, 5.0, -5.0)], dim=1)


class _SpreadWalk4(_SpreadWalk):
    """:class:`_SpreadWalk` reading the inverse-distance map of the four walk channels."""

    in_channels = N_WALK_CHANNELS

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(x[:, :1])


def _v2_models(
    doors: torch.nn.Module | None = None, footprint: torch.nn.Module | None = None
) -> CascadeModels:
    torch.manual_seed(3)
    return CascadeModels(
        footprint if footprint is not None else UNet(N_WALK_CHANNELS, 2, width=4),  # type: ignore[arg-type]
        doors if doors is not None else DoorGCN(n_node_features=N_NODE_FEATURES + N_END_FEATURES),  # type: ignore[arg-type]
        UNet(N_WALK_CHANNELS + 3, 2, width=4),
        "test-v2",
    ).eval()


def test_a_v2_model_set_plans_rooms_of_one_and_of_two_walks() -> None:
    """The walk channels reach the networks of one-walk and fused rooms alike; the plans are well formed."""
    m = _v2_models()
    loop = rectangle_loop(4, 3)
    plans = plan_many([[loop], [loop, rectangle_loop(4, 3)]], cascade_method(m), m.version)
    assert [p.n_walks for p in plans] == [1, 2]
    for p in plans:
        assert p.confidence is not None and p.confidence.interior_prob.shape == (64, 64)


def test_a_v2_model_set_needs_the_walk_channels() -> None:
    prep = prepare_walk(rectangle_loop(4, 3))
    with pytest.raises(InvalidInputError, match="walk_maps"):
        run_cascade(_v2_models(), prep.idm[None], endpoints_m=prep.walk_grid.xy_m[[0, -1]][None])


def test_the_v2_door_network_reads_each_walks_own_ends() -> None:
    """A door network that calls a door only where a walk end lies: the door comes out at the walk's start."""
    loop_walk = rectangle_loop(4, 3)
    prep = prepare_walk(loop_walk)
    m = _v2_models(_ReadsEnds(), _SpreadWalk4())
    maps = room_walk_maps(prep.idm, [prep.walk_grid], GridParams())
    ends = prep.walk_grid.xy_m[[0, -1]]
    ((grid, conf),) = run_cascade(
        m,
        prep.idm[None],
        CascadeParams(endpoint_door_radius_m=0.0),
        endpoints_m=ends[None],
        walk_maps=maps[None],
    )
    c = 0.25
    ih, jh = np.nonzero(grid.door_h)  # horizontal segment (i, j): y = i c, x in [j c, (j + 1) c]
    iv, jv = np.nonzero(grid.door_v)  # vertical segment (i, j): x = j c, y in [i c, (i + 1) c]
    mids = np.concatenate([np.c_[(jh + 0.5) * c, ih * c], np.c_[jv * c, (iv + 0.5) * c]])
    assert len(mids) >= 4  # one door of 1 m (door_width_segments), at least
    nearest = np.min(np.hypot(*(mids[:, None, :] - ends[None]).transpose(2, 0, 1)), axis=1)
    # every door segment lies by the walk's ends (the stand-in's walls run 1.25 m outside the walk;
    # the room's far walls are more than 4 m away)
    assert float(nearest.max()) <= 2.0
    assert float(max(conf.door_prob_h.max(), conf.door_prob_v.max())) > 0.99


class _FurnitureEverywhere(torch.nn.Module):
    """A stand-in furniture network that calls every cell furniture."""

    in_channels = 4

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = torch.zeros_like(x[:, :1])
        return torch.cat([z, z + 5.0], dim=1)


def test_walked_cells_are_not_furniture_within_the_clearance(models: CascadeModels) -> None:
    """With a clearance, no furniture cell lies within it of the walk (idm > 1 - clearance / cutoff)."""
    m = CascadeModels(_Everywhere(), models.doors, _FurnitureEverywhere(), "test").eval()  # type: ignore[arg-type]
    idm = _idm_batch()[:1]
    near = idm[0] > 0.5  # within 0.25 m of the walk (cut-off 0.5 m)
    ((called, _),) = run_cascade(m, idm)
    assert (called.cells[near] == Cell.FURN).any()  # the network's call, without a clearance
    ((cleared, _),) = run_cascade(m, idm, CascadeParams(furniture_walk_clearance_m=0.25))
    assert not (cleared.cells[near] == Cell.FURN).any()
    far = called.interior & (idm[0] == 0)
    assert np.array_equal(cleared.cells[far], called.cells[far])  # away from the walk, unchanged
    with pytest.raises(InvalidInputError, match="idm_cutoff_m"):
        run_cascade(m, idm, CascadeParams(furniture_walk_clearance_m=0.6))


def test_the_pooled_door_threshold_applies_to_several_walks_only(models: CascadeModels) -> None:
    idm = _idm_batch()[:1]
    twice = [np.stack([idm[0], idm[0]])]
    ((single, conf),) = run_cascade(models, idm, CascadeParams(door_threshold=0.3))
    assert single.door_h.any() or single.door_v.any()
    assert max(conf.door_prob_h.max(), conf.door_prob_v.max()) < 0.99
    # None: a pooled room of two copies uses door_threshold, as one walk does
    ((same, _),) = run_cascade(models, idm, CascadeParams(door_threshold=0.3), walk_idms=twice)
    assert np.array_equal(same.seg_h, single.seg_h) and np.array_equal(same.seg_v, single.seg_v)
    strict = CascadeParams(door_threshold=0.3, pooled_door_threshold=0.99)
    ((pooled, _),) = run_cascade(models, idm, strict, walk_idms=twice)
    assert not (pooled.door_h.any() or pooled.door_v.any())
    ((alone, _),) = run_cascade(models, idm, strict)  # one walk: door_threshold still
    assert np.array_equal(alone.seg_h, single.seg_h)
    with pytest.raises(InvalidInputError, match="pooled_door_threshold"):
        CascadeParams(pooled_door_threshold=1.0)


class _RecordsInput(torch.nn.Module):
    """A stand-in fused footprint network of the walk channels that keeps the shape it was given."""

    in_channels = N_WALK_CHANNELS

    def __init__(self) -> None:
        super().__init__()
        self.shapes: list[tuple[int, ...]] = []

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        self.shapes.append(tuple(x.shape))
        return torch.cat([torch.zeros_like(x[:, :1]), 5.0 * x[:, :1] - 2.0], dim=1)


def test_a_walk_channel_fused_network_reads_the_fused_walk_channels() -> None:
    """Cascade v2.1: rooms of several walks go to a fused network of four input maps; one walk does not."""
    fused = _RecordsInput()
    m = _v2_models()
    m.footprint_fused = fused  # type: ignore[assignment]
    loop = rectangle_loop(4, 3)
    plans = plan_many([[loop], [loop, rectangle_loop(4, 3)]], cascade_method(m), m.version)
    assert fused.shapes == [(1, N_WALK_CHANNELS, 64, 64)]  # the two-walk room only
    assert plans[1].grid.interior.any() and plans[1].n_walks == 2
