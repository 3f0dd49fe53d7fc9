"""The viewer's JSON API: read-only GET endpoints over a :class:`~storage.repository.Repository`.

=========================================================  ==================================================
``GET /api/config``                                         the basemap tile URL (``null`` when none) and version
``GET /api/buildings``                                      sites' buildings with room counts, rooms in none
``GET /api/rooms?site=&building=&q=``                       rooms (with their current plan's numbers)
``GET /api/rooms/{key}``                                    a room and its plan versions
``GET /api/rooms/{key}/plan?version=N``                     a version as GeoJSON, with its walks (default: current)
``GET /api/rooms/{key}/diff?a=N&b=M``                       what changed from version N to version M
``GET /api/buildings/{site}/{building}/plans``              current plans of a building's rooms, WGS84 GeoJSON
=========================================================  ==================================================

Path parts (room keys, site and building names) are percent-encoded, ``/`` as ``%2F``: they are split
on the raw path, so any character works. ``site=`` and ``building=`` given empty select the rooms in no
building. Errors are JSON ``{"error": message, "status": code}``: 404 naming the unknown room,
version or building, 400 for a malformed parameter, 503 when the database fails.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Any
from urllib.parse import unquote

from starlette.requests import Request
from starlette.responses import JSONResponse

from flows.viewer.diff import plan_diff
from flows.viewer.documents import building_document, plan_document, room_json, summary_json
from storage.records import RoomInfo, StoredPlan
from storage.repository import Repository
from w2m_core.errors import InvalidInputError, W2MError

__all__ = [
    "BadRequestError",
    "NotFoundError",
    "building_plans",
    "buildings",
    "config",
    "error_response",
    "path_parts",
    "room_route",
    "rooms",
]


class NotFoundError(W2MError, LookupError):
    """An unknown room, plan version or building (HTTP 404); the message names it."""


class BadRequestError(InvalidInputError):
    """A malformed request parameter (HTTP 400); the message says what is expected."""


def error_response(exc: Exception) -> JSONResponse:
    """The JSON error of a project error: 404, 400, or 503 for anything else (the database)."""
    if isinstance(exc, NotFoundError):
        code = 404
    elif isinstance(exc, InvalidInputError):
        code = 400
    else:
        code = 503
    return JSONResponse({"error": str(exc), "status": code}, status_code=code)


def _repo(request: Request) -> Repository:
    repo: Repository = request.app.state.repo
    return repo


def path_parts(request: Request, prefix: str) -> list[str]:
    """The percent-decoded parts of the request path after ``prefix`` (split before decoding)."""
    raw = request.scope.get("raw_path")
    path = raw.decode("latin-1") if raw else request.url.path
    at = path.find(prefix)
    if at < 0:
        raise NotFoundError(f"no such path {request.url.path!r}")
    return [unquote(p) for p in path[at + len(prefix) :].split("/")]


def _int_param(request: Request, name: str) -> int | None:
    value = request.query_params.get(name)
    if value is None or value == "":
        return None
    try:
        return int(value)
    except ValueError:
        raise BadRequestError(f"{name}={value!r}: give a plan version number (1, 2, 3 ...)") from None


def _room(repo: Repository, key: str) -> RoomInfo:
    room = repo.room(key)
    if room is None:
        raise NotFoundError(f"no room {key!r} in the plan database")
    return room


def _version(repo: Repository, key: str, n: int | None) -> StoredPlan:
    """Version ``n`` of the room's plan (``None``: the current one); 404 when there is none."""
    if n is None:
        stored = repo.current_plan(key)
        if stored is None:
            raise NotFoundError(f"room {key!r} has no plan yet")
        return stored
    if n not in {s.version for s in repo.plan_history(key)}:
        raise NotFoundError(f"room {key!r} has no plan version {n}")
    return repo.plan_version(key, n)


