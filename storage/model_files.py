"""Model folders without their networks: where they are, their cards, and their files' sha256.

A model folder holds ``footprint.pt``, ``doors.pt``, ``furniture.pt`` and ``card.json`` (and
optionally ``footprint_fused.pt``, ``doors_fused.pt`` and the baseline's ``pix2pix.pt``); the card
records the sha256 of every weight file. This module imports no torch, so that a process that only
needs a folder's version (a reconstruct flow planning on worker processes, the command line's
progress bar) does not load the networks; :mod:`storage.models` loads them and re-exports this.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import w2m_core
from w2m_core.errors import ModelNotFoundError

DEFAULT_MODEL_DIR = Path(w2m_core.__file__).resolve().parent / "weights" / "cascade-v2"
PAPER_MODEL_DIR = Path(w2m_core.__file__).resolve().parent / "weights" / "cascade-v1"
"""``w2m-cascade-1.2``: the paper's inputs (kept so that plans and numbers of that version can be remade)."""
FILES = {"footprint": "footprint.pt", "doors": "doors.pt", "furniture": "furniture.pt"}
PIX2PIX_FILE = "pix2pix.pt"  # the pix2pix-like baseline, shipped beside the cascade
EXTRA_FILES = (PIX2PIX_FILE,)
FUSED_FILE = "footprint_fused.pt"  # the footprint network for rooms with several walks (optional)
DOORS_FUSED_FILE = "doors_fused.pt"  # the door network for rooms with several walks (optional)


def sha256_of(path: Path) -> str:
    """Hex sha256 of a file."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_card(model_dir: Path = DEFAULT_MODEL_DIR) -> dict[str, Any]:
    """The model card of a model folder."""
    path = model_dir / "card.json"
    if not path.is_file():
        raise ModelNotFoundError(
            f"{path} not found; train the models with `make train` or point to a model folder"
        )
    card: dict[str, Any] = json.loads(path.read_text())
    return card


def check_file(path: Path, card: dict[str, Any]) -> None:
    """Raise :class:`ModelNotFoundError` unless ``path`` exists and has the sha256 its card records."""
    if not path.is_file():
        raise ModelNotFoundError(f"{path} not found; the model folder {path.parent} is incomplete")
    digest = sha256_of(path)
    if digest != card["sha256"].get(path.name):
        raise ModelNotFoundError(
            f"{path}: sha256 {digest[:12]}... does not match its model card; the file is damaged or "
            "was replaced without updating card.json"
        )


def cascade_version(model_dir: Path = DEFAULT_MODEL_DIR) -> str:
    """The cascade version of a model folder, once its files are checked against the card.

    The same check, and the same version, as :func:`storage.models.load_cascade`, without loading
    the networks (or importing torch).

    Raises
    ------
    ModelNotFoundError
        The card is missing, or a weight file of the cascade is missing or does not match it.
    """
    card = read_card(model_dir)
    optional = [f for f in (FUSED_FILE, DOORS_FUSED_FILE) if f in card["sha256"]]
    for name in [*FILES.values(), *optional]:
        check_file(model_dir / name, card)
    return str(card["version"])
