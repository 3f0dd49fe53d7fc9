"""The viewer's web application: the page (static files), the JSON API, and its safety headers.

:func:`create_app` takes an open :class:`~storage.repository.Repository`, so a test can drive the app
in-process (``starlette.testclient.TestClient``) and ``w2m serve`` runs the same app under uvicorn.
Every route is ``GET`` (and ``HEAD``): nothing the viewer serves writes to the database. The page
loads nothing from elsewhere (a Content-Security-Policy holds it to its own origin), except basemap
tiles from the one host of the operator's ``tiles_url``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from flows.viewer import api
from storage.repository import Repository
from w2m_core.errors import InvalidInputError, W2MError

__all__ = ["STATIC_DIR", "InvalidTileUrlError", "create_app", "tile_source", "validate_tile_url"]

STATIC_DIR = Path(__file__).resolve().parent / "static"
"""The page: ``index.html``, ``viewer.js``, ``viewer.css`` (package data)."""


class InvalidTileUrlError(InvalidInputError):
    """A basemap tile URL that is not an http(s) template with ``{z}``, ``{x}`` and ``{y}``."""


def validate_tile_url(url: str) -> str:
    """``url`` when it is an ``http(s)://`` XYZ tile template (``{z}``, ``{x}``, ``{y}``; ``{s}`` optional).

    Raises
    ------
    InvalidTileUrlError
        Another scheme, no host, or a placeholder missing.

    Examples
    --------
    >>> validate_tile_url("https://tile.example.org/{z}/{x}/{y}.png")
    'https://tile.example.org/{z}/{x}/{y}.png'
    """
    parts = urlsplit(url.replace("{s}", "a"))
    missing = [p for p in ("{z}", "{x}", "{y}") if p not in url]
    if parts.scheme not in ("http", "https") or not parts.netloc or missing:
        raise InvalidTileUrlError(
            f"tile URL {url!r}: give an http(s) XYZ template such as "
            "https://tile.example.org/{z}/{x}/{y}.png"
            + (f" (it lacks {', '.join(missing)})" if missing else "")
        )
    return url


def tile_source(url: str) -> str:
    """The CSP source that admits the tiles of ``url``: its scheme and host, ``{s}`` as a wildcard.

    >>> tile_source("https://{s}.tile.example.org/{z}/{x}/{y}.png")
    'https://*.tile.example.org'
    """
    scheme, _, rest = url.partition("://")
    host = re.split(r"[/?#]", rest, maxsplit=1)[0]
    if host.startswith("{s}."):
        host = "*." + host[4:]
    elif "{" in host:  # a placeholder elsewhere in the host: admit the scheme only
        return f"{scheme}:"
    return f"{scheme}://{host}"


def _csp(tiles_url: str | None) -> str:
    img = "'self' data:" + (f" {tile_source(tiles_url)}" if tiles_url else "")
    return (
        "default-src 'none'; script-src 'self'; style-src 'self'; connect-src 'self'; "
        f"img-src {img}; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
    )


class SecurityHeaders:
    """ASGI middleware: the Content-Security-Policy and friends on every response."""

    def __init__(self, app: ASGIApp, csp: str) -> None:
        self.app = app
        self.headers = [
            (b"content-security-policy", csp.encode("latin-1")),
            (b"x-content-type-options", b"nosniff"),
            (b"referrer-policy", b"no-referrer"),
            (b"cache-control", b"no-store"),
        ]

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = [*message.get("headers", []), *self.headers]
            await send(message)

        await self.app(scope, receive, send_with_headers)


def _index(request: Request) -> Response:
    return FileResponse(STATIC_DIR / "index.html", media_type="text/html")


async def _w2m_error(request: Request, exc: Exception) -> Response:
    return api.error_response(exc)


async def _http_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, HTTPException)
    if exc.status_code == 405:
        message = f"{request.method} {request.url.path}: the viewer is read-only, use GET"
    else:
        message = f"no such path {request.url.path!r}"
    headers = dict(exc.headers or {})
    return JSONResponse({"error": message, "status": exc.status_code}, exc.status_code, headers)


def create_app(
    repo: Repository, *, tiles_url: str | None = None, allowed_hosts: Sequence[str] | None = None
) -> Starlette:
    """The viewer over ``repo``: the page at ``/``, its files at ``/static/``, the API at ``/api/``.

    Parameters
    ----------
    repo : an open repository; the app only reads it (and does not close it).
    tiles_url : an XYZ tile URL template for a basemap under georeferenced plans; ``None`` (the
        default): no basemap, and the page fetches nothing from elsewhere.
    allowed_hosts : the ``Host`` headers to answer (a guard against DNS rebinding when served on
        loopback); ``None`` answers any.

    Raises
    ------
    InvalidTileUrlError
        ``tiles_url`` is not an http(s) XYZ template.
    """
    if tiles_url:
        validate_tile_url(tiles_url)
    get = ["GET"]
    routes = [
        Route("/", _index, methods=get),
        Route("/api/config", api.config, methods=get),
        Route("/api/buildings", api.buildings, methods=get),
        Route("/api/buildings/{rest:path}", api.building_plans, methods=get),
        Route("/api/rooms", api.rooms, methods=get),
        Route("/api/rooms/{rest:path}", api.room_route, methods=get),
        Mount("/static", StaticFiles(directory=STATIC_DIR), name="static"),
    ]
    middleware = [Middleware(SecurityHeaders, csp=_csp(tiles_url or None))]
    if allowed_hosts is not None:
        middleware.append(Middleware(TrustedHostMiddleware, allowed_hosts=list(allowed_hosts)))
    handlers: dict[Any, Any] = {W2MError: _w2m_error, HTTPException: _http_error}
    app = Starlette(routes=routes, middleware=middleware, exception_handlers=handlers)
    app.state.repo = repo
    app.state.tiles_url = tiles_url or None
    return app
