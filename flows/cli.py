"""The ``w2m`` command line (typer + rich).

Exit status 0 on success; on bad input a one-line error on stderr naming the input, and status 2
(see the contracts in the README).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, TypeVar

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from w2m_core.errors import W2MError

app = typer.Typer(add_completion=False, no_args_is_help=True, help="walk2map: floor plans from indoor walks.")
data_app = typer.Typer(no_args_is_help=True, help="Synthetic data sets.")
app.add_typer(data_app, name="data")


def _register_db_commands() -> None:
    from flows.cli_db import db_app, forget_cmd

    app.add_typer(db_app, name="db")
    app.command("forget")(forget_cmd)

    from flows.cli_ops import ingest_cmd, nightly_cmd, plans_app, reconstruct_cmd

    app.command("ingest")(ingest_cmd)
    app.command("reconstruct")(reconstruct_cmd)
    app.command("nightly")(nightly_cmd)
    app.add_typer(plans_app, name="plans")


_register_db_commands()
console = Console(width=None if sys.stdout.isatty() else 120)
err_console = Console(stderr=True)

WALK_SUFFIXES = (
    ".csv",
    ".csv.gz",
    ".parquet",
    ".txt",
    ".txt.gz",
    ".log",
    ".log.gz",
)  # walks and Android logs
T = TypeVar("T")


def _fail(message: str) -> None:
    err_console.print(f"w2m: error: {message}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(2)


@contextmanager
def _user_errors(what: str = "") -> Iterator[None]:
    """Turn the project's errors into a one-line message and exit status 2."""
    try:
        yield
    except W2MError as exc:
        prefix = f"{what}: " if what and what not in str(exc) else ""
        _fail(f"{prefix}{exc}")


def _progress() -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=False,
    )


def _is_walk_file(p: Path) -> bool:
    name = p.name.lower()
    return p.is_file() and any(name.endswith(s) for s in WALK_SUFFIXES)


# ---------------------------------------------------------------- data
@data_app.command("make")
def data_make(
    out: Annotated[Path, typer.Option(help="output folder")],
    family: Annotated[str, typer.Option(help="room source: simple, complex or real")] = "complex",
    n: Annotated[int, typer.Option(help="number of samples (rooms)")] = 1000,
    seed: Annotated[int, typer.Option(help="base seed")] = 0,
    walks_per_room: Annotated[int, typer.Option(help="walks simulated per room")] = 1,
    noise: Annotated[str, typer.Option(help="simulated, or measured (odometry errors)")] = "simulated",
    workers: Annotated[int, typer.Option(help="worker processes")] = 2,
) -> None:
    """Write a deterministic, sharded train/val/test data set (rooms disjoint across splits)."""
    from storage.datasets import make_dataset
    from w2m_core.synth.dataset import SampleSpec

    if family not in ("simple", "complex", "real"):
        _fail(f"--family {family!r}: use simple, complex or real")
    with _user_errors("data make"):
        spec = SampleSpec(family=family, seed=seed, walks_per_room=walks_per_room, noise=noise)  # type: ignore[arg-type]
        t0 = time.perf_counter()
        with _progress() as bar:
            task = bar.add_task(f"{family} rooms", total=n)
            manifest = make_dataset(out, spec, n, workers=workers, progress=lambda k: bar.advance(task, k))
        dt = time.perf_counter() - t0
    splits = ", ".join(f"{s} {v['n_samples']}" for s, v in manifest["splits"].items())
    console.print(f"wrote {n} samples to {out} ({splits}) in {dt:.1f} s ({n / dt:.0f} samples/s)")


# ---------------------------------------------------------------- plan
def _read_walks(paths: Sequence[Path]) -> list[Any]:
    """The recordings' :class:`~w2m_core.odometry.RecordingWalk` s, in order."""
    from w2m_core.odometry import read_recording

    recordings = []
    for p in paths:
        with _user_errors(str(p)):
            recordings.append(read_recording(p))
    return recordings


