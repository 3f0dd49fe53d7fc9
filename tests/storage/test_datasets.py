from pathlib import Path

import numpy as np
import pytest

from storage.datasets import (
    DatasetNotFoundError,
    iter_split,
    make_dataset,
    plan_shards,
    read_manifest,
    read_shard,
)
from w2m_core.synth.dataset import SampleSpec, make_sample, split_of


def test_splits_are_disjoint_and_cover_every_room() -> None:
    plan = plan_shards(95, shard_size=10)
    seen = [i for shards in plan.values() for shard in shards for i in shard]
    assert sorted(seen) == list(range(95))
    assert {split_of(i) for i in plan["test"][0]} == {"test"}
    assert len([i for s in plan["val"] for i in s]) == 9  # 8, 18, ..., 88


def test_dataset_is_the_same_whatever_the_number_of_workers(tmp_path: Path) -> None:
    spec = SampleSpec(family="complex", seed=3)
    a = make_dataset(tmp_path / "a", spec, 24, workers=1, shard_size=5)
    b = make_dataset(tmp_path / "b", spec, 24, workers=2, shard_size=7)
    assert a["splits"]["train"]["n_samples"] == b["splits"]["train"]["n_samples"] == 20
    for split in ("train", "val", "test"):
        sa, sb = list(iter_split(tmp_path / "a", split)), list(iter_split(tmp_path / "b", split))
        assert [s.index for s in sa] == [s.index for s in sb]
        for x, y in zip(sa, sb, strict=True):
            assert np.array_equal(x.grid.cells, y.grid.cells)
            assert np.array_equal(x.grid.seg_h, y.grid.seg_h)
            assert np.array_equal(x.idm, y.idm)
            assert np.array_equal(x.walks[0].t_s, y.walks[0].t_s)


def test_shard_round_trip_keeps_labels_exactly(tmp_path: Path) -> None:
    spec = SampleSpec(family="simple", seed=1, walks_per_room=2)
    make_dataset(tmp_path, spec, 10, workers=1, shard_size=4)
    (first,) = [s for s in iter_split(tmp_path, "train", limit=1)]
    direct = make_sample(first.index, spec)
    assert np.array_equal(first.grid.cells, direct.grid.cells)
    assert np.array_equal(first.grid.seg_v, direct.grid.seg_v)
    assert len(first.walks) == 2
    assert np.allclose(first.walks[1].xy_m, direct.walks[1].xy_m, atol=1e-5)  # stored as float32
    assert np.allclose(first.idm, direct.idm, atol=1e-3)  # stored as float16
    shards = sorted((tmp_path / "train").glob("*.npz"))
    assert sum(len(read_shard(p)) for p in shards) == 8


def test_sample_is_centred_on_its_walk_and_walk_inside_room() -> None:
    s = make_sample(5, SampleSpec(family="complex", seed=0))
    xy = s.walks[0].xy_m
    centre = (xy.min(0) + xy.max(0)) / 2
    assert np.all(np.abs(centre - 8.0) <= 0.125 + 1e-9)  # whole-cell shift: within half a cell
    ij = np.floor(xy / 0.25).astype(int)
    assert s.grid.interior[ij[:, 1], ij[:, 0]].all()


def test_measured_noise_changes_the_walk_not_the_room() -> None:
    a = make_sample(2, SampleSpec(seed=4, noise="simulated"))
    b = make_sample(2, SampleSpec(seed=4, noise="measured"))
    assert a.grid.interior.sum() == b.grid.interior.sum()
    assert b.walks[0].duration_s > a.walks[0].duration_s  # standing still at both ends


def test_missing_dataset_names_the_folder(tmp_path: Path) -> None:
    with pytest.raises(DatasetNotFoundError, match="w2m data make"):
        read_manifest(tmp_path / "nope")


def test_shards_keep_each_walks_behaviour_and_older_shards_read_without(tmp_path: Path) -> None:
    from storage.datasets import write_shard
    from w2m_core.synth.walks import BEHAVIOURS, simulate_walk

    spec = SampleSpec(family="complex", seed=5, walks_per_room=2)
    samples = [make_sample(k, spec) for k in range(6)]
    assert all(len(s.behaviours) == 2 and set(s.behaviours) <= set(BEHAVIOURS) for s in samples)
    write_shard(tmp_path / "shard-00000.npz", samples)
    back = read_shard(tmp_path / "shard-00000.npz")
    assert [s.behaviours for s in back] == [s.behaviours for s in samples]
    # the behaviour drawn first is the one simulate_walk would have drawn: the same walk
    rng_a, rng_b = np.random.default_rng(1), np.random.default_rng(1)
    grid = samples[0].grid
    from w2m_core.synth.walks import draw_behaviour

    assert np.array_equal(
        simulate_walk(grid, rng_a).xy_m, simulate_walk(grid, rng_b, draw_behaviour(rng_b)).xy_m
    )
    # a shard without the key (written before behaviours were recorded) reads with none
    with np.load(tmp_path / "shard-00000.npz") as z:
        arrays = {k: z[k] for k in z.files if k != "behaviour"}
    np.savez_compressed(tmp_path / "old.npz", **arrays)
    assert all(s.behaviours == () for s in read_shard(tmp_path / "old.npz"))
