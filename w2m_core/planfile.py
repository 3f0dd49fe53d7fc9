"""Plan GeoJSON: writing a :class:`~w2m_core.types.Plan` and reading it back.

The format is a public interface (``docs/contracts.md``, "Plan GeoJSON"). A plan file is a GeoJSON
``FeatureCollection`` whose features each carry ``properties.kind`` and ``properties.confidence``
(in [0, 1]):

- ``footprint``: exactly one ``Polygon``, the interior space enclosed by the walls;
- ``door``: one 2-point ``LineString`` per door, on the footprint boundary;
- ``furniture``: ``Polygon`` or ``MultiPolygon``, inside the footprint (writers emit one ``Polygon``
  feature per furniture polygon);
- ``wall``: one straight 2-point ``LineString`` per wall, the footprint's boundary less its doors
  (:func:`footprint_walls`); writers emit them last, with the footprint's confidence.

Every feature written has a stable ``id``, ``"{prefix}{kind}-{k}"`` (``k`` counts within its kind).
Coordinates are metres in the frame of the (first) input walk, rounded to 1 mm, polygons in RFC 7946
winding (exterior counter-clockwise, holes clockwise); the legacy ``crs`` member names a local
engineering CRS in metres (:func:`local_crs_wkt`; GDAL honours it). The collection's ``properties`` carry
``model_version``, ``cell_size_m``, ``n_walks``, the ``grid_transform`` (walk frame to grid frame) and
every JSON-serialisable entry of ``Plan.extra``. Features of unknown kinds are kept aside by the
reader, so files from newer writers still read.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.validation import explain_validity

from w2m_core.errors import InvalidInputError, PlanNotFoundError
from w2m_core.geojson import DIGITS, WGS84_DIGITS, geojson_geometries, geojson_geometry, round_xy
from w2m_core.types import Plan

__all__ = [
    "FEATURE_KINDS",
    "WGS84_DIGITS",
    "PlanFeatures",
    "PlanNotFoundError",
    "footprint_walls",
    "geojson_geometries",
    "geojson_geometry",
    "local_crs_wkt",
    "plan_features_from_geojson",
    "plan_to_geojson",
    "read_plan_geojson",
    "write_plan_geojson",
]

FEATURE_KINDS: tuple[str, ...] = ("footprint", "door", "furniture", "wall")
"""The feature kinds a plan file defines."""

_RESERVED = ("model_version", "cell_size_m", "n_walks", "n_cells", "grid_transform", "crs")

PathLike = str | os.PathLike[str]


@dataclass(frozen=True, slots=True, eq=False)
class PlanFeatures:
    """The geometry and confidences of a plan file.

    Attributes
    ----------
    footprint : the room's interior, metres, in the file's frame.
    doors : one 2-point segment per door, in file order.
    furniture : every furniture polygon (parts of a ``MultiPolygon`` feature become separate
        polygons), in file order; empty when there is none.
    footprint_confidence : in [0, 1].
    door_confidences : in [0, 1], one per door.
    furniture_confidences : in [0, 1], one per polygon of ``furniture.geoms``.
    properties : the collection's ``properties`` (``model_version``, ``cell_size_m``, ``n_walks`` ...).
    extra_features : features of kinds this reader does not know, as parsed JSON, untouched.
    walls : one segment per ``wall`` feature, in file order (empty for files without walls).
    wall_confidences : in [0, 1], one per wall.
    """

    footprint: Polygon
    doors: tuple[LineString, ...]
    furniture: MultiPolygon
    footprint_confidence: float
    door_confidences: tuple[float, ...]
    furniture_confidences: tuple[float, ...]
    properties: dict[str, Any] = field(default_factory=dict)
    extra_features: tuple[dict[str, Any], ...] = ()
    walls: tuple[LineString, ...] = ()
    wall_confidences: tuple[float, ...] = ()

    @property
    def model_version(self) -> str | None:
        """``properties.model_version`` when present."""
        return None if (v := self.properties.get("model_version")) is None else str(v)

    @property
    def cell_size_m(self) -> float | None:
        """``properties.cell_size_m`` when present."""
        return None if (v := self.properties.get("cell_size_m")) is None else float(v)

    @property
    def n_walks(self) -> int | None:
        """``properties.n_walks`` when present."""
        return None if (v := self.properties.get("n_walks")) is None else int(v)


# ---------------------------------------------------------------------------------------- writing
def local_crs_wkt(frame: str = "walk") -> str:
    """WKT2 of a local engineering CRS in metres, for a file in a local (walk or room) frame.

    GDAL reads it from the legacy GeoJSON ``crs`` member (``SetFromUserInput``) as a ``LOCAL_CS``
    in metres, neither geographic nor projected, so a GIS never takes the metres for degrees.
    """
    name = f"walk2map {frame} frame (local metres, not georeferenced)"
    axes = ",".join(
        f'AXIS["{a}",unspecified,ORDER[{k}],LENGTHUNIT["metre",1]]' for k, a in ((1, "x"), (2, "y"))
    )
    return f'ENGCRS["{name}",EDATUM["walk2map {frame} frame"],CS[Cartesian,2],{axes}]'


def footprint_walls(
    footprint: Polygon, doors: Sequence[LineString] = (), tol_m: float = 1e-3
) -> tuple[LineString, ...]:
    """The walls of a footprint: each straight edge of its rings, less the doors on it.

    Rings are taken with the RFC 7946 winding (exterior counter-clockwise, then each hole clockwise),
    each from its first vertex; a door lies on an edge when both its ends are within ``tol_m`` of it,
    and an edge a door interrupts gives one wall on each side of it. Pieces no longer than ``tol_m``
    are dropped.

    >>> [w.length for w in footprint_walls(Polygon([(0, 0), (4, 0), (4, 3), (0, 3)]),
    ...                                    [LineString([(1, 0), (2, 0)])])]
    [1.0, 2.0, 3.0, 4.0, 3.0]
    """
    poly = shapely.orient_polygons(footprint.simplify(0.0))
    end_xy = [np.asarray(d.coords, dtype=np.float64)[[0, -1], :2] for d in doors]
    ends = shapely.points(np.concatenate(end_xy) if end_xy else np.zeros((0, 2)))
    walls: list[LineString] = []
    for ring in (poly.exterior, *poly.interiors):
        xy = np.asarray(ring.coords)[:, :2]
        edges = shapely.linestrings(np.stack([xy[:-1], xy[1:]], axis=1))
        lengths = shapely.length(edges)
        # per edge and door end: distance and position along the edge (GEOS, as edge.distance/project)
        dist = shapely.distance(edges[:, None], ends[None, :]).reshape(len(edges), -1, 2)
        along = shapely.line_locate_point(edges[:, None], ends[None, :]).reshape(len(edges), -1, 2)
        pieces: list[tuple[int, float, float]] = []
        for k, length in enumerate(lengths.tolist()):
            on = [sorted(a) for a, d in zip(along[k].tolist(), dist[k], strict=True) if d.max() <= tol_m]
            t = 0.0
            for t0, t1 in [*sorted(on), [length, length]]:
                if t0 - t > tol_m:
                    pieces.append((k, t, t0))
                t = max(t, t1)
        if pieces:
            k_, a_, b_ = (np.asarray(v) for v in zip(*pieces, strict=True))
            pa = shapely.get_coordinates(shapely.line_interpolate_point(edges[k_], a_))
            pb = shapely.get_coordinates(shapely.line_interpolate_point(edges[k_], b_))
            walls.extend(shapely.linestrings(np.stack([pa, pb], axis=1)).tolist())
    return tuple(walls)


def _door_coords(door: LineString, k: int) -> list[list[float]]:
    xy = np.asarray(door.coords, dtype=np.float64)[:, :2]
    if xy.shape[0] < 2 or door.length == 0:
        raise InvalidInputError(f"door {k} is degenerate ({xy.shape[0]} points, length {door.length:g} m)")
    a, b = xy[0], xy[-1]
    if xy.shape[0] > 2:
        d = b - a
        off = np.abs(d[0] * (xy[:, 1] - a[1]) - d[1] * (xy[:, 0] - a[0])) / float(np.hypot(*d))
        if off.max() > 10.0**-DIGITS:
            raise InvalidInputError(
                f"door {k} is not straight (a point lies {off.max():.3f} m off its chord); split it "
                "into one LineString per straight door"
            )
    out: list[list[float]] = round_xy(np.stack([a, b])).tolist()
    return out


def _jsonable(value: Any) -> tuple[bool, Any]:
    """(ok, value converted to plain JSON types) for a ``Plan.extra`` entry."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    elif isinstance(value, tuple):
        value = list(value)
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError):
        return False, None
    return True, value


