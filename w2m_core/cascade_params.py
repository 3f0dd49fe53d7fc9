"""The cascade's decision thresholds and post-processing (paper Sec. 6), without its networks.

Kept apart from :mod:`w2m_core.cascade` so that what only needs the thresholds (the reconstruct
flow's parameter hash, in a process that plans on worker processes) imports no torch; re-exported
from :mod:`w2m_core.cascade`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

from w2m_core.errors import InvalidInputError
from w2m_core.postprocess import FootprintRegParams

DoorPooling = Literal["max", "mean", "noisy_or", "fused"]
"""How the door probabilities of several walks of one room are pooled per boundary segment."""


SINGLE_NETWORK_FUSED_THRESHOLD = 0.6
"""Interior threshold for a room with several walks when the model set has no ``footprint_fused``
(``w2m-cascade-2`` as released, ``w2m-cascade-1``): the single-walk network's calibrated probability
on the fused maps. 0.6, chosen with the networks of ``w2m-cascade-2`` on the validation rooms
(``benchmarks/eval_fusion.py``, docs/benchmarks.md); ``w2m-cascade-1`` used 0.7. The shipped
``w2m-cascade-2.1`` has a ``footprint_fused`` and reads ``fused_interior_threshold``."""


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
    furniture_walk_clearance_m : if > 0, no cell whose centre lies within this distance of a walk is
        furniture (a cell that was walked through is not furniture, whatever the network says); read
        off the inverse-distance map, so at most ``GridParams.idm_cutoff_m``; 0 leaves the network's
        call.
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
        network, the paper's cascade); 0.5, chosen on the validation rooms for ``w2m-cascade-1.2`` and
        again for ``w2m-cascade-2.1`` (docs/benchmarks.md).
    single_network_fused_threshold : the same for a model set without ``footprint_fused``: the
        single-walk network's calibrated probability on the fused maps (``SINGLE_NETWORK_FUSED_THRESHOLD``
        by default).
    fused_door_threshold : calibrated door probability above which a segment of a room with several
        walks is a door, when ``CascadeModels.doors_fused`` classifies it (otherwise
        ``door_threshold`` applies); chosen on the validation rooms (docs/benchmarks.md).
    pooled_door_threshold : calibrated door probability from which a segment of a room with several
        walks is a door when the walks' door probabilities are pooled (no ``doors_fused``); ``None``:
        ``door_threshold``. The maximum over more walks is higher by chance, so a room of several
        walks may need a higher threshold (``benchmarks/eval_fusion.py``, docs/benchmarks.md).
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
    furniture_walk_clearance_m: float = 0.0
    door_width_segments: int = 4
    footprint: FootprintRegParams = FootprintRegParams()
    endpoint_door_radius_m: float = 0.5
    door_pooling: DoorPooling = "max"
    fused_interior_threshold: float = 0.5
    single_network_fused_threshold: float = SINGLE_NETWORK_FUSED_THRESHOLD
    fused_door_threshold: float = 0.5
    pooled_door_threshold: float | None = None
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
            "single_network_fused_threshold",
            "fused_door_threshold",
            "fused_furniture_threshold",
            "pooled_door_threshold",
        ):
            value = getattr(self, name)
            if value is not None and not 0.0 < value < 1.0:
                raise InvalidInputError(f"{name}={value}; it must lie in (0, 1)")
        for name in (
            "snap_walls_to_ends_m",
            "endpoint_door_radius_m",
            "fused_endpoint_door_radius_m",
            "furniture_walk_clearance_m",
        ):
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
