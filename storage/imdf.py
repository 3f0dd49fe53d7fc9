"""A building's current plans out to an IMDF archive (Apple's Indoor Mapping Data Format, OGC 20-094).

What becomes what
-----------------
Each georeferenced room of the building that has a plan gives a ``unit`` (category ``room``, its
footprint), an ``anchor`` (a point inside the unit), one ``opening`` per door (category
``pedestrian``, the door's segment on the unit boundary) and one ``fixture`` per furniture polygon
(category ``furniture``). The building gives one ``venue`` (named after the site), one ``building``
(no geometry, as IMDF wants), one ``footprint`` and one ``level``; the footprint, the level and the
venue all have the *convex hull* of the units as their geometry, so they contain every unit even where
walks left corridors between rooms unmapped. Rooms carry no floor yet, so every unit is on the one
level, ordinal 0. Walls are left out: IMDF has no wall feature type (a unit's boundary is its walls).

Every plan feature (unit, opening, fixture) carries its confidence, the model version, the plan version
and the room key as properties named ``walk2map:...``: IMDF allows new properties on its feature types
only through a declared extension, so the manifest lists ``imdf:extension:walk2map:plan#1.0.0``. The
manifest also names the plans exported and the rooms left out (no georeference, or no plan yet).

Ids are UUIDs (version 5) of the site, building, room key, IMDF feature type and index, so a re-export
keeps them, and the same database exports to the same bytes (the manifest's ``created`` is the time of
the newest plan, the ZIP entries carry a fixed date).

The venue's postal address comes from the operator (:class:`storage.imdf_address.VenueAddress`,
``w2m export imdf --address ... --locality ... --country ...``): walk2map learns none from walks.
Without it there is no ``address.geojson`` and the venue's ``address_id`` is null, which IMDF does
not allow.
"""

from __future__ import annotations

import datetime as dt
import io
import json
import uuid
import zipfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import shapely
from shapely.geometry import Polygon, shape
from shapely.geometry.base import BaseGeometry

from storage.export_files import check_out_path, write_atomic
from storage.exports import plan_geojson
from storage.imdf_address import VenueAddress
from storage.records import BuildingInfo, RoomInfo, StoredPlan
from w2m_core.errors import InvalidInputError
from w2m_core.planfile import WGS84_DIGITS, geojson_geometry

if TYPE_CHECKING:
    from storage.repository import Repository

__all__ = [
    "EXTENSION_ID",
    "FEATURE_TYPES",
    "IMDF_VERSION",
    "VENUE_CATEGORIES",
    "BuildingExport",
    "BuildingNotFoundError",
    "ExportRoom",
    "ExportSummary",
    "LeftOutRoom",
    "NothingToExportError",
    "feature_id",
    "imdf_files",
    "imdf_zip_bytes",
    "load_building",
    "resolve_building",
    "write_imdf",
]

IMDF_VERSION = "1.0.0"
"""The one version IMDF 1.0.0 allows in ``manifest.json``."""
LANGUAGE = "en"
"""The manifest's default language; names (room keys, building and site names) are labelled with it."""
EXTENSION_ID = "imdf:extension:walk2map:plan#1.0.0"
"""The extension that declares the ``walk2map:...`` properties of units, openings and fixtures."""
EXT = "walk2map:"
ID_NAMESPACE = uuid.UUID("7b8778d7-14e8-47ea-b327-01fecb76563e")
"""The fixed namespace of the export ids (:func:`feature_id`); never change it, ids would change."""
FEATURE_TYPES = ("venue", "building", "footprint", "level", "unit", "opening", "fixture", "anchor")
"""The feature files of the archive, ``<feature_type>.geojson``, in this order after the manifest."""
# fmt: off
VENUE_CATEGORIES = (
    "airport", "airport.intl", "aquarium", "businesscampus", "casino", "communitycenter",
    "conventioncenter", "governmentfacility", "healthcarefacility", "hotel", "museum",
    "parkingfacility", "resort", "retailstore", "shoppingcenter", "stadium", "stripmall", "theater",
    "themepark", "trainstation", "transitstation", "university",
)
# fmt: on
"""IMDF's VENUE-CATEGORY values (it has no ``unspecified`` one)."""
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


class BuildingNotFoundError(InvalidInputError, LookupError):
    """No building of that name (in that site), or the name is in several sites; the message lists them."""


