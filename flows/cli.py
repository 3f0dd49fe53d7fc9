"""The ``w2m`` command line (typer + rich).

Exit status 0 on success; on bad input a one-line error on stderr naming the input, and status 2
(see the contracts in the README).
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from flows.batches import DEFAULT_WORKERS, cpu_cores, map_batches, network_threads
from flows.cli_common import METHOD_HELP, check_input_file, check_method_name, check_output_file
from flows.cli_common import console as console
from flows.cli_common import err_console as err_console
from flows.cli_common import fail as _fail
from flows.cli_common import method_option as _method
from flows.cli_common import progress_bar as _progress
from flows.cli_common import user_errors as _user_errors
from flows.cli_data import data_app
from flows.cli_eval import eval_cmd
from flows.cli_train import train_cmd
from flows.planning import POOL_CHOICES, PROCESS_MIN_BATCHES, choose_pool, start_worker
from w2m_core.errors import W2MError

# The temporary Prefect server that a run without PREFECT_API_URL starts sends no telemetry (walk2map
# runs offline); an operator's own setting wins.
os.environ.setdefault("PREFECT_SERVER_ANALYTICS_ENABLED", "false")

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,  # plain help: option types only where an option takes a value
    help="walk2map: floor plans from indoor walks.",
)
app.add_typer(data_app, name="data")


def _register_db_commands() -> None:
    from flows.cli_db import db_app, forget_cmd

    app.add_typer(db_app, name="db")
    app.command("forget")(forget_cmd)

    from flows.cli_ops import ingest_cmd, nightly_cmd, plans_app, reconstruct_cmd, requeue_cmd

    app.command("ingest")(ingest_cmd)
    app.command("requeue")(requeue_cmd)
    app.command("reconstruct")(reconstruct_cmd)
    app.command("nightly")(nightly_cmd)
    app.add_typer(plans_app, name="plans")

    from flows.cli_serve import serve_cmd

    app.command("serve")(serve_cmd)

    from flows.cli_export import export_app

    app.add_typer(export_app, name="export")


_register_db_commands()


def _print_version(value: bool) -> None:
    if not value:
        return
    from importlib.metadata import PackageNotFoundError, version

    import w2m_core

    try:
        package = version("walk2map")
    except PackageNotFoundError:  # run from a checkout that was never installed
        package = "(not installed)"
    card = Path(w2m_core.__file__).resolve().parent / "weights" / "cascade-v2" / "card.json"
    try:
        models = str(json.loads(card.read_text())["version"])
    except (OSError, ValueError, KeyError):
        models = "none installed"
    console.print(f"walk2map {package} (shipped models: {models})", markup=False, highlight=False)
    raise typer.Exit()


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_print_version, is_eager=True, help="Show the version and exit."),
    ] = False,
) -> None:
    """walk2map: floor plans from indoor walks."""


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


def _is_walk_file(p: Path) -> bool:
    name = p.name.lower()
    return p.is_file() and any(name.endswith(s) for s in WALK_SUFFIXES)


# ---------------------------------------------------------------- plan
def _read_walks(paths: Sequence[Path]) -> list[Any]:
    """The recordings' :class:`~w2m_core.odometry.RecordingWalk` s, in order."""
    from w2m_core.odometry import read_recording

    recordings = []
    for p in paths:
        with _user_errors(str(p)):
            recordings.append(read_recording(p))
    return recordings


def _write_outputs(plan: Any, out: Path, png: Path | None, title: str, first: Any = None) -> None:
    """The plan file and, when asked, its picture; a georeferenced ``first`` walk adds a north arrow."""
    from w2m_core.planfile import write_plan_geojson

    out.parent.mkdir(parents=True, exist_ok=True)
    write_plan_geojson(plan, out)
    if png is not None:
        from w2m_core.geo import Georeference
        from w2m_core.render import render_room_png

        anchor = None if first is None else first.framed_walk.frame.anchor
        georef = None if anchor is None else Georeference(anchor.lon_deg, anchor.lat_deg, 0.0)
        png.parent.mkdir(parents=True, exist_ok=True)
        render_room_png(png, plan, title=title, georef=georef)


def _plan(recordings: Sequence[Any], method: tuple[Any, str]) -> Any:
    from w2m_core.pipeline import plan_walks

    return plan_walks([r.framed_walk for r in recordings], method[0], method[1])


