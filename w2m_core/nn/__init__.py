"""The networks of the Walk2Map cascade: U-Net (footprint, furniture) and the door graph network.

References
----------
Mura et al., "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories", Eurographics 2021,
Sec. 4 and 6.
"""

from w2m_core.nn._door_gcn import (
    BLOCK_WIDTHS,
    FILTER_HIDDEN,
    DoorGCN,
    GraphTensors,
    balanced_door_weight,
    door_loss,
    gcn_train_step,
)
from w2m_core.nn._door_graph import (
    K_CELLS,
    N_EDGE_FEATURES,
    N_END_FEATURES,
    N_NODE_FEATURES,
    DoorGraph,
    DoorGraphBatch,
    batch_door_graphs,
    build_door_graph,
    build_walks_door_graph,
    door_graph_to_pyg,
    door_labels,
    n_node_features,
    n_walks_node_features,
)
from w2m_core.nn._edge_conv import EdgeConditionedConv
from w2m_core.nn._inputs import (
    N_WALK_CHANNELS,
    WalkChannelParams,
    door_cell_maps,
    furniture_input,
    fuse_walk_channels,
    room_walk_maps,
    walk_channels,
    walk_time_channels,
)
from w2m_core.nn._unet import ADAM_BETAS, UNet, make_optimiser, masked_cross_entropy, unet_train_step

__all__ = [
    "ADAM_BETAS",
    "BLOCK_WIDTHS",
    "FILTER_HIDDEN",
    "K_CELLS",
    "N_EDGE_FEATURES",
    "N_END_FEATURES",
    "N_NODE_FEATURES",
    "N_WALK_CHANNELS",
    "DoorGCN",
    "DoorGraph",
    "DoorGraphBatch",
    "EdgeConditionedConv",
    "GraphTensors",
    "UNet",
    "WalkChannelParams",
    "balanced_door_weight",
    "batch_door_graphs",
    "build_door_graph",
    "build_walks_door_graph",
    "door_cell_maps",
    "door_graph_to_pyg",
    "door_labels",
    "door_loss",
    "furniture_input",
    "fuse_walk_channels",
    "gcn_train_step",
    "make_optimiser",
    "masked_cross_entropy",
    "n_node_features",
    "n_walks_node_features",
    "room_walk_maps",
    "unet_train_step",
    "walk_channels",
    "walk_time_channels",
]
