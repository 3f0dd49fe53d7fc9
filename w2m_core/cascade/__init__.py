"""The Walk2Map cascade: footprint U-Net -> graph cut -> door GCN -> furniture U-Net (paper Sec. 4-6).

- :mod:`._models`: the trained networks (:class:`CascadeModels`); the thresholds
  (:class:`CascadeParams`) are in :mod:`w2m_core.cascade_params`, which imports no torch;
- :mod:`._run`: a batch of rooms through the cascade (:func:`run_cascade`; the module docstring
  says how rooms of several walks are planned);
- :mod:`._doors`: the door stage, its graphs classified in one batch and pooled over walks;
- :mod:`._method`: the cascade as a planning method (:func:`cascade_method`).

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021.
"""

from w2m_core.cascade._doors import pool_door_probabilities
from w2m_core.cascade._method import cascade_method
from w2m_core.cascade._models import STAGES, CascadeModels
from w2m_core.cascade._run import run_cascade
from w2m_core.cascade_params import SINGLE_NETWORK_FUSED_THRESHOLD, CascadeParams, DoorPooling
from w2m_core.nn import door_cell_maps, furniture_input, room_walk_maps

__all__ = [
    "SINGLE_NETWORK_FUSED_THRESHOLD",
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
