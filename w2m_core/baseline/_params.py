"""Parameters of the heuristic baseline (:func:`w2m_core.baseline.heuristic_plan_grid`)."""

from __future__ import annotations

from dataclasses import dataclass

from w2m_core.params import NON_NEGATIVE, POSITIVE, UNIT, Interval, check_fields


@dataclass(frozen=True, slots=True)
class HeuristicParams:
    """Parameters of :func:`heuristic_plan_grid`.

    Attributes
    ----------
    visit_radius_m : a cell is visited when its centre lies within this distance of the walk.
    wall_offset_m : how far people keep off walls; the core visited cells are dilated by this
        much (rounded to whole cells).
    closing_radius_m : half-width of the square used to close the dilated region.
    max_bump_width_m : one-cell-deep bumps and dents on straight walls up to this wide are removed.
    furniture_offset_m : how far people keep off furniture; a pocket is what the walk, dilated by
        this much, does not reach.
    furniture_min_area_m2, furniture_max_area_m2 : area range of a furniture pocket.
    furniture_max_fraction : a pocket larger than this fraction of the footprint is not furniture
        (e.g. the middle of a room walked along its walls).
    furniture_min_width_m : side of the square a furniture pocket is opened with.
    wall_pockets_as_furniture : also count unvisited pockets along walls, not only enclosed ones.
    orthogonal_hull : replace the closed footprint by its orthogonally convex hull (every row and
        column filled between its first and last footprint cell), before regularisation.
    door_width_m : width of every door (rounded to whole cells; 1 m in the paper).
    wall_touch_m : path length at both ends of the walk and around each turn-back that is not
        dilated at all (the walker may be touching a wall or standing in a door there).
    touch_zone_m : within this distance of a tip (walk end or turn-back) the core cells are
        dilated by ``touch_wall_offset_m`` only, so that the wall stays where the walker touched it.
    touch_wall_offset_m : the dilation near tips, metres.
    reversal_cos : a turn-back is where the cosine between the incoming and outgoing heading is
        at most ``-reversal_cos``.
    door_endpoint_max_m : the walk's first / last point makes a door if it lies within this
        distance of the footprint boundary.
    door_trigger_m : a mid-walk door needs the walk within this distance of the boundary.
    door_heading_cos : minimum cosine between the walk's heading and the boundary's outward normal
        for a mid-walk door.
    door_heading_window_m : path length over which the heading is measured, metres.
    resample_step_m : the walk is resampled at this spacing first.
    """

    visit_radius_m: float = 0.2
    wall_offset_m: float = 0.5
    closing_radius_m: float = 0.5
    max_bump_width_m: float = 1.5
    furniture_offset_m: float = 0.25
    furniture_min_area_m2: float = 0.5
    furniture_max_area_m2: float = 6.0
    furniture_max_fraction: float = 0.5
    furniture_min_width_m: float = 0.5
    wall_pockets_as_furniture: bool = True
    orthogonal_hull: bool = True
    door_width_m: float = 1.0
    door_endpoint_max_m: float = 0.5
    wall_touch_m: float = 0.5
    touch_zone_m: float = 1.0
    touch_wall_offset_m: float = 0.25
    reversal_cos: float = 0.8
    door_trigger_m: float = 0.3
    door_heading_cos: float = 0.7
    door_heading_window_m: float = 0.5
    resample_step_m: float = 0.05

    def __post_init__(self) -> None:
        positive = (
            "visit_radius_m",
            "closing_radius_m",
            "door_width_m",
            "door_heading_window_m",
            "resample_step_m",
        )
        non_negative = (
            "wall_offset_m",
            "max_bump_width_m",
            "furniture_offset_m",
            "furniture_min_area_m2",
            "furniture_max_area_m2",
            "furniture_min_width_m",
            "door_endpoint_max_m",
            "door_trigger_m",
            "wall_touch_m",
            "touch_zone_m",
            "touch_wall_offset_m",
        )
        cosine = Interval(-1.0, 1.0)
        rules = {
            **dict.fromkeys(positive, POSITIVE),
            **dict.fromkeys(non_negative, NON_NEGATIVE),
            "furniture_max_fraction": UNIT,
            "reversal_cos": cosine,
            "door_heading_cos": cosine,
        }
        check_fields(self, rules)


# -------------------------------------------------------------------------------------- morphology
