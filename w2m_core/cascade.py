"""The Walk2Map cascade: footprint U-Net -> graph cut -> door GCN -> furniture U-Net (paper Sec. 4-6).

Rooms run in batches: one U-Net forward pass for all footprints, one PyG batch for all door graphs,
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
  uses the single-walk one with the threshold ``SINGLE_NETWORK_FUSED_THRESHOLD`` (0.7);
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
from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np
import torch
from numpy.typing import NDArray
from torch_geometric.data import Batch  # type: ignore[import-untyped]

from w2m_core.errors import InvalidInputError
from w2m_core.grid import BoundaryLoop, extract_boundary_loop, make_grid, walk_idm
from w2m_core.nn import (
    N_NODE_FEATURES,
    DoorGCN,
    UNet,
    build_door_graph,
    build_walks_door_graph,
    door_cell_maps,
    door_graph_to_pyg,
    furniture_input,
    room_walk_maps,
    walk_channels,
)
from w2m_core.orientation import search_orientations_rad
from w2m_core.params import GridParams
from w2m_core.postprocess import (
    FootprintRegParams,
    StraightenParams,
    clean_door_labels,
    drop_isolated_furniture,
    endpoint_door_labels,
    loop_labels_to_door_masks,
    regularise_footprint,
    snap_walls_to_points,
    straighten_walls,
)
from w2m_core.types import Cell, CellConfidence, FloorPlanGrid, Method, MethodResult, PreparedRoom, Walk

__all__ = [
    "STAGES",
    "CascadeModels",
    "CascadeParams",
    "DoorPooling",
    "cascade_method",
    "door_cell_maps",
    "furniture_input",
    "pool_door_probabilities",
    "room_walk_maps",
    "run_cascade",
]

STAGES = ("interior", "doors", "furniture")

DoorPooling = Literal["max", "mean", "noisy_or", "fused"]
"""How the door probabilities of several walks of one room are pooled per boundary segment."""


@dataclass(frozen=True, slots=True)
class CascadeParams:
    """Decision thresholds and post-processing of the cascade.

    Attributes
    ----------
    door_threshold : calibrated door probability from which a boundary segment is a door; 0.8, chosen
        for ``w2m-cascade-2`` on validation rooms (docs/benchmarks.md; 0.35 for ``w2m-cascade-1.2``).
    furniture_threshold : calibrated furniture probability from which an interior cell is furniture;
        0.1, chosen on the validation rooms for the F1 of the paper's metric (docs/benchmarks.md: 0.5,
        the most probable label, under-calls a class that covers 10-35 % of a room).
    door_width_segments : doors are normalised to this many segments (4 = 1 m, paper Sec. 6).
    footprint : the MRF of the footprint regularisation.
    endpoint_door_radius_m : if > 0, a door is also put on the wall nearest to each end of the walk,
        when within this distance (the nearest straight run of at least two segments,
        :func:`w2m_core.postprocess.endpoint_door_labels`; people enter and leave through doors, paper
        Sec. 7.2); 0.5 m, chosen for ``w2m-cascade-2`` on validation rooms (1.0 m for 1.2); 0 keeps
        the paper's cascade. For rooms of one walk only.
    door_pooling : how a room with several walks pools its per-walk door probabilities (see the
        module docstring); no effect on one walk, nor with ``doors_fused``. ``"max"``: best for
        ``w2m-cascade-2`` on validation rooms (``benchmarks/eval_fusion.py``, docs/benchmarks.md).
    fused_interior_threshold : interior probability from which a cell is inside, for a room with
        several walks, read from ``CascadeModels.footprint_fused`` (one walk: 0.5 from the single-walk
        network, the paper's cascade); chosen on the validation rooms (docs/benchmarks.md).
    fused_door_threshold : calibrated door probability above which a segment of a room with several
        walks is a door, when ``CascadeModels.doors_fused`` classifies it (otherwise
        ``door_threshold`` applies); chosen on the validation rooms (docs/benchmarks.md).
    fused_furniture_threshold : calibrated furniture probability from which an interior cell of a
        room with several fused walks is furniture (one walk: ``furniture_threshold``); chosen on
        the validation rooms (docs/benchmarks.md).
    fused_endpoint_door_radius_m : the same for a room with several fused walks (every walk's two
        ends); 0 (not chosen on validation for several walks: off).
    snap_walls_to_ends_m : if > 0, a straight wall run at most this far beyond a walk's end is moved
        onto the end before the doors are classified (people enter and leave through doors:
        :func:`w2m_core.postprocess.snap_walls_to_points`); 0 keeps the paper's cascade.
    straighten_min_run_cells : if > 0, the regularised footprint's walls are straightened so that no
        wall run is shorter than this many cells, the walked cells kept inside
        (:func:`w2m_core.postprocess.straighten_walls`), before the doors are classified; 0 keeps the
        graph cut's walls. Chosen on validation rooms (docs/benchmarks.md, "Cascade v2").
    orientation_search : one-walk rooms are turned by the candidate orientation on which the
        footprint network is surest (:func:`w2m_core.orientation.search_orientations_rad`), not by
        the walk's dominant orientation; the method carries it as its ``orient``
        (:func:`w2m_core.types.method_orient`).
    """

    door_threshold: float = 0.8
    furniture_threshold: float = 0.1
    door_width_segments: int = 4
    footprint: FootprintRegParams = FootprintRegParams()
    endpoint_door_radius_m: float = 0.5
    door_pooling: DoorPooling = "max"
    fused_interior_threshold: float = 0.5
    fused_door_threshold: float = 0.5
    fused_furniture_threshold: float = 0.1
    fused_endpoint_door_radius_m: float = 0.0
    snap_walls_to_ends_m: float = 0.0
    straighten_min_run_cells: int = 0
    orientation_search: bool = False

    def __post_init__(self) -> None:
        for name in (
            "door_threshold",
            "furniture_threshold",
            "fused_interior_threshold",
            "fused_door_threshold",
            "fused_furniture_threshold",
        ):
            value = getattr(self, name)
            if not 0.0 < value < 1.0:
                raise InvalidInputError(f"{name}={value}; it must lie in (0, 1)")
        for name in ("snap_walls_to_ends_m", "endpoint_door_radius_m", "fused_endpoint_door_radius_m"):
            if not getattr(self, name) >= 0:
                raise InvalidInputError(f"{name}={getattr(self, name)}; it must be >= 0")
        if self.straighten_min_run_cells < 0:
            raise InvalidInputError(
                f"straighten_min_run_cells={self.straighten_min_run_cells}; it must be >= 0"
            )
        if self.door_pooling not in get_args(DoorPooling):
            raise InvalidInputError(
                f"door_pooling={self.door_pooling!r}; use one of {', '.join(get_args(DoorPooling))}"
            )


SINGLE_NETWORK_FUSED_THRESHOLD = 0.7
"""Interior threshold for a room with several walks when the model set has no ``footprint_fused``:
the single-walk network's probabilities on a fused map, pulled back (chosen on the validation rooms
before the fused network existed, docs/benchmarks.md)."""


@dataclass(eq=False)
class CascadeModels:
    """The trained networks, their calibration temperatures and a version string.

    ``footprint_fused`` and ``doors_fused`` (optional) are the footprint and door networks for rooms
    with several walks (module docstring), calibrated by ``temperatures["interior_fused"]`` and
    ``temperatures["doors_fused"]``; ``doors_fused`` reads one graph per room
    (:func:`w2m_core.nn.build_walks_door_graph`, ``n_walks_node_features()`` features per node).
    """

    footprint: UNet
    doors: DoorGCN
    furniture: UNet
    version: str
    temperatures: dict[str, float] = field(default_factory=lambda: dict.fromkeys(STAGES, 1.0))
    footprint_fused: UNet | None = None
    doors_fused: DoorGCN | None = None

    def eval(self) -> CascadeModels:
        """Put every network in inference mode."""
        self.footprint.eval()
        self.doors.eval()
        self.furniture.eval()
        for net in (self.footprint_fused, self.doors_fused):
            if net is not None:
                net.eval()
        return self


def _softmax1(logits: torch.Tensor, temperature: float) -> torch.Tensor:
    """Probability of class 1 from (..., 2, ...) logits along dim 1, with a temperature."""
    return torch.softmax(logits / temperature, dim=1)[:, 1]


def pool_door_probabilities(p_walk: NDArray[np.float32], pooling: DoorPooling) -> NDArray[np.float32]:
    """Pool the per-walk door probabilities of one room's boundary segments.

    Parameters
    ----------
    p_walk : (w, m) calibrated door probability of each of the ``m`` loop segments, per walk.
    pooling : ``"max"``, ``"mean"`` or ``"noisy_or"`` (``1 - prod_k (1 - p_k)``); ``"fused"`` has a
        single row to pool.

    Returns
    -------
    (m,) float32; with one walk, its row unchanged.

    Examples
    --------
    >>> p = np.array([[0.2, 0.9], [0.6, 0.5]], np.float32)
    >>> pool_door_probabilities(p, "max"), pool_door_probabilities(p, "noisy_or").round(2)
    (array([0.6, 0.9], dtype=float32), array([0.68, 0.95], dtype=float32))
    """
    p = np.asarray(p_walk, dtype=np.float32)
    if p.ndim != 2 or p.shape[0] < 1:
        raise InvalidInputError(f"p_walk has shape {p.shape}, expected (w, m) with w >= 1")
    out: NDArray[np.float32]
    if p.shape[0] == 1:
        out = p[0]
    elif pooling == "mean":
        out = p.mean(axis=0)
    elif pooling == "noisy_or":
        out = (1.0 - np.prod(1.0 - p, axis=0)).astype(np.float32)
    elif pooling == "fused":
        raise InvalidInputError("door_pooling='fused' classifies one graph per room; nothing to pool")
    else:
        out = p.max(axis=0)
    return out


@torch.no_grad()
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
    if x.ndim != 3 or x.shape[1:] != (grid.n_cells, grid.n_cells):
        raise InvalidInputError(f"idm has shape {x.shape}, expected (B, {grid.n_cells}, {grid.n_cells})")
    # a fused door network reads every walk of a room in one graph: there is nothing to pool
    pooling = params.door_pooling if models.doors_fused is None else "mean"
    door_maps = _door_stage_maps(x, walk_idms, pooling)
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
        p_in[single] = _softmax1(models.footprint(torch.from_numpy(fp_in[single])), t["interior"]).numpy()
    if fused_net is not None and several.any():
        fused_logits = fused_net(torch.from_numpy(x[several][:, None]))
        p_in[several] = _softmax1(fused_logits, t.get("interior_fused", 1.0)).numpy()
    fused_threshold = (
        params.fused_interior_threshold if fused_net is not None else SINGLE_NETWORK_FUSED_THRESHOLD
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
    p_node_rooms = _door_probabilities(models, loops, door_maps, several, endpoints_m)

    door_masks = []
    door_probs = []
    for b, lp in enumerate(loops):
        pn = pool_door_probabilities(p_node_rooms[b], params.door_pooling)
        joint = n_walks[b] > 1 and models.doors_fused is not None
        is_door = pn >= (params.fused_door_threshold if joint else params.door_threshold)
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
    p_furn = _softmax1(models.furniture(torch.from_numpy(x3)), t["furniture"]).numpy()

    out = []
    for b in range(x.shape[0]):
        interior = interiors[b]
        furn_threshold = params.furniture_threshold if n_walks[b] == 1 else params.fused_furniture_threshold
        furn = drop_isolated_furniture(p_furn[b] >= furn_threshold, interior)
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
    needed = models.footprint.in_channels > 1 or models.furniture.in_channels > 4
    if not needed:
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


def _door_probabilities(
    models: CascadeModels,
    loops: Sequence[BoundaryLoop],
    door_maps: Sequence[NDArray[np.float32]],
    several: NDArray[np.bool_],
    endpoints_m: NDArray[np.floating] | Sequence[NDArray[np.floating]] | None = None,
) -> list[NDArray[np.float32]]:
    """Per room, the calibrated door probabilities of its loop segments: (rows, m), a row to pool each.

    Rooms of one walk, and rooms of several when the model set has no ``doors_fused``, go through
    ``models.doors`` with one graph per walk (a row per walk). Rooms of several walks go through
    ``models.doors_fused`` with one graph per room reading every walk
    (:func:`w2m_core.nn.build_walks_door_graph`; one row). A door network with walk-end features
    (cascade v2) reads each walk's own two ends from ``endpoints_m`` (rows ``2k, 2k + 1`` of walk k).
    """
    with_ends = models.doors.n_node_features > N_NODE_FEATURES
    if with_ends and endpoints_m is None:
        raise InvalidInputError(
            f"the door network of {models.version} reads the walk's ends; pass endpoints_m"
        )

    def ends_of(b: int, k: int, w: int) -> NDArray[np.float64] | None:
        if not with_ends or endpoints_m is None:
            return None
        e = np.asarray(endpoints_m[b], np.float64).reshape(-1, 2)
        return e if w == 1 or len(e) != 2 * w else e[2 * k : 2 * k + 2]

    fused_net = models.doors_fused
    joint = several if fused_net is not None else np.zeros(len(loops), bool)
    out: list[NDArray[np.float32]] = [np.zeros((0, len(lp)), np.float32) for lp in loops]
    for members, net, stage in ((~joint, models.doors, "doors"), (joint, fused_net, "doors_fused")):
        rooms = [int(b) for b in np.flatnonzero(members)]
        if not rooms or net is None:
            continue
        if stage == "doors":
            graphs = [
                door_graph_to_pyg(build_door_graph(loops[b], m, ends_m=ends_of(b, k, len(door_maps[b]))))
                for b in rooms
                for k, m in enumerate(door_maps[b])
            ]
            rows = [len(door_maps[b]) for b in rooms]
        else:
            graphs = [door_graph_to_pyg(build_walks_door_graph(loops[b], door_maps[b])) for b in rooms]
            rows = [1] * len(rooms)
        p = _softmax1(net(Batch.from_data_list(graphs)), models.temperatures.get(stage, 1.0)).numpy()
        sizes = [r * len(loops[b]) for r, b in zip(rows, rooms, strict=True)]
        for b, r, chunk in zip(rooms, rows, np.split(p, np.cumsum(sizes)[:-1]), strict=True):
            out[b] = chunk.reshape(r, len(loops[b]))
    return out


def _door_stage_maps(
    x: NDArray[np.float32], walk_idms: Sequence[NDArray[np.floating]] | None, pooling: DoorPooling
) -> list[NDArray[np.float32]]:
    """Per room, the (w, n, n) maps the door graphs read: the walks' own, or the fused one."""
    if walk_idms is None:
        return [x[b][None] for b in range(x.shape[0])]
    if len(walk_idms) != x.shape[0]:
        raise InvalidInputError(f"walk_idms has {len(walk_idms)} rooms but idm has {x.shape[0]}")
    maps = []
    for b, w in enumerate(walk_idms):
        m = np.asarray(w, dtype=np.float32)
        if m.ndim != 3 or m.shape[0] < 1 or m.shape[1:] != x.shape[1:]:
            raise InvalidInputError(
                f"walk_idms[{b}] has shape {m.shape}, expected (w, {x.shape[1]}, {x.shape[2]}) with w >= 1"
            )
        maps.append(x[b][None] if pooling == "fused" else m)
    return maps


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
            if models.footprint.in_channels > 1 or models.furniture.in_channels > 4:
                maps = np.stack([room_walk_maps(p.idm, p.evidence_walks, grid) for p in chunk])
            results.extend(run_cascade(models, idm, params, grid, ends, walk_idms, maps))
        return results

    if params.orientation_search:
        method.orient = orient  # type: ignore[attr-defined]
    return method
