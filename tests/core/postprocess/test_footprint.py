import itertools

import numpy as np
import pytest

from w2m_core import postprocess
from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid import extract_boundary_loop, largest_component, wall_masks


def _rectangle(n: int = 16) -> np.ndarray:
    m = np.zeros((n, n), dtype=bool)
    m[3:13, 4:14] = True  # rows 3..12, cols 4..13: 10 x 10 cells
    return m


def _noisy_rectangle() -> tuple[np.ndarray, np.ndarray]:
    truth = _rectangle()
    pred = truth.copy()
    # pepper: isolated OUT cells inside
    for i, j in [(5, 6), (7, 10), (10, 8), (11, 12)]:
        pred[i, j] = False
    # salt: isolated IN cells well outside (no neighbour, not even diagonal, of anything IN)
    for i, j in [(0, 0), (1, 8), (14, 1), (15, 15), (8, 1)]:
        pred[i, j] = True
    # jagged edge: notches one cell deep along the top row of the rectangle
    for j in (5, 7, 9, 11):
        pred[12, j] = False
    # and a notch two cells deep on the left side
    pred[6:8, 4] = False
    return truth, pred


def _all_labelings(shape: tuple[int, int]) -> np.ndarray:
    k = shape[0] * shape[1]
    bits = np.array(list(itertools.product([False, True], repeat=k)), dtype=bool)
    return bits.reshape(-1, *shape)


def _energies(labs: np.ndarray, pred: np.ndarray, params: postprocess.FootprintRegParams) -> np.ndarray:
    cost_in, cost_out = postprocess.footprint_unary_costs(pred, params)
    data = np.where(labs, cost_in, cost_out).sum(axis=(1, 2))
    cuts = (labs[:, 1:] != labs[:, :-1]).sum(axis=(1, 2)) + (labs[:, :, 1:] != labs[:, :, :-1]).sum(
        axis=(1, 2)
    )
    return np.asarray(data + params.gamma_border * cuts)


def test_noisy_rectangle_comes_back_as_the_rectangle() -> None:
    truth, pred = _noisy_rectangle()
    out = postprocess.regularise_footprint(pred)
    np.testing.assert_array_equal(out, truth)


def test_noisy_probability_rectangle_comes_back_as_the_rectangle() -> None:
    truth, pred = _noisy_rectangle()
    rng = np.random.default_rng(0)
    # OUT cells need a clearly low probability: with cost_out = 4 p and cost_in = 1 - p a cell is
    # indifferent at p = 0.2, and the rectangle's 40 border edges (cost 80) must be paid for.
    p = np.where(pred, rng.uniform(0.8, 1.0, pred.shape), rng.uniform(0.0, 0.05, pred.shape))
    np.testing.assert_array_equal(postprocess.regularise_footprint(p), truth)


def test_probability_map_leans_in_above_one_fifth() -> None:
    # No smoothness: each cell is IN exactly when 4 p > 1 - p, i.e. p > 0.2.
    p = np.array([[0.1, 0.19], [0.21, 0.6]])
    params = postprocess.FootprintRegParams(gamma_border=0.0)
    cut = postprocess.graph_cut_labels(*postprocess.footprint_unary_costs(p, params), params.gamma_border)
    assert cut.tolist() == [[False, False], [True, True]]


def test_result_is_locally_and_globally_better() -> None:
    truth, pred = _noisy_rectangle()
    params = postprocess.FootprintRegParams()
    out = postprocess.regularise_footprint(pred, params)
    e = postprocess.mrf_energy(out, pred, params)
    assert e <= postprocess.mrf_energy(pred, pred, params)
    assert e <= postprocess.mrf_energy(truth, pred, params)
    rng = np.random.default_rng(1)
    for _ in range(200):
        flipped = out.copy()
        i, j = rng.integers(0, out.shape[0], size=2)
        flipped[i, j] = ~flipped[i, j]
        assert e <= postprocess.mrf_energy(flipped, pred, params) + 1e-12


def test_energy_known_value() -> None:
    truth, pred = _noisy_rectangle()
    # truth vs pred: 4 + 4 + 2 pepper/notch cells labelled IN at 1 each, 5 specks OUT at 4 each;
    # the truth's border is 40 unit edges (none on the grid border).
    assert postprocess.mrf_energy(truth, pred) == pytest.approx(10 * 1.0 + 5 * 4.0 + 40 * 2.0)


