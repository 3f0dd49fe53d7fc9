"""Training of the cascade's networks: inputs and labels, training loops, stages and calibration.

Pure functions of arrays and modules: data loading and saving live in ``storage`` and ``flows``
(``w2m train``, :mod:`flows.train`). Adam with beta1 = 0.5, beta2 = 0.999 and "keep the epoch with the
best validation score", as in the paper's Sec. 6; random quarter turns and flips as augmentation;
one temperature per stage (Guo et al., ICML 2017) fitted on the validation split.

Modules
-------
``_params``: :class:`TrainParams` (one fitting run) and :class:`TrainBudget` (a training run).
``_loops``: :func:`train_unet`, :func:`train_door_gcn` and batched logits.
``_labels``: the stages' inputs and labels (:func:`transfer_door_labels`, :func:`furniture_arrays` ...).
``_fused``: training rooms with several registered walks, generated on the fly.
``_calibration``: :func:`fit_temperature`, :func:`expected_calibration_error`, the stages' calibration.
``_stages``: one ``fit_*`` function per stage.

References
----------
Mura et al., "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories", Eurographics 2021,
Sec. 6.
"""

from w2m_core.training._calibration import (
    calibration_sets,
    expected_calibration_error,
    fit_temperature,
    fused_doors_temperature,
    fused_footprint_temperature,
    near_walk,
    stage_temperature,
)
from w2m_core.training._fused import (
    FusedRoom,
    fused_arrays,
    fused_data_card,
    fused_door_graphs,
    fused_door_rooms,
    fused_doors_data_card,
)
from w2m_core.training._labels import (
    StageArrays,
    furniture_arrays,
    pix2pix_arrays,
    predicted_door_graphs,
    transfer_door_labels,
)
from w2m_core.training._loops import augment_maps, gcn_logits, train_door_gcn, train_unet, unet_logits
from w2m_core.training._params import (
    Checkpoint,
    Checkpoints,
    Log,
    TrainBudget,
    TrainParams,
    no_checkpoints,
)
from w2m_core.training._stages import (
    FusedValidation,
    History,
    fit_doors,
    fit_footprint,
    fit_furniture,
    fit_fused_doors,
    fit_fused_footprint,
    fit_pix2pix,
    fused_door_training_graphs,
    state_in_channels,
    unet_from_state,
    walk_inputs,
)

__all__ = [
    "Checkpoint",
    "Checkpoints",
    "FusedRoom",
    "FusedValidation",
    "History",
    "Log",
    "StageArrays",
    "TrainBudget",
    "TrainParams",
    "augment_maps",
    "calibration_sets",
    "expected_calibration_error",
    "fit_doors",
    "fit_footprint",
    "fit_furniture",
    "fit_fused_doors",
    "fit_fused_footprint",
    "fit_pix2pix",
    "fit_temperature",
    "furniture_arrays",
    "fused_arrays",
    "fused_data_card",
    "fused_door_graphs",
    "fused_door_rooms",
    "fused_door_training_graphs",
    "fused_doors_data_card",
    "fused_doors_temperature",
    "fused_footprint_temperature",
    "gcn_logits",
    "near_walk",
    "no_checkpoints",
    "pix2pix_arrays",
    "predicted_door_graphs",
    "stage_temperature",
    "state_in_channels",
    "train_door_gcn",
    "train_unet",
    "transfer_door_labels",
    "unet_from_state",
    "unet_logits",
    "walk_inputs",
]
