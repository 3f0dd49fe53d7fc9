"""What the command line imports: ``w2m --help`` and ``w2m plans list`` no torch; ``w2m plan`` no PyG."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.common import rectangle_loop
from w2m_core.recordings import write_walk_csv

PROBE = """
import json, sys
from flows.cli import app
try:
    app(sys.argv[1:])
except SystemExit:
    pass
print(json.dumps({m: m in sys.modules for m in ("torch", "torch_geometric", "scipy.signal")}))
"""


def _loaded(args: list[str], env: dict[str, str]) -> dict[str, bool]:
    out = subprocess.run(
        [sys.executable, "-c", PROBE, *args], capture_output=True, text=True, check=True, env=env, timeout=300
    )
    result: dict[str, bool] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


@pytest.fixture
def env(tmp_path: Path) -> dict[str, str]:
    e = {k: v for k, v in os.environ.items() if not k.startswith("W2M_")}
    e["W2M_DATA_DIR"] = str(tmp_path / "w2m-data")  # an empty SQLite database of its own
    return e


@pytest.mark.parametrize("args", [["--help"], ["--version"], ["plans", "list"], ["plan", "--help"]])
def test_help_and_listing_plans_import_no_torch(args: list[str], env: dict[str, str]) -> None:
    assert _loaded(args, env) == {"torch": False, "torch_geometric": False, "scipy.signal": False}


def test_planning_one_room_imports_torch_but_not_pyg(tmp_path: Path, env: dict[str, str]) -> None:
    walk = tmp_path / "walk.csv"
    write_walk_csv(rectangle_loop(4.0, 3.0), walk)
    loaded = _loaded(["plan", str(walk), "--out", str(tmp_path / "plan.geojson")], env)
    assert (tmp_path / "plan.geojson").is_file()
    assert loaded == {"torch": True, "torch_geometric": False, "scipy.signal": False}
