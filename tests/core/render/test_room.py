"""Pictures of plans with several walks: what is drawn, read off the matplotlib figure before saving.

The room: a 3 m x 2 m box on a 32 x 32 grid of 0.25 m cells, a door in the bottom wall and a sofa,
walked by three walks; the third (a 2 m stretch at the grid's corner) was not fused.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D
from matplotlib.text import Annotation, Text
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.geo import Georeference
from w2m_core.grid import inverse_distance_map, make_grid
from w2m_core.render import (
    PLAN_COLOURS,
    PlanScene,
    north_in_grid_rad,
    panel_titles,
    plan_figure,
    render_room_png,
    scene_from_plan,
    walk_count_text,
)
from w2m_core.types import CellConfidence, FloorPlanGrid, Plan, RigidTransform, RoomRegistration, Walk
from w2m_core.vectorise import grid_to_plan

N = 32
C = 0.25
NOT_FUSED = "walks not fused (own frames, not placed)"


def _grid() -> FloorPlanGrid:
    cells = np.zeros((N, N), np.uint8)
    cells[8:16, 8:20] = 1
    cells[13:16, 9:13] = 2
    door_h = np.zeros((N + 1, N), bool)
    door_h[8, 10:14] = True
    return make_grid(cells, door_h=door_h, cell_size_m=C)


def _loop(cx: float, cy: float) -> Walk:
    t = np.linspace(0, 2 * np.pi, 100)
    return Walk(t * 10, np.stack([cx + 1.0 * np.cos(t), cy + 0.6 * np.sin(t)], axis=1))


def _corner_stretch() -> Walk:
    """2 m along the grid's lower edge: where an unfused walk's evidence must not show."""
    return Walk(np.arange(41, dtype=np.float64) * 0.1, np.c_[np.linspace(0.3, 2.3, 41), np.full(41, 0.4)])


def _walks() -> tuple[Walk, Walk, Walk]:
    return _loop(3.5, 3.0), _loop(3.6, 3.1), _corner_stretch()


def _confidence() -> CellConfidence:
    g = _grid()
    door_h = g.door_h.astype(np.float32) * 0.8
    return CellConfidence(
        g.interior.astype(np.float32) * 0.9,
        g.furniture.astype(np.float32) * 0.7,
        door_h,
        np.zeros((N, N + 1), np.float32),
    )


def _plan(
    n_walks: int = 3, confidence: CellConfidence | None = None, transform: RigidTransform = RigidTransform()
) -> Plan:
    walks = _walks()[:n_walks]
    reg = None
    if n_walks > 1:
        fused = np.array([True, True, False][:n_walks])
        reg = RoomRegistration(
            np.array([1.0, 0.97, 0.46][:n_walks]), np.array([np.inf, 0.2, 0.005][:n_walks]), fused
        )
    idm = inverse_distance_map(walks[0].xy_m, N, C)
    return grid_to_plan(_grid(), transform, idm, "test", confidence, n_walks, walks, registration=reg)


def _axes(fig: Figure) -> dict[str, Axes]:
    """The panels by title (inset colour bars left out)."""
    return {ax.get_title(): ax for ax in fig.axes if ax.get_title()}


def _walk_lines(ax: Axes) -> dict[str, Line2D]:
    return {
        str(line.get_gid()): line
        for line in ax.lines
        if str(line.get_gid()).startswith("walk-") and not str(line.get_gid()).endswith("-start")
    }


def _xy(line: Line2D) -> NDArray[np.float64]:
    return np.column_stack([np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)])


def _by_gid(fig: Figure, gid: str) -> list[object]:
    return list(fig.findobj(lambda a: a.get_gid() == gid))


def test_each_walk_is_its_own_polyline_and_no_line_joins_two_walks() -> None:
    walks = _walks()
    fig = plan_figure(scene_from_plan(_plan()))
    panels = _axes(fig)
    for title in ("plan", panel_titles(scene_from_plan(_plan()))[0]):
        lines = _walk_lines(panels[title])
        assert sorted(lines) == ["walk-fused-0", "walk-fused-1"]
        for k in (0, 1):
            np.testing.assert_array_equal(_xy(lines[f"walk-fused-{k}"]), walks[k].xy_m)
    # no polyline anywhere in the figure jumps: a line joining two walks would (walk steps are < 0.1 m)
    for line in fig.findobj(Line2D):
        xy = _xy(line)
        if len(xy) > 2 and str(line.get_gid()).startswith("walk-"):
            assert float(np.max(np.hypot(*np.diff(xy, axis=0).T))) < 0.2


def test_walks_not_fused_are_drawn_apart_dashed_and_labelled() -> None:
    fig = plan_figure(scene_from_plan(_plan()))
    panels = _axes(fig)
    assert NOT_FUSED in panels
    for title, ax in panels.items():
        assert ("walk-not-fused-2" in _walk_lines(ax)) == (title == NOT_FUSED)
    (line,) = _walk_lines(panels[NOT_FUSED]).values()
    xy, own = _xy(line), _corner_stretch().xy_m
    np.testing.assert_allclose(xy - xy[0], own - own[0], atol=1e-12)  # moved, not turned, not joined
    assert line.get_color() == PLAN_COLOURS["walk_not_fused"]
    assert line.get_linestyle() != "-"
    labels = [t.get_text() for t in panels[NOT_FUSED].texts]
    assert any(t.startswith("walk 3\nscore 0.46\nmargin 0.005") for t in labels)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "walks not fused (own panel)" in legend


def test_a_room_whose_walks_were_all_fused_has_no_not_fused_panel() -> None:
    fig = plan_figure(scene_from_plan(_plan(n_walks=2)))
    assert NOT_FUSED not in _axes(fig)
    assert not any(str(a.get_gid()).startswith("walk-not-fused") for a in fig.findobj(Line2D))


def test_the_input_panel_shows_the_fused_walks_evidence_in_place() -> None:
    walks = _walks()
    scene = scene_from_plan(_plan())
    expected = np.maximum(*(inverse_distance_map(w.xy_m, N, C) for w in walks[:2]))
    np.testing.assert_allclose(scene.idm, expected)
    assert scene.idm[:3, :10].max() == 0.0  # nothing of the corner stretch that was not fused
    assert inverse_distance_map(walks[2].xy_m, N, C)[:3, :10].max() > 0.5
    panel = _axes(plan_figure(scene))[panel_titles(scene)[0]]
    (image,) = (a for a in panel.get_images() if isinstance(a, AxesImage))
    np.testing.assert_array_equal(np.asarray(image.get_array()), scene.idm)
    assert tuple(image.get_extent()) == (0.0, N * C, 0.0, N * C)
    assert "2 fused walks" in panel.get_title()


@pytest.mark.parametrize("per_cell", [False, True])
def test_door_and_furniture_confidence_panels_with_colour_bars_on_0_1(per_cell: bool) -> None:
    plan = _plan(confidence=_confidence() if per_cell else None)
    assert len(plan.doors) == 1 and len(plan.furniture.geoms) == 1
    fig = plan_figure(scene_from_plan(plan))
    panels = _axes(fig)
    assert {"door confidence", "furniture confidence"} <= set(panels)
    assert ("interior probability" in panels) == per_cell
    for title in ("door confidence", "furniture confidence"):
        (cbar,) = panels[title].child_axes
        assert cbar.get_ylim() == pytest.approx((0.0, 1.0))
    doors = [c for c in panels["door confidence"].collections if c.get_gid() == "door-confidence"]
    assert isinstance(doors[0], LineCollection)
    np.testing.assert_allclose(np.asarray(doors[0].get_array()), plan.door_confidences)
    furn = [c for c in panels["furniture confidence"].collections if c.get_gid() == "furniture-confidence"]
    assert isinstance(furn[0], PatchCollection)
    if not per_cell:  # the polygons carry the confidences
        np.testing.assert_allclose(np.asarray(furn[0].get_array()), plan.furniture_confidences)
    for title, confs in (
        ("door confidence", plan.door_confidences),
        ("furniture confidence", plan.furniture_confidences),
    ):
        texts = {t.get_text() for t in panels[title].texts}
        assert {f"{c:.2f}" for c in confs} <= texts
    segs = [c for c in panels["door confidence"].collections if c.get_gid() == "door-segment-probability"]
    assert len(segs) == int(per_cell)


def test_a_bare_grid_without_confidences_has_no_confidence_panels() -> None:
    scene = PlanScene(idm=np.zeros((N, N)), plan_grid=_grid())
    assert panel_titles(scene) == ["input: inverse-distance map", "plan"]


@pytest.mark.parametrize("heading_deg", [None, 0.0, 90.0, -30.0])
def test_a_north_arrow_exactly_when_georeferenced(heading_deg: float | None) -> None:
    transform = RigidTransform(0.4, (0.0, 0.0), (4.0, 3.0))
    plan = _plan(transform=transform)
    georef = None if heading_deg is None else Georeference(8.54, 47.37, heading_deg)
    fig = plan_figure(scene_from_plan(plan, georef=georef))
    arrows = _by_gid(fig, "north-arrow")
    assert len(arrows) == (0 if georef is None else 1)
    if georef is not None:
        (arrow,) = arrows
        assert isinstance(arrow, Annotation) and arrow.axes is _axes(fig)["plan"]
        d = np.subtract(arrow.xy, arrow.xyann)
        expected = math.pi / 2 + math.radians(heading_deg or 0.0) + 0.4
        assert math.atan2(d[1], d[0]) == pytest.approx(math.remainder(expected, 2 * math.pi))


def test_north_is_the_frame_y_turned_by_the_heading_then_by_the_grid() -> None:
    assert north_in_grid_rad(Georeference(0.0, 0.0), RigidTransform()) == pytest.approx(math.pi / 2)
    # +y bearing 90 (east): north is the frame's -x; a grid turned by a quarter turn sends it to -y
    g = Georeference(0.0, 0.0, heading_deg=90.0)
    assert north_in_grid_rad(g, RigidTransform(math.pi / 2)) == pytest.approx(3 * math.pi / 2)


def test_every_panel_has_a_scale_bar_in_metres() -> None:
    fig = plan_figure(scene_from_plan(_plan(confidence=_confidence()), truth_grid=_grid()))
    panels = _axes(fig)
    assert len(panels) == 7
    for ax in panels.values():
        bars = [a for a in ax.artists if a.get_gid() == "scale-bar"]
        assert len(bars) == 1


@pytest.mark.parametrize(
    ("n_walks", "at_hand", "expected"),
    [
        (3, True, "walks 2 / 3 fused"),
        (2, True, "walks 2 / 2 fused"),
        (1, True, "walks 1 / 1 fused"),
        (3, False, "walks 2 / 3 fused; 3 not at hand, not drawn"),
    ],
)
def test_the_walk_count_reads_fused_over_total(n_walks: int, at_hand: bool, expected: str) -> None:
    plan = _plan(n_walks)
    scene = scene_from_plan(plan, None if at_hand else [None] * n_walks)
    assert walk_count_text(scene) == expected
    (text,) = _by_gid(plan_figure(scene), "walk-count")
    assert isinstance(text, Text) and text.get_text() == expected


def test_a_stored_plan_without_walks_still_counts_them() -> None:
    bare = _plan()
    stored = Plan(**{f: getattr(bare, f) for f in Plan.__slots__ if f != "walks_grid"})
    scene = scene_from_plan(stored)
    assert scene.walks == (None, None, None) and walk_count_text(scene).startswith("walks 2 / 3 fused")
    assert scene.idm.max() == 0.0


def test_walks_must_be_one_per_walk_of_the_plan() -> None:
    with pytest.raises(InvalidInputError, match="walks_grid has 2 walks but the plan 3"):
        scene_from_plan(_plan(), list(_walks()[:2]))
    with pytest.raises(InvalidInputError, match=r"walks_grid\[1\] has shape \(4, 3\)"):
        scene_from_plan(_plan(), [_walks()[0], np.zeros((4, 3)), None])
    with pytest.raises(InvalidInputError, match="always fused"):
        PlanScene(idm=np.zeros((N, N)), plan_grid=_grid(), walks=(np.zeros((2, 2)),), fused=(False,))
    with pytest.raises(InvalidInputError, match="fused has 0 entries for 1 walks"):
        PlanScene(idm=np.zeros((N, N)), plan_grid=_grid(), walks=(np.zeros((2, 2)),))


def test_render_room_png_writes_a_picture_of_a_georeferenced_room(tmp_path: Path) -> None:
    walks = list(_walks())
    walks[2] = Walk(walks[2].t_s, walks[2].xy_m + 40.0)  # a stored walk that kept its own frame
    p = render_room_png(
        tmp_path / "room.png", _plan(confidence=_confidence()), walks, georef=Georeference(8.5, 47.4, 30.0)
    )
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert p.stat().st_size < 1_000_000
