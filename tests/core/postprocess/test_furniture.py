import numpy as np
import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.postprocess import drop_isolated_furniture


def _m(rows: list[str]) -> np.ndarray:
    """A mask from strings, first string = row 0."""
    return np.array([[ch == "#" for ch in r] for r in rows], dtype=bool)


def test_isolated_cells_are_dropped() -> None:
    furn = _m(
        [
            "#...#",
            "....#",
            "..#..",
            ".#...",
            "##..#",
        ]
    )
    expected = _m(
        [
            "....#",  # (0, 0) alone; (0, 4) and (1, 4) keep each other
            "....#",
            ".....",  # (2, 2) touches (3, 1) only diagonally
            ".#...",
            "##...",  # (4, 4) alone
        ]
    )
    out = drop_isolated_furniture(furn, np.ones_like(furn))
    np.testing.assert_array_equal(out, expected)


def test_furniture_outside_the_interior_is_cleared_first() -> None:
    furn = _m(
        [
            "###.",
            "....",
            "##..",
            "....",
        ]
    )
    interior = _m(
        [
            "##..",
            "....",
            "####",
            "####",
        ]
    )
    # (0, 2) is outside; (0, 0)-(0, 1) stay; (2, 0)-(2, 1) stay.
    expected = _m(
        [
            "##..",
            "....",
            "##..",
            "....",
        ]
    )
    np.testing.assert_array_equal(drop_isolated_furniture(furn, interior), expected)
    # A cell whose only furniture neighbour lies outside becomes isolated and is dropped.
    interior[0, 0] = False
    expected[0, :] = False
    np.testing.assert_array_equal(drop_isolated_furniture(furn, interior), expected)


def test_empty_and_full() -> None:
    z = np.zeros((4, 4), dtype=bool)
    assert not drop_isolated_furniture(z, ~z).any()
    assert drop_isolated_furniture(~z, ~z).all()
    assert not drop_isolated_furniture(~z, z).any()


def test_does_not_modify_input() -> None:
    furn = _m(["#..", "...", "..#"])
    before = furn.copy()
    drop_isolated_furniture(furn, np.ones_like(furn))
    np.testing.assert_array_equal(furn, before)


def test_shape_mismatch_raises() -> None:
    with pytest.raises(InvalidInputError, match="same"):
        drop_isolated_furniture(np.zeros((3, 3), bool), np.zeros((3, 4), bool))
