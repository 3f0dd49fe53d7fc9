"""Synthetic Manhattan single rooms on the floor-plan grid: footprint, doors and furniture.

The generator stands in for the training data of the paper (Sec. 3.2): ``simple`` rooms mimic the
LIFULL HOME'S rooms used to pre-train the footprint network (plain shapes, mostly rectangles and L,
little furniture; mean area about 9.5 m2, mean bounding-box diagonal about 4.3 m), ``complex``
rooms mimic the Matterport3D rooms (L, T, U, Z shapes, notches and closets, more furniture; mean
area about 14 m2, mean diagonal about 6 m), and ``real`` rooms take their footprint from given
polygons (for instance :func:`w2m_core.synth.real_footprints.load_ilc_footprints`) and get doors and
furniture from the same logic.

Every room satisfies, by construction and by check:

- the footprint is one 4-connected component without holes, every wall side and every row and
  column run of interior cells is at least ``min_side_m`` long, and the room keeps a margin of
  free cells to the grid border;
- one to three doors of 3 to 5 segments (0.75 to 1.25 m) on straight wall runs, at least one
  segment from a corner, never touching each other;
- furniture blocks (beds, wardrobes, desks, tables, sofas ...) against walls or as islands, never
  in the clearance in front of a door, covering a fraction of the interior inside the family's range;
  the free space stays 4-connected, holds every door's inside cells and has no new slivers thinner
  than ``min_passage_m``.

All draws come from the ``numpy.random.Generator`` passed in, so the same seed gives the same room.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sections 3.1, 3.2 and 6.
"""

from w2m_core.synth.rooms._furnish import furnish_footprint
from w2m_core.synth.rooms._generate import generate_room
from w2m_core.synth.rooms._masks import room_mask_is_valid, shortest_side_cells
from w2m_core.synth.rooms._params import (
    COMPLEX_FAMILY,
    FURNITURE_CATALOGUE,
    REAL_FAMILY,
    ROOM_FAMILIES,
    ROOM_SHAPES,
    SIMPLE_FAMILY,
    FamilyParams,
    FurnitureKind,
    RoomFamily,
    RoomGenParams,
    RoomShape,
)
from w2m_core.synth.rooms._shapes import generate_shape
from w2m_core.synth.rooms._stats import RoomStats, room_stats

__all__ = [
    "COMPLEX_FAMILY",
    "FURNITURE_CATALOGUE",
    "REAL_FAMILY",
    "ROOM_FAMILIES",
    "ROOM_SHAPES",
    "SIMPLE_FAMILY",
    "FamilyParams",
    "FurnitureKind",
    "RoomFamily",
    "RoomGenParams",
    "RoomShape",
    "RoomStats",
    "furnish_footprint",
    "generate_room",
    "generate_shape",
    "room_mask_is_valid",
    "room_stats",
    "shortest_side_cells",
]
