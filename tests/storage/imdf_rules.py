"""An IMDF 1.0.0 rule set, written from the specification (OGC 20-094, docs.ogc.org/cs/20-094), for the tests.

It checks an archive's files independently of :mod:`storage.imdf` (nothing is imported from it):

========================== ================================================================================
rule                       what the specification says
========================== ================================================================================
``archive.files``          a ``manifest.json``; every other file ``<feature_type>.geojson``, a
                           FeatureCollection of Feature objects (Reference: Archives)
``manifest.version``       ``version`` is ``"1.0.0"``, the only permissible value (Manifest)
``manifest.created``       ``created`` is a DATE-TIME (ISO 8601)
``manifest.language``      ``language`` is a LANGUAGE-TAG (BCP 47)
``manifest.extensions``    ``extensions`` is null or an array of ``imdf:extension:provider:name#version``
                           (Extending IMDF)
``feature.schema``         per feature type: ``id`` a FEATURE-ID (UUID), ``type`` "Feature", the geometry
                           type, and every property key with its type (LABELS, DISPLAY-POINT, categories,
                           DOOR ...): :data:`SCHEMAS`
``feature.type``           ``feature_type`` equals the file's feature type
``feature.extension``      a property the specification does not define is namespaced ``provider:...`` by a
                           provider of a declared extension (extensions MAY add properties)
``id.unique``              feature ids are unique across the archive
``ref.*``                  ``level_id``, ``building_ids``, ``unit_id``, ``anchor_id``, ``address_id`` name
                           existing features of that type
``geom.valid``             polygons are valid, RFC 7946 winding (exterior counter-clockwise)
``geom.unit_in_level``     a unit lies within its level
``geom.opening_boundary``  an opening lies on the boundary of a unit of its level
``geom.fixture_in_unit``   a fixture lies inside a unit of its level
``geom.anchor_in_unit``    an anchor lies inside its unit
``geom.display_point``     a polygonal feature's display point lies inside it
========================== ================================================================================

Distances are in metres on a local equirectangular projection; :data:`TOL_M` absorbs the 7-decimal
rounding (about 1 cm) of WGS84 coordinates.
"""

from __future__ import annotations

import datetime as dt
import json
import math
import re
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jsonschema
import shapely
from shapely.geometry import shape
from shapely.geometry.base import BaseGeometry

TOL_M = 0.05
"""Tolerance of the geometric rules, metres."""
FEATURE_TYPES = (
    "address", "amenity", "anchor", "building", "detail", "fixture", "footprint", "geofence", "kiosk",
    "level", "occupant", "opening", "relationship", "section", "unit", "venue",
)  # fmt: skip
UUID = r"^[0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12}$"
LANGUAGE_TAG = r"^[A-Za-z]{2,3}(-[A-Za-z0-9]{1,8})*$"
EXTENSION = (
    r"^imdf:extension:([A-Za-z0-9][A-Za-z0-9._-]*):([A-Za-z0-9][A-Za-z0-9._-]*)#([A-Za-z0-9][A-Za-z0-9._-]*)$"
)


def _words(text: str) -> list[str]:
    return text.split()


CATEGORIES: dict[str, list[str]] = {
    "venue": _words(
        "airport airport.intl aquarium businesscampus casino communitycenter conventioncenter "
        "governmentfacility healthcarefacility hotel museum parkingfacility resort retailstore shoppingcenter "
        "stadium stripmall theater themepark trainstation transitstation university"
    ),
    "building": _words("parking transit transit.bus transit.train unspecified"),
    "footprint": _words("aerial ground subterranean"),
    "level": _words(
        "arrivals arrivals.domestic arrivals.intl departures departures.domestic departures.intl "
        "parking transit unspecified"
    ),
    "unit": _words(
        "auditorium brick classroom column concrete conferenceroom drywall elevator escalator "
        "fieldofplay firstaid fitnessroom foodservice footbridge glass huddleroom kitchen laboratory library "
        "lobby lounge mailroom mothersroom movietheater movingwalkway nonpublic office opentobelow parking "
        "phoneroom platform privatelounge ramp recreation restroom restroom.family restroom.female "
        "restroom.female.wheelchair restroom.male restroom.male.wheelchair restroom.transgender "
        "restroom.transgender.wheelchair restroom.unisex restroom.unisex.wheelchair restroom.wheelchair road "
        "room serverroom shower smokingarea stairs steps storage structure terrace theater unenclosedarea "
        "unspecified vegetation waitingroom walkway walkway.island wood"
    ),
    "opening": _words(
        "automobile bicycle emergencyexit pedestrian pedestrian.principal pedestrian.transit service"
    ),
    "fixture": _words(
        "baggagecarousel boardinggate.desk checkin.desk checkin.kiosk desk equipment furniture "
        "immigration.desk inspection.desk obstruction securityequipment stage vegetation wall"
    ),
    "restriction": _words("employeesonly restricted"),
    "accessibility": _words(
        "assisted.listening braille hearing hearingloop signlanginterpreter tactilepaving "
        "tdd trs volume wheelchair"
    ),
    "access_control": _words(
        "badgereader fingerprintreader guard keyaccess outofservice passwordaccess "
        "retinascanner voicerecognition"
    ),
    "door_type": _words(
        "movablepartition open revolving shutter sliding swinging turnstile "
        "turnstile.fullheight turnstile.waistheight"
    ),
    "door_material": _words("wood glass metal gate"),
}


