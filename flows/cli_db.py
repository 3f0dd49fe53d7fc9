"""``w2m db ...`` and ``w2m forget``: the database from the command line.

The lead registers them on the main app::

    from flows.cli_db import db_app, forget_cmd
    app.add_typer(db_app, name="db")
    app.command("forget")(forget_cmd)
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer
from rich.console import Console

from flows.cli_common import exit_code
from w2m_core.errors import W2MError

db_app = typer.Typer(
    no_args_is_help=True, rich_markup_mode=None, help="The plan database (W2M_DATABASE_URL)."
)
_err = Console(stderr=True)
_out = Console(width=None if sys.stdout.isatty() else 120)


def _fail(message: str, code: int = 2) -> None:
    _err.print(f"w2m: error: {message}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code)


@db_app.command("upgrade")
def db_upgrade(
    revision: Annotated[str, typer.Option(help="target schema revision")] = "head",
) -> None:
    """Migrate the database (W2M_DATABASE_URL, default: a SQLite file in the data directory)."""
    from storage.engine import make_engine
    from storage.migrate import current_revision, upgrade
    from storage.settings import get_settings

    url = "the database"
    try:
        url = get_settings().resolved_database_url()
        engine = make_engine(url, create_folder=get_settings().uses_default_database)
        try:
            before = current_revision(engine)
            upgrade(engine, revision)
            after = current_revision(engine)
        finally:
            engine.dispose()
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    except Exception as exc:  # alembic and driver errors: one line, status 2
        _fail(f"cannot upgrade {url}: {exc}")
    _out.print(f"database at schema {after} (was {before or 'empty'})", markup=False, highlight=False)


@db_app.command("current")
def db_current() -> None:
    """Print the database's schema revision."""
    from storage.engine import make_engine
    from storage.migrate import current_revision
    from storage.settings import get_settings

    s = get_settings()
    engine = make_engine(s.resolved_database_url(), create_folder=s.uses_default_database)
    try:
        _out.print(current_revision(engine) or "empty", markup=False, highlight=False)
    finally:
        engine.dispose()


def forget_cmd(
    contributor: Annotated[str, typer.Option(help="the contributor's device id or name, as uploaded")],
    pseudonymous: Annotated[
        bool, typer.Option(help="CONTRIBUTOR is already the pseudonymous contributor id (64 hex digits)")
    ] = False,
    yes: Annotated[bool, typer.Option("--yes", help="do not ask for confirmation")] = False,
) -> None:
    """Erase a contributor: their recordings and walks; their rooms are marked for re-planning."""
    from storage.repository import Repository

    if not yes:
        typer.confirm(f"erase every recording and walk of contributor {contributor!r}?", abort=True)
    try:
        with Repository.open() as repo:
            report = repo.forget_contributor(contributor, pseudonymous=pseudonymous)
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    rooms = ", ".join(report.rooms) if report.rooms else "none"
    _out.print(
        f"erased {report.n_recordings} recording(s), {report.n_walks} walk(s), {report.n_blobs} blob(s); "
        f"rooms to re-plan: {rooms}; later runs take none of this contributor's files in again "
        f"(tombstones kept); {report.n_orphan_blobs} orphan blob(s) swept",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )


@db_app.command("check")
def db_check(
    dry_run: Annotated[bool, typer.Option("--dry-run", help="report only; remove nothing")] = False,
    grace_s: Annotated[
        float,
        typer.Option(help="orphan blobs younger than this (seconds) are kept: an ingest may be writing"),
    ] = 3600.0,
) -> None:
    """Check the database and the blob store: schema, orphan blobs (removed), recordings missing their blob.

    Exit status 1 when recordings miss their blob (restore them from a backup).
    """
    from storage.migrate import current_revision, head_revision
    from storage.repository import Repository

    try:
        with Repository.open() as repo:
            revision = current_revision(repo.engine)
            sweep = repo.sweep_blobs(grace_s, dry_run=dry_run)
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    _out.print(f"schema {revision} (this walk2map: {head_revision()})", markup=False, highlight=False)
    due = len(sweep.orphans) - len(sweep.young_orphans)
    what = f"would remove {due}" if dry_run else f"removed {len(sweep.removed)}"
    _out.print(
        f"blob store: {sweep.n_blobs} blob(s), {sweep.n_referenced} named by recordings; "
        f"{len(sweep.orphans)} orphan(s): {what}, kept {len(sweep.young_orphans)} younger than {grace_s:g} s",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )
    if sweep.missing:
        ids = ", ".join(str(i) for i in sweep.missing[:20]) + (" ..." if len(sweep.missing) > 20 else "")
        _out.print(
            f"{len(sweep.missing)} recording(s) miss their blob (ids {ids}): restore the blob store from a backup",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
        raise typer.Exit(1)
