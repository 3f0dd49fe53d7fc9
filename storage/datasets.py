"""Sharded data sets on disk: ``DIR/manifest.json`` and ``DIR/<split>/shard-00000.npz``.

Each shard is a compressed ``.npz`` (no pickles) with, for ``b`` samples of ``w`` walks on an
``n x n`` grid:

=============== ================= ===========================================================
key             shape, dtype      meaning
=============== ================= ===========================================================
index           (b,) int64        sample (room) index in the data set
cells           (b, n, n) uint8   cell labels (out 0, in 1, furniture 2)
seg_h           (b, n+1, n) uint8 horizontal segment labels (none 0, wall 1, door 2)
seg_v           (b, n, n+1) uint8 vertical segment labels
idm             (b, w, n, n) f16  inverse-distance map of each walk
walk_offsets    (b*w+1,) int64    walk k's samples are rows offsets[k]:offsets[k+1]
walk_t_s        (total,) float64  sample times, seconds
walk_xy_m       (total, 2) f32    positions, grid frame, metres
behaviour       (b*w,) uint8      walk k's behaviour, index into BEHAVIOURS (tour, visits, wander);
                                  absent in shards written before it was recorded
=============== ================= ===========================================================
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from w2m_core.errors import InvalidInputError, W2MError
from w2m_core.synth.dataset import SPLITS, Sample, SampleSpec, Split, make_sample, split_of
from w2m_core.synth.real_footprints import load_ilc_footprints
from w2m_core.synth.walks import BEHAVIOURS
from w2m_core.types import FloorPlanGrid, Walk

FORMAT_VERSION = 1
SHARD_SIZE = 250


class DatasetNotFoundError(W2MError, FileNotFoundError):
    """A data-set folder has no manifest."""


def _pack(samples: Sequence[Sample]) -> dict[str, np.ndarray]:
    walks = [w for s in samples for w in s.walks]
    lengths = np.array([w.n_samples for w in walks], dtype=np.int64)
    return {
        "index": np.array([s.index for s in samples], dtype=np.int64),
        "cells": np.stack([s.grid.cells for s in samples]),
        "seg_h": np.stack([s.grid.seg_h for s in samples]),
        "seg_v": np.stack([s.grid.seg_v for s in samples]),
        "idm": np.stack([s.idm for s in samples]).astype(np.float16),
        "walk_offsets": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        "walk_t_s": np.concatenate([w.t_s for w in walks]),
        "walk_xy_m": np.concatenate([w.xy_m for w in walks]).astype(np.float32),
        "behaviour": np.array(
            [BEHAVIOURS.index(b) for s in samples for b in s.behaviours], dtype=np.uint8
        ).reshape(-1),
    }


def write_shard(path: Path, samples: Sequence[Sample]) -> None:
    """Write samples to one compressed shard (atomically: a temporary file, then a rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    save: Any = np.savez_compressed
    save(tmp, allow_pickle=False, **_pack(samples))
    os.replace(tmp, path)


def read_shard(path: Path, cell_size_m: float = 0.25) -> list[Sample]:
    """Read a shard back into samples (walk positions come back as float64)."""
    with np.load(path, allow_pickle=False) as z:
        d = {k: z[k] for k in z.files}
    b = d["index"].shape[0]
    w = d["idm"].shape[1]
    off = d["walk_offsets"]
    out = []
    for k in range(b):
        walks = tuple(
            Walk(
                d["walk_t_s"][off[k * w + q] : off[k * w + q + 1]],
                d["walk_xy_m"][off[k * w + q] : off[k * w + q + 1]].astype(np.float64),
            )
            for q in range(w)
        )
        grid = FloorPlanGrid(d["cells"][k], d["seg_h"][k], d["seg_v"][k], cell_size_m)
        codes = d["behaviour"][k * w : (k + 1) * w] if d.get("behaviour", np.zeros(0)).size == b * w else ()
        behaviours = tuple(BEHAVIOURS[int(c)] for c in codes)
        out.append(Sample(int(d["index"][k]), grid, walks, d["idm"][k].astype(np.float32), behaviours))
    return out


def _spec_to_json(spec: SampleSpec) -> dict[str, Any]:
    out: dict[str, Any] = json.loads(json.dumps(asdict(spec), default=_jsonable))
    return out


def _jsonable(x: Any) -> Any:
    """Mappings (read-only behaviour tables) and tuples as JSON."""
    return dict(x) if hasattr(x, "items") else list(x)


def _work(args: tuple[SampleSpec, list[int], str]) -> tuple[str, list[int]]:
    spec, indices, path = args
    footprints = load_ilc_footprints(grid=spec.grid) if spec.family == "real" else None
    samples = [make_sample(i, spec, footprints) for i in indices]
    write_shard(Path(path), samples)
    return path, indices


def plan_shards(n: int, shard_size: int = SHARD_SIZE) -> dict[Split, list[list[int]]]:
    """Which sample indices go to which shard of which split."""
    by_split: dict[Split, list[int]] = {s: [] for s in SPLITS}
    for i in range(n):
        by_split[split_of(i)].append(i)
    return {
        s: [idx[k : k + shard_size] for k in range(0, len(idx), shard_size)] for s, idx in by_split.items()
    }


def make_dataset(
    out: Path,
    spec: SampleSpec,
    n: int,
    workers: int = 2,
    shard_size: int = SHARD_SIZE,
    progress: Callable[[int], None] | None = None,
    splits: Sequence[Split] = SPLITS,
) -> dict[str, Any]:
    """Generate ``n`` samples into ``out`` (sharded by split) and write its manifest.

    Work is cut into shards of ``shard_size`` samples spread over ``workers`` processes; the result
    does not depend on ``workers``. ``progress(k)`` is called with the number of samples each time a
    shard is done. ``splits``: the splits written (the rooms of each are those of the whole set; a
    test set alone costs a tenth); the manifest lists the splits left out with 0 samples.

    Returns
    -------
    The manifest (also written to ``out/manifest.json``).
    """
    if n < 1:
        raise InvalidInputError(f"n={n}; ask for at least one sample")
    bad = [x for x in splits if x not in SPLITS]
    if bad or not splits:
        raise InvalidInputError(f"splits={list(splits)}; use some of {', '.join(SPLITS)}")
    out.mkdir(parents=True, exist_ok=True)
    plan = {k: (v if k in splits else []) for k, v in plan_shards(n, shard_size).items()}
    jobs = [
        (spec, idx, str(out / split / f"shard-{k:05d}.npz"))
        for split, shards in plan.items()
        for k, idx in enumerate(shards)
    ]
    if workers <= 1:
        for job in jobs:
            _, idx = _work(job)
            if progress:
                progress(len(idx))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for _, idx in pool.map(_work, jobs):
                if progress:
                    progress(len(idx))
    manifest = {
        "format_version": FORMAT_VERSION,
        "n_samples": n,
        "spec": _spec_to_json(spec),
        "splits": {s: {"n_samples": sum(len(x) for x in plan[s]), "shards": len(plan[s])} for s in SPLITS},
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2))
    return manifest


