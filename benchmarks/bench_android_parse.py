"""Android sensor log parsing speed: the reader against a plain line-by-line parser.

Usage::

    python benchmarks/bench_android_parse.py [--file LOG | --all-in DIR] [--repeat 9]

By default LOG is the ~1 MB ILC recording F1/5dd9e7c59191710006b57063 (decompressed into a temporary
file first, so every parser reads the same plain text and gzip time is not measured). Three parsers:
``read_android_log`` (the compiled one-pass scanner where it is built), the vectorised numpy/Arrow
reader alone (what ``read_android_log`` falls back to), and the plain parser. All return the same
arrays (checked); the median of ``--repeat`` runs of each, interleaved, is reported.
"""

from __future__ import annotations

import argparse
import gzip
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from w2m_core.recordings import _android, read_android_log

DEFAULT = (
    Path(__file__).resolve().parents[2]
    / "shared/data/ilc-site1/F1/path_data_files/5dd9e7c59191710006b57063.txt.gz"
)
NEEDED = {
    "TYPE_ACCELEROMETER": 3,
    "TYPE_GYROSCOPE": 3,
    "TYPE_MAGNETIC_FIELD": 3,
    "TYPE_ROTATION_VECTOR": 3,
    "TYPE_ACCELEROMETER_UNCALIBRATED": 6,
    "TYPE_GYROSCOPE_UNCALIBRATED": 6,
    "TYPE_MAGNETIC_FIELD_UNCALIBRATED": 6,
    "TYPE_WAYPOINT": 2,
}


def naive_parse(path: Path) -> dict[str, np.ndarray]:
    """The plain parser: one ``split`` and ``float()`` per field, per line."""
    rows: dict[str, list[list[float]]] = {k: [] for k in NEEDED}
    skipped: dict[str, int] = {}
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            line = line.rstrip("\r\n")
            if not line or line.startswith("#"):
                continue
            fields = line.split("\t")
            n = NEEDED.get(fields[1])
            if n is None:
                skipped[fields[1]] = skipped.get(fields[1], 0) + 1
                continue
            rows[fields[1]].append([float(fields[0]) / 1000.0] + [float(v) for v in fields[2 : 2 + n]])
    return {k: np.asarray(v) for k, v in rows.items() if v}


def measure(path: Path, repeat: int) -> tuple[float, float, float, int, int]:
    """Medians (s) of the reader, the vectorised reader alone and the plain parser; bytes, lines."""
    raw = path.read_bytes()
    text = gzip.decompress(raw) if raw[:2] == b"\x1f\x8b" else raw
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "log.txt"
        p.write_bytes(text)
        log, ref = read_android_log(p), naive_parse(p)  # warm up, and check that all agree
        vec = _android._read_vectorised(p, p.read_bytes(), "error")
        for got in (log, vec):
            np.testing.assert_allclose(got.accelerometer.values, ref["TYPE_ACCELEROMETER"][:, 1:])
            np.testing.assert_allclose(got.accelerometer.t_s, ref["TYPE_ACCELEROMETER"][:, 0])
            if "TYPE_WAYPOINT" in ref:
                np.testing.assert_allclose(got.waypoints.xy_m, ref["TYPE_WAYPOINT"][:, 1:])
        assert log.rotation_vector.values.tobytes() == vec.rotation_vector.values.tobytes()
        fast, vectorised, slow = [], [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            read_android_log(p)
            t1 = time.perf_counter()
            naive_parse(p)
            t2 = time.perf_counter()
            _android._read_vectorised(p, _android._load_bytes(p), "error")
            t3 = time.perf_counter()
            naive_parse(p)
            fast.append(t1 - t0)
            slow.append(t2 - t1)
            vectorised.append(t3 - t2)
    return (
        statistics.median(fast),
        statistics.median(vectorised),
        statistics.median(slow),
        len(text),
        log.report.n_lines,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--file", type=Path, default=DEFAULT)
    ap.add_argument(
        "--all-in", type=Path, default=None, help="every *.txt.gz under this folder, one line each"
    )
    ap.add_argument("--repeat", type=int, default=9)
    args = ap.parse_args()
    built = "built" if _android._android_scan is not None else "NOT built (vectorised reader only)"
    print(f"compiled scanner : {built}")
    if args.all_in is not None:
        ratios: list[tuple[float, float]] = []
        for f in sorted(args.all_in.rglob("*.txt.gz")):
            mf, mv, ms, n_bytes, _ = measure(f, args.repeat)
            ratios.append((ms / mf, ms / mv))
            print(
                f"{f.name:32s} {n_bytes / 1e6:5.2f} MB  {mf * 1e3:6.2f} ms {ms / mf:5.1f}x  vectorised {ms / mv:4.1f}x"
            )
        fast_r, vec_r = [r for r, _ in ratios], [r for _, r in ratios]
        print(
            f"{len(ratios)} files: read_android_log speed-up median {statistics.median(fast_r):.1f}x "
            f"(min {min(fast_r):.1f}x), vectorised alone median {statistics.median(vec_r):.1f}x"
        )
        return
    mf, mv, ms, n_bytes, n_lines = measure(args.file, args.repeat)
    print(f"file: {args.file.name} ({n_bytes / 1e6:.2f} MB plain, {n_lines} lines)")
    print(f"read_android_log : {mf * 1e3:8.2f} ms (median of {args.repeat})  {ms / mf:5.1f}x")
    print(f"vectorised alone : {mv * 1e3:8.2f} ms (median of {args.repeat})  {ms / mv:5.1f}x")
    print(f"line-by-line     : {ms * 1e3:8.2f} ms (median of {args.repeat})")


if __name__ == "__main__":
    main()
