"""What the ``w2m`` commands share: the consoles, the one-line errors (exit status 2), progress bars.

Exit status 0 on success; on bad input a one-line error on stderr naming the input, and status 2
(see the contracts in the README).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
from rich.console import Console

from w2m_core.errors import StorageError, W2MError

if TYPE_CHECKING:
    from rich.progress import Progress

console = Console(width=None if sys.stdout.isatty() else 120)
err_console = Console(stderr=True)


def fail(message: str, code: int = 2) -> None:
    """Print ``w2m: error: <message>`` on stderr and exit with status ``code`` (2: bad input)."""
    err_console.print(f"w2m: error: {message}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def exit_code(exc: W2MError) -> int:
    """The exit status of one of our errors: 2 for bad input, 1 when storage failed (a database away)."""
    return 1 if isinstance(exc, StorageError) else 2


@contextmanager
def user_errors(what: str = "") -> Iterator[None]:
    """Turn the project's errors into a one-line message: exit status 2 (bad input) or 1 (storage)."""
    try:
        yield
    except W2MError as exc:
        prefix = f"{what}: " if what and what not in str(exc) else ""
        fail(f"{prefix}{exc}", exit_code(exc))


def progress_bar(auto_refresh: bool = True) -> Progress:
    """A progress bar on stderr: description, bar, done of total, elapsed time.

    ``auto_refresh=False``: no refresh thread; the bar is drawn when the caller refreshes it.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=False,
        auto_refresh=auto_refresh,
    )


def _method_help() -> str:
    from flows.methods import METHODS, RULES

    what = {
        "auto": "the shipped cascade, or the heuristic where no models are installed",
        "cascade": "the learned Walk2Map cascade",
        "heuristic": "the hand-written baseline",
        "pix2pix": "the one-network baseline",
    }
    named = [f"{name} ({what[name]})" for name in METHODS if name not in RULES]
    return ", ".join(named) + "; or a trivial yardstick rule: " + ", ".join(r for r in METHODS if r in RULES)


METHOD_HELP = _method_help()
"""The help of every ``--method`` option: each name :func:`flows.methods.select_method` knows, and what it is."""


def check_method_name(name: str) -> None:
    """Exit with status 2 unless ``name`` is a ``--method`` that :func:`flows.methods.select_method` knows."""
    from flows.methods import METHODS

    if name not in METHODS:
        fail(f"--method {name!r}: use {', '.join(METHODS)}")


def method_option(name: str, models: Path | None = None) -> tuple[Any, str]:
    """The pipeline method and its version string for a ``--method`` choice (an unknown one: status 2).

    ``auto`` is the learned cascade when its shipped models are present, else the heuristic
    (:func:`flows.methods.select_method`).
    """
    from flows.methods import select_method

    check_method_name(name)
    return select_method(name, models)


def check_input_file(path: Path) -> None:
    """Exit with status 2 unless ``path`` is a regular file (a FIFO or a device would hang or never end)."""
    if not path.exists():
        fail(f"{path}: no such file")
    if not path.is_file():
        kind = "a folder" if path.is_dir() else "not a regular file (a pipe or a device)"
        fail(f"{path} is {kind}; give a recording file")


def check_output_file(path: Path, inputs: Sequence[Path] = (), option: str = "--out") -> None:
    """Exit with status 2 when writing ``path`` would clobber an input, a folder, a pipe or a device."""
    if path.is_dir():
        fail(f"{option} {path} is a folder; name the file to write, e.g. {path / 'plan.geojson'}")
    if path.exists() and not path.is_file():
        fail(f"{option} {path} is not a regular file (a pipe or a device); name a file to write")
    for p in inputs:
        if path.exists() and p.exists() and os.path.samefile(path, p):
            fail(f"{option} {path} is one of the inputs; write the output to another file")