def _null(s: dict[str, Any]) -> dict[str, Any]:
    return {"anyOf": [{"type": "null"}, s]}


def _enum(name: str) -> dict[str, Any]:
    return {"type": "string", "enum": CATEGORIES[name]}


_ID = {"type": "string", "pattern": UUID}
_LABELS = {
    "type": "object",
    "minProperties": 1,
    "propertyNames": {"pattern": LANGUAGE_TAG},
    "additionalProperties": {"type": "string", "minLength": 1},
}
_POINT = {
    "type": "object",
    "required": ["type", "coordinates"],
    "properties": {
        "type": {"const": "Point"},
        "coordinates": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
    },
}
_DOOR = {
    "type": "object",
    "required": ["type", "automatic", "material"],
    "properties": {
        "type": _null(_enum("door_type")),
        "automatic": {"type": ["boolean", "null"]},
        "material": _null(_enum("door_material")),
    },
}
_STR = {"type": ["string", "null"]}
_ACCESS = _null({"type": "array", "items": _enum("accessibility")})
_POLYGONAL = ["Polygon", "MultiPolygon"]
_PROPS: dict[str, tuple[list[str] | None, dict[str, Any]]] = {
    "venue": (_POLYGONAL, {
        "category": _enum("venue"), "restriction": _null(_enum("restriction")), "name": _LABELS,
        "alt_name": _null(_LABELS), "hours": _STR, "phone": _STR, "website": _STR, "display_point": _POINT,
        "address_id": _ID,
    }),
    "building": (None, {
        "category": _enum("building"), "restriction": _null(_enum("restriction")), "name": _null(_LABELS),
        "alt_name": _null(_LABELS), "display_point": _null(_POINT), "address_id": _null(_ID),
    }),
    "footprint": (_POLYGONAL, {
        "category": _enum("footprint"), "name": _null(_LABELS),
        "building_ids": {"type": "array", "items": _ID, "minItems": 1},
    }),
    "level": (_POLYGONAL, {
        "category": _enum("level"), "restriction": _null(_enum("restriction")), "outdoor": {"type": "boolean"},
        "ordinal": {"type": "integer"}, "name": _LABELS, "short_name": _LABELS,
        "display_point": _null(_POINT), "address_id": _null(_ID),
        "building_ids": _null({"type": "array", "items": _ID}),
    }),
    "unit": (_POLYGONAL, {
        "category": _enum("unit"), "restriction": _null(_enum("restriction")), "accessibility": _ACCESS,
        "name": _null(_LABELS), "alt_name": _null(_LABELS), "level_id": _ID, "display_point": _null(_POINT),
    }),
    "opening": (["LineString"], {
        "category": _enum("opening"), "accessibility": _ACCESS,
        "access_control": _null({"type": "array", "items": _enum("access_control")}), "door": _null(_DOOR),
        "name": _null(_LABELS), "alt_name": _null(_LABELS), "display_point": _null(_POINT), "level_id": _ID,
    }),
    "fixture": (_POLYGONAL, {
        "category": _enum("fixture"), "name": _null(_LABELS), "alt_name": _null(_LABELS),
        "anchor_id": _null(_ID), "level_id": _ID, "display_point": _null(_POINT),
    }),
    "anchor": (["Point"], {"address_id": _null(_ID), "unit_id": _ID}),
    "address": (None, {
        "address": {"type": "string", "minLength": 1}, "unit": _STR, "locality": {"type": "string", "minLength": 1},
        "province": _null({"type": "string", "pattern": r"^[A-Z]{2}-[A-Z0-9]{1,3}$"}),
        "country": {"type": "string", "pattern": r"^[A-Z]{2}$"}, "postal_code": _STR, "postal_code_ext": _STR,
        "postal_code_vanity": _STR,
    }),
}  # fmt: skip