class NothingToExportError(InvalidInputError):
    """None of the building's rooms has both a georeference and a plan."""


@dataclass(frozen=True, slots=True)
class LeftOutRoom:
    """A room of the building that is not in the export, and why."""

    room_key: str
    reason: str


@dataclass(frozen=True, slots=True, eq=False)
class ExportRoom:
    """A room that is exported: its record, its current plan and that plan as WGS84 plan GeoJSON."""

    info: RoomInfo
    stored: StoredPlan
    doc: dict[str, Any]

    def features(self, kind: str) -> list[tuple[int, dict[str, Any]]]:
        """The plan GeoJSON features of one ``kind`` (footprint, door, furniture, wall), numbered 0, 1 ..."""
        return list(enumerate(f for f in self.doc["features"] if f["properties"]["kind"] == kind))


@dataclass(frozen=True, slots=True, eq=False)
class BuildingExport:
    """What an export of one building holds: the rooms exported, by key, and those left out."""

    site: str
    building: str
    rooms: tuple[ExportRoom, ...]
    left_out: tuple[LeftOutRoom, ...] = ()

    def __post_init__(self) -> None:
        if not self.rooms:
            raise NothingToExportError(
                f"building {self.building!r} of site {self.site!r}: no rooms to export"
            )


@dataclass(frozen=True, slots=True)
class ExportSummary:
    """A written export: its path, its feature counts (by IMDF feature type or layer) and the rooms left out."""

    path: Path
    counts: Mapping[str, int] = field(default_factory=dict)
    left_out: tuple[LeftOutRoom, ...] = ()


# ---------------------------------------------------------------- which rooms
def resolve_building(
    buildings: Sequence[BuildingInfo], building: str, site: str | None = None
) -> BuildingInfo:
    """The one building named ``building`` (of ``site`` when given) among ``buildings``.

    Raises
    ------
    BuildingNotFoundError
        No such building (the message lists the buildings there are), or the name is in several sites
        and ``site`` is not given (the message lists them).
    """
    named = [b for b in buildings if b.building == building]
    matches = [b for b in named if site is None or b.site == site]
    if len(matches) == 1:
        return matches[0]
    if len(matches) > 1:
        sites = ", ".join(repr(b.site) for b in matches)
        raise BuildingNotFoundError(
            f"building {building!r} is in several sites ({sites}); pick one with --site"
        )
    known = "; ".join(f"{b.building!r} (site {b.site!r})" for b in buildings) or "none yet"
    where = f" in site {site!r}" if site is not None else ""
    raise BuildingNotFoundError(f"no building {building!r}{where}; the buildings are: {known}")


def load_building(repo: Repository, building: str, site: str | None = None) -> BuildingExport:
    """The building's rooms with their current plans in WGS84, and the rooms that cannot be exported.

    A room is left out when it has no georeference (its plan has no place on Earth) or no plan yet.

    Raises
    ------
    BuildingNotFoundError
        See :func:`resolve_building`.
    NothingToExportError
        No room of the building has both a georeference and a plan.
    """
    info = resolve_building(repo.buildings(), building, site)
    rooms: list[ExportRoom] = []
    left: list[LeftOutRoom] = []
    for room in repo.rooms(site=info.site, building=info.building):
        if not room.is_georeferenced:
            left.append(LeftOutRoom(room.room_key, "no georeference (give it an anchor in its room.json)"))
            continue
        stored = repo.current_plan(room.room_key)
        if stored is None:
            left.append(LeftOutRoom(room.room_key, "no plan yet (run w2m reconstruct)"))
            continue
        rooms.append(ExportRoom(room, stored, plan_geojson(stored, room, "EPSG:4326")))
    if not rooms:
        why = "; ".join(f"{r.room_key}: {r.reason}" for r in left) or "it has no rooms"
        raise NothingToExportError(
            f"building {info.building!r} of site {info.site!r}: no room has both a georeference and a plan, "
            f"so there is nothing to export ({why})"
        )
    return BuildingExport(info.site, info.building, tuple(rooms), tuple(left))


def feature_id(export: BuildingExport, room_key: str, kind: str, index: int) -> str:
    """The UUID of one exported feature: version 5 of the site, building, room key, kind and index.

    ``room_key`` is ``""`` for the building-wide features (venue, building, footprint, level).
    """
    key = json.dumps([export.site, export.building, room_key, kind, index], ensure_ascii=False)
    return str(uuid.uuid5(ID_NAMESPACE, key))


