"""Shipped cascade models: weights (PyTorch state dicts, loaded with ``weights_only=True``) and a card.

A model folder holds ``footprint.pt``, ``doors.pt``, ``furniture.pt`` and ``card.json`` (and, for rooms
with several walks, optionally ``footprint_fused.pt`` and ``doors_fused.pt``); the card
records data, seeds, widths, epochs, metrics, temperatures and the sha256 of every weight file, which
is checked on load.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import torch

import w2m_core
from w2m_core.cascade import CascadeModels
from w2m_core.errors import ModelNotFoundError
from w2m_core.nn import DoorGCN, UNet, n_walks_node_features

DEFAULT_MODEL_DIR = Path(w2m_core.__file__).resolve().parent / "weights" / "cascade-v1"
FILES = {"footprint": "footprint.pt", "doors": "doors.pt", "furniture": "furniture.pt"}
EXTRA_FILES = ("pix2pix.pt",)  # the pix2pix-like baseline, shipped beside the cascade
FUSED_FILE = "footprint_fused.pt"  # the footprint network for rooms with several walks (optional)
DOORS_FUSED_FILE = "doors_fused.pt"  # the door network for rooms with several walks (optional)


def sha256_of(path: Path) -> str:
    """Hex sha256 of a file."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def save_cascade(models: CascadeModels, out: Path, card: dict[str, Any]) -> dict[str, Any]:
    """Write the three state dicts and the card (with their sha256) to ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    nets = {"footprint": models.footprint, "doors": models.doors, "furniture": models.furniture}
    sums = {}
    for name, net in nets.items():
        path = out / FILES[name]
        torch.save(net.state_dict(), path)
        sums[FILES[name]] = sha256_of(path)
    for file, optional in ((FUSED_FILE, models.footprint_fused), (DOORS_FUSED_FILE, models.doors_fused)):
        if optional is not None:
            torch.save(optional.state_dict(), out / file)
            sums[file] = sha256_of(out / file)
    for extra in EXTRA_FILES:
        if (out / extra).is_file():
            sums[extra] = sha256_of(out / extra)
    full = {**card, "version": models.version, "temperatures": models.temperatures, "sha256": sums}
    if models.doors_fused is not None:
        full["architecture"] = {
            **card.get("architecture", {}),
            "doors_fused_node_features": models.doors_fused.n_node_features,
        }
    (out / "card.json").write_text(json.dumps(full, indent=2, sort_keys=True) + "\n")
    return full


def read_card(model_dir: Path = DEFAULT_MODEL_DIR) -> dict[str, Any]:
    """The model card of a model folder."""
    path = model_dir / "card.json"
    if not path.is_file():
        raise ModelNotFoundError(
            f"{path} not found; train the models with `make train` or point to a model folder"
        )
    card: dict[str, Any] = json.loads(path.read_text())
    return card


def load_cascade(model_dir: Path = DEFAULT_MODEL_DIR) -> CascadeModels:
    """Load a model folder, checking every weight file against the sha256 in its card."""
    card = read_card(model_dir)
    arch = card["architecture"]
    nets: dict[str, torch.nn.Module] = {
        "footprint": UNet(1, 2, width=arch["footprint_width"], levels=arch["levels"]),
        "doors": DoorGCN(),
        "furniture": UNet(4, 2, width=arch["furniture_width"], levels=arch["levels"]),
    }
    for name, net in nets.items():
        _load_checked(net, model_dir / FILES[name], card)
    fused = None
    if FUSED_FILE in card["sha256"]:
        fused = UNet(1, 2, width=arch["footprint_width"], levels=arch["levels"])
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
    if not path.is_file():
        raise ModelNotFoundError(f"{path} not found; the model folder {path.parent} is incomplete")
    digest = sha256_of(path)
    if digest != card["sha256"].get(path.name):
        raise ModelNotFoundError(
            f"{path}: sha256 {digest[:12]}... does not match its model card; the file is damaged or "
            "was replaced without updating card.json"
        )
    net.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))


def load_pix2pix(model_dir: Path = DEFAULT_MODEL_DIR) -> UNet:
    """The shipped pix2pix-like baseline network (five classes), checked against the card."""
    card = read_card(model_dir)
    arch = card["architecture"]
    net = UNet(1, 5, width=arch["footprint_width"], levels=arch["levels"])
    _load_checked(net, model_dir / "pix2pix.pt", card)
    return net.eval()