def feature_schema(feature_type: str) -> dict[str, Any]:
    """The JSON Schema of one feature type: members, geometry type, every property key and its type."""
    geometry_types, props = _PROPS[feature_type]
    geometry: dict[str, Any] = (
        {"type": "null"}
        if geometry_types is None
        else {
            "type": "object",
            "required": ["type", "coordinates"],
            "properties": {"type": {"enum": geometry_types}},
        }
    )
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "type": "object",
        "required": ["id", "type", "feature_type", "geometry", "properties"],
        "properties": {
            "id": _ID,
            "type": {"const": "Feature"},
            "feature_type": {"type": "string"},
            "geometry": geometry,
            "properties": {"type": "object", "required": sorted(props), "properties": props},
        },
    }


SCHEMAS = {t: feature_schema(t) for t in _PROPS}
"""The per-feature JSON Schemas of the feature types an export of walk2map can hold."""


@dataclass(frozen=True, slots=True)
class Violation:
    """A broken rule: its name, the file, the feature (when one) and what is wrong."""

    rule: str
    file: str
    feature_id: str | None
    message: str


def read_archive(path: Path) -> dict[str, Any]:
    """An archive's files, name to parsed JSON."""
    with zipfile.ZipFile(path) as zf:
        return {name: json.loads(zf.read(name)) for name in zf.namelist()}


def _metres(geom: BaseGeometry, lat0_deg: float) -> BaseGeometry:
    k = math.pi / 180 * 6_371_008.8
    c = math.cos(math.radians(lat0_deg))
    return shapely.transform(geom, lambda xy: xy * [k * c, k])


