"""The dominant-orientation vote: the full kernel sums against the Fourier-series search, same answer.

Run: ``.venv/bin/python benchmarks/bench_orientation.py ROOMS_DIR [--walks 2000] [--repeats 5]``.

For the walks ``ROOMS_DIR/<room>/walk.csv`` (e.g. ``bench_throughput.py``'s generated rooms), the
votes of :func:`w2m_core.grid.dominant_orientation_rad` are found as it finds them; then the peak bin
is taken two ways, in alternation: ``np.argmax`` of the kernel sums at all 720 bins
(:func:`w2m_core.grid._walk._vote_scores`, what the function did before) and
:func:`w2m_core.grid._walk._peak_bin`. Prints the median time per walk of each (of ``--repeats``
passes) and the number of walks whose peak differs (must be 0), then the whole function per walk.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from numpy.typing import NDArray


def votes(xy_m: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The 4-theta directions and weights of the walk's straight stretches, as the function finds them."""
    from w2m_core.grid import resample_polyline

    pts = resample_polyline(xy_m, 0.1)
    if pts.shape[0] <= 10:
        return None
    chord = pts[10:] - pts[:-10]
    length = np.linalg.norm(chord, axis=1)
    ok = length >= 0.97 * 1.0 * 0.999
    if not np.any(ok):
        return None
    return 4.0 * np.arctan2(chord[ok, 1], chord[ok, 0]), length[ok]


def main() -> None:
    from w2m_core.grid import dominant_orientation_rad
    from w2m_core.grid._walk import _peak_bin, _vote_scores
    from w2m_core.recordings import read_walk

    ap = argparse.ArgumentParser()
    ap.add_argument("rooms_dir", type=Path)
    ap.add_argument("--walks", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    walks = [read_walk(d / "walk.csv").xy_m for d in sorted(a.rooms_dir.iterdir())[: a.walks]]
    found = [v for v in (votes(w) for w in walks) if v is not None]
    phi = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    full_s, series_s = [], []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        full = [int(np.argmax(_vote_scores(t, w, phi, 20.0))) for t, w in found]
        t1 = time.perf_counter()
        series = [_peak_bin(t, w, phi, 20.0) for t, w in found]
        t2 = time.perf_counter()
        full_s.append(t1 - t0)
        series_s.append(t2 - t1)
    n = len(found)
    differ = sum(f != s for f, s in zip(full, series, strict=True))
    print(f"{n} walks with straight stretches, median of {a.repeats} passes:")
    print(f"  peak from all 720 kernel sums: {1000 * statistics.median(full_s) / n:.3f} ms per walk")
    print(f"  peak from the Fourier series:  {1000 * statistics.median(series_s) / n:.3f} ms per walk")
    print(f"  walks whose peak differs: {differ}")
    t0 = time.perf_counter()
    for w in walks:
        dominant_orientation_rad(w)
    print(
        f"dominant_orientation_rad, whole: {1000 * (time.perf_counter() - t0) / len(walks):.3f} ms per walk"
    )


if __name__ == "__main__":
    main()
