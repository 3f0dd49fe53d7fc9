"""A model folder's version and file checks without its networks (storage.model_files)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from storage.model_files import DEFAULT_MODEL_DIR, FUSED_FILE, cascade_version, read_card
from storage.models import load_cascade
from w2m_core.errors import ModelNotFoundError

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_version_is_the_loaded_one() -> None:
    assert cascade_version() == load_cascade().version == read_card()["version"]


@pytest.mark.parametrize("name", ["doors.pt", FUSED_FILE])
def test_a_damaged_or_missing_file_is_refused_as_on_loading(tmp_path: Path, name: str) -> None:
    folder = tmp_path / "models"
    shutil.copytree(DEFAULT_MODEL_DIR, folder)
    with (folder / name).open("ab") as f:
        f.write(b"x")
    with pytest.raises(ModelNotFoundError, match=f"{name}: sha256 .* does not match its model card"):
        cascade_version(folder)
    (folder / name).unlink()
    with pytest.raises(ModelNotFoundError, match=f"{name} not found"):
        cascade_version(folder)


def test_a_folder_without_a_card_says_what_to_do(tmp_path: Path) -> None:
    with pytest.raises(ModelNotFoundError, match="make train"):
        cascade_version(tmp_path)


def test_reading_the_version_imports_no_torch() -> None:
    code = (
        "import sys; from flows.reconstruct import model_version; v = model_version(); "
        "print(v, 'torch' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.split() == [read_card()["version"], "False"], out.stderr