def _write_outputs(plan: Any, out: Path, png: Path | None, title: str) -> None:
    from w2m_core.grid import walk_idm
    from w2m_core.planfile import write_plan_geojson

    out.parent.mkdir(parents=True, exist_ok=True)
    write_plan_geojson(plan, out)
    if png is not None:
        from w2m_core.render import render_plan_png

        walk_grid = plan.walks_grid[0] if plan.walks_grid else None
        n = plan.grid.cells.shape[0]
        idm = walk_idm(walk_grid) if walk_grid is not None else np.zeros((n, n), np.float32)
        png.parent.mkdir(parents=True, exist_ok=True)
        render_plan_png(
            png,
            idm=idm,
            plan_grid=plan.grid,
            walk_xy_grid_m=None if walk_grid is None else walk_grid.xy_m,
            title=title,
            confidence=plan.confidence,
        )


METHODS = ("auto", "cascade", "heuristic", "pix2pix")


def _method(name: str, models: Path | None = None) -> tuple[Any, str]:
    """The pipeline method and its version string for a ``--method`` choice.

    ``auto`` is the learned cascade when its shipped models are present, else the heuristic.
    """
    from storage.models import DEFAULT_MODEL_DIR, load_cascade
    from w2m_core.cascade import cascade_method
    from w2m_core.pipeline import BASELINE_VERSION, heuristic_method

    if name not in METHODS:
        _fail(f"--method {name!r}: use {', '.join(METHODS)}")
    model_dir = models or DEFAULT_MODEL_DIR
    if name == "heuristic" or (name == "auto" and not (model_dir / "card.json").is_file()):
        return heuristic_method, BASELINE_VERSION
    if name == "pix2pix":
        from storage.models import load_pix2pix, read_card
        from w2m_core.baseline.pix2pix import pix2pix_method

        return pix2pix_method(load_pix2pix(model_dir)), f"pix2pix-{read_card(model_dir)['version']}"
    loaded = load_cascade(model_dir)
    return cascade_method(loaded), loaded.version


def _plan(recordings: Sequence[Any], method: tuple[Any, str]) -> Any:
    from w2m_core.pipeline import plan_walks

    walks = [r.walk for r in recordings]
    return plan_walks(
        walks,
        method[0],
        method[1],
        north_up=[r.north_up for r in recordings],
        anchors=[r.anchor for r in recordings],
    )


@app.command("plan")
def plan_cmd(
    walks: Annotated[
        list[Path], typer.Argument(help="recordings of one room: walk CSV/Parquet or Android logs")
    ],
    out: Annotated[Path, typer.Option(help="plan GeoJSON to write")],
    png: Annotated[Path | None, typer.Option(help="also draw the plan to this PNG")] = None,
    method: Annotated[
        str, typer.Option(help="cascade, heuristic, or auto (the cascade when its models ship)")
    ] = "auto",
    models: Annotated[Path | None, typer.Option(help="model folder (default: the shipped models)")] = None,
) -> None:
    """One room's floor plan from its walk(s)."""
    for p in walks:
        if not p.exists():
            _fail(f"{p}: no such file")
    loaded = _read_walks(walks)
    with _user_errors(str(walks[0])):
        plan = _plan(loaded, _method(method, models))
    _write_outputs(plan, out, png, title=walks[0].name)
    console.print(
        f"{out}: footprint {plan.footprint.area:.1f} m², {len(plan.doors)} door(s), "
        f"furniture {plan.furniture.area:.1f} m² ({plan.model_version})"
    )


def _room_inputs(rooms_dir: Path) -> list[tuple[str, list[Path]]]:
    rooms: list[tuple[str, list[Path]]] = []
    for entry in sorted(rooms_dir.iterdir()):
        if entry.is_dir():
            files = sorted(p for p in entry.iterdir() if _is_walk_file(p))
            rooms.append((entry.name, files))
        elif _is_walk_file(entry):
            name = entry.name
            for s in WALK_SUFFIXES:
                if name.lower().endswith(s):
                    name = name[: -len(s)]
                    break
            rooms.append((name, [entry]))
    return rooms