def read_manifest(root: Path) -> dict[str, Any]:
    """The manifest of a data set folder."""
    path = root / "manifest.json"
    if not path.is_file():
        raise DatasetNotFoundError(f"{path} not found; make the data set with `w2m data make --out {root}`")
    manifest: dict[str, Any] = json.loads(path.read_text())
    return manifest


def iter_split(root: Path, split: Split, limit: int | None = None) -> Iterator[Sample]:
    """Samples of one split in index order (at most ``limit``)."""
    read_manifest(root)
    shards = sorted((root / split).glob("shard-*.npz"))
    k = 0
    for shard in shards:
        for sample in read_shard(shard):
            if limit is not None and k >= limit:
                return
            yield sample
            k += 1


def load_arrays(
    root: Path, split: Split, limit: int | None = None, walk: int = 0, channels: bool = False
) -> dict[str, np.ndarray]:
    """One split as stacked arrays, for training.

    Returns ``idm`` (N, n, n) float16 of walk number ``walk``, ``cells`` (N, n, n), ``seg_h``
    (N, n+1, n), ``seg_v`` (N, n, n+1) uint8 and ``index`` (N,). With ``channels``, also ``walk``
    (N, 4, n, n) float16, the walk's :func:`w2m_core.nn.walk_channels` (the stored inverse-distance
    map, then ends, dwell and passes from the stored walk), and ``ends_m`` (N, 2, 2) float32, the
    walk's first and last point (grid frame).
    """
    from w2m_core.nn import walk_time_channels

    read_manifest(root)
    keys = ("idm", "cells", "seg_h", "seg_v", "index") + (("walk", "ends_m") if channels else ())
    parts: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    total = 0
    for shard in sorted((root / split).glob("shard-*.npz")):
        with np.load(shard, allow_pickle=False) as z:
            take = z["index"].shape[0] if limit is None else min(z["index"].shape[0], limit - total)
            parts["idm"].append(z["idm"][:take, walk])
            for k in ("cells", "seg_h", "seg_v", "index"):
                parts[k].append(z[k][:take])
            if channels:  # the walks from the arrays already open, not the shard read again
                w, off = z["idm"].shape[1], z["walk_offsets"]
                t_s, xy_m = z["walk_t_s"], z["walk_xy_m"]
                rows = [slice(off[k * w + walk], off[k * w + walk + 1]) for k in range(take)]
                walks = [Walk(t_s[r], xy_m[r].astype(np.float64)) for r in rows]
                times = np.stack([walk_time_channels(x) for x in walks]).astype(np.float16)
                parts["walk"].append(np.concatenate([parts["idm"][-1][:, None], times], axis=1))
                parts["ends_m"].append(np.stack([x.xy_m[[0, -1]] for x in walks]).astype(np.float32))
        total += take
        if limit is not None and total >= limit:
            break
    if total == 0:
        raise DatasetNotFoundError(f"{root / split}: no samples; make the data set with `w2m data make`")
    return {k: np.concatenate(v) for k, v in parts.items()}
