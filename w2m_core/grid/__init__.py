"""The discrete floor-plan grid (DFPG): labels, geometry conversions, boundary loop, walk input."""

from w2m_core.grid._bound import MAX_PLAN_SAMPLES, bounded_walk, decimate_walk
from w2m_core.grid._boundary import HORIZONTAL, VERTICAL, BoundaryLoop, extract_boundary_loop
from w2m_core.grid._dfpg import (
    cell_centres_m,
    empty_grid,
    make_grid,
    segments_from_cells,
    shift_grid,
    transform_grid,
    wall_masks,
)
from w2m_core.grid._polygons import (
    FOUR_CONNECTED,
    bounds_of_mask,
    door_segments,
    features_to_grid,
    footprint_polygon,
    largest_component,
    lines_to_door_masks,
    mask_to_polygons,
    polygons_to_mask,
    segment_lines,
)
from w2m_core.grid._walk import (
    align_walk,
    dominant_orientation_rad,
    fit_rigid_transform,
    inverse_distance_map,
    resample_polyline,
    walk_idm,
    walks_in_first_frame,
)

__all__ = [
    "FOUR_CONNECTED",
    "HORIZONTAL",
    "MAX_PLAN_SAMPLES",
    "VERTICAL",
    "BoundaryLoop",
    "align_walk",
    "bounded_walk",
    "bounds_of_mask",
    "cell_centres_m",
    "decimate_walk",
    "dominant_orientation_rad",
    "door_segments",
    "empty_grid",
    "extract_boundary_loop",
    "features_to_grid",
    "fit_rigid_transform",
    "footprint_polygon",
    "inverse_distance_map",
    "largest_component",
    "lines_to_door_masks",
    "make_grid",
    "mask_to_polygons",
    "polygons_to_mask",
    "resample_polyline",
    "segment_lines",
    "segments_from_cells",
    "shift_grid",
    "transform_grid",
    "walk_idm",
    "walks_in_first_frame",
    "wall_masks",
]
