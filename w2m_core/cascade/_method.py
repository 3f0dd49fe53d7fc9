"""The cascade as a planning method: rooms in batches, walk channels made, orientation optional."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from w2m_core.cascade._models import CascadeModels
from w2m_core.cascade._run import run_cascade
from w2m_core.cascade_params import CascadeParams
from w2m_core.grid import walk_idm
from w2m_core.nn import room_walk_maps, walk_channels
from w2m_core.orientation import search_orientations_rad
from w2m_core.params import GridParams
from w2m_core.types import Method, MethodResult, PreparedRoom, Walk


def cascade_method(
    models: CascadeModels, params: CascadeParams = CascadeParams(), batch_size: int = 32
) -> Method:
    """The cascade as a :data:`w2m_core.pipeline.Method` (rooms processed ``batch_size`` at a time).

    Rooms with several walks are planned from their fused map, doors pooled over their walks (see the
    module docstring); rooms with different numbers of walks share a batch.
    """

    def orient(walks: Sequence[Walk], grid: GridParams) -> NDArray[np.float64]:
        def make_input(w: Walk) -> NDArray[np.float32]:
            return walk_channels(w, grid) if models.footprint.in_channels > 1 else walk_idm(w, grid)[None]

        models.eval()
        return search_orientations_rad(walks, models.footprint, make_input, grid)

    def method(prepared: Sequence[PreparedRoom], grid: GridParams) -> list[MethodResult]:
        results: list[MethodResult] = []
        for k in range(0, len(prepared), batch_size):
            chunk = prepared[k : k + batch_size]
            idm = np.stack([p.idm for p in chunk])
            ends = [np.concatenate([w.xy_m[[0, -1]] for w in p.evidence_walks]) for p in chunk]
            walk_idms = [p.evidence_idms for p in chunk]
            maps = None
            if models.reads_walk_channels:
                maps = np.stack([room_walk_maps(p.idm, p.evidence_walks, grid) for p in chunk])
            results.extend(run_cascade(models, idm, params, grid, ends, walk_idms, maps))
        return results

    if params.orientation_search:
        method.orient = orient  # type: ignore[attr-defined]
    return method