def _normalise_crs(crs: str) -> str:
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        c = CRS.from_user_input(crs)
    except CRSError as exc:
        raise InvalidInputError(
            f"crs={crs!r} is not a coordinate reference system pyproj knows ({exc})"
        ) from exc
    if not c.is_projected or any(ax.unit_name not in ("metre", "meter") for ax in c.axis_info[:2]):
        raise InvalidInputError(
            f"crs={crs!r} is not a projected CRS in metres; plan coordinates are metres, so name "
            "the projected CRS the walk was recorded in (for example a UTM zone, 'EPSG:32632')"
        )
    auth = c.to_authority()
    return f"{auth[0]}:{auth[1]}" if auth else str(c.to_string())


def plan_to_geojson(
    plan: Plan, crs: str | None = None, *, id_prefix: str = "", frame: str = "walk"
) -> dict[str, Any]:
    """The plan as a GeoJSON ``FeatureCollection`` (a dict ready for ``json.dump``).

    Parameters
    ----------
    plan : the plan; its geometries are in the walk frame, metres, and are written as they are.
    crs : optional name of the projected CRS (metres) that the walk frame *is*, e.g. ``"EPSG:32632"``
        when the walk was recorded in UTM coordinates. The coordinates are not transformed; the CRS is
        recorded as a legacy GeoJSON ``crs`` member and as ``properties.crs``. Omit it for a local
        frame: the ``crs`` member then names the local engineering CRS :func:`local_crs_wkt` of
        ``frame`` (``"walk"``, or ``"room"`` for a stored plan).
    id_prefix : put before every feature ``id`` (``"{id_prefix}{kind}-{k}"``), e.g. the room and
        version of a stored plan.

    Returns
    -------
    dict
        ``{"type": "FeatureCollection", "properties": {...}, "features": [...]}``: one ``footprint``
        Polygon, one ``door`` LineString per door, one ``furniture`` Polygon per furniture polygon,
        one ``wall`` LineString per wall; coordinates rounded to 1 mm.

    Raises
    ------
    InvalidInputError
        The footprint is empty, a door is degenerate or not straight, or ``crs`` is not a projected
        CRS in metres.
    """
    if plan.footprint.is_empty:
        raise InvalidInputError("the plan's footprint is empty; there is nothing to write")

    def feature(kind: str, k: int, conf: float, geometry: dict[str, Any], **size: float) -> dict[str, Any]:
        props = {"kind": kind, "confidence": float(conf), **{n: round(v, 4) for n, v in size.items()}}
        return {"type": "Feature", "id": f"{id_prefix}{kind}-{k}", "properties": props, "geometry": geometry}

    fp = plan.footprint
    features = [feature("footprint", 0, plan.footprint_confidence, geojson_geometry(fp), area_m2=fp.area)]
    for k, (door, conf) in enumerate(zip(plan.doors, plan.door_confidences, strict=True)):
        xy = _door_coords(door, k)
        line = {"type": "LineString", "coordinates": xy}
        features.append(feature("door", k, conf, line, width_m=math.dist(xy[0], xy[1])))
    furniture = list(plan.furniture.geoms)
    shapes = zip(furniture, geojson_geometries(furniture), plan.furniture_confidences, strict=True)
    for k, (poly, geometry, conf) in enumerate(shapes):
        features.append(feature("furniture", k, conf, geometry, area_m2=poly.area))
    walls = footprint_walls(fp, plan.doors)
    for k, (wall, line) in enumerate(zip(walls, geojson_geometries(walls), strict=True)):
        features.append(feature("wall", k, plan.footprint_confidence, line, length_m=wall.length))
    t = plan.transform
    props: dict[str, Any] = {} if plan.registration is None else plan.registration.to_properties()
    for key, value in plan.extra.items():
        ok, v = _jsonable(value)
        if ok and isinstance(key, str) and key not in _RESERVED:
            props[key] = v
    props.update(model_version=str(plan.model_version), cell_size_m=float(plan.cell_size_m))
    props.update(n_walks=int(plan.n_walks), n_cells=int(plan.grid.n_cells))
    props["grid_transform"] = {
        "rotation_rad": float(t.rotation_rad),
        "pivot_walk_m": [float(t.pivot_from_m[0]), float(t.pivot_from_m[1])],
        "pivot_grid_m": [float(t.pivot_to_m[0]), float(t.pivot_to_m[1])],
    }
    name = local_crs_wkt(frame) if crs is None else _normalise_crs(crs)
    if crs is not None:
        props["crs"] = name
    crs_member = {"type": "name", "properties": {"name": name}}
    return {"type": "FeatureCollection", "crs": crs_member, "properties": props, "features": features}


