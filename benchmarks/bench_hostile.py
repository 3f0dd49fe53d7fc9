"""Issue #18's bar for hostile inputs: one batch with 20 hostile files beside the same batch without them.

Run: ``.venv/bin/python benchmarks/bench_hostile.py [--rooms 200] [--repeats 3] [--work DIR]``.

The bar: "A batch of 200 rooms with 20 hostile files (bombs, spikes, 10-million-row walks, deep JSON,
odd names) lands every good room, holds peak RSS under 2 GB, and finishes within 2x the time of the
same batch without the hostile files."

Two inboxes are built once in ``--work`` (default: a temporary folder, removed at the end; a folder
that is given is kept, and a later run with the same ``--rooms`` reuses its inboxes):

- ``clean/``: ``--rooms`` rooms ``room-NNN/``, each with one or two simulated walk CSVs
  ``walk-1.csv``, ``walk-2.csv`` (``make_sample_with_long_walks``: complex family, seed 7, walks of
  10 m or more, as in ``tests/flows/helpers.room_walks``; both walks in the room's frame), simulated
  on a process pool;
- ``hostile/``: the same files plus 20 hostile ones (:func:`hostile_cases`), named ``a-...`` so that
  each is read before the good walks of its room: one in each of 19 good rooms spread over the batch,
  and one in a folder of its own (a room key of 250 characters cannot be a good room's). They are two
  gzip bombs (1 GiB of zeros, ``.txt.gz`` and ``.csv.gz``), a ``.csv.gz`` of 1 GiB of valid-looking
  rows, three plain 10-million-row walk CSVs (220 MB each), a gzipped and a Parquet one, two copies
  of the room's first walk with one finite spike (1e308 m, 50 km), walks with a NaN, an inf, time
  going backwards, a NUL in the header, one of 4 h 1 min, a ``room.json`` nested 60 000 deep, a walk
  beside a ``.meta.json`` nested 60 000 deep and one beside a 70 KiB ``.meta.json``, a file name
  that is not UTF-8 (``a-\\xff.csv``) and the room key of 250 characters. Big files are written a
  chunk at a time (fixed-width rows made with numpy, gzip members compressed on a few threads), so
  the generator stays small; the 1 GiB ``.csv.gz`` takes most of the time (38 s of 83 s on two busy
  cores for ``--rooms 20``).

Then, for each of ``--repeats`` repeats, the clean inbox and then the hostile one: ``w2m nightly
INBOX`` in a fresh process with a fresh data folder (``W2M_DATA_DIR``; ``W2M_DATABASE_URL``,
``W2M_BLOB_ROOT``, ``W2M_INBOX`` and ``W2M_DASK_ADDRESS`` unset, so SQLite and the blobs live in that
folder), against one temporary local Prefect server for the whole benchmark, runs ``--settle``
seconds apart (untimed: the server records a run's task runs for a while after it ends, and a flow
run created meanwhile waits, docs/benchmarks.md). Measured per run: the wall time; the peak RSS of
the command's process tree (RSS summed over the process and its children, polled every 50 ms: the
figure of the bar); the command's own ``ru_maxrss`` (``os.wait4``, its largest process) and the
benchmark's ``RUSAGE_CHILDREN`` ``ru_maxrss`` after it (the largest of all children so far); the
flows' own times (ingest, reconstruct, the nightly flow) from their log lines, the rest of the wall
time being the command's start-up and Prefect's. Recorded: the exit status (non-zero when files or
rooms *failed*, not when they were quarantined) and the tail of the output.

After every run the database is checked (``Repository.open`` on the data folder): every good room has
a current plan; every good file is an accepted recording of its room; every hostile file is a
quarantined recording whose reason says what its kind expects (a walk with a spike: wider than
``ReadLimits.max_extent_m``), and the ``room.json`` is ignored with a warning while its room's walks land; the blob store
holds exactly one blob per recording row (no orphan, none missing, no stray file). A table of the
hostile files (kind, file, outcome, reason shortened) follows the first hostile run.

Printed at the end: the medians over the repeats of each inbox's wall time, the ratio hostile /
clean (bar: <= 2.0), the largest tree peak RSS of the hostile runs (bar: < 2 GiB), whether every
good room landed in every run, the other checks, and one line ``BAR MET`` or ``BAR NOT MET: ...``
(not met when a bar is missed or any check failed in any run).
Every run's figures go to ``WORK/results.json``; each run's data folder is removed after its checks
(the hostile runs keep about 1.2 GB of quarantined bytes) unless ``--keep-data``.
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import re
import resource
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from w2m_core.types import Walk

_SCRIPT = Path(sys.executable).with_name("w2m")
W2M = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-c", "from flows.cli import main; main()"]
"""The ``w2m`` command as a user runs it (the venv's console script)."""

MANIFEST_VERSION = 2
GIB = 1 << 30
RSS_BAR_BYTES = 2 * GIB
TIME_BAR = 2.0
N_BIG_ROWS = 10_000_000
CHUNK_ROWS = 500_000
POLL_S = 0.05
LONG_KEY = "k" * 250
_ENV_UNSET = ("W2M_DATABASE_URL", "W2M_BLOB_ROOT", "W2M_INBOX", "W2M_DASK_ADDRESS")


# --- the good rooms ------------------------------------------------------------------------------


def good_walks(k: int) -> list[Walk]:
    """The one or two simulated walks of good room ``k`` (two when ``k`` is odd)."""
    from w2m_core.synth.dataset import SampleSpec, make_sample_with_long_walks

    spec = SampleSpec(family="complex", seed=7, walks_per_room=1 + k % 2)
    return list(make_sample_with_long_walks(k, spec, 10.0).walks)


def room_key(k: int) -> str:
    return f"room-{k:03d}"


# --- big files, a chunk at a time ----------------------------------------------------------------


_DIGITS4 = np.array([list(f"{i:04d}".encode()) for i in range(10_000)], dtype=np.uint8)
"""(10 000, 4) the ASCII digits of 0000 .. 9999."""


def _digits(v: NDArray[np.int64], width: int) -> NDArray[np.uint8]:
    """(n, width) ASCII digits of the non-negative integers ``v`` (n,), zero-padded on the left."""
    n_groups = -(-width // 4)
    out = np.empty((v.shape[0], 4 * n_groups), np.uint8)
    rest = v
    for g in range(n_groups - 1, -1, -1):
        rest, low = np.divmod(rest, 10_000)
        out[:, 4 * g : 4 * g + 4] = _DIGITS4[low]
    return out[:, 4 * n_groups - width :]


def rows_block(t0_cs: int, n_rows: int) -> bytes:
    """``n_rows`` lines ``t_s,x_m,y_m`` of a slow walk on a 3 m circle, at 100 Hz from ``t0_cs`` centiseconds.

    Fixed width (``t_s`` with two decimals, ``x_m`` and ``y_m`` between 2 and 8 m with three), so a
    block is a few numpy operations; the first and last time must have as many digits.

    >>> rows_block(100_000, 2)
    b'1000.00,3.276,2.545\\n1000.01,3.277,2.544\\n'
    """
    t_cs = np.arange(t0_cs, t0_cs + n_rows, dtype=np.int64)
    n_t = len(str(t0_cs))
    if len(str(t0_cs + n_rows - 1)) != n_t or n_t < 3:
        raise ValueError(f"times from {t0_cs} to {t0_cs + n_rows - 1} cs do not have one width")
    n_int = n_t - 2
    angle_rad = t_cs / 6000.0  # 1/60 rad/s: 5 cm/s on the circle
    out = np.empty((n_rows, n_int + 16), np.uint8)
    t = _digits(t_cs, n_t)
    out[:, :n_int] = t[:, :n_int]
    out[:, n_int] = ord(".")
    out[:, n_int + 1 : n_int + 3] = t[:, n_int:]
    c = n_int + 3
    for v_m in (5 + 3 * np.cos(angle_rad), 5 + 3 * np.sin(angle_rad)):
        d = _digits(np.rint(1000 * v_m).astype(np.int64), 4)
        out[:, c] = ord(",")
        out[:, c + 1] = d[:, 0]
        out[:, c + 2] = ord(".")
        out[:, c + 3 : c + 6] = d[:, 1:]
        c += 6
    out[:, c] = ord("\n")
    return out.tobytes()


def write_rows_csv(path: Path, n_rows: int, t0_cs: int, gz: bool) -> None:
    """A walk CSV of ``n_rows`` rows of :func:`rows_block`, written a block at a time.

    Gzipped (level 1) when ``gz``: each block is a gzip member of its own, compressed on a few
    threads (a file of several members is valid gzip; the blocks in flight are all it holds).
    """
    header = b"t_s,x_m,y_m\n"
    starts = range(0, n_rows, CHUNK_ROWS)

    def block(k: int) -> bytes:
        return rows_block(t0_cs + k, min(CHUNK_ROWS, n_rows - k))

    with open(path, "wb") as f:
        if not gz:
            f.write(header)
            for k in starts:
                f.write(block(k))
            return
        f.write(gzip.compress(header, compresslevel=1, mtime=0))
        n_threads = min(4, os.cpu_count() or 1)
        with ThreadPoolExecutor(n_threads) as pool:
            pending: deque[Future[bytes]] = deque()
            for k in starts:
                pending.append(pool.submit(lambda k=k: gzip.compress(block(k), compresslevel=1, mtime=0)))
                if len(pending) > 2 * n_threads:
                    f.write(pending.popleft().result())
            while pending:
                f.write(pending.popleft().result())


def write_rows_parquet(path: Path, n_rows: int, t0_s: float) -> None:
    """A walk Parquet file (float64 ``t_s, x_m, y_m``) of ``n_rows`` rows at 100 Hz, one row group a chunk."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pa.schema([("t_s", pa.float64()), ("x_m", pa.float64()), ("y_m", pa.float64())])
    with pq.ParquetWriter(path, schema) as w:
        for k in range(0, n_rows, CHUNK_ROWS):
            t_s = t0_s + np.arange(k, min(k + CHUNK_ROWS, n_rows)) / 100.0
            a_rad = t_s / 60.0
            w.write_table(pa.table([t_s, 5 + 3 * np.cos(a_rad), 5 + 3 * np.sin(a_rad)], schema=schema))


def write_gzip_zeros(path: Path, n_bytes: int) -> None:
    """A gzip file of ``n_bytes`` zeros (about 1/230 of that on disk), written a MiB at a time."""
    chunk = bytes(1 << 20)
    with gzip.open(path, "wb", compresslevel=1) as f:
        for _ in range(n_bytes // len(chunk)):
            f.write(chunk)


# --- small hostile walks -------------------------------------------------------------------------


def circle_walk(duration_s: float) -> Walk:
    """A walk on a 3 m circle at 1 Hz lasting ``duration_s`` (each duration gives other bytes)."""
    from w2m_core.types import Walk

    t_s = np.arange(0.0, duration_s, 1.0)
    a_rad = t_s / 60.0
    return Walk(t_s, np.stack([5 + 3 * np.cos(a_rad), 5 + 3 * np.sin(a_rad)], axis=1))


def walk_text(walk: Walk, edit: Callable[[list[list[str]]], None]) -> bytes:
    """The walk as CSV text, its cells (``[t_s, x_m, y_m]`` per row) changed by ``edit`` first."""
    rows = [[f"{t:.3f}", f"{x:.4f}", f"{y:.4f}"] for t, (x, y) in zip(walk.t_s, walk.xy_m, strict=True)]
    edit(rows)
    return ("t_s,x_m,y_m\n" + "".join(",".join(r) + "\n" for r in rows)).encode()


def _set(row: int, col: int, text: str) -> Callable[[list[list[str]]], None]:
    def edit(rows: list[list[str]]) -> None:
        rows[row][col] = text

    return edit


def with_spike(walk: Walk, x_m: float) -> Walk:
    """``walk`` with its middle sample moved to ``(x_m, 0)``: one finite outlier."""
    from w2m_core.types import Walk

    xy_m = walk.xy_m.copy()
    xy_m[walk.n_samples // 2] = (x_m, 0.0)
    return Walk(walk.t_s, xy_m)


def write_walk_as(walk: Walk, folder: Path, name: bytes) -> None:
    """A walk CSV under a name that may not be UTF-8 (Arrow cannot open such a path: renamed after)."""
    from w2m_core.recordings import write_walk_csv

    tmp = write_walk_csv(walk, folder.parent / ".tmp-walk.csv")
    os.rename(os.fsencode(tmp), os.path.join(os.fsencode(folder), name))


# --- the cases -----------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Hostile:
    """A hostile file: what it is, where, and what the database should say of it.

    ``room`` and ``name`` are ``os.fsdecode``'d (a byte that is not UTF-8 is a lone surrogate);
    ``recording`` is the file whose recording row shows the outcome (the hostile file itself, or the
    walk beside a hostile ``.meta.json``; empty for a ``room.json``); ``expect`` is ``quarantined``
    (with ``reason`` in its error), ``spike`` (quarantined, or accepted with its room planned) or
    ``warning`` (a ``room.json`` ignored: the run warns of the room and its walks land).
    """

    kind: str
    room: str
    name: str
    recording: str
    expect: str
    reason: str


def hostile_cases(hostile_rooms: list[str]) -> list[tuple[Hostile, Callable[[Path], object]]]:
    """The 20 hostile files, each with the writer that makes it in its room folder, one per room.

    ``hostile_rooms`` are 19 good rooms; the room key of 250 characters is a folder of its own.
    """
    from w2m_core.recordings import DEFAULT_READ_LIMITS, write_walk_csv

    lim = DEFAULT_READ_LIMITS
    assert lim.max_decompressed_bytes < GIB and lim.max_rows < N_BIG_ROWS
    too_big = f"decompresses to more than {lim.max_decompressed_bytes >> 20} MiB"
    too_many = f"more than {lim.max_rows} rows"
    rooms = iter(hostile_rooms)
    out: list[tuple[Hostile, Callable[[Path], object]]] = []

    def case(
        kind: str,
        name: str,
        write: Callable[[Path], object],
        reason: str = "",
        expect: str = "quarantined",
        recording: str | None = None,
        room: str | None = None,
    ) -> None:
        r = room if room is not None else next(rooms)
        out.append((Hostile(kind, r, name, name if recording is None else recording, expect, reason), write))

    def spike(x_m: float) -> Callable[[Path], object]:
        def write(d: Path) -> None:
            k = int(d.name.split("-")[1])
            name = "a-spike-1e308.csv" if x_m > 1e300 else "a-spike-50km.csv"
            write_walk_csv(with_spike(good_walks(k)[0], x_m), d / name)

        return write

    def text(name: str, data: bytes, meta: str | None = None) -> Callable[[Path], object]:
        def write(d: Path) -> None:
            (d / name).write_bytes(data)
            if meta is not None:
                (d / f"{name}.meta.json").write_text(meta)

        return write

    case(
        "gzip bomb, 1 GiB of zeros (.txt.gz)",
        "a-bomb.txt.gz",
        lambda d: write_gzip_zeros(d / "a-bomb.txt.gz", GIB),
        too_big,
    )
    case(
        "gzip bomb, 1 GiB of zeros (.csv.gz)",
        "a-bomb.csv.gz",
        lambda d: write_gzip_zeros(d / "a-bomb.csv.gz", GIB),
        too_big,
    )
    n_gib_rows = (GIB - 12) // 24  # rows of 24 bytes from 10 000 000.00 s
    case(
        "1 GiB of valid rows (.csv.gz)",
        "a-rows-1gib.csv.gz",
        lambda d: write_rows_csv(d / "a-rows-1gib.csv.gz", n_gib_rows, 10**9, gz=True),
        too_many,
    )

    def rows(name: str, t0_cs: int, gz: bool) -> Callable[[Path], object]:
        return lambda d: write_rows_csv(d / name, N_BIG_ROWS, t0_cs, gz)

    for j in (1, 2, 3):
        name = f"a-rows-10m-{j}.csv"
        case(f"10 million rows (plain .csv) #{j}", name, rows(name, j * 10**7, False), too_many)
    case(
        "10 million rows (.csv.gz)",
        "a-rows-10m.csv.gz",
        rows("a-rows-10m.csv.gz", 4 * 10**7, True),
        too_many,
    )
    case(
        "10 million rows (.parquet)",
        "a-rows-10m.parquet",
        lambda d: write_rows_parquet(d / "a-rows-10m.parquet", N_BIG_ROWS, 5e5),
        too_many,
    )
    case("spike: one sample at x_m = 1e308", "a-spike-1e308.csv", spike(1e308), "(ReadLimits.max_extent_m)")
    case("spike: one sample 50 km away", "a-spike-50km.csv", spike(5e4), "(ReadLimits.max_extent_m)")
    nan = walk_text(circle_walk(100.0), _set(10, 1, "nan"))
    case("NaN in x_m", "a-nan.csv", text("a-nan.csv", nan), "x_m is nan")
    inf = walk_text(circle_walk(110.0), _set(20, 2, "inf"))
    case("inf in y_m", "a-inf.csv", text("a-inf.csv", inf), "y_m is inf")
    back = walk_text(circle_walk(130.0), _set(30, 0, "20.000"))
    case("time going backwards", "a-backwards.csv", text("a-backwards.csv", back), "goes backwards")
    nul = b"t_s,x\x00_m,y_m\n0,0,0\n1,1,1\n"
    case("NUL byte in the header", "a-nul.csv", text("a-nul.csv", nul), "t_s,x\\x00_m,y_m")
    hours = lim.max_duration_s / 3600
    case(
        f"walk lasting more than {hours:g} h",
        "a-long.csv",
        lambda d: write_walk_csv(circle_walk(lim.max_duration_s + 60), d / "a-long.csv"),
        f"more than {lim.max_duration_s / 60:g} min (ReadLimits.max_duration_s)",
    )
    case(
        "room.json nested 60 000 deep (under 64 KiB)",
        "room.json",
        text("room.json", b"[" * 60_000),
        "nested deeper than",
        "warning",
        "",
    )
    nested = walk_text(circle_walk(60.0), lambda rows: None)
    case(
        "<recording>.meta.json nested 60 000 deep",
        "a-nested.csv.meta.json",
        text("a-nested.csv", nested, "[" * 60_000),
        "nested deeper than",
        recording="a-nested.csv",
    )
    big = walk_text(circle_walk(70.0), lambda rows: None)
    pad = json.dumps({"contributor": "x", "pad": "p" * 70_000})
    case(
        "<recording>.meta.json of 70 KiB",
        "a-big.csv.meta.json",
        text("a-big.csv", big, pad),
        "larger than 64 KiB",
        recording="a-big.csv",
    )
    case(
        "file name not UTF-8",
        os.fsdecode(b"a-\xff.csv"),
        lambda d: write_walk_as(circle_walk(80.0), d, b"a-\xff.csv"),
        "not valid UTF-8",
    )
    case(
        "room key (folder name) of 250 characters",
        "a.csv",
        lambda d: write_walk_csv(circle_walk(90.0), d / "a.csv"),
        "has 250 characters",
        room=LONG_KEY,
    )
    assert len(out) == 20 and next(rooms, None) is None, len(out)
    return out


# --- the inboxes ---------------------------------------------------------------------------------


def _sha256_file(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(1 << 22):
            h.update(chunk)
    return h.hexdigest()


def make_inboxes(work: Path, n_rooms: int) -> dict[str, Any]:
    """``work/clean`` and ``work/hostile`` (reused when ``work/manifest.json`` says they were made for
    ``n_rooms`` rooms); returns the manifest: good files and hostile cases with their sha256."""
    manifest_path = work / "manifest.json"
    if manifest_path.exists():
        m: dict[str, Any] = json.loads(manifest_path.read_text())
        if m.get("version") == MANIFEST_VERSION and m.get("rooms") == n_rooms:
            print(f"inboxes: reusing those in {work} (made in {m['seconds']:.1f} s)")
            return m
    for sub in ("clean", "hostile"):
        shutil.rmtree(work / sub, ignore_errors=True)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=min(8, os.cpu_count() or 1)) as pool:
        walks = list(pool.map(good_walks, range(n_rooms), chunksize=8))
    t_sim = time.perf_counter() - t0
    from w2m_core.recordings import write_walk_csv

    good: dict[str, dict[str, str]] = {}
    for k, ws in enumerate(walks):
        key = room_key(k)
        d, h = work / "clean" / key, work / "hostile" / key
        d.mkdir(parents=True)
        h.mkdir(parents=True)
        good[key] = {}
        for j, w in enumerate(ws, start=1):
            p = write_walk_csv(w, d / f"walk-{j}.csv")
            shutil.copyfile(p, h / p.name)
            good[key][p.name] = _sha256_file(p)
    t_good = time.perf_counter() - t0
    hostile_rooms = [room_key(round(i * (n_rooms - 1) / 18)) for i in range(19)]
    cases = []
    timings = {}
    for c, write in hostile_cases(hostile_rooms):
        t1 = time.perf_counter()
        d = work / "hostile" / c.room
        d.mkdir(exist_ok=True)
        write(d)
        sha = _sha256_file(d / c.recording) if c.recording else ""
        cases.append({**asdict(c), "sha256": sha})
        timings[c.kind] = time.perf_counter() - t1
    seconds = time.perf_counter() - t0
    m = {
        "version": MANIFEST_VERSION,
        "rooms": n_rooms,
        "good": good,
        "hostile": cases,
        "seconds": seconds,
        "seconds_good": t_good,
        "seconds_simulate": t_sim,
        "seconds_hostile": timings,
    }
    manifest_path.write_text(json.dumps(m, indent=1))
    n_good = sum(len(v) for v in good.values())
    slowest = max(timings, key=lambda k: timings[k])
    print(
        f"inboxes: {n_rooms} rooms, {n_good} good walks (simulated in {t_sim:.1f} s, written in "
        f"{t_good - t_sim:.1f} s), 20 hostile files in {seconds - t_good:.1f} s (slowest: {slowest}, "
        f"{timings[slowest]:.1f} s); {seconds:.1f} s in all; hostile inbox {_du(work / 'hostile') / 1e9:.2f} GB"
    )
    return m


def _du(root: Path) -> int:
    return sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(os.fsencode(root)) for f in fs)


# --- one run -------------------------------------------------------------------------------------


@dataclass
class Run:
    """One ``w2m nightly`` run and what its checks found."""

    inbox: str
    repeat: int
    wall_s: float = 0.0
    tree_peak_bytes: int = 0
    own_maxrss_bytes: int = 0
    children_maxrss_bytes: int = 0
    exit_code: int = 0
    tail: list[str] = field(default_factory=list)
    good_rooms_missing: list[str] = field(default_factory=list)
    good_files_not_accepted: list[str] = field(default_factory=list)
    hostile_unexpected: list[str] = field(default_factory=list)
    blob_problems: list[str] = field(default_factory=list)
    outcomes: list[dict[str, str]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    stage_s: dict[str, float] = field(default_factory=dict)


_STAGE_LINES = {
    "ingest": re.compile(r"- ingest of .*\(([0-9.]+) s\)$"),
    "reconstruct": re.compile(r"- reconstruct: .*, ([0-9.]+) s\)$"),
    "nightly flow": re.compile(r"- nightly: .*\(([0-9.]+) s\)$"),
}
"""The flows' own timings, from their log lines (the rest of the wall time is start-up and Prefect)."""


def stage_seconds(output: str) -> dict[str, float]:
    out = {}
    for line in output.splitlines():
        for stage, pattern in _STAGE_LINES.items():
            if match := pattern.search(line):
                out[stage] = float(match.group(1))
    return out


def _tree_rss_bytes(root: Any) -> int:
    import psutil

    total = 0
    for p in [root, *root.children(recursive=True)]:
        try:
            total += p.memory_info().rss
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return int(total)


def run_nightly(inbox: Path, env: dict[str, str], log: Path, timeout_s: float, run: Run) -> None:
    """``w2m nightly inbox``: its wall time, tree peak RSS, ``ru_maxrss``, exit status, output tail."""
    import psutil

    stop = threading.Event()
    peak = [0]

    def watch(proc: subprocess.Popen[bytes], deadline: float) -> None:
        try:
            root = psutil.Process(proc.pid)
            while not stop.is_set():
                peak[0] = max(peak[0], _tree_rss_bytes(root))
                if time.perf_counter() > deadline and not stop.is_set():
                    os.killpg(proc.pid, signal.SIGKILL)
                    return
                stop.wait(POLL_S)
        except psutil.NoSuchProcess:  # it ended (and was reaped) between two polls
            return

    with open(log, "wb") as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [*W2M, "nightly", str(inbox)],
            stdout=out,
            stderr=subprocess.STDOUT,
            env=env,
            start_new_session=True,
        )
        watcher = threading.Thread(target=watch, args=(proc, t0 + timeout_s), daemon=True)
        watcher.start()
        _, status, usage = os.wait4(proc.pid, 0)
        run.wall_s = time.perf_counter() - t0
        stop.set()
        proc.returncode = os.waitstatus_to_exitcode(status)
        watcher.join()
    run.tree_peak_bytes = peak[0]
    run.own_maxrss_bytes = usage.ru_maxrss * 1024
    run.children_maxrss_bytes = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    run.exit_code = proc.returncode
    run.tail = log.read_bytes().decode("utf-8", "replace").splitlines()[-15:]


def check_run(data_dir: Path, m: dict[str, Any], hostile: bool, output: str, run: Run) -> None:
    """The database of a run against the manifest: good rooms planned, good files accepted, hostile
    files as their kind expects, one blob per recording row."""
    from sqlalchemy import select
    from sqlalchemy.orm import Session

    from storage.blobs import LocalBlobStore
    from storage.repository import Repository
    from storage.schema import RecordingRow, RoomRow
    from storage.settings import StorageSettings

    settings = StorageSettings(data_dir=data_dir, database_url=None, blob_root=None)
    with Repository.open(settings, upgrade_empty=False) as repo:
        planned = {p.room_key for p in repo.current_plans()}
        with Session(repo.engine) as s:
            q = select(RecordingRow.sha256, RecordingRow.status, RecordingRow.error, RoomRow.room_key).join(
                RoomRow, RoomRow.id == RecordingRow.room_id
            )
            rows = {sha: (status, error or "", key) for sha, status, error, key in s.execute(q)}
        run.counts = repo.counts()
        sweep = repo.sweep_blobs(dry_run=True)
    lines = output.splitlines()
    n_expected = 0
    for key, files in m["good"].items():
        if key not in planned:
            why = [ln for ln in lines if ln.startswith((f"rejected room {key}:", "failed "))]
            run.good_rooms_missing.append(key + (f" ({why[0][:160]})" if why else ""))
        for name, sha in files.items():
            n_expected += 1
            status, error, stored_key = rows.get(sha, ("missing", "", ""))
            if status != "accepted" or stored_key != key:
                run.good_files_not_accepted.append(f"{key}/{name}: {status} {error[:120]}")
    for c in m["hostile"] if hostile else []:
        outcome, reason, ok = _hostile_outcome(c, rows, planned, lines)
        n_expected += bool(c["recording"])
        run.outcomes.append(
            {k: c[k] for k in ("kind", "room", "recording")}
            | {"file": c["name"], "outcome": outcome, "reason": reason}
        )
        if not ok:
            run.hostile_unexpected.append(
                f"{c['kind']}: {outcome}" + (f" ({reason[:120]})" if reason else "")
            )
    blob_root = settings.resolved_blob_root()
    n_blobs = sum(1 for _ in LocalBlobStore(blob_root).iter_blobs())
    n_files = sum(len(fs) for _, _, fs in os.walk(blob_root))
    if not n_blobs == n_files == run.counts["recordings"] == n_expected:
        run.blob_problems.append(
            f"{n_blobs} blobs ({n_files} files) under the blob root, {run.counts['recordings']} recording "
            f"rows, {n_expected} files in the inbox"
        )
    if sweep.orphans or sweep.missing:
        run.blob_problems.append(
            f"{len(sweep.orphans)} orphan blobs, {len(sweep.missing)} recordings missing theirs"
        )


def _hostile_outcome(
    c: dict[str, str], rows: dict[str, tuple[str, str, str]], planned: set[str], lines: list[str]
) -> tuple[str, str, bool]:
    """(outcome, reason, as expected) of one hostile file."""
    if c["expect"] == "warning":
        start = f"warning, room {c['room']}: "
        warned = [ln for ln in lines if ln.startswith(start) and "room.json" in ln and c["reason"] in ln]
        if warned:
            return "warning, room.json ignored", warned[0][len(start) :], True
        return "no warning", "", False
    status, error, _ = rows.get(c["sha256"], ("not stored", "", ""))
    if status == "quarantined":
        return status, error, c["expect"] == "spike" or c["reason"] in error
    if status == "accepted" and c["expect"] == "spike":
        room_ok = c["room"] in planned
        return f"accepted, room {'planned' if room_ok else 'NOT planned'}", "", room_ok
    return status, error, False


# --- the benchmark -------------------------------------------------------------------------------


def _mib(n_bytes: float) -> str:
    return f"{n_bytes / (1 << 20):.0f} MiB"


def _short(reason: str, inbox: Path, room: str, files: tuple[str, ...], n: int) -> str:
    """``reason`` without the inbox's path and the file's own name (the table shows it), cut to ``n``."""
    text = reason.replace(f"{inbox}/", "")
    for name in files:
        text = text.replace(f"{room}/{name}: ", "")
    text = text.replace("|", "/")
    return text if len(text) <= n else text[: n - 1] + "…"


def print_outcomes(run: Run, inbox: Path) -> None:
    print(f"\nhostile files, repeat {run.repeat + 1}:")
    print("| kind | room/file | outcome | reason (shortened) |")
    print("|---|---|---|---|")
    for o in run.outcomes:
        room = o["room"] if len(o["room"]) <= 20 else f"{o['room'][:8]}…({len(o['room'])} chars)"
        where = f"{room}/{o['file']}".encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
        why = _short(o["reason"], inbox, o["room"], (o["file"], o["recording"]), 110)
        print(f"| {o['kind']} | {where} | {o['outcome']} | {why} |")
    print()


def landing_problems(run: Run) -> list[str]:
    """What keeps the run from landing every good room."""
    out = []
    if run.good_rooms_missing:
        n = len(run.good_rooms_missing)
        out.append(f"{n} good rooms without a plan: {', '.join(run.good_rooms_missing[:5])}")
    if run.good_files_not_accepted:
        n = len(run.good_files_not_accepted)
        out.append(f"{n} good files not accepted: {'; '.join(run.good_files_not_accepted[:3])}")
    return out


def other_problems(run: Run) -> list[str]:
    """The run's exit status, hostile files and blob store, where they are not as expected."""
    out = [f"w2m nightly exited {run.exit_code}"] if run.exit_code != 0 else []
    if run.hostile_unexpected:
        out.append(f"hostile files not as expected: {'; '.join(run.hostile_unexpected)}")
    return out + run.blob_problems


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--rooms", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--work", default="", help="build the inboxes here and keep them (default: a temporary folder)"
    )
    ap.add_argument("--settle", type=float, default=20.0, help="s between two runs (untimed)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="s before a run is killed")
    ap.add_argument("--keep-data", action="store_true", help="keep each run's data folder")
    a = ap.parse_args()
    if a.rooms < 19:
        ap.error("--rooms must be 19 or more (19 good rooms get a hostile file)")
    sys.stdout.reconfigure(line_buffering=True)  # type: ignore[union-attr]
    os.environ["PREFECT_SERVER_ANALYTICS_ENABLED"] = "false"
    for var in _ENV_UNSET:
        os.environ.pop(var, None)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(a.work) if a.work else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        m = make_inboxes(work, a.rooms)
        runs = bench(work, m, a)
    summarize(runs, m, a)


def bench(work: Path, m: dict[str, Any], a: argparse.Namespace) -> list[Run]:
    from prefect.settings import PREFECT_API_URL
    from prefect.testing.utilities import prefect_test_harness

    runs: list[Run] = []
    t_start = time.perf_counter()
    with prefect_test_harness(server_startup_timeout=120):
        env = {**os.environ, "PREFECT_API_URL": str(PREFECT_API_URL.value())}
        print(
            f"local Prefect server up in {time.perf_counter() - t_start:.0f} s; load {os.getloadavg()[0]:.2f}"
        )
        for r in range(a.repeats):
            for name in ("clean", "hostile"):
                if runs:
                    time.sleep(a.settle)
                folder = work / "runs" / f"{r + 1}-{name}"
                shutil.rmtree(folder, ignore_errors=True)
                (folder / "data").mkdir(parents=True)
                run = Run(name, r)
                run_nightly(
                    work / name,
                    {**env, "W2M_DATA_DIR": str(folder / "data")},
                    folder / "nightly.log",
                    a.timeout,
                    run,
                )
                output = (folder / "nightly.log").read_bytes().decode("utf-8", "replace")
                run.stage_s = stage_seconds(output)
                try:
                    check_run(folder / "data", m, name == "hostile", output, run)
                except Exception as exc:  # no database (the run died early): reported, the benchmark goes on
                    run.blob_problems.append(f"cannot check the database: {type(exc).__name__}: {exc}")
                runs.append(run)
                problems = landing_problems(run) + other_problems(run)
                stages = ", ".join(f"{k} {v:.1f} s" for k, v in run.stage_s.items())
                print(
                    f"run {r + 1} {name}: {run.wall_s:.1f} s ({stages}), tree peak RSS {_mib(run.tree_peak_bytes)} "
                    f"(own ru_maxrss {_mib(run.own_maxrss_bytes)}, RUSAGE_CHILDREN max so far "
                    f"{_mib(run.children_maxrss_bytes)}), exit {run.exit_code}, {run.counts}; "
                    + ("checks passed" if not problems else "PROBLEMS: " + " | ".join(problems)),
                    flush=True,
                )
                if run.exit_code != 0:
                    print("  output tail:\n    " + "\n    ".join(run.tail))
                if name == "hostile" and r == 0:
                    print_outcomes(run, work / name)
                if not a.keep_data:
                    shutil.rmtree(folder / "data", ignore_errors=True)
    (work / "results.json").write_text(json.dumps([asdict(x) for x in runs], indent=1))
    return runs


def summarize(runs: list[Run], m: dict[str, Any], a: argparse.Namespace) -> None:
    clean = [x for x in runs if x.inbox == "clean"]
    hostile = [x for x in runs if x.inbox == "hostile"]
    t_clean = statistics.median(x.wall_s for x in clean)
    t_hostile = statistics.median(x.wall_s for x in hostile)
    ratio = t_hostile / t_clean
    rss = max(x.tree_peak_bytes for x in hostile)
    rss_own = max(x.own_maxrss_bytes for x in hostile)
    rss_clean = max(x.tree_peak_bytes for x in clean)
    not_landed = sorted({p for x in runs for p in landing_problems(x)})
    n_good = sum(len(v) for v in m["good"].values())
    print()
    print(
        f"{a.rooms} rooms, {n_good} good walks; hostile inbox: the same + 20 hostile files; {a.repeats} repeats"
    )
    for label, rs, t in (("clean:  ", clean, t_clean), ("hostile:", hostile, t_hostile)):
        stages = {k: statistics.median(x.stage_s.get(k, float("nan")) for x in rs) for k in _STAGE_LINES}
        print(
            f"{label} median {t:.1f} s wall ({', '.join(f'{x.wall_s:.1f}' for x in rs)}); medians of the "
            "flows' own times: " + ", ".join(f"{k} {v:.1f} s" for k, v in stages.items())
        )
    print(f"hostile / clean wall time: {ratio:.2f}x (bar: <= {TIME_BAR:.1f})")
    print(
        f"peak RSS of the hostile runs (process tree, polled every {POLL_S * 1000:.0f} ms): {_mib(rss)} "
        f"(bar: < {_mib(RSS_BAR_BYTES)}); own ru_maxrss {_mib(rss_own)}; clean runs {_mib(rss_clean)}"
    )
    print(
        f"every good room landed (a current plan, every good file accepted) in every run: {'NO' if not_landed else 'yes'}"
    )
    for p in not_landed:
        print(f"  - {p}")
    other = sorted({p for x in runs for p in other_problems(x)})
    print(
        "other checks (exit status, hostile files quarantined, blobs): "
        + ("passed" if not other else "FAILED")
    )
    for p in other:
        print(f"  - {p}")
    why = []
    if not ratio <= TIME_BAR:
        why.append(f"hostile / clean {ratio:.2f}x > {TIME_BAR:.1f}")
    if not rss < RSS_BAR_BYTES:
        why.append(f"peak RSS {_mib(rss)} >= {_mib(RSS_BAR_BYTES)}")
    if not_landed:
        why.append("not every good room landed")
    if other:
        why.append(f"{len(other)} other check(s) failed (listed above)")
    print("BAR MET" if not why else "BAR NOT MET: " + "; ".join(why))


if __name__ == "__main__":
    main()
