"""The analyst queries shown in the README, kept here so the tests run exactly these texts.

Each query reads only the views (``current_floor_plans``, ``floor_plan_history``, ``current_doors``,
``current_furniture``; their ``site``, ``building``, ``is_first_version`` and ``n_contributors`` come
from migration 0004), so it works for the read-only ``w2m_analyst`` role. ``portable`` runs on SQLite
and PostgreSQL; ``postgis``, where given, is the PostGIS form (native geometry, true distances).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["QUERIES", "AnalystQuery"]


@dataclass(frozen=True, slots=True)
class AnalystQuery:
    """One README query: a title, the portable SQL and optionally its PostGIS form."""

    title: str
    portable: str
    postgis: str | None = None


QUERIES: tuple[AnalystQuery, ...] = (
    AnalystQuery(
        "Rooms over 20 m² with at least two doors",
        """SELECT room_key, version, area_m2, n_doors
FROM current_floor_plans
WHERE area_m2 > 20 AND n_doors >= 2
ORDER BY area_m2 DESC, room_key""",
    ),
    AnalystQuery(
        "Rooms whose newest version has lower confidence than the one before",
        """SELECT room_key, version, mean_confidence, previous_confidence
FROM (
    SELECT room_key, version, mean_confidence, is_current,
           LAG(mean_confidence) OVER (PARTITION BY room_key ORDER BY version) AS previous_confidence
    FROM floor_plan_history
) AS h
WHERE is_current AND mean_confidence < previous_confidence
ORDER BY room_key""",
    ),
    AnalystQuery(
        "Rooms within 200 m of a point (lon 8.5417, lat 47.3769)",
        """SELECT room_key, version, area_m2, distance_m
FROM (
    SELECT room_key, version, area_m2,
           6371008.8 * sqrt(power(radians(centroid_lon_deg - 8.5417) * cos(radians(47.3769)), 2)
                            + power(radians(centroid_lat_deg - 47.3769), 2)) AS distance_m
    FROM current_floor_plans
    WHERE centroid_lon_deg IS NOT NULL
) AS d
WHERE distance_m <= 200
ORDER BY distance_m""",
        """SELECT room_key, version, area_m2,
       ST_Distance(footprint_wgs84_geom::geography,
                   ST_SetSRID(ST_MakePoint(8.5417, 47.3769), 4326)::geography) AS distance_m
FROM current_floor_plans
WHERE ST_DWithin(footprint_wgs84_geom::geography,
                 ST_SetSRID(ST_MakePoint(8.5417, 47.3769), 4326)::geography, 200)
ORDER BY distance_m""",
    ),
    AnalystQuery(
        "The most furnished rooms (furniture share of the floor area)",
        """SELECT room_key, area_m2, furniture_area_m2,
       ROUND(CAST(100 * furniture_area_m2 / area_m2 AS NUMERIC), 1) AS furniture_pct
FROM current_floor_plans
WHERE area_m2 > 0
ORDER BY furniture_pct DESC, room_key
LIMIT 10""",
    ),
    AnalystQuery(
        "Doors to check on site (confidence under 0.5), as GeoJSON",
        """SELECT room_key, door_index, width_m, confidence, geojson
FROM current_doors
WHERE confidence < 0.5
ORDER BY confidence, room_key, door_index""",
    ),
    AnalystQuery(
        "Furniture area per building, and how many of its rooms are new (first version)",
        """SELECT site, building, COUNT(*) AS n_rooms,
       SUM(CASE WHEN is_first_version THEN 1 ELSE 0 END) AS n_new_rooms,
       SUM(area_m2) AS floor_area_m2, SUM(furniture_area_m2) AS furniture_area_m2,
       ROUND(CAST(100 * SUM(furniture_area_m2) / SUM(area_m2) AS NUMERIC), 1) AS furniture_pct
FROM current_floor_plans
WHERE building IS NOT NULL
GROUP BY site, building
HAVING SUM(area_m2) > 0
ORDER BY site, building""",
    ),
)


def readme_markdown() -> str:
    """The queries as README markdown (a numbered list of titled ``sql`` blocks)."""
    parts = []
    for k, q in enumerate(QUERIES, 1):
        parts.append(f"{k}. {q.title}:\n\n```sql\n{q.portable};\n```\n")
        if q.postgis:
            parts.append(
                f"   On PostGIS, with true distances to the footprint:\n\n```sql\n{q.postgis};\n```\n"
            )
    return "\n".join(parts)