@app.command("plan")
def plan_cmd(
    walks: Annotated[
        list[Path],
        typer.Argument(metavar="WALK", help="recordings of one room: walk CSV/Parquet or Android logs"),
    ],
    out: Annotated[Path, typer.Option(help="plan GeoJSON to write")],
    png: Annotated[Path | None, typer.Option(help="also draw the plan to this PNG")] = None,
    method: Annotated[str, typer.Option(metavar="NAME", help=METHOD_HELP)] = "auto",
    models: Annotated[Path | None, typer.Option(help="model folder (default: the shipped models)")] = None,
) -> None:
    """One room's floor plan from its walk(s)."""
    for p in walks:
        check_input_file(p)
    check_output_file(out, walks)
    if png is not None:
        check_output_file(png, [*walks, out], "--png")
    loaded = _read_walks(walks)
    with _user_errors(str(walks[0])):
        plan = _plan(loaded, _method(method, models))
    _write_outputs(plan, out, png, title=walks[0].name, first=loaded[0])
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
    rooms_dir: Annotated[
        Path,
        typer.Argument(metavar="ROOMS_DIR", help="ROOMS_DIR/<room>/ walk files, or ROOMS_DIR/<room>.csv"),
    ],
    out: Annotated[Path, typer.Option(help="output folder: <room>.geojson per room")],
    png: Annotated[bool, typer.Option(help="also write <room>.png")] = False,
    method: Annotated[str, typer.Option(metavar="NAME", help=METHOD_HELP)] = "auto",
    models: Annotated[Path | None, typer.Option(help="model folder (default: the shipped models)")] = None,
    batch: Annotated[int, typer.Option(help="rooms per batch of the cascade")] = 32,
    workers: Annotated[
        int, typer.Option(help="planning threads or processes; the cores are shared among them")
    ] = DEFAULT_WORKERS,
    pool: Annotated[
        str,
        typer.Option(
            metavar="KIND",
            help=f"threads, processes, or auto (processes from {PROCESS_MIN_BATCHES} batches on)",
        ),
    ] = "auto",
) -> None:
    """Plans of many rooms in batches; one bad room is reported and skipped, the others still come out.

    Rooms are read, planned and written a batch at a time on ``--workers`` threads or worker
    processes (at most twice as many batches in memory at once), so any number of rooms runs in
    bounded memory.
    """
    if not rooms_dir.is_dir():
        _fail(f"{rooms_dir}: not a folder")
    if batch < 1 or workers < 1:
        _fail(f"--batch {batch} --workers {workers}: both must be at least 1")
    if pool not in POOL_CHOICES:
        _fail(f"--pool {pool!r}: use threads, processes or auto")
    rooms = _room_inputs(rooms_dir)
    if not rooms:
        _fail(f"{rooms_dir}: no room folders or walk files (.csv, .csv.gz, .parquet) inside")
    out.mkdir(parents=True, exist_ok=True)
    batches = [rooms[k : k + batch] for k in range(0, len(rooms), batch)]
    kind = choose_pool(pool, workers, len(batches))
    failed: list[tuple[str, str]] = []
    if kind == "processes":
        check_method_name(method)  # the workers load it
        plan_batch: Callable[[Any], tuple[int, list[tuple[str, str]]]] = functools.partial(
            _plan_room_batch_in_worker, rooms_dir, out, png
        )
        start: tuple[Any, ...] = (start_worker, (method, models, max(1, cpu_cores() // workers)))
        shared: Any = contextlib.nullcontext()
    else:
        with _user_errors():
            chosen = _method(method, models)
        plan_batch = functools.partial(_plan_room_batch, rooms_dir, out, png, chosen)
        start = (None, ())
        shared = network_threads(workers)
    # no progress-refresh thread while workers are forked from this process
    with _progress(auto_refresh=kind == "threads") as bar, shared, _user_errors(), _worker_deaths(out):
        task = bar.add_task("rooms", total=len(rooms))
        planned = map_batches(
            plan_batch, batches, workers, kind, initializer=start[0], initargs=start[1], keep_memory=True
        )
        for n_rooms, batch_failed in planned:
            failed.extend(batch_failed)
            bar.advance(task, n_rooms)
            bar.refresh()
    ok = len(rooms) - len(failed)
    console.print(f"planned {ok} of {len(rooms)} rooms into {out}")
    for name, why in failed:
        err_console.print(f"w2m: skipped room {name}: {why}", markup=False, highlight=False, soft_wrap=True)
    if failed:
        (out / "failed.json").write_text(json.dumps(dict(failed), indent=2))
        if ok == 0:
            raise typer.Exit(2)


@contextlib.contextmanager
def _worker_deaths(out: Path) -> Iterator[None]:
    """A planning worker process that died (killed, out of memory) ends the command with status 1."""
    from concurrent.futures.process import BrokenProcessPool

    try:
        yield
    except BrokenProcessPool as exc:
        _fail(
            f"a planning worker process died ({exc}); the plans written so far are in {out}. "
            "Rerun with fewer --workers, a smaller --batch, or --pool threads",
            1,
        )


def _plan_room_batch(
    rooms_dir: Path, out: Path, png: bool, chosen: tuple[Any, str], rooms: list[tuple[str, list[Path]]]
) -> tuple[int, list[tuple[str, str]]]:
    """Read, plan and write one batch of rooms; the rooms that could not be planned, with why."""
    from w2m_core.grid import decimate_walk
    from w2m_core.odometry import read_recording
    from w2m_core.params import GridParams
    from w2m_core.pipeline import plan_prepared, prepare_walks
    from w2m_core.types import method_orient

    orient = method_orient(chosen[0])
    failed: list[tuple[str, str]] = []
    ready: list[tuple[str, Any]] = []
    for name, files in rooms:
        try:
            if not files:
                raise W2MError(f"{rooms_dir / name}: no walk files inside")
            recs = [read_recording(p) for p in files]
            # several walks of a room are fused; one walk is turned as the method chooses
            angle = None
            if orient is not None and len(recs) == 1:
                angle = float(orient([decimate_walk(recs[0].framed_walk.walk)], GridParams())[0])
            ready.append((name, prepare_walks([r.framed_walk for r in recs], orientation_rad=angle)))
        except W2MError as exc:
            failed.append((name, str(exc)))
    if ready:
        plans = plan_prepared([p for _, p in ready], chosen[0], chosen[1])
        for (name, _), plan in zip(ready, plans, strict=True):
            try:
                _write_outputs(plan, out / f"{name}.geojson", out / f"{name}.png" if png else None, name)
            except W2MError as exc:
                failed.append((name, str(exc)))
    return len(rooms), failed


def _plan_room_batch_in_worker(
    rooms_dir: Path, out: Path, png: bool, rooms: list[tuple[str, list[Path]]]
) -> tuple[int, list[tuple[str, str]]]:
    """:func:`_plan_room_batch` with the method this worker process loaded (its loading error raised)."""
    from flows.planning import worker_method

    return _plan_room_batch(rooms_dir, out, png, worker_method(), rooms)


@app.command("odometry")
def odometry_cmd(
    recording: Annotated[
        Path,
        typer.Argument(metavar="RECORDING", help="phone IMU recording (Android sensor log, .txt or .txt.gz)"),
    ],
    out: Annotated[Path, typer.Option(help="walk CSV to write (t_s on the recording's clock)")],
    manhattan: Annotated[
        bool, typer.Option(help="pull step headings towards the walk's dominant axes")
    ] = True,
) -> None:
    """Phone IMU recording to a walk CSV by pedestrian dead reckoning."""
    from w2m_core.odometry import PdrParams, pdr_walk
    from w2m_core.recordings import read_android_log, write_walk_csv

    check_input_file(recording)
    check_output_file(out, [recording])
    with _user_errors(str(recording)):
        walk = pdr_walk(read_android_log(recording), PdrParams(manhattan=manhattan))
    out.parent.mkdir(parents=True, exist_ok=True)
    write_walk_csv(walk, out)
    console.print(f"{out}: {walk.n_samples} steps, {walk.length_m:.1f} m in {walk.duration_s:.1f} s")


# ---------------------------------------------------------------- eval, train
app.command("eval")(eval_cmd)
app.command("train")(train_cmd)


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


FAST_EXIT_COMMANDS = frozenset({"plan", "plan-many"})
"""Commands after which the ``w2m`` process ends without tearing the interpreter down.

Their work is done when they return (every output written and closed, their thread pools joined, no
database, server or log shipping behind them); what is left is unloading the modules, which for
PyTorch takes 0.3-0.4 s, a sixth of a one-room ``w2m plan`` (docs/benchmarks.md, throughput)."""


def main(argv: Sequence[str] | None = None) -> None:  # pragma: no cover - console entry
    """Run the CLI.

    As the console script (``argv`` None), a command of ``FAST_EXIT_COMMANDS`` ends the process as
    soon as it has returned and standard output, standard error and the log handlers are flushed
    (:func:`os._exit`), with the exit status it set. Called with ``argv`` (in-process), it returns
    or raises ``SystemExit`` as typer does.
    """
    args = list(argv) if argv is not None else sys.argv[1:]
    if argv is not None or not args or args[0] not in FAST_EXIT_COMMANDS:
        app(args=args)
        return
    try:
        app(args=args)
        status = 0
    except SystemExit as exc:
        status = exit_status(exc)
    _exit_now(status)


def exit_status(exc: SystemExit) -> int:
    """The process exit status that Python gives a ``SystemExit`` (a message is printed to stderr, status 1)."""
    if exc.code is None:
        return 0
    if isinstance(exc.code, int):
        return exc.code
    print(exc.code, file=sys.stderr)
    return 1


def _exit_now(status: int) -> None:  # pragma: no cover - ends the process
    """Flush the log handlers and standard streams, then end the process with ``status``.

    A stream that cannot be flushed gives status 120, as Python's own shutdown does.
    """
    import logging

    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            status = status or 120
    os._exit(status)


_: Callable[..., Any] = main