def write_plan_geojson(plan: Plan, path: PathLike, crs: str | None = None) -> Path:
    """Write :func:`plan_to_geojson` of ``plan`` to ``path`` (UTF-8 JSON, renamed into place); return it."""
    p = Path(path)
    text = json.dumps(plan_to_geojson(plan, crs=crs), allow_nan=False)
    tmp = p.with_name(f".{p.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(text + "\n", encoding="utf-8")
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return p


# ---------------------------------------------------------------------------------------- reading
def _positions(coords: Any, depth: int, where: str) -> Any:
    """Check nested coordinate arrays of the given depth (1 = one position) hold finite numbers."""
    if depth == 1:
        ok = (
            isinstance(coords, list)
            and len(coords) >= 2
            and all(
                isinstance(c, int | float) and not isinstance(c, bool) and math.isfinite(c) for c in coords
            )
        )
        if not ok:
            raise InvalidInputError(f"{where}: {coords!r} is not a position [x, y] of finite numbers")
        return coords[:2]
    if not isinstance(coords, list):
        raise InvalidInputError(f"{where}: coordinates must be nested lists, got {type(coords).__name__}")
    return [_positions(c, depth - 1, where) for c in coords]


def _polygon_from(rings: list[Any], where: str) -> Polygon:
    if not rings:
        raise InvalidInputError(f"{where}: a Polygon needs at least an exterior ring")
    for r in rings:
        if len(r) < 4:
            raise InvalidInputError(f"{where}: a polygon ring needs at least 4 positions, got {len(r)}")
    poly = Polygon(rings[0], rings[1:])
    if not poly.is_valid:
        raise InvalidInputError(f"{where}: the polygon is invalid ({explain_validity(poly)})")
    if poly.is_empty or poly.area <= 0:
        raise InvalidInputError(f"{where}: the polygon has no area")
    return poly


def _confidence(props: dict[str, Any], where: str) -> float:
    c = props.get("confidence")
    if isinstance(c, bool) or not isinstance(c, int | float) or not math.isfinite(c) or not 0.0 <= c <= 1.0:
        raise InvalidInputError(f"{where}: properties.confidence must be a number in [0, 1], got {c!r}")
    return float(c)


def plan_features_from_geojson(
    obj: dict[str, Any], *, source: str = "plan GeoJSON", strict: bool = False, tol_m: float = 0.01
) -> PlanFeatures:
    """Validate a plan ``FeatureCollection`` and return its geometry.

    Parameters
    ----------
    obj : the parsed GeoJSON.
    source : how to name the input in error messages (a file name).
    strict : also check that every door and wall lies on the footprint boundary and every furniture
        polygon inside the footprint, within ``tol_m``.
    tol_m : tolerance of the ``strict`` checks, metres.

    Returns
    -------
    PlanFeatures

    Raises
    ------
    InvalidInputError
        The input breaks the contract; the message names ``source`` and the feature index.
    """
    if not isinstance(obj, dict) or obj.get("type") != "FeatureCollection":
        got = obj.get("type") if isinstance(obj, dict) else type(obj).__name__
        raise InvalidInputError(f"{source}: expected a GeoJSON FeatureCollection, got {got!r}")
    feats = obj.get("features")
    if not isinstance(feats, list):
        raise InvalidInputError(f"{source}: 'features' must be a list")
    props = obj.get("properties") or {}
    if not isinstance(props, dict):
        raise InvalidInputError(f"{source}: the collection's 'properties' must be an object")

    found: dict[str, list[tuple[int, Any, float]]] = {kind: [] for kind in FEATURE_KINDS}
    extra: list[dict[str, Any]] = []
    for k, f in enumerate(feats):
        where = f"{source} feature {k}"
        if not isinstance(f, dict) or f.get("type") != "Feature":
            raise InvalidInputError(f"{where}: expected a GeoJSON Feature")
        fprops = f.get("properties")
        if not isinstance(fprops, dict) or not isinstance(fprops.get("kind"), str) or not fprops["kind"]:
            raise InvalidInputError(
                f"{where}: properties.kind is missing; use one of {', '.join(FEATURE_KINDS)}"
            )
        kind = fprops["kind"]
        if kind not in FEATURE_KINDS:
            extra.append(f)
            continue
        where = f"{where} (kind {kind!r})"
        conf = _confidence(fprops, where)
        geom = f.get("geometry")
        if not isinstance(geom, dict):
            raise InvalidInputError(f"{where}: the geometry is missing")
        gtype = geom.get("type")
        coords = geom.get("coordinates")
        if kind == "footprint":
            if gtype != "Polygon":
                raise InvalidInputError(f"{where}: a footprint must be a Polygon, got {gtype!r}")
            found[kind].append((k, _polygon_from(_positions(coords, 3, where), where), conf))
        elif kind in ("door", "wall"):
            if gtype != "LineString":
                raise InvalidInputError(f"{where}: a {kind} must be a LineString, got {gtype!r}")
            pts = _positions(coords, 2, where)
            if kind == "door" and len(pts) != 2:
                raise InvalidInputError(
                    f"{where}: a door must be a 2-point LineString, got {len(pts)} points"
                )
            line = LineString(pts)
            if line.length == 0:
                raise InvalidInputError(f"{where}: the {kind} has zero length")
            found[kind].append((k, line, conf))
        else:
            if gtype == "Polygon":
                polys = [_polygon_from(_positions(coords, 3, where), where)]
            elif gtype == "MultiPolygon":
                polys = [_polygon_from(p, where) for p in _positions(coords, 4, where)]
            else:
                raise InvalidInputError(
                    f"{where}: furniture must be a Polygon or MultiPolygon, got {gtype!r}"
                )
            found[kind].extend((k, p, conf) for p in polys)

    footprints = found["footprint"]
    if len(footprints) != 1:
        at = ", ".join(str(k) for k, _, _ in footprints)
        raise InvalidInputError(
            f"{source}: expected exactly one footprint feature, found {len(footprints)}"
            + (f" (features {at})" if footprints else "")
        )
    _, footprint, fp_conf = footprints[0]
    if strict:
        edge, region = footprint.boundary.buffer(tol_m), footprint.buffer(tol_m)
        for kind, zone, what in (
            ("door", edge, "is not on the footprint boundary"),
            ("furniture", region, "is not inside the footprint"),
            ("wall", edge, "is not on the footprint boundary"),
        ):
            for k, g, _ in found[kind]:
                if not zone.covers(g):
                    raise InvalidInputError(f"{source} feature {k} (kind {kind!r}): the {kind} {what}")
    return PlanFeatures(
        footprint=footprint,
        doors=tuple(g for _, g, _ in found["door"]),
        furniture=MultiPolygon([g for _, g, _ in found["furniture"]]),
        footprint_confidence=fp_conf,
        door_confidences=tuple(c for _, _, c in found["door"]),
        furniture_confidences=tuple(c for _, _, c in found["furniture"]),
        properties=dict(props),
        extra_features=tuple(extra),
        walls=tuple(g for _, g, _ in found["wall"]),
        wall_confidences=tuple(c for _, _, c in found["wall"]),
    )


def read_plan_geojson(path: PathLike, *, strict: bool = False) -> PlanFeatures:
    """Read and validate a plan GeoJSON file.

    Parameters
    ----------
    path : the file.
    strict : see :func:`plan_features_from_geojson`.

    Returns
    -------
    PlanFeatures

    Raises
    ------
    PlanNotFoundError
        The file does not exist.
    InvalidInputError
        The file is not JSON or breaks the contract; the message names the file and the feature index.
    """
    p = Path(path)
    if not p.exists():
        raise PlanNotFoundError(f"{p}: no such plan file; check the path")
    try:
        obj = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InvalidInputError(
            f"{p} line {exc.lineno} column {exc.colno}: not valid JSON ({exc.msg})"
        ) from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"{p}: cannot read the plan file ({exc})") from exc
    return plan_features_from_geojson(obj, source=str(p), strict=strict)
