"""The planning method of a run: the cascade, pix2pix, the heuristic, or a trivial rule.

The trivial rules are the yardsticks of :mod:`w2m_core.baseline` (:data:`RULES`).

One choice for the command line (``--method``) and the flows: :func:`select_method` gives the method
and the model version that the plans record. The models of a folder are loaded once per process and
kept (checked against their card on that first load); a run that retrains a folder in place needs a
new process, or :func:`clear_method_cache`. Importing this module loads no model and no torch.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING

from w2m_core.errors import InvalidInputError

if TYPE_CHECKING:
    from w2m_core.types import Method

METHODS = ("auto", "cascade", "heuristic", "pix2pix", "rule-box", "rule-walk", "rule-unvisited")
"""The names :func:`select_method` knows."""

RULES = {
    "rule-box": "the walk's bounding box grown by 0.4 m; no doors, no furniture",
    "rule-walk": "the walk dilated by 0.5 m, a 1 m door on the wall nearest to each end of the walk",
    "rule-unvisited": "the cascade's footprint and doors, every interior cell the walk did not come near furniture",
}
"""The trivial rules every element of the cascade must beat, by name."""


def select_method(name: str = "auto", model_dir: Path | None = None) -> tuple[Method, str]:
    """The pipeline method and its version string for a method name.

    Parameters
    ----------
    name : ``cascade`` (the learned cascade of ``model_dir``), ``pix2pix`` (the pix2pix-like baseline
        shipped beside it, paper Sec. 7.3), ``heuristic`` (no learned model), a trivial rule
        (:data:`RULES`), or ``auto``: the cascade when ``model_dir`` holds a model card, else the
        heuristic.
    model_dir : the model folder (default: the shipped models).

    Returns
    -------
    The method and the model version its plans record: the card's version for the cascade,
    ``pix2pix-<card version>`` for the baseline, :data:`w2m_core.baseline.BASELINE_VERSION` for the
    heuristic, the rule's name for a rule.

    Raises
    ------
    InvalidInputError
        For a name not in :data:`METHODS`.
    ModelNotFoundError
        When the models are missing or do not match their card.
    """
    from storage.model_files import DEFAULT_MODEL_DIR
    from w2m_core.baseline import (
        BASELINE_VERSION,
        dilated_walk_method,
        heuristic_method,
        unvisited_furniture_method,
        walk_box_method,
    )

    if name not in METHODS:
        raise InvalidInputError(f"method {name!r}: use {', '.join(METHODS)}")
    folder = model_dir or DEFAULT_MODEL_DIR
    if name == "heuristic" or (name == "auto" and not (folder / "card.json").is_file()):
        return heuristic_method, BASELINE_VERSION
    if name in ("rule-box", "rule-walk"):
        return (walk_box_method() if name == "rule-box" else dilated_walk_method()), name
    if name == "rule-unvisited":
        return unvisited_furniture_method(_load_method("cascade", str(folder))[0]), name
    return _load_method("pix2pix" if name == "pix2pix" else "cascade", str(folder))


@functools.lru_cache(maxsize=8)
def _load_method(kind: str, model_dir: str) -> tuple[Method, str]:
    """The learned method ``kind`` (cascade or pix2pix) of a model folder, loaded once per process."""
    from storage.models import load_cascade, load_pix2pix, read_card
    from w2m_core.cascade import cascade_method

    folder = Path(model_dir)
    if kind == "pix2pix":
        from w2m_core.baseline.pix2pix import pix2pix_method

        return pix2pix_method(load_pix2pix(folder)), f"pix2pix-{read_card(folder)['version']}"
    loaded = load_cascade(folder)
    return cascade_method(loaded), loaded.version


def clear_method_cache() -> None:
    """Forget the loaded models (the next :func:`select_method` reads them again)."""
    _load_method.cache_clear()
