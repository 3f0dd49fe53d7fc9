"""Writing an export file safely: never over the plan database, never half a file, never into a folder."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from w2m_core.errors import InvalidInputError

if TYPE_CHECKING:
    from storage.repository import Repository

__all__ = ["check_out_path", "database_path", "write_atomic"]


def database_path(repo: Repository) -> Path | None:
    """The file of a SQLite plan database (an export must never overwrite it), else ``None``."""
    url = repo.engine.url
    if url.get_backend_name() != "sqlite" or not url.database or url.database == ":memory:":
        return None
    return Path(url.database)


def check_out_path(out: Path, suffix: str, protected: Iterable[Path | None] = ()) -> Path:
    """``out`` when an export may be written there.

    Raises
    ------
    InvalidInputError
        ``out`` is a folder, does not end in ``suffix`` or is one of the ``protected`` files (the input).
    """
    if out.is_dir():
        raise InvalidInputError(
            f"--out {out} is a folder; name the file to write, e.g. {out / ('export' + suffix)}"
        )
    if not out.name.lower().endswith(suffix):
        raise InvalidInputError(f"--out {out}: the file name must end in {suffix}")
    target = out.resolve()
    for p in protected:
        if p is not None and target == p.resolve():
            raise InvalidInputError(
                f"--out {out} is the plan database itself; write the export to another file"
            )
    return out


def write_atomic(out: Path, write: Callable[[Path], None], tmp_suffix: str = "") -> Path:
    """Run ``write`` on a temporary file beside ``out``, then rename it to ``out``; returns ``out``.

    A failed ``write`` leaves ``out`` as it was (and no temporary file behind).
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}{tmp_suffix}")
    try:
        write(tmp)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    return out