@app.command("plan-many")
def plan_many_cmd(
    rooms_dir: Annotated[Path, typer.Argument(help="ROOMS_DIR/<room>/ walk files, or ROOMS_DIR/<room>.csv")],
    out: Annotated[Path, typer.Option(help="output folder: <room>.geojson per room")],
    png: Annotated[bool, typer.Option(help="also write <room>.png")] = False,
    method: Annotated[
        str, typer.Option(help="cascade, heuristic, or auto (the cascade when its models ship)")
    ] = "auto",
    models: Annotated[Path | None, typer.Option(help="model folder (default: the shipped models)")] = None,
    batch: Annotated[int, typer.Option(help="rooms per batch of the cascade")] = 32,
) -> None:
    """Plans of many rooms in batches; one bad room is reported and skipped, the others still come out."""
    if not rooms_dir.is_dir():
        _fail(f"{rooms_dir}: not a folder")
    rooms = _room_inputs(rooms_dir)
    if not rooms:
        _fail(f"{rooms_dir}: no room folders or walk files (.csv, .csv.gz, .parquet) inside")
    out.mkdir(parents=True, exist_ok=True)
    failed: list[tuple[str, str]] = []
    with _user_errors():
        chosen = _method(method, models)
    from w2m_core.odometry import read_recording
    from w2m_core.pipeline import plan_prepared, prepare_walks

    with _progress() as bar:
        task = bar.add_task("rooms", total=len(rooms))
        for k in range(0, len(rooms), batch):
            ready: list[tuple[str, Any]] = []
            for name, files in rooms[k : k + batch]:
                try:
                    if not files:
                        raise W2MError(f"{rooms_dir / name}: no walk files inside")
                    recs = [read_recording(p) for p in files]
                    # several walks of a room are fused
                    ready.append(
                        (
                            name,
                            prepare_walks(
                                [r.walk for r in recs],
                                north_up=[r.north_up for r in recs],
                                anchors=[r.anchor for r in recs],
                            ),
                        )
                    )
                except W2MError as exc:
                    failed.append((name, str(exc)))
                    bar.advance(task)
            if not ready:
                continue
            plans = plan_prepared([p for _, p in ready], chosen[0], chosen[1])
            for (name, _), plan in zip(ready, plans, strict=True):
                try:
                    _write_outputs(plan, out / f"{name}.geojson", out / f"{name}.png" if png else None, name)
                except W2MError as exc:
                    failed.append((name, str(exc)))
                bar.advance(task)
    ok = len(rooms) - len(failed)
    console.print(f"planned {ok} of {len(rooms)} rooms into {out}")
    for name, why in failed:
        err_console.print(f"w2m: skipped room {name}: {why}", markup=False, highlight=False, soft_wrap=True)
    if failed:
        (out / "failed.json").write_text(json.dumps(dict(failed), indent=2))
        if ok == 0:
            raise typer.Exit(2)


@app.command("odometry")
def odometry_cmd(
    recording: Annotated[
        Path, typer.Argument(help="phone IMU recording (Android sensor log, .txt or .txt.gz)")
    ],
    out: Annotated[Path, typer.Option(help="walk CSV to write (t_s on the recording's clock)")],
    manhattan: Annotated[
        bool, typer.Option(help="pull step headings towards the walk's dominant axes")
    ] = True,
) -> None:
    """Phone IMU recording to a walk CSV by pedestrian dead reckoning."""
    from w2m_core.odometry import PdrParams, pdr_walk
    from w2m_core.recordings import read_android_log, write_walk_csv

    if not recording.exists():
        _fail(f"{recording}: no such file")
    with _user_errors(str(recording)):
        walk = pdr_walk(read_android_log(recording), PdrParams(manhattan=manhattan))
    out.parent.mkdir(parents=True, exist_ok=True)
    write_walk_csv(walk, out)
    console.print(f"{out}: {walk.n_samples} steps, {walk.length_m:.1f} m in {walk.duration_s:.1f} s")


