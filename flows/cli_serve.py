"""``w2m serve``: the read-only web viewer of the plan database, on 127.0.0.1 by default.

The viewer (:mod:`flows.viewer`, Starlette under uvicorn) is imported only when the command runs, so
``w2m --help`` stays light. It reads the database of ``W2M_DATABASE_URL`` (or ``W2M_DATA_DIR``) and
writes nothing: an empty or missing database is an error, never created.
"""

from __future__ import annotations

import ipaddress
from typing import Annotated, Any

import typer

from flows.cli_common import console as _out
from flows.cli_common import err_console as _err
from flows.cli_common import exit_code
from flows.cli_common import fail as _fail
from w2m_core.errors import W2MError

__all__ = ["LOOPBACK_NAMES", "allowed_hosts", "is_loopback", "open_repository_read_only", "serve_cmd"]

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1", "[::1]")
"""Host names of this machine's loopback interface."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) is the loopback interface only.

    >>> is_loopback("127.0.0.1"), is_loopback("localhost"), is_loopback("0.0.0.0")
    (True, True, False)
    """
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def allowed_hosts(host: str) -> list[str] | None:
    """The ``Host`` headers to answer when bound to ``host``: loopback names on loopback, else any."""
    return [*LOOPBACK_NAMES, host] if is_loopback(host) else None


def open_repository_read_only() -> Any:
    """The repository of the environment's settings, after checking there is a walk2map database.

    Raises
    ------
    DataNotFoundError
        No database file, or an empty database (bad input: the settings name the wrong one).
    StorageError
        A database whose schema is not this walk2map's.
    """
    from sqlalchemy.engine import make_url

    from storage.migrate import current_revision, head_revision
    from storage.repository import Repository
    from storage.settings import get_settings
    from w2m_core.errors import DataNotFoundError, StorageError

    url = get_settings().resolved_database_url()
    u = make_url(url)
    if u.get_backend_name() == "sqlite" and u.database and u.database != ":memory:":
        from pathlib import Path

        if not Path(u.database).expanduser().exists():
            raise DataNotFoundError(
                f"no plan database at {u.database}; set W2M_DATA_DIR or W2M_DATABASE_URL, "
                "or fill one first (w2m demo, w2m nightly INBOX)"
            )
    repo = Repository.open(upgrade_empty=False)
    rev, head = current_revision(repo.engine), head_revision()
    if rev != head:
        repo.close()
        safe = u.render_as_string(hide_password=True)
        if rev is None:
            raise DataNotFoundError(f"{safe} holds no walk2map schema; fill it first (w2m nightly INBOX)")
        raise StorageError(
            f"{safe} is at schema revision {rev}, not {head}; run `w2m db upgrade` or upgrade walk2map"
        )
    return repo


def serve_cmd(
    host: Annotated[
        str, typer.Option(help="address to listen on; anything but loopback serves every plan to the network")
    ] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="TCP port")] = 8765,
    tiles: Annotated[
        str | None,
        typer.Option(
            envvar="W2M_TILE_URL",
            help="XYZ basemap tile URL template (https://.../{z}/{x}/{y}.png) under georeferenced "
            "plans; default: no basemap, nothing fetched",
        ),
    ] = None,
) -> None:
    """Serve the read-only web viewer of the plan database (rooms, plans, versions, buildings)."""
    if not 0 < port < 65536:
        _fail(f"--port {port}: give a TCP port from 1 to 65535")
    try:
        import uvicorn

        from flows.viewer import create_app

        repo = open_repository_read_only()
        app = create_app(repo, tiles_url=tiles or None, allowed_hosts=allowed_hosts(host))
    except W2MError as exc:
        _fail(str(exc), exit_code(exc))
    shown = f"[{host}]" if ":" in host else host
    _out.print(
        f"w2m viewer on http://{shown}:{port}/ (read-only); Ctrl-C stops it", markup=False, highlight=False
    )
    if not is_loopback(host):
        _err.print(
            f"w2m: warning: listening on {host}: anyone who reaches this port can read every plan",
            markup=False,
            highlight=False,
        )
    try:
        uvicorn.run(app, host=host, port=port, log_level="warning", access_log=False)
    finally:
        repo.close()
