"""``w2m data make``: deterministic synthetic data sets (registered on the main app by :mod:`flows.cli`)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from flows.cli_common import console, fail, progress_bar, user_errors

data_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Synthetic data sets.")


@data_app.command("make")
def data_make(
    out: Annotated[Path, typer.Option(help="output folder")],
    family: Annotated[str, typer.Option(help="room source: simple, complex or real")] = "complex",
    n: Annotated[int, typer.Option(help="number of samples (rooms)")] = 1000,
    seed: Annotated[int, typer.Option(help="base seed")] = 0,
    walks_per_room: Annotated[int, typer.Option(help="walks simulated per room")] = 1,
    noise: Annotated[str, typer.Option(help="simulated, or measured (odometry errors)")] = "simulated",
    workers: Annotated[int, typer.Option(help="worker processes")] = 2,
    vary_ends: Annotated[
        bool,
        typer.Option(help="walk ends on the door line, further inside or mid-room (cascade v2 training)"),
    ] = False,
    splits: Annotated[
        str, typer.Option(help="comma-separated splits to write (train,val,test); e.g. test for a test set")
    ] = "train,val,test",
) -> None:
    """Write a deterministic, sharded train/val/test data set (rooms disjoint across splits)."""
    from storage.datasets import make_dataset
    from w2m_core.synth.dataset import SampleSpec, split_of
    from w2m_core.synth.walks import WalkEndParams

    if family not in ("simple", "complex", "real"):
        fail(f"--family {family!r}: use simple, complex or real")
    with user_errors("data make"):
        spec = SampleSpec(
            family=family,  # type: ignore[arg-type]
            seed=seed,
            walks_per_room=walks_per_room,
            noise=noise,  # type: ignore[arg-type]
            ends=WalkEndParams() if vary_ends else None,
        )
        t0 = time.perf_counter()
        with progress_bar() as bar:
            chosen = [x.strip() for x in splits.split(",") if x.strip()]
            total = sum(1 for k in range(n) if split_of(k) in chosen)
            task = bar.add_task(f"{family} rooms", total=total)
            manifest = make_dataset(
                out,
                spec,
                n,
                workers=workers,
                progress=lambda k: bar.advance(task, k),
                splits=chosen,  # type: ignore[arg-type]
            )
        dt = time.perf_counter() - t0
    counts = ", ".join(f"{s} {v['n_samples']}" for s, v in manifest["splits"].items())
    console.print(f"wrote {total} samples to {out} ({counts}) in {dt:.1f} s ({total / dt:.0f} samples/s)")
