"""The one choice of planning method, shared by the command line and the reconstruct flow."""

import shutil
from pathlib import Path

import pytest

from flows.methods import METHODS, clear_method_cache, select_method
from flows.reconstruct import model_version
from storage.models import DEFAULT_MODEL_DIR, read_card
from w2m_core.baseline import BASELINE_VERSION, heuristic_method
from w2m_core.errors import InvalidInputError, ModelNotFoundError


def test_heuristic_and_auto_without_models_need_no_model_folder(tmp_path: Path) -> None:
    assert select_method("heuristic") == (heuristic_method, BASELINE_VERSION)
    assert select_method("auto", tmp_path) == (heuristic_method, BASELINE_VERSION)


def test_auto_and_cascade_load_the_models_once(tmp_path: Path) -> None:
    version = read_card()["version"]
    first = select_method()
    assert first[1] == version and select_method("cascade", DEFAULT_MODEL_DIR) is first
    assert model_version() == version
    assert select_method("pix2pix")[1] == f"pix2pix-{version}"


def test_the_cache_is_per_folder_and_can_be_cleared(tmp_path: Path) -> None:
    models = tmp_path / "models"
    shutil.copytree(DEFAULT_MODEL_DIR, models)
    method = select_method("cascade", models)
    assert select_method("cascade", models) is method
    clear_method_cache()
    assert select_method("cascade", models) is not method


def test_unknown_names_and_missing_models_are_refused(tmp_path: Path) -> None:
    assert set(METHODS) == {
        "auto",
        "cascade",
        "heuristic",
        "pix2pix",
        "rule-box",
        "rule-walk",
        "rule-unvisited",
    }
    with pytest.raises(InvalidInputError, match="castle"):
        select_method("castle")
    with pytest.raises(ModelNotFoundError, match="make train"):
        select_method("cascade", tmp_path)
