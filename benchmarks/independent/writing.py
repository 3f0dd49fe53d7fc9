"""Writing a data set: walk CSVs, truth GeoJSON (as in docs/contracts.md), the manifest."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import MultiPolygon, Polygon, mapping
from shapely.geometry.polygon import orient

from .generate import RoomSample

MODEL_VERSION = "independent-truth"
GENERATOR_VERSION = "1"


def write_walk_csv(path: Path, t_s: np.ndarray, xy_m: np.ndarray) -> None:
    """Write a walk as ``t_s,x_m,y_m`` (seconds, metres).

    Parameters
    ----------
    path : Path
        Output file.
    t_s : numpy.ndarray
        Sample times, seconds.
    xy_m : numpy.ndarray
        ``(n, 2)`` positions, metres.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = np.column_stack([t_s, xy_m])
    with path.open("w", encoding="utf-8", newline="\n") as fh:
        fh.write("t_s,x_m,y_m\n")
        np.savetxt(fh, rows, fmt=("%.2f", "%.4f", "%.4f"), delimiter=",")


def _rounded(geom: dict[str, Any], ndigits: int = 4) -> dict[str, Any]:
    """GeoJSON geometry with coordinates rounded (nested tuples become lists)."""

    def walk(c: Any) -> Any:
        if isinstance(c, (list, tuple)) and c and isinstance(c[0], (int, float)):
            return [round(float(v), ndigits) for v in c]
        return [walk(v) for v in c]

    return {"type": geom["type"], "coordinates": walk(geom["coordinates"])}


def _ccw(geom: Polygon | MultiPolygon) -> Polygon | MultiPolygon:
    """Counter-clockwise exteriors (holes clockwise)."""
    if isinstance(geom, MultiPolygon):
        return MultiPolygon([orient(g, 1.0) for g in geom.geoms])
    return orient(geom, 1.0)


def truth_geojson(room: RoomSample, seed: int) -> dict[str, Any]:
    """The ground-truth plan of a room as a GeoJSON FeatureCollection (room frame).

    Parameters
    ----------
    room : RoomSample
        The generated room.
    seed : int
        Data-set seed (recorded).

    Returns
    -------
    dict
        The FeatureCollection.
    """
    features: list[dict[str, Any]] = [
        {
            "type": "Feature",
            "geometry": _rounded(mapping(_ccw(room.footprint))),
            "properties": {"kind": "footprint", "confidence": 1.0},
        }
    ]
    for door in room.doors:
        features.append(
            {
                "type": "Feature",
                "geometry": _rounded(mapping(door.line())),
                "properties": {
                    "kind": "door",
                    "confidence": 1.0,
                    "width_m": round(door.width_m, 3),
                },
            }
        )
    for piece in room.pieces:
        if piece.polygon.is_empty:
            continue
        features.append(
            {
                "type": "Feature",
                "geometry": _rounded(mapping(_ccw(piece.polygon))),
                "properties": {
                    "kind": "furniture",
                    "confidence": 1.0,
                    "furniture_type": piece.kind,
                    "against_wall": piece.edge_index >= 0,
                },
            }
        )
    props: dict[str, Any] = {
        "model_version": MODEL_VERSION,
        "cell_size_m": 0.25,
        "n_walks": 1,
        "family": room.family,
        "behaviour": room.behaviour,
        "ends_at_doors": room.ends_at_doors,
        "start_at_door": room.door_ends[0],
        "end_at_door": room.door_ends[1],
        "area_m2": round(room.footprint.area, 4),
        "furniture_fraction": round(room.furniture_fraction, 4),
        "duration_s": round(float(room.t_s[-1] - room.t_s[0]), 2),
        "cruise_speed_mps": round(room.cruise_mps, 3),
        "generator": "benchmarks.independent",
        "generator_version": GENERATOR_VERSION,
        "seed": seed,
        "room": room.name,
        "odometry": room.errors is not None,
    }
    if room.errors is not None:
        props.update(room.errors.as_properties())
    return {"type": "FeatureCollection", "properties": props, "features": features}


def manifest_entry(room: RoomSample) -> dict[str, Any]:
    """The per-room line of the manifest."""
    return {
        "room": room.name,
        "family": room.family,
        "behaviour": room.behaviour,
        "ends_at_doors": room.ends_at_doors,
        "n_doors": len(room.doors),
        "n_furniture": len(room.pieces),
        "area_m2": round(room.footprint.area, 3),
        "furniture_fraction": round(room.furniture_fraction, 4),
        "n_samples": len(room.t_s),
    }


def write_room(out_dir: Path, room: RoomSample, seed: int) -> None:
    """Write one room's walk(s) and truth under ``out_dir``."""
    write_walk_csv(out_dir / "walks" / f"{room.name}.csv", room.t_s, room.walk_xy_m)
    if room.errors is not None:
        write_walk_csv(out_dir / "walks-true" / f"{room.name}.csv", room.t_s, room.true_xy_m)
    truth_path = out_dir / "truth" / f"{room.name}.geojson"
    truth_path.parent.mkdir(parents=True, exist_ok=True)
    truth_path.write_text(json.dumps(truth_geojson(room, seed)), encoding="utf-8")


def write_manifest(out_dir: Path, options: dict[str, Any], entries: list[dict[str, Any]]) -> None:
    """Write ``manifest.json``: the generator, its options and one entry per room."""
    out_dir.mkdir(parents=True, exist_ok=True)
    manifest = {
        "generator": "benchmarks.independent",
        "generator_version": GENERATOR_VERSION,
        "options": options,
        "walk_frame": "odometry (see truth properties)" if options.get("odometry") else "room",
        "n_rooms": len(entries),
        "rooms": entries,
    }
    (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1), encoding="utf-8")
