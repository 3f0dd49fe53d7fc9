"""The baselines every model must beat: the non-learned heuristic and pix2pix (paper Sec. 7.3).

The heuristic reads visited cells, morphology and door rules; the pix2pix-like one-network baseline
is :mod:`w2m_core.baseline.pix2pix`.
"""

from w2m_core.baseline._heuristic import heuristic_plan_grid
from w2m_core.baseline._method import BASELINE_VERSION, heuristic_method, merge_heuristic_grids
from w2m_core.baseline._params import HeuristicParams
from w2m_core.baseline._rules import dilated_walk_method, unvisited_furniture_method, walk_box_method
from w2m_core.baseline._walk_evidence import visited_cells

__all__ = [
    "BASELINE_VERSION",
    "HeuristicParams",
    "dilated_walk_method",
    "heuristic_method",
    "heuristic_plan_grid",
    "merge_heuristic_grids",
    "unvisited_furniture_method",
    "visited_cells",
    "walk_box_method",
]