# ---------------------------------------------------------------- IMDF features
def _labels(text: str) -> dict[str, str]:
    return {LANGUAGE: text}


def _point(geom: BaseGeometry) -> dict[str, Any]:
    """A DISPLAY-POINT: a point inside ``geom`` (or the middle of a line), 7 decimals."""
    p = geom.interpolate(0.5, normalized=True) if geom.geom_type == "LineString" else geom.point_on_surface()
    return geojson_geometry(p, digits=WGS84_DIGITS)


def _feature(
    fid: str, feature_type: str, geometry: dict[str, Any] | None, props: dict[str, Any]
) -> dict[str, Any]:
    return {
        "id": fid,
        "type": "Feature",
        "feature_type": feature_type,
        "geometry": geometry,
        "properties": props,
    }


def _plan_props(room: ExportRoom, conf: float) -> dict[str, Any]:
    """The extension's properties of a plan feature (see :data:`EXTENSION_ID`)."""
    return {
        f"{EXT}confidence": float(conf),
        f"{EXT}model_version": room.stored.summary.model_version,
        f"{EXT}plan_version": room.stored.version,
        f"{EXT}room_key": room.info.room_key,
    }


def _room_features(
    export: BuildingExport, room: ExportRoom, level_id: str, out: dict[str, list[dict[str, Any]]]
) -> Polygon:
    """Append one room's unit, anchor, openings and fixtures to ``out``; returns the unit's polygon."""
    key = room.info.room_key
    (_, fp), *_ = room.features("footprint")
    unit_geom = shape(fp["geometry"])
    unit_id, point = feature_id(export, key, "unit", 0), _point(unit_geom)
    unit = {
        "category": "room",
        "restriction": None,
        "accessibility": None,
        "name": _labels(key),
        "alt_name": None,
        "level_id": level_id,
        "display_point": point,
    }
    out["unit"].append(
        _feature(unit_id, "unit", fp["geometry"], unit | _plan_props(room, fp["properties"]["confidence"]))
    )
    anchor = {"address_id": None, "unit_id": unit_id}
    out["anchor"].append(_feature(feature_id(export, key, "anchor", 0), "anchor", point, anchor))
    for k, door in room.features("door"):
        props = {
            "category": "pedestrian",
            "accessibility": None,
            "access_control": None,
            # a door was walked through; its type, drive and material are unknown
            "door": {"type": None, "automatic": None, "material": None},
            "name": None,
            "alt_name": None,
            "display_point": _point(shape(door["geometry"])),
            "level_id": level_id,
        }
        props |= _plan_props(room, door["properties"]["confidence"])
        out["opening"].append(
            _feature(feature_id(export, key, "opening", k), "opening", door["geometry"], props)
        )
    for k, furn in room.features("furniture"):
        props = {
            "category": "furniture",
            "name": None,
            "alt_name": None,
            "anchor_id": None,
            "level_id": level_id,
            "display_point": _point(shape(furn["geometry"])),
        }
        props |= _plan_props(room, furn["properties"]["confidence"])
        out["fixture"].append(
            _feature(feature_id(export, key, "fixture", k), "fixture", furn["geometry"], props)
        )
    assert isinstance(unit_geom, Polygon)
    return unit_geom


def _generated_by() -> str:
    try:
        return f"walk2map {version('walk2map')}"
    except PackageNotFoundError:  # a checkout that was never installed
        return "walk2map"