# ---------------------------------------------------------------- eval
def _score_table(title: str, tables: Sequence[Any]) -> Table:
    t = Table(title=title)
    t.add_column("method")
    t.add_column("element")
    for col in ("precision", "recall", "F1", "rooms (P/R)"):
        t.add_column(col, justify="right")
    for table in tables:
        for row in table.rows:
            t.add_row(
                table.method,
                row.element,
                f"{row.precision:.3f}",
                f"{row.recall:.3f}",
                f"{row.f1:.3f}",
                f"{row.n_rooms_precision}/{row.n_rooms_recall}",
            )
        t.add_row(table.method, "footprint IoU", "", "", f"{table.footprint_iou:.3f}", str(table.n_rooms_iou))
    return t


def evaluate_split(
    root: Path, split: str, n: int | None, align: str, method: tuple[Any, str], label: str
) -> tuple[Any, float]:
    """Score a method end to end (walk in, plan in the walk's frame out) on a stored split."""
    from storage.datasets import iter_split
    from w2m_core.metrics import aggregate_scores, score_plan
    from w2m_core.pipeline import plan_many

    samples = list(iter_split(root, split, n))  # type: ignore[arg-type]
    if not samples:
        raise W2MError(f"{root}: split {split!r} is empty")
    scores = []
    t0 = time.perf_counter()
    batch = 64
    with _progress() as bar:
        task = bar.add_task(f"{label} on {split}", total=len(samples))
        for k in range(0, len(samples), batch):
            chunk = samples[k : k + batch]
            plans = plan_many([[s.walks[0]] for s in chunk], method[0], method[1])
            for s, p in zip(chunk, plans, strict=True):
                scores.append(score_plan(p, s.grid, align=align))  # type: ignore[arg-type]
            bar.advance(task, len(chunk))
    dt = time.perf_counter() - t0
    return aggregate_scores(scores, label), dt


@app.command("eval")
def eval_cmd(
    data: Annotated[Path | None, typer.Option(help="data-set folder made by `w2m data make`")] = None,
    split: Annotated[str, typer.Option(help="train, val or test")] = "test",
    n: Annotated[int | None, typer.Option(help="score at most this many rooms")] = None,
    align: Annotated[
        str, typer.Option(help="none, or bbox_centre (as the paper does for measured walks)")
    ] = "auto",
    pred: Annotated[Path | None, typer.Option(help="folder of predicted plan GeoJSON files")] = None,
    truth: Annotated[
        Path | None, typer.Option(help="folder of ground-truth plan GeoJSON files (same names)")
    ] = None,
    markdown: Annotated[Path | None, typer.Option(help="also write the table as Markdown")] = None,
    method: Annotated[str, typer.Option(help="with --data: cascade, pix2pix, heuristic, or all")] = "all",
    models: Annotated[Path | None, typer.Option(help="model folder (default: the shipped models)")] = None,
) -> None:
    """The paper-style precision / recall / F1 table (Sec. 7.1), plus footprint IoU."""
    from w2m_core.metrics import aggregate_scores, score_plan_features

    if (data is None) == (pred is None):
        _fail("give either --data DIR (score the baseline on a data set) or --pred DIR --truth DIR")
    with _user_errors():
        if data is not None:
            from storage.datasets import read_manifest

            manifest = read_manifest(data)
            if align == "auto":
                align = "bbox_centre" if manifest["spec"].get("noise") == "measured" else "none"
            names = ["cascade", "pix2pix", "heuristic"] if method == "all" else [method]
            tables, times = [], []
            for name in names:
                table, dt = evaluate_split(data, split, n, align, _method(name, models), name)
                tables.append(table)
                times.append(f"{name} {dt:.1f} s")
            title = f"{data} [{split}], {tables[0].n_rooms} rooms, align {align} ({', '.join(times)})"
        else:
            from w2m_core.planfile import read_plan_geojson

            if truth is None:
                _fail("--pred needs --truth")
            assert truth is not None
            scores = []
            for p in sorted(pred.glob("*.geojson")):  # type: ignore[union-attr]
                t = truth / p.name
                if not t.is_file():
                    err_console.print(f"w2m: no ground truth {t} for {p}; skipped", markup=False)
                    continue
                a, b = read_plan_geojson(p), read_plan_geojson(t)
                scores.append(
                    score_plan_features(
                        a.footprint,
                        a.doors,
                        a.furniture,
                        b.footprint,
                        b.doors,
                        b.furniture,
                        align="none" if align == "auto" else align,  # type: ignore[arg-type]
                    )
                )
            if not scores:
                _fail(f"{pred}: no plan with a matching ground truth in {truth}")
            tables = [aggregate_scores(scores, "plans")]
            title = f"{pred} vs {truth}, {tables[0].n_rooms} rooms"
    console.print(_score_table(title, tables))
    if markdown is not None:
        markdown.write_text("\n\n".join(t.to_markdown() for t in tables) + "\n")


