"""Fused training samples: 2-4 walks registered as at inference, drawn in the room's grid frame."""

import numpy as np

from w2m_core.synth.dataset import SampleSpec, make_sample
from w2m_core.synth.fused import fused_training_sample


def test_fused_samples_cover_the_first_walk_and_are_deterministic() -> None:
    spec = SampleSpec(family="complex", seed=0)
    seen = set()
    for k in range(6):
        a = fused_training_sample(k, spec, np.random.default_rng([0, k]))
        b = fused_training_sample(k, spec, np.random.default_rng([0, k]))
        assert np.array_equal(a.idm, b.idm) and (a.n_walks, a.n_fused) == (b.n_walks, b.n_fused)
        assert 2 <= a.n_walks <= 4 and 1 <= a.n_fused <= a.n_walks
        assert a.idm.shape == (64, 64) and a.idm.dtype == np.float32
        assert float(a.idm.min()) >= 0.0 and float(a.idm.max()) <= 1.0
        # the first walk is the data set's own, and the fused map is at least its map
        first = make_sample(k, spec).idm[0]
        assert np.all(a.idm >= first)
        assert np.array_equal(a.sample.grid.cells, make_sample(k, spec).grid.cells)
        seen.add(a.north_up)
    assert seen == {True, False}  # both kinds of heading are drawn


def test_a_fused_sample_with_exact_registration_is_the_union_of_its_walks() -> None:
    """Walks that register exactly land where they were simulated: the map of their union."""
    spec = SampleSpec(family="complex", seed=0)
    for k in range(12):
        fs = fused_training_sample(k, spec, np.random.default_rng([1, k]))
        if fs.n_fused == fs.n_walks:
            union = fs.sample.idm[: fs.n_walks].max(axis=0)
            # registration errors are a few tenths of a metre: most of the union's cells agree
            assert np.mean(np.abs(fs.idm - union) < 0.25) > 0.9
            return
    raise AssertionError("no sample among 12 fused all its walks")
