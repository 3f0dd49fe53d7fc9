"""Wall-clock time of each stage of planning, one thread, no profiler: ms per room.

Run: ``.venv/bin/python benchmarks/time_plan_stages.py ROOMS_DIR [--rooms 256]``.

What ``w2m plan-many`` does to each batch of 32 rooms (``ROOMS_DIR/<room>/walk.csv``), on one thread
with torch on one core: read the walk file, align and rasterise it (``prepare_walks``), the cascade
(its networks and, inside it, the graph cut, boundary loop, door graph, walk channels and door
labels, each timed by a wrapper put around the function where the cascade looks it up),
vectorise, write the GeoJSON. Unlike ``profile_plan.py`` (``cProfile``, which inflates Python),
these are plain ``perf_counter`` sums; the wrappers add a few microseconds per call.
"""

from __future__ import annotations

import argparse
import collections
import functools
import importlib
import pkgutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

SPENT: collections.defaultdict[str, float] = collections.defaultdict(float)

WRAPPED = {
    "regularise_footprint": "graph cut",
    "extract_boundary_loop": "boundary loop",
    "build_door_graph": "door graphs",
    "room_walk_maps": "walk channels",
    "clean_door_labels": "door labels",
}
"""Functions inside the cascade to time, wherever a core module holds them by name."""


def timed(label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def run(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            SPENT[label] += time.perf_counter() - t0

    return run


def wrap_core() -> None:
    import w2m_core

    originals: dict[str, Any] = {}
    for info in pkgutil.walk_packages(w2m_core.__path__, "w2m_core."):
        module = importlib.import_module(info.name)
        for name, label in WRAPPED.items():
            if hasattr(module, name):
                fn = originals.setdefault(name, getattr(module, name))
                setattr(module, name, timed(label, fn))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("rooms_dir", type=Path)
    ap.add_argument("--rooms", type=int, default=256)
    a = ap.parse_args()

    import torch

    torch.set_num_threads(1)
    wrap_core()
    from flows.cli import _write_outputs
    from storage.models import DEFAULT_MODEL_DIR, load_cascade
    from w2m_core.cascade import cascade_method
    from w2m_core.errors import W2MError
    from w2m_core.odometry import read_recording
    from w2m_core.params import GridParams
    from w2m_core.pipeline import prepare_walks
    from w2m_core.vectorise import grid_to_plan

    models = load_cascade(DEFAULT_MODEL_DIR).eval()
    for net, label in (
        (models.footprint, "U-Nets"),
        (models.furniture, "U-Nets"),
        (models.doors, "door GCN"),
    ):
        net.forward = timed(label, net.forward)  # type: ignore[method-assign]
    method = cascade_method(models)
    rooms = sorted(a.rooms_dir.iterdir())[: a.rooms]
    n = 0
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        t_all = time.perf_counter()
        for b in range(0, len(rooms), 32):
            ready = []
            for d in rooms[b : b + 32]:
                try:
                    t0 = time.perf_counter()
                    rec = read_recording(d / "walk.csv")
                    t1 = time.perf_counter()
                    prepared = prepare_walks([rec.framed_walk])
                    t2 = time.perf_counter()
                except W2MError:
                    continue
                SPENT["read walk file"] += t1 - t0
                SPENT["align + inverse-distance map"] += t2 - t1
                ready.append((d.name, prepared))
            t0 = time.perf_counter()
            with torch.inference_mode():
                results = method([p for _, p in ready], GridParams())
            SPENT["cascade, in all"] += time.perf_counter() - t0
            for (name, p), (grid, conf) in zip(ready, results, strict=True):
                t0 = time.perf_counter()
                plan = grid_to_plan(grid, p.transform, p.idm, models.version, conf, p.n_walks, p.walks_grid)
                t1 = time.perf_counter()
                _write_outputs(plan, out / f"{name}.geojson", None, name)
                SPENT["vectorise"] += t1 - t0
                SPENT["write GeoJSON"] += time.perf_counter() - t1
                n += 1
        total = time.perf_counter() - t_all
    for label, s in sorted(SPENT.items(), key=lambda kv: -kv[1]):
        print(f"{label:30s} {1000 * s / n:7.2f} ms/room")
    print(f"{'all':30s} {1000 * total / n:7.2f} ms/room ({n} rooms planned)")


if __name__ == "__main__":
    main()
