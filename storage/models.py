"""Shipped cascade models: weights (PyTorch state dicts, loaded with ``weights_only=True``) and a card.

A model folder holds ``footprint.pt``, ``doors.pt``, ``furniture.pt`` and ``card.json`` (and, for rooms
with several walks, optionally ``footprint_fused.pt`` and ``doors_fused.pt``; the pix2pix-like
baseline ``pix2pix.pt``); the card records data, seeds, widths, epochs, metrics, temperatures and the
sha256 of every weight file, which is checked on load. While training, each network's state dict is
written beside its history (``<name>.history.json``, :func:`save_stage`); the card is written last,
by :func:`save_cascade`, or amended by one network (:func:`amend_card`).
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from storage.model_files import (  # re-exported: the folder's names and checks
    DEFAULT_MODEL_DIR as DEFAULT_MODEL_DIR,
)
from storage.model_files import DOORS_FUSED_FILE as DOORS_FUSED_FILE
from storage.model_files import EXTRA_FILES as EXTRA_FILES
from storage.model_files import FILES as FILES
from storage.model_files import FUSED_FILE as FUSED_FILE
from storage.model_files import PAPER_MODEL_DIR as PAPER_MODEL_DIR
from storage.model_files import PIX2PIX_FILE as PIX2PIX_FILE
from storage.model_files import cascade_version as cascade_version
from storage.model_files import check_file as check_file
from storage.model_files import read_card as read_card
from storage.model_files import sha256_of as sha256_of
from w2m_core.cascade import CascadeModels
from w2m_core.nn import N_NODE_FEATURES, DoorGCN, UNet, n_walks_node_features


def save_cascade(models: CascadeModels, out: Path, card: dict[str, Any]) -> dict[str, Any]:
    """Write the three state dicts and the card (with their sha256) to ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    nets = {"footprint": models.footprint, "doors": models.doors, "furniture": models.furniture}
    sums = {}
    for name, net in nets.items():
        path = out / FILES[name]
        _save_unless_same(net, path)
        sums[FILES[name]] = sha256_of(path)
    for file, optional in ((FUSED_FILE, models.footprint_fused), (DOORS_FUSED_FILE, models.doors_fused)):
        if optional is not None:
            _save_unless_same(optional, out / file)
            sums[file] = sha256_of(out / file)
    for extra in EXTRA_FILES:
        if (out / extra).is_file():
            sums[extra] = sha256_of(out / extra)
    full = {**card, "version": models.version, "temperatures": models.temperatures, "sha256": sums}
    full["architecture"] = {
        **card.get("architecture", {}),
        "footprint_in_channels": models.footprint.in_channels,
        "furniture_in_channels": models.furniture.in_channels,
        "door_node_features": models.doors.n_node_features,
    }
    if models.footprint_fused is not None:
        full["architecture"]["footprint_fused_in_channels"] = models.footprint_fused.in_channels
    if models.doors_fused is not None:
        full["architecture"]["doors_fused_node_features"] = models.doors_fused.n_node_features
    _write_card(out, full)
    return full


def _save_unless_same(net: torch.nn.Module, path: Path) -> None:
    """Write a network's state dict to ``path``, unless the file there already holds exactly these tensors.

    Calibration reloads and re-saves networks it does not change; ``torch.save`` of equal tensors need
    not give equal bytes, and a shipped file's sha256 should change only with its weights.
    """
    state = net.state_dict()
    old = None
    if path.is_file():
        with contextlib.suppress(RuntimeError, OSError, EOFError, ValueError):  # damaged: replaced
            old = load_state(path)
    if (
        old is not None
        and old.keys() == state.keys()
        and all(torch.equal(old[k], v) for k, v in state.items())
    ):
        return
    torch.save(state, path)


def _write_card(model_dir: Path, card: dict[str, Any]) -> None:
    (model_dir / "card.json").write_text(json.dumps(card, indent=2, sort_keys=True) + "\n")


def load_state(path: Path) -> dict[str, Tensor]:
    """A state dict from a weight file, on the CPU, without checking it against a card."""
    state: dict[str, Tensor] = torch.load(path, map_location="cpu", weights_only=True)
    return state


def save_stage(model_dir: Path, file: str, net: torch.nn.Module, history: Mapping[str, Any]) -> None:
    """Write a trained network's state dict to ``model_dir / file`` and its history beside it.

    The history goes to ``<stem>.history.json`` (``footprint.pt``: ``footprint.history.json``).
    """
    model_dir.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), model_dir / file)
    (model_dir / f"{Path(file).stem}.history.json").write_text(json.dumps(history, indent=2) + "\n")


def read_histories(model_dir: Path, names: Iterable[str]) -> dict[str, Any]:
    """The training histories ``<name>.history.json`` of ``model_dir`` that exist, by name, in order."""
    return {
        name: json.loads((model_dir / f"{name}.history.json").read_text())
        for name in names
        if (model_dir / f"{name}.history.json").is_file()
    }