def _created(export: BuildingExport) -> str:
    """The newest plan's creation time, UTC: the archive holds nothing newer, and re-exports stay the same."""
    newest = max(r.stored.summary.created_at for r in export.rooms)
    if newest.tzinfo is None:
        newest = newest.replace(tzinfo=dt.UTC)
    return newest.astimezone(dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def imdf_files(
    export: BuildingExport, venue_category: str = "businesscampus", address: VenueAddress | None = None
) -> dict[str, dict[str, Any]]:
    """The archive's files as JSON objects: ``manifest.json``, then ``<feature_type>.geojson`` of :data:`FEATURE_TYPES`.

    With the venue's ``address``, also ``address.geojson``, which the venue names; without it the
    venue's ``address_id`` is null (the one rule such an archive breaks).

    Raises
    ------
    InvalidInputError
        ``venue_category`` is not one of :data:`VENUE_CATEGORIES`.
    """
    if venue_category not in VENUE_CATEGORIES:
        raise InvalidInputError(
            f"venue category {venue_category!r}: use one of {', '.join(VENUE_CATEGORIES)}"
        )
    out: dict[str, list[dict[str, Any]]] = {t: [] for t in FEATURE_TYPES}
    address_id = None if address is None else feature_id(export, "", "address", 0)
    building_id = feature_id(export, "", "building", 0)
    level_id = feature_id(export, "", "level", 0)
    units = [_room_features(export, room, level_id, out) for room in export.rooms]
    hull = shapely.union_all(units).convex_hull  # hull vertices are unit vertices: already 7 decimals
    outline, inside = geojson_geometry(hull, digits=WGS84_DIGITS), _point(hull)
    out["venue"].append(
        _feature(
            feature_id(export, "", "venue", 0),
            "venue",
            outline,
            {
                "category": venue_category,
                "restriction": None,
                "name": _labels(export.site),
                "alt_name": None,
                "hours": None,
                "phone": None,
                "website": None,
                "display_point": inside,
                "address_id": address_id,  # walk2map learns no address: the operator gives it
            },
        )
    )
    building = {
        "category": "unspecified",
        "restriction": None,
        "name": _labels(export.building),
        "alt_name": None,
        "display_point": inside,
        "address_id": None,
    }
    out["building"].append(_feature(building_id, "building", None, building))
    footprint = {"category": "ground", "name": None, "building_ids": [building_id]}
    out["footprint"].append(_feature(feature_id(export, "", "footprint", 0), "footprint", outline, footprint))
    level = {
        "category": "unspecified",
        "restriction": None,
        "outdoor": False,
        "ordinal": 0,
        "name": _labels("Level 0"),
        "short_name": _labels("0"),
        "display_point": inside,
        "address_id": None,
        "building_ids": [building_id],
    }
    out["level"].append(_feature(level_id, "level", outline, level))
    manifest = {
        "version": IMDF_VERSION,
        "created": _created(export),
        "generated_by": _generated_by(),
        "language": LANGUAGE,
        "extensions": [EXTENSION_ID],
        f"{EXT}site": export.site,
        f"{EXT}building": export.building,
        f"{EXT}plans": [
            {
                "room_key": r.info.room_key,
                "plan_version": r.stored.version,
                "model_version": r.stored.summary.model_version,
            }
            for r in export.rooms
        ],
        f"{EXT}left_out": [{"room_key": r.room_key, "reason": r.reason} for r in export.left_out],
        f"{EXT}not_exported": "walls: IMDF has no wall feature type (the unit boundaries are the walls)",
    }
    files: dict[str, dict[str, Any]] = {"manifest.json": manifest}
    if address is not None and address_id is not None:
        feature = _feature(address_id, "address", None, address.properties())
        files["address.geojson"] = {"type": "FeatureCollection", "features": [feature]}
    for t in FEATURE_TYPES:
        files[f"{t}.geojson"] = {"type": "FeatureCollection", "features": out[t]}
    return files


def imdf_zip_bytes(files: Mapping[str, Mapping[str, Any]]) -> bytes:
    """The ZIP archive of ``files`` (name to JSON object), the same bytes for the same files."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, obj in files.items():
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            text = json.dumps(obj, ensure_ascii=False, allow_nan=False, separators=(",", ":")) + "\n"
            zf.writestr(info, text.encode("utf-8"))
    return buf.getvalue()


def _write_bytes(path: Path, data: bytes) -> None:
    path.write_bytes(data)


def write_imdf(
    export: BuildingExport,
    out: Path,
    venue_category: str = "businesscampus",
    protected: Iterable[Path | None] = (),
    address: VenueAddress | None = None,
) -> ExportSummary:
    """Write the IMDF archive of ``export`` to ``out`` (``.zip``), atomically.

    Raises
    ------
    InvalidInputError
        ``out`` is a folder, not a ``.zip`` or a ``protected`` file (:func:`storage.export_files.check_out_path`), or the
        venue category is unknown (:func:`imdf_files`).
    """
    check_out_path(out, ".zip", protected)
    files = imdf_files(export, venue_category, address)
    data = imdf_zip_bytes(files)
    write_atomic(out, lambda tmp: _write_bytes(tmp, data))
    counts = {t: len(files[f"{t}.geojson"]["features"]) for t in FEATURE_TYPES}
    return ExportSummary(out, counts, export.left_out)