class _Checker:
    def __init__(self, files: Mapping[str, Any]) -> None:
        self.files = files
        self.found: list[Violation] = []
        self.by_type: dict[str, list[dict[str, Any]]] = {}
        self.ids: dict[str, str] = {}
        self.malformed: set[int] = set()  # features that broke their schema: no geometric rules on them

    def fail(self, rule: str, file: str, fid: str | None, message: str) -> None:
        self.found.append(Violation(rule, file, fid, message))

    def manifest(self) -> list[str]:
        m = self.files.get("manifest.json")
        if not isinstance(m, dict):
            self.fail("archive.files", "manifest.json", None, "no manifest.json object")
            return []
        if m.get("version") != "1.0.0":
            self.fail("manifest.version", "manifest.json", None, f"version {m.get('version')!r}, not '1.0.0'")
        try:
            dt.datetime.fromisoformat(str(m.get("created", "")).replace("Z", "+00:00"))
        except ValueError:
            self.fail(
                "manifest.created", "manifest.json", None, f"created {m.get('created')!r} is no DATE-TIME"
            )
        if not re.match(LANGUAGE_TAG, str(m.get("language", ""))):
            self.fail("manifest.language", "manifest.json", None, f"language {m.get('language')!r}")
        ext = m.get("extensions")
        if ext is not None and (
            not isinstance(ext, list) or not all(re.match(EXTENSION, str(e)) for e in ext)
        ):
            self.fail("manifest.extensions", "manifest.json", None, f"extensions {ext!r}")
        return [re.match(EXTENSION, e).group(1) for e in ext or [] if re.match(EXTENSION, str(e))]  # type: ignore[union-attr]

    def features(self, providers: list[str]) -> None:
        for name, doc in self.files.items():
            if name == "manifest.json":
                continue
            ftype = name.removesuffix(".geojson")
            if not name.endswith(".geojson") or ftype not in FEATURE_TYPES:
                self.fail("archive.files", name, None, "not manifest.json or <feature_type>.geojson")
                continue
            if not (
                isinstance(doc, dict)
                and doc.get("type") == "FeatureCollection"
                and isinstance(doc.get("features"), list)
            ):
                self.fail("archive.files", name, None, "not a FeatureCollection")
                continue
            for f in doc["features"]:
                self.feature(name, ftype, f, providers)

    def feature(self, name: str, ftype: str, f: Any, providers: list[str]) -> None:
        fid = f.get("id") if isinstance(f, dict) else None
        if isinstance(fid, str):
            if fid in self.ids:
                self.fail("id.unique", name, fid, f"id also in {self.ids[fid]}")
            self.ids[fid] = name
        if not isinstance(f, dict) or f.get("feature_type") != ftype:
            self.fail(
                "feature.type",
                name,
                fid,
                f"feature_type {f.get('feature_type') if isinstance(f, dict) else f!r}",
            )
            return
        if ftype in SCHEMAS:
            for err in jsonschema.Draft202012Validator(SCHEMAS[ftype]).iter_errors(f):
                self.fail(
                    "feature.schema", name, fid, f"{'/'.join(map(str, err.absolute_path))}: {err.message}"
                )
                where = list(err.absolute_path)
                if where[:1] == ["geometry"] or where[:2] == ["properties", "display_point"]:
                    self.malformed.add(id(f))
            known = _PROPS[ftype][1]
            for key in f.get("properties") or {}:
                if key not in known and key.split(":")[0] not in providers:
                    self.fail(
                        "feature.extension",
                        name,
                        fid,
                        f"property {key!r} is neither IMDF's nor a declared extension's",
                    )
        self.by_type.setdefault(ftype, []).append(f)

    def refs(self) -> None:
        ids = {t: {f["id"] for f in fs} for t, fs in self.by_type.items()}

        def ref(f: dict[str, Any], key: str, target: str) -> None:
            values = f["properties"].get(key)
            for v in values if isinstance(values, list) else [values]:
                if v is not None and v not in ids.get(target, set()):
                    self.fail(
                        f"ref.{key}",
                        f"{f['feature_type']}.geojson",
                        f.get("id"),
                        f"{key} {v!r} names no {target}",
                    )

        for fs in self.by_type.values():
            for f in fs:
                p = f.get("properties") or {}
                for key, target in (("level_id", "level"), ("building_ids", "building"), ("unit_id", "unit"),
                                    ("anchor_id", "anchor"), ("address_id", "address")):  # fmt: skip
                    if key in p:
                        ref(f, key, target)

    def geometry(self) -> None:
        shapes = {
            t: [(f, shape(f["geometry"])) for f in fs if f.get("geometry") and id(f) not in self.malformed]
            for t, fs in self.by_type.items()
        }
        pts = [g.centroid for fs in shapes.values() for _, g in fs]
        if not pts:
            return
        lat0 = pts[0].y
        m = {t: [(f, _metres(g, lat0)) for f, g in fs] for t, fs in shapes.items()}
        for t, fs in m.items():
            for f, g in fs:
                if g.geom_type in _POLYGONAL:
                    polys = getattr(g, "geoms", [g])
                    if not g.is_valid or not all(
                        p.exterior.is_ccw and not any(r.is_ccw for r in p.interiors) for p in polys
                    ):
                        self.fail(
                            "geom.valid", f"{t}.geojson", f["id"], "invalid polygon or not RFC 7946 winding"
                        )
                    dp = f["properties"].get("display_point")
                    if dp and not g.buffer(TOL_M).contains(_metres(shape(dp), lat0)):
                        self.fail("geom.display_point", f"{t}.geojson", f["id"], "display point outside")
        levels = {f["id"]: g for f, g in m.get("level", [])}
        units = m.get("unit", [])
        by_id = {f["id"]: g for f, g in units}
        for f, g in units:
            lv = levels.get(f["properties"].get("level_id"))
            if lv is not None and not lv.buffer(TOL_M).contains(g):
                self.fail("geom.unit_in_level", "unit.geojson", f["id"], "unit outside its level")

        def level_units(f: dict[str, Any]) -> list[BaseGeometry]:
            return [g for u, g in units if u["properties"].get("level_id") == f["properties"].get("level_id")]

        for f, g in m.get("opening", []):
            if not any(u.boundary.buffer(TOL_M).contains(g) for u in level_units(f)):
                self.fail(
                    "geom.opening_boundary", "opening.geojson", f["id"], "on no unit boundary of its level"
                )
        for f, g in m.get("fixture", []):
            if not any(u.buffer(TOL_M).contains(g) for u in level_units(f)):
                self.fail("geom.fixture_in_unit", "fixture.geojson", f["id"], "inside no unit of its level")
        for f, g in m.get("anchor", []):
            u = by_id.get(f["properties"].get("unit_id"))
            if u is not None and not u.buffer(TOL_M).contains(g):
                self.fail("geom.anchor_in_unit", "anchor.geojson", f["id"], "outside its unit")


def check_files(files: Mapping[str, Any]) -> list[Violation]:
    """Every rule broken by an archive's files (name to parsed JSON); empty when it follows them all."""
    c = _Checker(files)
    providers = c.manifest()
    c.features(providers)
    c.refs()
    c.geometry()
    return c.found


def check_archive(path: Path) -> list[Violation]:
    """:func:`check_files` of the archive at ``path``."""
    return check_files(read_archive(path))
