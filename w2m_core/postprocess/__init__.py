"""Post-processing of the cascade's raw predictions (paper Sec. 6).

Footprint: an exact binary MRF (graph cut), then one closed wall loop. Doors: isolated nodes dropped,
widths normalised to 1 m on straight walls. Furniture: isolated cells dropped.
"""

from w2m_core.postprocess._doors import (
    clean_door_labels,
    door_masks_to_loop_labels,
    drop_isolated_doors,
    endpoint_door_labels,
    loop_labels_to_door_masks,
)
from w2m_core.postprocess._footprint import (
    FootprintRegParams,
    close_wall_loop,
    footprint_unary_costs,
    graph_cut_labels,
    mrf_energy,
    regularise_footprint,
)
from w2m_core.postprocess._furniture import drop_isolated_furniture
from w2m_core.postprocess._rectilinear import StraightenParams, corner_count, straighten_walls, wall_runs
from w2m_core.postprocess._walls import snap_walls_to_points

__all__ = [
    "FootprintRegParams",
    "StraightenParams",
    "clean_door_labels",
    "close_wall_loop",
    "corner_count",
    "door_masks_to_loop_labels",
    "drop_isolated_doors",
    "drop_isolated_furniture",
    "endpoint_door_labels",
    "footprint_unary_costs",
    "graph_cut_labels",
    "loop_labels_to_door_masks",
    "mrf_energy",
    "regularise_footprint",
    "snap_walls_to_points",
    "straighten_walls",
    "wall_runs",
]
