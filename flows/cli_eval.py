"""``w2m eval``: the paper-style score table of a method on a data set, or of plan files against the truth."""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from flows.cli_common import console, err_console, fail, method_option, progress_bar, user_errors
from flows.methods import RULES
from w2m_core.errors import W2MError

ALL = ("cascade", "pix2pix", "heuristic")
"""``--method all``: the learned methods and the heuristic."""
RULE_NAMES = tuple(RULES)
"""The trivial rules (:data:`flows.methods.RULES`), added by ``--method rules``."""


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


def split_samples(root: Path, split: str, n: int | None, behaviour: str | None = None) -> list[Any]:
    """The first ``n`` rooms of a stored split (with ``behaviour``: of those whose first walk has it).

    Raises
    ------
    W2MError
        If none is left, or the shards record no behaviours and one is asked for.
    """
    from storage.datasets import iter_split

    rooms = iter_split(root, split, None if behaviour else n)  # type: ignore[arg-type]
    if behaviour is not None:
        first = next(rooms, None)
        if first is not None and not first.behaviours:
            raise W2MError(f"{root}: its shards record no walk behaviours; make the data set again")
        chosen = (s for s in itertools.chain([first] if first else [], rooms) if s.behaviours[0] == behaviour)
        rooms = itertools.islice(chosen, n)
    samples = list(rooms)
    if not samples:
        raise W2MError(
            f"{root}: split {split!r} is empty" + (f" of {behaviour!r} walks" if behaviour else "")
        )
    return samples


def evaluate_split(
    samples: Sequence[Any], split: str, align: str, method: tuple[Any, str], label: str
) -> tuple[Any, float]:
    """Score a method end to end (walk in, plan in the walk's frame out) on rooms of a stored split."""
    from w2m_core.metrics import aggregate_scores, score_plan
    from w2m_core.pipeline import plan_many

    scores = []
    t0 = time.perf_counter()
    batch = 64
    with progress_bar() as bar:
        task = bar.add_task(f"{label} on {split}", total=len(samples))
        for k in range(0, len(samples), batch):
            chunk = samples[k : k + batch]
            plans = plan_many([[s.walks[0]] for s in chunk], method[0], method[1])
            for s, p in zip(chunk, plans, strict=True):
                scores.append(score_plan(p, s.grid, align=align))  # type: ignore[arg-type]
            bar.advance(task, len(chunk))
    dt = time.perf_counter() - t0
    return aggregate_scores(scores, label), dt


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
    method: Annotated[
        str,
        typer.Option(
            help="with --data: cascade, pix2pix, heuristic, rule-box, rule-walk, rule-unvisited, "
            "all (the first three), or rules (all and the three rules)"
        ),
    ] = "all",
    models: Annotated[Path | None, typer.Option(help="model folder (default: the shipped models)")] = None,
    behaviour: Annotated[
        str | None, typer.Option(help="with --data: score only the rooms of tour, visits or wander walks")
    ] = None,
) -> None:
    """The paper-style precision / recall / F1 table (Sec. 7.1), plus footprint IoU."""
    from w2m_core.metrics import aggregate_scores, score_plan_features

    if (data is None) == (pred is None):
        fail("give either --data DIR (score the baseline on a data set) or --pred DIR --truth DIR")
    with user_errors():
        if data is not None:
            from storage.datasets import read_manifest

            manifest = read_manifest(data)
            if align == "auto":
                align = "bbox_centre" if manifest["spec"].get("noise") == "measured" else "none"
            if behaviour is not None and behaviour not in ("tour", "visits", "wander"):
                fail(f"--behaviour {behaviour!r}: use tour, visits or wander")
            names = {"all": ALL, "rules": (*ALL, *RULE_NAMES)}.get(method, (method,))
            tables, times = [], []
            samples = split_samples(data, split, n, behaviour)  # read once for every method
            for name in names:
                table, dt = evaluate_split(samples, split, align, method_option(name, models), name)
                tables.append(table)
                times.append(f"{name} {dt:.1f} s")
            which = f", {behaviour} walks" if behaviour else ""
            title = f"{data} [{split}{which}], {tables[0].n_rooms} rooms, align {align} ({', '.join(times)})"
        else:
            from w2m_core.planfile import read_plan_geojson

            if truth is None:
                fail("--pred needs --truth")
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
                fail(f"{pred}: no plan with a matching ground truth in {truth}")
            tables = [aggregate_scores(scores, "plans")]
            title = f"{pred} vs {truth}, {tables[0].n_rooms} rooms"
    console.print(_score_table(title, tables))
    if markdown is not None:
        markdown.write_text("\n\n".join(t.to_markdown() for t in tables) + "\n")
