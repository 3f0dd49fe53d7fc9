"""The independent test generator writes files our readers accept, the same for the same seed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from shapely.geometry import Point

from w2m_core.planfile import read_plan_geojson
from w2m_core.recordings import read_walk

ROOT = Path(__file__).resolve().parents[1]


def _generate(out: Path, *options: str) -> None:
    cmd = [sys.executable, "-m", "benchmarks.independent", "--n", "4", "--seed", "7", "--out", str(out)]
    subprocess.run([*cmd, *options], check=True, capture_output=True, cwd=ROOT)


def test_rooms_walks_and_truth_read_back_and_repeat(tmp_path: Path) -> None:
    _generate(tmp_path / "a")
    _generate(tmp_path / "b")
    names = sorted(p.stem for p in (tmp_path / "a" / "walks").glob("*.csv"))
    assert len(names) == 4
    for name in names:
        walk = read_walk(tmp_path / "a" / "walks" / f"{name}.csv")
        truth = read_plan_geojson(tmp_path / "a" / "truth" / f"{name}.geojson", strict=True)
        assert 7.0 <= truth.footprint.area <= 41.0 and 1 <= len(truth.doors) <= 3
        # both ends of the walk lie within 0.5 m of a door (ends at doors unless asked otherwise)
        for end in (walk.xy_m[0], walk.xy_m[-1]):
            assert min(d.distance(Point(end)) for d in truth.doors) <= 0.5 + 1e-6
        assert (tmp_path / "a" / "truth" / f"{name}.geojson").read_bytes() == (
            tmp_path / "b" / "truth" / f"{name}.geojson"
        ).read_bytes()
