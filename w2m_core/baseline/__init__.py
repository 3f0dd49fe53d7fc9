"""The non-learned baseline: a floor plan from visited cells, morphology and door rules."""

from w2m_core.baseline._heuristic import HeuristicParams, heuristic_plan_grid, visited_cells

__all__ = ["HeuristicParams", "heuristic_plan_grid", "visited_cells"]