@pytest.mark.parametrize("shape", [(3, 3), (4, 4)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_graph_cut_equals_brute_force_minimum(shape: tuple[int, int], seed: int) -> None:
    rng = np.random.default_rng(seed)
    labs = _all_labelings(shape)
    for params in (postprocess.FootprintRegParams(), postprocess.FootprintRegParams(3.0, 2.0, 1.5)):
        for pred in (rng.random(shape) < 0.5, rng.random(shape)):
            cost_in, cost_out = postprocess.footprint_unary_costs(pred, params)
            cut = postprocess.graph_cut_labels(cost_in, cost_out, params.gamma_border)
            brute = _energies(labs, pred, params).min()
            assert postprocess.mrf_energy(cut, pred, params) == pytest.approx(brute, abs=1e-9)


def test_graph_cut_known_answers_3x3() -> None:
    params = postprocess.FootprintRegParams()
    labs = _all_labelings((3, 3))
    # A lone IN cell in the centre: keeping it costs 4 borders x 2 = 8, dropping it costs 4.
    speck = np.zeros((3, 3), dtype=bool)
    speck[1, 1] = True
    cut = postprocess.graph_cut_labels(*postprocess.footprint_unary_costs(speck, params), params.gamma_border)
    assert not cut.any()
    assert _energies(labs, speck, params).min() == pytest.approx(4.0)
    # A full square with its centre predicted OUT: filling costs 1, the hole would cost 8.
    ring = ~speck
    cut = postprocess.graph_cut_labels(*postprocess.footprint_unary_costs(ring, params), params.gamma_border)
    assert cut.all()
    assert _energies(labs, ring, params).min() == pytest.approx(1.0)


def _protrusion(length: int) -> np.ndarray:
    m = np.zeros((16, 16), dtype=bool)
    m[2:8, 2:12] = True  # 6 x 10 block, top edge at row 7
    m[8 : 8 + length, 6] = True  # one-cell-thin protrusion upwards
    return m


@pytest.mark.parametrize("length", [1, 3])
def test_thin_protrusion_follows_the_gammas(length: int) -> None:
    pred = _protrusion(length)
    body = pred.copy()
    body[8:, :] = False
    # Keeping the protrusion adds 2 * length border edges; removing it costs gamma_in_to_out * length.
    # gamma_border = 1.5: keep 3 L < remove 4 L; gamma_border = 2.5: remove 4 L < keep 5 L.
    kept = postprocess.regularise_footprint(pred, postprocess.FootprintRegParams(4.0, 1.0, 1.5))
    np.testing.assert_array_equal(kept, pred)
    removed = postprocess.regularise_footprint(pred, postprocess.FootprintRegParams(4.0, 1.0, 2.5))
    np.testing.assert_array_equal(removed, body)
    # With the paper's gammas both cost 4 L: a tie, either answer has the same energy.
    out = postprocess.regularise_footprint(pred)
    assert postprocess.mrf_energy(out, pred) == pytest.approx(postprocess.mrf_energy(pred, pred))


def test_thin_notch_is_filled_with_paper_gammas() -> None:
    # The inverse asymmetry: a one-cell notch predicted OUT costs 1 per cell to fill, 2 per cell of
    # border (times 2 sides) to keep, so it is filled.
    truth = np.zeros((16, 16), dtype=bool)
    truth[2:10, 2:12] = True
    pred = truth.copy()
    pred[6:10, 6] = False
    np.testing.assert_array_equal(postprocess.regularise_footprint(pred), truth)


def test_isolated_speck_is_removed() -> None:
    pred = _rectangle()
    pred[0, 0] = True
    np.testing.assert_array_equal(postprocess.regularise_footprint(pred), _rectangle())


def test_hole_is_filled() -> None:
    ring = _rectangle()
    ring[5:11, 6:12] = False  # a 6 x 6 hole: the MRF keeps it, postprocess.close_wall_loop fills it
    out = postprocess.close_wall_loop(ring)
    np.testing.assert_array_equal(out, _rectangle())
    np.testing.assert_array_equal(postprocess.regularise_footprint(ring), _rectangle())


def test_diagonal_connection_is_repaired_into_one_loop() -> None:
    m = np.zeros((12, 12), dtype=bool)
    m[1:5, 1:5] = True
    m[5:9, 5:9] = True  # touches the first square only at the corner between (4, 4) and (5, 5)
    out = postprocess.close_wall_loop(m)
    expected = m.copy()
    expected[4, 5] = True  # both gap cells have 4 IN 8-neighbours: the lower row wins
    np.testing.assert_array_equal(out, expected)
    loop = extract_boundary_loop(out)
    wall_h, wall_v = wall_masks(out)
    assert len(loop) == wall_h.sum() + wall_v.sum()  # one loop runs along every wall


def test_regularise_keeps_both_diagonal_squares_in_one_loop() -> None:
    m = np.zeros((12, 12), dtype=bool)
    m[1:5, 1:5] = True
    m[5:9, 5:9] = True
    out = postprocess.regularise_footprint(m)
    assert out[m].all()  # the MRF only grows it here (it fills part of the two concave corners)
    assert (largest_component(out) == out).all()
    loop = extract_boundary_loop(out)
    wall_h, wall_v = wall_masks(out)
    assert len(loop) == wall_h.sum() + wall_v.sum()


def test_regularise_repairs_a_diagonal_the_mrf_leaves() -> None:
    # With bridging as dear as shrinking, the MRF keeps the two squares touching at a corner and
    # postprocess.close_wall_loop adds the single bridge cell.
    m = np.zeros((12, 12), dtype=bool)
    m[1:5, 1:5] = True
    m[5:9, 5:9] = True
    out = postprocess.regularise_footprint(
        m, postprocess.FootprintRegParams(gamma_in_to_out=4.0, gamma_out_to_in=4.0)
    )
    expected = m.copy()
    expected[4, 5] = True
    np.testing.assert_array_equal(out, expected)


def test_close_wall_loop_keeps_one_cell_necks() -> None:
    m = np.zeros((12, 12), dtype=bool)
    m[1:5, 1:5] = True
    m[1:5, 7:11] = True
    m[2, 5:7] = True  # one-cell-wide corridor of length 2
    out = postprocess.close_wall_loop(m)
    np.testing.assert_array_equal(out, m)
    loop = extract_boundary_loop(out)
    wall_h, wall_v = wall_masks(out)
    assert len(loop) == wall_h.sum() + wall_v.sum()


def test_close_wall_loop_keeps_largest_component() -> None:
    m = np.zeros((10, 10), dtype=bool)
    m[0:2, 0:2] = True
    m[5:9, 5:9] = True
    expected = np.zeros_like(m)
    expected[5:9, 5:9] = True
    np.testing.assert_array_equal(postprocess.close_wall_loop(m), expected)


def test_close_wall_loop_fills_pinch_inside_one_component() -> None:
    # A C-shaped component whose tip touches its own base diagonally: the enclosed background cell
    # reaches the outside only through a corner, so it is a hole and is filled.
    m = np.array(
        [
            [1, 1, 1, 0],
            [0, 0, 1, 0],
            [1, 0, 1, 0],
            [0, 1, 1, 0],
        ],
        dtype=bool,
    )[::-1]
    out = postprocess.close_wall_loop(m)
    loop = extract_boundary_loop(out)
    wall_h, wall_v = wall_masks(out)
    assert len(loop) == wall_h.sum() + wall_v.sum()
    assert out.sum() >= largest_component(m).sum()


def test_empty_input_raises() -> None:
    with pytest.raises(EmptyGeometryError, match="empty"):
        postprocess.regularise_footprint(np.zeros((8, 8), dtype=bool))
    with pytest.raises(EmptyGeometryError, match="no IN cell"):
        postprocess.close_wall_loop(np.zeros((8, 8), dtype=bool))
    p = np.zeros((8, 8))
    p[3, 3] = 0.5  # keeping it costs 8, dropping it 2
    with pytest.raises(EmptyGeometryError, match="every cell OUT"):
        postprocess.regularise_footprint(p)


def test_bad_input_raises() -> None:
    with pytest.raises(InvalidInputError, match="square"):
        postprocess.regularise_footprint(np.ones((3, 4), dtype=bool))
    with pytest.raises(InvalidInputError, match=r"\[0, 1\]"):
        postprocess.regularise_footprint(np.full((3, 3), 1.5))
    with pytest.raises(InvalidInputError, match="gamma_border"):
        postprocess.FootprintRegParams(gamma_border=-1.0)
    with pytest.raises(InvalidInputError, match="same"):
        postprocess.graph_cut_labels(np.zeros((2, 2)), np.zeros((2, 3)), 1.0)


def test_close_wall_loop_random_masks_give_one_loop_along_every_wall() -> None:
    rng = np.random.default_rng(3)
    for _ in range(100):
        m = rng.random((10, 10)) < rng.uniform(0.3, 0.7)
        if not m.any():
            continue
        out = postprocess.close_wall_loop(m)
        assert (largest_component(out) == out).all()
        wall_h, wall_v = wall_masks(out)
        assert len(extract_boundary_loop(out)) == wall_h.sum() + wall_v.sum()
        np.testing.assert_array_equal(postprocess.close_wall_loop(out), out)  # idempotent
