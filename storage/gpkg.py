"""A building's current plans out to a GeoPackage: one layer per kind of plan feature, WGS84.

Layers (EPSG:4326, lon/lat): ``units`` (the room footprints, Polygon), ``doors`` (LineString),
``furniture`` (Polygon) and ``walls`` (LineString: the footprint edges less the doors; IMDF has no
walls, the GeoPackage keeps them). Every feature has ``id`` (the UUID the IMDF export gives the same
unit, opening or fixture; walls get their own), ``room_key``, ``site``, ``building``, ``kind``,
``version`` (the plan version), ``model_version``, ``confidence`` and ``plan_feature`` (the id of the
feature in the room's plan GeoJSON). The same rooms as the IMDF export are left out (no georeference,
no plan yet).

GDAL writes the file, through pyogrio (the ``gis`` extra).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from storage.export_files import check_out_path, write_atomic
from storage.extras import import_extra
from storage.imdf import BuildingExport, ExportSummary, feature_id

__all__ = ["LAYERS", "gpkg_layers", "write_gpkg"]

LAYERS: dict[str, tuple[str, str, str]] = {
    "units": ("footprint", "unit", "Polygon"),
    "doors": ("door", "opening", "LineString"),
    "furniture": ("furniture", "fixture", "Polygon"),
    "walls": ("wall", "wall", "LineString"),
}
"""Layer name to (plan feature kind, kind of its export id, geometry type)."""
FIELDS = (
    "id",
    "room_key",
    "site",
    "building",
    "kind",
    "version",
    "model_version",
    "confidence",
    "plan_feature",
)
_DTYPES = {"version": np.int64, "confidence": np.float64}


def gpkg_layers(export: BuildingExport) -> dict[str, tuple[list[bytes], dict[str, list[Any]]]]:
    """Each layer's WKB geometries and field columns (:data:`FIELDS`), rooms in order, features in plan order."""
    layers: dict[str, tuple[list[bytes], dict[str, list[Any]]]] = {}
    for layer, (kind, id_kind, _) in LAYERS.items():
        wkb: list[bytes] = []
        cols: dict[str, list[Any]] = {f: [] for f in FIELDS}
        for room in export.rooms:
            for k, feat in room.features(kind):
                wkb.append(shapely.to_wkb(shapely.from_geojson(json.dumps(feat["geometry"]))))
                row = {
                    "id": feature_id(export, room.info.room_key, id_kind, k),
                    "room_key": room.info.room_key,
                    "site": export.site,
                    "building": export.building,
                    "kind": kind,
                    "version": room.stored.version,
                    "model_version": room.stored.summary.model_version,
                    "confidence": float(feat["properties"]["confidence"]),
                    "plan_feature": str(feat["id"]),
                }
                for f in FIELDS:
                    cols[f].append(row[f])
        layers[layer] = (wkb, cols)
    return layers


def _write_layers(path: Path, layers: dict[str, tuple[list[bytes], dict[str, list[Any]]]]) -> None:
    pyogrio = import_extra("pyogrio", "gis")
    for n, (layer, (wkb, cols)) in enumerate(layers.items()):
        pyogrio.raw.write(
            path,
            np.array(wkb, dtype=object),
            [np.array(cols[f], dtype=_DTYPES.get(f, object)) for f in FIELDS],
            list(FIELDS),
            layer=layer,
            driver="GPKG",
            geometry_type=LAYERS[layer][2],
            crs="EPSG:4326",
            encoding="UTF-8",
            promote_to_multi=False,
            append=n > 0,
        )


def write_gpkg(export: BuildingExport, out: Path, protected: Iterable[Path | None] = ()) -> ExportSummary:
    """Write the GeoPackage of ``export`` to ``out`` (``.gpkg``), atomically; counts are per layer.

    Raises
    ------
    InvalidInputError
        ``out`` is a folder, not a ``.gpkg`` or a ``protected`` file (:func:`storage.export_files.check_out_path`).
    MissingExtraError
        pyogrio is not installed: ``pip install 'walk2map[gis]'``.
    """
    check_out_path(out, ".gpkg", protected)
    import_extra("pyogrio", "gis")  # before any file is touched
    layers = gpkg_layers(export)
    write_atomic(out, lambda tmp: _write_layers(tmp, layers), tmp_suffix=".gpkg")
    return ExportSummary(out, {name: len(wkb) for name, (wkb, _) in layers.items()}, export.left_out)
