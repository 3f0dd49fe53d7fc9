"""``w2m train``: train, calibrate and save the cascade (:mod:`flows.train`), stage by stage."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from flows.cli_common import console, fail, user_errors


def train_cmd(
    stage: Annotated[
        str,
        typer.Option(
            help="footprint, doors (after footprint), furniture, calibrate (after the others), or all of "
            "them; footprint-fused fine-tunes the footprint network for rooms of several walks (after "
            "footprint; then calibrate), doors-fused trains a door network for them on a paper-input "
            "(w2m-cascade-1) fused footprint network"
        ),
    ] = "all",
    data: Annotated[
        Path, typer.Option(help="folder with the simple/, complex/ and measured/ data sets")
    ] = Path("data/v2"),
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
    names = ["footprint", "doors", "furniture", "calibrate"] if stage == "all" else [stage]
    if any(n not in STAGES for n in names):
        fail(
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
    with user_errors("train"):
        for name in names:
            t0 = time.perf_counter()

            def say(s: str, n: str = name) -> None:
                console.print(f"{n}: {s}", markup=False)

            STAGES[name](data, out or DEFAULT_MODEL_DIR, budget, say)
            console.print(f"{name}: done in {time.perf_counter() - t0:.0f} s", markup=False)
