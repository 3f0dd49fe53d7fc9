"""A batch of rooms through the cascade: footprint U-Net, graph cut, door GCN, furniture U-Net.

Rooms run in batches (paper Sec. 4-6): one U-Net forward pass for all footprints, one batch of
all door graphs (:func:`w2m_core.nn.batch_door_graphs`),
one U-Net pass for all furniture maps. Probabilities are calibrated by a temperature per stage
(fitted on the validation split, see :mod:`w2m_core.training`), and returned per cell and per segment.

Several walks of one room
-------------------------
The networks were trained on single walks. A room with several registered walks (see
:mod:`w2m_core.fusion`) is planned as follows:

- footprint and furniture read the fused inverse-distance map, the pixel-wise maximum of the walks'
  maps (the map of the walks' union). The single-walk footprint U-Net pushes walls outward on such a
  map (it learnt how far walls lie beyond *one* walk), which leaves doors off the true walls, so such
  rooms have a footprint network of their own, ``CascadeModels.footprint_fused``: the single-walk
  network fine-tuned on fused maps of training rooms whose walks were registered as at inference,
  misplacements included (:mod:`w2m_core.synth.fused`), with its own temperature
  (``"interior_fused"``); a cell is inside from a calibrated probability of
  ``CascadeParams.fused_interior_threshold``. A model set without that network (older folders)
  uses the single-walk one with the threshold ``CascadeParams.single_network_fused_threshold``;
- doors are classified on the boundary loop of that footprint. A model set with a door network for
  several walks (``CascadeModels.doors_fused``, trained on such rooms) builds **one graph per room**
  whose nodes read every walk (:func:`w2m_core.nn.build_walks_door_graph`: the fused map's features
  of the single-walk graph, plus the walks' mean reading and the share of walks that came near each
  cell), calibrated by ``temperatures["doors_fused"]``, a door from
  ``CascadeParams.fused_door_threshold``. Without it (older model folders) the single-walk network
  classifies the loop **once per walk**, the node features reading that walk's own map, and the
  calibrated per-segment probabilities ``p_1 .. p_w`` are pooled (``CascadeParams.door_pooling``):
  ``"mean"`` (a door is where the walks agree on average), ``"max"`` (the default: a door is where any
  walk shows one, as each walk's ends show its own doors), ``"noisy_or"``
  (``1 - prod_k (1 - p_k)``), or ``"fused"`` (one graph on the fused map). Door cleaning then
  applies as for one walk, and the endpoint rule (every walk's two ends) at
  ``CascadeParams.fused_endpoint_door_radius_m``.

With one walk every rule gives the single-walk cascade exactly (``benchmarks/eval_fusion.py``).

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from numpy.typing import NDArray

from w2m_core.cascade._doors import door_probabilities, door_stage_maps, pool_door_probabilities
from w2m_core.cascade._models import CascadeModels, class1_probability
from w2m_core.cascade_params import CascadeParams
from w2m_core.errors import InvalidInputError
from w2m_core.grid import extract_boundary_loop, make_grid
from w2m_core.nn import furniture_input
from w2m_core.params import GridParams
from w2m_core.postprocess import (
    StraightenParams,
    clean_door_labels,
    drop_isolated_furniture,
    endpoint_door_labels,
    loop_labels_to_door_masks,
    regularise_footprint,
    snap_walls_to_points,
    straighten_walls,
)
from w2m_core.types import Cell, CellConfidence, FloorPlanGrid


@torch.inference_mode()
def run_cascade(
    models: CascadeModels,
    idm: NDArray[np.floating],
    params: CascadeParams = CascadeParams(),
    grid: GridParams = GridParams(),
    endpoints_m: NDArray[np.floating] | Sequence[NDArray[np.floating]] | None = None,
    walk_idms: Sequence[NDArray[np.floating]] | None = None,
    walk_maps: Sequence[NDArray[np.floating]] | NDArray[np.floating] | None = None,
) -> list[tuple[FloorPlanGrid, CellConfidence]]:
    """Plan a batch of rooms from their inverse-distance maps.

    Parameters
    ----------
    models : trained networks (put in eval mode here).
    idm : (B, n, n) inverse-distance maps (with several walks, the fused maps).
    endpoints_m : per room, the (k, 2) ends of its walks, grid frame (first and last point of every
        walk; a (B, 2, 2) array for one walk each), for ``params.endpoint_door_radius_m``.
    walk_idms : per room, the (w, n, n) maps of its walks, registered (``idm[b]`` is their maximum);
        the door stage reads them walk by walk and pools (``params.door_pooling``). ``None``: one
        walk per room, ``idm`` itself.
    walk_maps : per room, the (4, n, n) walk channels (:func:`room_walk_maps`), which the footprint
        and furniture networks of cascade v2 read (``in_channels`` 4 and 7); ``None`` for the
        paper's networks, which read ``idm`` alone.

    Returns
    -------
    One labelled grid and its calibrated per-cell / per-segment probabilities per room.
    """
    x = np.array(idm, dtype=np.float32)
    clearance = params.furniture_walk_clearance_m / grid.idm_cutoff_m  # as a fraction of the map's cut-off
    if clearance > 1.0:
        raise InvalidInputError(
            f"furniture_walk_clearance_m={params.furniture_walk_clearance_m} exceeds the grid's "
            f"idm_cutoff_m={grid.idm_cutoff_m}, the farthest the walk's map can tell; use at most that"
        )
    if x.ndim != 3 or x.shape[1:] != (grid.n_cells, grid.n_cells):
        raise InvalidInputError(f"idm has shape {x.shape}, expected (B, {grid.n_cells}, {grid.n_cells})")
    # a fused door network reads every walk of a room in one graph: there is nothing to pool
    pooling = params.door_pooling if models.doors_fused is None else "mean"
    door_maps = door_stage_maps(x, walk_idms, pooling)
    n_walks = [1] * x.shape[0] if walk_idms is None else [len(w) for w in walk_idms]
    models.eval()
    n = grid.n_cells
    t = models.temperatures
    several = np.asarray(n_walks) > 1
    fused_net = models.footprint_fused
    p_in = np.zeros((x.shape[0], n, n), np.float32)
    single = ~several if fused_net is not None else np.ones(x.shape[0], bool)
    maps = _walk_maps(models, x, walk_maps)
    fp_in = x[:, None] if models.footprint.in_channels == 1 else maps
    if single.any():
        p_in[single] = class1_probability(
            models.footprint(torch.from_numpy(fp_in[single])), t["interior"]
        ).numpy()
    if fused_net is not None and several.any():
        fused_in = x[several][:, None] if fused_net.in_channels == 1 else maps[several]
        fused_logits = fused_net(torch.from_numpy(fused_in))
        p_in[several] = class1_probability(fused_logits, t.get("interior_fused", 1.0)).numpy()
    fused_threshold = (
        params.fused_interior_threshold if fused_net is not None else params.single_network_fused_threshold
    )
    interiors = []
    for b in range(x.shape[0]):
        # The MRF regularises the predicted *labels* (paper Sec. 6); on raw probabilities the
        # asymmetric data term would move the decision boundary to p = 0.2.
        predicted = p_in[b] >= (0.5 if n_walks[b] == 1 else fused_threshold)
        if not predicted.any():
            # Nothing predicted inside: the walk's own cells are the only safe interior.
            predicted = x[b] > 0
        interior = regularise_footprint(predicted, params.footprint)
        walked = x[b] >= 1.0 - 0.5 * grid.cell_size_m / grid.idm_cutoff_m  # within half a cell
        if params.straighten_min_run_cells > 0:
            interior = straighten_walls(
                interior, StraightenParams(params.straighten_min_run_cells), keep=walked
            )
        if params.snap_walls_to_ends_m > 0 and endpoints_m is not None:
            interior = snap_walls_to_points(
                interior, np.asarray(endpoints_m[b]), walked, grid.cell_size_m, params.snap_walls_to_ends_m
            )
        interiors.append(interior)

    loops = [extract_boundary_loop(m, grid.cell_size_m) for m in interiors]
    p_node_rooms = door_probabilities(models, loops, door_maps, several, endpoints_m)

    door_masks = []
    door_probs = []
    for b, lp in enumerate(loops):
        pn = pool_door_probabilities(p_node_rooms[b], params.door_pooling)
        joint = n_walks[b] > 1 and models.doors_fused is not None
        threshold = params.door_threshold
        if joint:
            threshold = params.fused_door_threshold
        elif n_walks[b] > 1 and params.pooled_door_threshold is not None:
            threshold = params.pooled_door_threshold
        is_door = pn >= threshold
        radius = params.endpoint_door_radius_m if n_walks[b] == 1 else params.fused_endpoint_door_radius_m
        if radius > 0 and endpoints_m is not None:
            is_door |= endpoint_door_labels(lp, endpoints_m[b], radius)
        is_door = clean_door_labels(is_door, lp, params.door_width_segments)
        door_masks.append(loop_labels_to_door_masks(is_door, lp, n))
        ph = np.zeros((n + 1, n), np.float32)
        pv = np.zeros((n, n + 1), np.float32)
        horiz = lp.orientation == 0
        ph[lp.index[horiz, 0], lp.index[horiz, 1]] = pn[horiz]
        pv[lp.index[~horiz, 0], lp.index[~horiz, 1]] = pn[~horiz]
        door_probs.append((ph, pv))

    furn_maps = x[:, None] if models.furniture.in_channels == 4 else maps
    x3 = np.stack([furniture_input(furn_maps[b], interiors[b], *door_masks[b]) for b in range(x.shape[0])])
    p_furn = class1_probability(models.furniture(torch.from_numpy(x3)), t["furniture"]).numpy()

    out = []
    for b in range(x.shape[0]):
        interior = interiors[b]
        furn_threshold = params.furniture_threshold if n_walks[b] == 1 else params.fused_furniture_threshold
        furn = p_furn[b] >= furn_threshold
        if params.furniture_walk_clearance_m > 0:  # idm = 1 - d / cutoff: within the clearance of a walk
            furn &= x[b] <= 1.0 - clearance
        furn = drop_isolated_furniture(furn, interior)
        cells = np.where(furn, Cell.FURN, np.where(interior, Cell.IN, Cell.OUT)).astype(np.uint8)
        plan_grid = make_grid(cells, *door_masks[b], cell_size_m=grid.cell_size_m)
        conf = CellConfidence(
            interior_prob=p_in[b].astype(np.float32),
            furniture_prob=np.where(interior, p_furn[b], 0.0).astype(np.float32),
            door_prob_h=door_probs[b][0],
            door_prob_v=door_probs[b][1],
        )
        out.append((plan_grid, conf))
    return out


def _walk_maps(
    models: CascadeModels,
    x: NDArray[np.float32],
    walk_maps: Sequence[NDArray[np.floating]] | NDArray[np.floating] | None,
) -> NDArray[np.float32]:
    """(B, 4, n, n) walk channels when a network reads them, else an empty (B, 0, n, n) array."""
    if not models.reads_walk_channels:
        return np.zeros((x.shape[0], 0, *x.shape[1:]), np.float32)
    if walk_maps is None:
        raise InvalidInputError(
            f"the model set {models.version} reads the walk's channels; pass walk_maps "
            "(w2m_core.cascade.room_walk_maps) or plan through cascade_method"
        )
    maps = np.asarray(walk_maps, dtype=np.float32)
    if maps.shape != (x.shape[0], models.footprint.in_channels, *x.shape[1:]):
        raise InvalidInputError(
            f"walk_maps has shape {maps.shape}, expected ({x.shape[0]}, "
            f"{models.footprint.in_channels}, {x.shape[1]}, {x.shape[2]})"
        )
    return maps