# ---------------------------------------------------------------- train
@app.command("train")
def train_cmd(
    stage: Annotated[
        str,
        typer.Option(
            help="footprint, footprint-fused (after footprint), doors-fused (after footprint-fused), doors, "
            "furniture, calibrate (after the others), or all"
        ),
    ] = "all",
    data: Annotated[
        Path, typer.Option(help="folder with the simple/, complex/ and measured/ data sets")
    ] = Path("data"),
    out: Annotated[Path | None, typer.Option(help="model folder to write (default: the shipped one)")] = None,
    threads: Annotated[int, typer.Option(help="torch threads")] = 2,
    width: Annotated[int, typer.Option(help="U-Net first-layer width")] = 16,
    quick: Annotated[
        bool, typer.Option(help="a tiny smoke-test budget (minutes, not the shipped models)")
    ] = False,
) -> None:
    """Train, calibrate and save the cascade (``make train`` runs the stages in parallel)."""
    import torch

    from flows.train import STAGES, TrainBudget
    from storage.models import DEFAULT_MODEL_DIR

    torch.set_num_threads(threads)
    names = (
        ["footprint", "footprint-fused", "doors-fused", "doors", "furniture", "calibrate"]
        if stage == "all"
        else [stage]
    )
    if any(n not in STAGES for n in names):
        _fail(
            f"--stage {stage!r}: use footprint, footprint-fused, doors-fused, doors, furniture, calibrate or all"
        )
    budget = TrainBudget(width=width)
    if quick:
        budget = TrainBudget(
            width=width,
            pretrain_epochs=1,
            footprint_epochs=1,
            furniture_epochs=1,
            door_epochs=1,
            n_simple=64,
            n_complex=64,
            n_measured=32,
            n_door_graphs=32,
            n_val=32,
            n_val_graphs=16,
            n_fused=16,
            n_fused_val=8,
            fused_epochs=1,
            n_fused_doors=16,
            n_fused_doors_val=8,
            fused_door_epochs=1,
        )
    with _user_errors("train"):
        for name in names:
            t0 = time.perf_counter()

            def say(s: str, n: str = name) -> None:
                console.print(f"{n}: {s}", markup=False)

            STAGES[name](data, out or DEFAULT_MODEL_DIR, budget, say)
            console.print(f"{name}: done in {time.perf_counter() - t0:.0f} s", markup=False)


# ---------------------------------------------------------------- demo
@app.command("demo")
def demo_cmd(
    out: Annotated[Path, typer.Option(help="where the demo writes its inbox and pictures")] = Path(
        "demo-out"
    ),
    rooms: Annotated[int, typer.Option(help="rooms to simulate")] = 6,
    seed: Annotated[int, typer.Option(help="seed")] = 7,
) -> None:
    """Simulate rooms and phone recordings, run the nightly flow into the database, show and draw the plans."""
    from flows.demo import run_demo

    with _user_errors("demo"):
        run_demo(out, rooms, seed, console, _progress)


def main(argv: Sequence[str] | None = None) -> None:  # pragma: no cover - console entry
    """Run the CLI."""
    app(args=list(argv) if argv is not None else sys.argv[1:])


_: Callable[..., Any] = main