def amend_card(
    model_dir: Path,
    file: str,
    stage: str,
    calibration: tuple[float, dict[str, Any]],
    budget: Mapping[str, Any],
    data: tuple[str, dict[str, Any]],
    version: str,
    architecture: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Add one network (``file``, its history beside it) to the card of ``model_dir`` and rewrite it.

    Parameters
    ----------
    file : the network's weight file in ``model_dir``; its sha256 and its history are recorded.
    stage : the name of its temperature and ECE entries.
    calibration : its temperature and ECE (:func:`w2m_core.training.stage_temperature`).
    budget : budget entries to add or replace.
    data : the name and content of its entry in the card's ``data``.
    version : the card's new version.
    architecture : architecture entries to add or replace.

    Returns
    -------
    The card as written.
    """
    name = Path(file).stem
    card = read_card(model_dir)
    card["temperatures"][stage], card["calibration_ece_val"][stage] = calibration
    card["sha256"][file] = sha256_of(model_dir / file)
    card["history"][name] = json.loads((model_dir / f"{name}.history.json").read_text())
    card["budget"] = {**card["budget"], **budget}
    card["data"][data[0]] = data[1]
    card["version"] = version
    if architecture is not None:
        card["architecture"].update(architecture)
    _write_card(model_dir, card)
    return card


def load_cascade(model_dir: Path = DEFAULT_MODEL_DIR) -> CascadeModels:
    """Load a model folder, checking every weight file against the sha256 in its card."""
    card = read_card(model_dir)
    arch = card["architecture"]
    nets: dict[str, torch.nn.Module] = {
        "footprint": UNet(
            int(arch.get("footprint_in_channels", 1)), 2, width=arch["footprint_width"], levels=arch["levels"]
        ),
        "doors": DoorGCN(n_node_features=int(arch.get("door_node_features", N_NODE_FEATURES))),
        "furniture": UNet(
            int(arch.get("furniture_in_channels", 4)), 2, width=arch["furniture_width"], levels=arch["levels"]
        ),
    }
    for name, net in nets.items():
        _load_checked(net, model_dir / FILES[name], card)
    fused = None
    if FUSED_FILE in card["sha256"]:
        fused = UNet(
            int(arch.get("footprint_fused_in_channels", 1)),
            2,
            width=arch["footprint_width"],
            levels=arch["levels"],
        )
        _load_checked(fused, model_dir / FUSED_FILE, card)
    doors_fused = None
    if DOORS_FUSED_FILE in card["sha256"]:
        doors_fused = DoorGCN(
            n_node_features=int(arch.get("doors_fused_node_features", n_walks_node_features()))
        )
        _load_checked(doors_fused, model_dir / DOORS_FUSED_FILE, card)
    return CascadeModels(
        footprint=nets["footprint"],  # type: ignore[arg-type]
        doors=nets["doors"],  # type: ignore[arg-type]
        furniture=nets["furniture"],  # type: ignore[arg-type]
        version=str(card["version"]),
        temperatures={k: float(v) for k, v in card["temperatures"].items()},
        footprint_fused=fused,
        doors_fused=doors_fused,
    ).eval()


def _load_checked(net: torch.nn.Module, path: Path, card: dict[str, Any]) -> None:
    check_file(path, card)
    net.load_state_dict(load_state(path))


def load_pix2pix(model_dir: Path = DEFAULT_MODEL_DIR) -> UNet:
    """The shipped pix2pix-like baseline network (five classes), checked against the card."""
    card = read_card(model_dir)
    arch = card["architecture"]
    net = UNet(1, 5, width=arch["footprint_width"], levels=arch["levels"])
    _load_checked(net, model_dir / PIX2PIX_FILE, card)
    return net.eval()


class FileCheckpoint:
    """A training run's checkpoint in one file (:class:`w2m_core.training.Checkpoint`), written atomically.

    The file is our own (it holds the random generators' states, so it is read with
    ``weights_only=False``): keep checkpoint folders out of what users hand in.
    """

    def __init__(self, path: Path) -> None:
        self.path = path

    def load(self) -> dict[str, Any] | None:
        """The saved state, or ``None`` when there is no file."""
        if not self.path.is_file():
            return None
        state: dict[str, Any] = torch.load(self.path, weights_only=False)
        return state

    def save(self, state: dict[str, Any]) -> None:
        """Write ``state`` beside the file, then move it into place."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_suffix(".tmp")
        torch.save(state, tmp)
        tmp.replace(self.path)


def file_checkpoints(folder: Path) -> Callable[[str], FileCheckpoint]:
    """One :class:`FileCheckpoint` per fitting run name, ``folder / <name>.ckpt``."""
    return lambda name: FileCheckpoint(folder / f"{name}.ckpt")
