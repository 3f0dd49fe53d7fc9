"""PNG renderer: a valid picture, clear refusals, and the furniture colour exactly when there is furniture."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.image import imread
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.grid import inverse_distance_map, make_grid
from w2m_core.render import PLAN_COLOURS, render_grid_ax, render_plan_png
from w2m_core.types import CellConfidence, FloorPlanGrid, Seg, Walk

N = 32
C = 0.25


def _room(furniture: bool) -> FloorPlanGrid:
    """A 3 m x 2 m room (cells 8..20 x 8..16), a 1 m door in the bottom wall, a sofa when asked."""
    cells = np.zeros((N, N), np.uint8)
    cells[8:16, 8:20] = 1
    if furniture:
        cells[13:16, 9:13] = 2
    door_h = np.zeros((N + 1, N), bool)
    door_h[8, 10:14] = True
    return make_grid(cells, door_h=door_h, cell_size_m=C)


def _walk() -> NDArray[np.float64]:
    t = np.linspace(0, 2 * np.pi, 100)
    return np.stack([3.5 + 1.0 * np.cos(t), 3.0 + 0.6 * np.sin(t)], axis=1)


def _render(path: Path, grid: FloorPlanGrid, **kw: object) -> Path:
    walk = _walk()
    idm = inverse_distance_map(walk, n_cells=N, cell_size_m=C)
    return render_plan_png(path, idm=idm, plan_grid=grid, walk_xy_grid_m=walk, **kw)  # type: ignore[arg-type]


def _colour_fraction(png: Path, colour: str, tol: float = 6 / 255) -> float:
    rgb = imread(str(png))[..., :3]
    return float(np.mean(np.all(np.abs(rgb - np.asarray(to_rgb(colour))) <= tol, axis=-1)))


def test_writes_a_valid_png_of_sensible_size(tmp_path: Path) -> None:
    p = _render(
        tmp_path / "plan.png", _room(True), truth_grid=_room(False), title="room", scores_text="F1 0.9"
    )
    assert p == tmp_path / "plan.png"
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    h, w = imread(str(p)).shape[:2]
    assert 300 <= h <= 1200
    assert 2.0 <= w / h <= 4.0  # three panels side by side
    assert p.stat().st_size < 1_000_000


def test_more_panels_make_a_wider_picture(tmp_path: Path) -> None:
    two = _render(tmp_path / "a.png", _room(True))
    prob = np.full((N, N), 0.5, np.float32)
    conf = CellConfidence(prob, prob, np.zeros((N + 1, N), np.float32), np.zeros((N, N + 1), np.float32))
    four = _render(tmp_path / "b.png", _room(True), truth_grid=_room(True), confidence=conf)
    assert imread(str(four)).shape[1] > 1.8 * imread(str(two)).shape[1]


def test_furniture_colour_appears_exactly_when_there_is_furniture(tmp_path: Path) -> None:
    with_f = _render(tmp_path / "with.png", _room(True))
    without = _render(tmp_path / "without.png", _room(False))
    assert _colour_fraction(with_f, PLAN_COLOURS["furniture"]) > 0.005
    assert _colour_fraction(without, PLAN_COLOURS["furniture"]) == 0.0
    # the other elements are visible in both
    for p in (with_f, without):
        assert _colour_fraction(p, PLAN_COLOURS["in"]) > 0.02
        assert _colour_fraction(p, PLAN_COLOURS["door"]) > 0.0005
        assert _colour_fraction(p, PLAN_COLOURS["wall"], tol=20 / 255) > 0.002


def test_empty_grid_and_no_walk_still_render(tmp_path: Path) -> None:
    empty = make_grid(np.zeros((N, N), np.uint8), cell_size_m=C)
    p = render_plan_png(tmp_path / "e.png", idm=np.zeros((N, N)), plan_grid=empty)
    assert p.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        ({"idm": np.zeros((N + 1, N))}, "idm has shape"),
        ({"idm": np.full((N, N), np.nan)}, "idm contains NaN"),
        ({"truth_grid": make_grid(np.zeros((N // 2, N // 2), np.uint8))}, "truth_grid is 16 x 16"),
        ({"truth_grid": make_grid(np.zeros((N, N), np.uint8), cell_size_m=0.5)}, "they must match"),
        ({"walk_xy_grid_m": np.zeros((5, 3))}, "walk_xy_grid_m has shape (5, 3)"),
        ({"walk_xy_grid_m": np.array([[0.0, np.inf]])}, "walk_xy_grid_m contains NaN or inf"),
        (
            {
                "confidence": CellConfidence(
                    *(
                        np.zeros(s, np.float32)
                        for s in ((N + 2, N + 2), (N + 2, N + 2), (N + 3, N + 2), (N + 2, N + 3))
                    )
                )
            },
            "confidence.interior_prob has shape",
        ),
    ],
)
def test_refuses_mismatched_inputs(tmp_path: Path, kwargs: dict[str, object], expected: str) -> None:
    args: dict[str, object] = {"idm": np.zeros((N, N)), "plan_grid": _room(False)}
    args.update(kwargs)
    with pytest.raises(InvalidInputError) as info:
        render_plan_png(tmp_path / "x.png", **args)  # type: ignore[arg-type]
    assert expected in str(info.value)
    assert not (tmp_path / "x.png").exists()


def test_render_grid_ax_draws_merged_wall_and_door_runs() -> None:
    fig = Figure()
    ax = fig.add_subplot()
    grid = _room(False)
    render_grid_ax(ax, grid, Walk(np.arange(3.0), np.ones((3, 2))))
    walls, doors = (c for c in ax.collections if isinstance(c, LineCollection))
    # bottom wall split by the door into 2 runs, plus top, left, right: 5 straight wall runs, 1 door
    assert len(walls.get_segments()) == 5
    (door,) = doors.get_segments()
    np.testing.assert_allclose(sorted(map(tuple, door)), [(2.5, 2.0), (3.5, 2.0)])
    total = sum(float(np.linalg.norm(s[1] - s[0])) for s in walls.get_segments())
    assert total == pytest.approx(
        C * (int(np.sum(grid.seg_h == Seg.WALL)) + int(np.sum(grid.seg_v == Seg.WALL)))
    )
    assert ax.get_aspect() == 1.0
    assert len(ax.lines) == 2  # the walk and its start marker