# ---------------------------------------------------------------------------------------- endpoints
def config(request: Request) -> JSONResponse:
    """``GET /api/config``: the operator's basemap tile URL template (or ``null``) and our version."""
    try:
        package = version("walk2map")
    except PackageNotFoundError:  # a checkout that was never installed
        package = None
    return JSONResponse({"tiles": request.app.state.tiles_url, "version": package})


def buildings(request: Request) -> JSONResponse:
    """``GET /api/buildings``: every building by site, and how many rooms are in no building."""
    repo = _repo(request)
    rows = [
        {"site": b.site, "building": b.building, "n_rooms": b.n_rooms, "n_georeferenced": b.n_georeferenced}
        for b in repo.buildings()
    ]
    return JSONResponse({"buildings": rows, "n_rooms_without_building": len(repo.rooms(building=""))})


def rooms(request: Request) -> JSONResponse:
    """``GET /api/rooms?site=&building=&q=``: the rooms that match, by key, each with its current plan."""
    q = request.query_params
    repo = _repo(request)
    found = repo.rooms(site=q.get("site"), building=q.get("building"), search=q.get("q") or None)
    current = {s.room_key: s for s in repo.current_plans()}
    fused = repo.fused_walk_counts([s.plan_id for s in current.values()])
    rows = []
    for r in found:
        row = room_json(r, current.get(r.room_key))
        if row["current"] is not None:
            row["current"]["n_walks_fused"] = fused[row["current"]["plan_id"]]
        rows.append(row)
    return JSONResponse({"rooms": rows})


def _room_detail(repo: Repository, key: str) -> dict[str, Any]:
    room = _room(repo, key)
    history = repo.plan_history(key)
    fused = repo.fused_walk_counts([s.plan_id for s in history])
    return {
        "room": room_json(room, history[-1] if history else None),
        "versions": [summary_json(s, fused[s.plan_id]) for s in history],
        "n_walks": len(repo.walks_of_room(key)),
    }


def _room_plan(repo: Repository, key: str, request: Request) -> dict[str, Any]:
    room = _room(repo, key)
    stored = _version(repo, key, _int_param(request, "version"))
    return plan_document(stored, room, repo.walks_of_room(key))


def _room_diff(repo: Repository, key: str, request: Request) -> dict[str, Any]:
    _room(repo, key)
    a, b = _int_param(request, "a"), _int_param(request, "b")
    if a is None or b is None:
        raise BadRequestError("give the two versions to compare: diff?a=N&b=M")
    return plan_diff(_version(repo, key, a), _version(repo, key, b))


def room_route(request: Request) -> JSONResponse:
    """``GET /api/rooms/{key}``, ``.../plan`` and ``.../diff`` (the key percent-encoded)."""
    parts = path_parts(request, "/api/rooms/")
    repo = _repo(request)
    key, rest = parts[0], parts[1:]
    if rest == []:
        return JSONResponse(_room_detail(repo, key))
    if rest == ["plan"]:
        return JSONResponse(_room_plan(repo, key, request))
    if rest == ["diff"]:
        return JSONResponse(_room_diff(repo, key, request))
    raise NotFoundError(f"no such path {request.url.path!r}; a room has /plan and /diff")


def building_plans(request: Request) -> JSONResponse:
    """``GET /api/buildings/{site}/{building}/plans``: the building's current plans (WGS84)."""
    parts = path_parts(request, "/api/buildings/")
    if len(parts) != 3 or parts[2] != "plans":
        raise NotFoundError(f"no such path {request.url.path!r}; use /api/buildings/SITE/BUILDING/plans")
    site, building = parts[0], parts[1]
    repo = _repo(request)
    if not any(b.site == site and b.building == building for b in repo.buildings()):
        raise NotFoundError(f"no building {building!r} in site {site!r}")
    entries = [(r, repo.current_plan(r.room_key)) for r in repo.rooms(site=site, building=building)]
    return JSONResponse(building_document(site, building, entries))
