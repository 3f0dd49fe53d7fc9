"""How north-up are dead-reckoned phone walks? Rotation-vector headings of the ILC site-1 recordings.

Usage::

    .venv/bin/python benchmarks/eval_north_up.py [--data ../shared/data/ilc-site1]

Every recording with at least 3 waypoints goes through :func:`w2m_core.odometry.pdr_walk` (its frame:
x east, y north, from the Android rotation vector) and is rigidly fitted onto its surveyed waypoints
(the site's own frame). The fitted turn is the site frame's rotation from north plus the recording's
heading error; its spread around the circular mean over the recordings is the heading error of a
north-up walk. Printed per file and summarised (median, 90th percentile, maximum of the absolute
deviation, standard deviation): :data:`w2m_core.fusion.NORTH_UP_TOLERANCE_DEG` and the ``north-up``
setting of ``benchmarks/eval_fusion.py`` come from these numbers.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from w2m_core.grid import fit_rigid_transform
from w2m_core.odometry import pdr_walk
from w2m_core.recordings import read_android_log

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "ilc-site1"


def fitted_turn_deg(t_s: np.ndarray, xy_m: np.ndarray, walk_t_s: np.ndarray, walk_xy_m: np.ndarray) -> float:
    """The turn (degrees) of the least-squares rigid fit of a walk at the waypoint times onto the waypoints."""
    at_waypoints = np.c_[np.interp(t_s, walk_t_s, walk_xy_m[:, 0]), np.interp(t_s, walk_t_s, walk_xy_m[:, 1])]
    return float(np.degrees(fit_rigid_transform(at_waypoints, xy_m).rotation_rad))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    a = ap.parse_args()
    rows = []
    for f in sorted(a.data.glob("*/path_data_files/*.txt*")):
        log = read_android_log(f)
        wp = log.waypoints
        if wp.n_points < 3:
            continue
        walk = pdr_walk(log)
        rows.append(
            (f.parts[-3], f.name.split(".")[0][:8], fitted_turn_deg(wp.t_s, wp.xy_m, walk.t_s, walk.xy_m))
        )
    if not rows:
        raise SystemExit(f"no recordings with 3 or more waypoints under {a.data}")
    turn = np.array([r[2] for r in rows])
    mean = float(np.degrees(np.angle(np.mean(np.exp(1j * np.radians(turn))))))
    dev = (turn - mean + 180.0) % 360.0 - 180.0
    print("| floor | file | fitted turn (deg) | deviation from the mean (deg) |\n|---|---|---:|---:|")
    for (floor, name, t), d in zip(rows, dev, strict=True):
        print(f"| {floor} | {name} | {t:.1f} | {d:+.1f} |")
    ad = np.abs(dev)
    print(
        f"\n{len(rows)} recordings: circular mean {mean:.1f} deg; |deviation| median {np.median(ad):.1f}, "
        f"p90 {np.percentile(ad, 90):.1f}, max {ad.max():.1f} deg; standard deviation {dev.std():.1f} deg"
    )


if __name__ == "__main__":
    main()
