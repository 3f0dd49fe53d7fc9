"""Self-check of the generator: ``python -m benchmarks.independent.check [--n 50] [--png PATH]``.

Generates rooms with free-floor ends and odometry errors switched on, asserts the rules and draws
six rooms (footprint, doors in red, furniture in grey, walk in blue).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from .generate import RoomSample, generate_room
from .rooms import wall_edges
from .writing import truth_geojson, write_room


def _check_room(room: RoomSample) -> dict[str, float]:
    """Assert the rules on one room; return a few statistics."""
    fp = room.footprint
    name = room.name
    assert isinstance(fp, Polygon) and fp.is_valid and not fp.interiors, name
    assert fp.exterior.is_ccw, name
    assert 7.0 <= fp.area <= 41.0, (name, fp.area)
    minx, miny, maxx, maxy = fp.bounds
    assert maxx - minx <= 14.0 and maxy - miny <= 14.0, name
    edges = wall_edges(fp)
    for p0, p1 in edges:
        assert 1.5 - 1e-6 <= np.hypot(*(p1 - p0)) <= 10.0 + 1e-6, (name, p0, p1)
    assert 1 <= len(room.doors) <= 3, name
    boundary = fp.exterior
    vertices = shapely.points(np.asarray(boundary.coords))
    for door in room.doors:
        assert 0.8 - 1e-6 <= door.width_m <= 1.2 + 1e-6, (name, door.width_m)
        assert boundary.distance(shapely.Point(door.start_xy_m)) < 1e-6, name
        assert boundary.distance(shapely.Point(door.end_xy_m)) < 1e-6, name
        assert shapely.distance(door.line(), vertices).min() >= 0.1, (name, "door at a corner")
        assert door.zone(0.3).within(fp.buffer(1e-6)), (name, "door not on a straight run")
    frac = room.furniture_fraction
    assert 0.10 - 1e-9 <= frac <= 0.35 + 1e-9, (name, frac)
    furn = shapely.union_all([p.polygon for p in room.pieces])
    assert furn.within(fp.buffer(1e-6)), name
    for door in room.doors:
        assert furn.intersection(door.zone(1.0)).area < 1e-6, (name, "furniture blocks a door")
    # the walk, in the room frame
    xy = room.true_xy_m
    assert np.allclose(np.diff(room.t_s), 0.1), name
    pts = shapely.points(xy)
    outside_m = shapely.distance(pts, fp)
    assert outside_m.max() <= 0.01, (name, "walk leaves the room", outside_m.max())
    near_door = np.zeros(len(xy), dtype=bool)
    for door in room.doors:
        near_door |= shapely.distance(pts, door.line()) < 0.8
    to_wall_m = shapely.distance(pts, boundary)
    assert np.all(to_wall_m[~near_door] >= 0.1), (name, "walk hugs a wall", to_wall_m.min())
    inside_furn = shapely.contains_xy(furn.buffer(-0.02), xy[:, 0], xy[:, 1])
    assert inside_furn.mean() <= 0.02, (name, "walk crosses furniture", inside_furn.mean())
    assert shapely.distance(pts[inside_furn], furn.boundary).max(initial=0.0) <= 0.1, name
    ends = zip((xy[0], xy[-1]), room.door_ends, room.end_doors, strict=True)
    for end, at_door, door_i in ends:
        p = shapely.Point(end)
        if at_door:
            d_m = room.doors[door_i].line().distance(p)
            assert d_m <= 0.5 + 1e-6 and fp.buffer(1e-6).contains(p), (name, "end off door", d_m)
        else:
            assert fp.contains(p) and not furn.contains(p), (name, "free end not free")
    assert np.all(np.ptp(room.walk_xy_m, axis=0) <= 15.0), (name, "walk wider than 15 m")
    odo_err_m = 0.0
    if room.errors is not None:  # undo the frame errors: what is left is drift and noise
        e = room.errors
        back = room.walk_xy_m - np.asarray(e.translation_m)
        c, s = np.cos(np.deg2rad(-e.rotation_deg)), np.sin(np.deg2rad(-e.rotation_deg))
        back = np.column_stack([c * back[:, 0] - s * back[:, 1], s * back[:, 0] + c * back[:, 1]])
        back /= e.scale
        odo_err_m = float(np.hypot(*(back - xy).T).max())
        assert odo_err_m < 1.5, (name, "odometry drift too large", odo_err_m)
        assert not np.allclose(room.walk_xy_m, xy), name
    step_mps = np.hypot(*np.diff(xy, axis=0).T) / 0.1
    moving = step_mps > 0.2
    return {
        "area_m2": fp.area,
        "fraction": frac,
        "median_moving_speed_mps": float(np.median(step_mps[moving])),
        "max_speed_mps": float(step_mps.max()),
        "duration_s": float(room.t_s[-1]),
        "n_edges": float(len(edges)),
        "in_furniture": float(inside_furn.mean()),
        "min_wall_m": float(to_wall_m[~near_door].min(initial=np.inf)),
        "odometry_residual_m": odo_err_m,
    }


def _draw(rooms: list[RoomSample], png: Path) -> None:
    """Draw rooms to a PNG: footprint black, doors red, furniture grey, walk blue."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(15, 10))
    for ax, room in zip(axes.ravel(), rooms, strict=False):
        ax.fill(*room.footprint.exterior.xy, color="#f4f1ea", zorder=0)
        ax.plot(*room.footprint.exterior.xy, color="k", lw=2)
        for piece in room.pieces:
            geoms = getattr(piece.polygon, "geoms", [piece.polygon])
            for g in geoms:
                ax.fill(*g.exterior.xy, color="0.6", zorder=1)
        for door in room.doors:
            ax.plot(*door.line().xy, color="red", lw=5, solid_capstyle="butt", zorder=3)
        ax.plot(room.true_xy_m[:, 0], room.true_xy_m[:, 1], color="tab:blue", lw=1, zorder=2)
        ax.plot(*room.true_xy_m[0], "o", color="tab:green", zorder=4)
        ax.plot(*room.true_xy_m[-1], "s", color="tab:blue", zorder=4)
        ax.set_title(
            f"{room.name} {room.family} {room.behaviour} ends@doors={room.ends_at_doors}\n"
            f"{room.footprint.area:.1f} m2, furniture {100 * room.furniture_fraction:.0f} %, "
            f"{room.t_s[-1]:.0f} s"
        )
        ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(png, dpi=80)
    plt.close(fig)


def main() -> int:
    """Run the checks; print a summary."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.independent.check")
    parser.add_argument("--n", type=int, default=50)
    parser.add_argument("--seed", type=int, default=20240601)
    parser.add_argument("--png", type=Path, default=Path("/tmp/independent-rooms.png"))
    args = parser.parse_args()
    t0 = time.perf_counter()
    rooms = [generate_room(args.seed, k, off_door_prob=0.3, odometry=True) for k in range(args.n)]
    gen_s = time.perf_counter() - t0
    stats = [_check_room(r) for r in rooms]
    again = generate_room(args.seed, 3, off_door_prob=0.3, odometry=True)
    assert np.array_equal(again.walk_xy_m, rooms[3].walk_xy_m), "not deterministic"
    plain = generate_room(args.seed, 3)
    assert np.array_equal(plain.walk_xy_m, plain.true_xy_m) and plain.ends_at_doors == 2
    with tempfile.TemporaryDirectory() as tmp:
        write_room(Path(tmp), rooms[0], args.seed)
        head = (Path(tmp) / "walks" / f"{rooms[0].name}.csv").read_text().splitlines()[0]
        assert head == "t_s,x_m,y_m", head
        fc = json.loads((Path(tmp) / "truth" / f"{rooms[0].name}.geojson").read_text())
        kinds = [f["properties"]["kind"] for f in fc["features"]]
        assert kinds.count("footprint") == 1 and "door" in kinds and "furniture" in kinds
        assert fc == json.loads(json.dumps(truth_geojson(rooms[0], args.seed)))
        props = fc["properties"]
        assert props["model_version"] == "independent-truth" and props["cell_size_m"] == 0.25
        assert props["n_walks"] == 1 and "odometry_rotation_deg" in props
        fp_file = shapely.geometry.shape(fc["features"][0]["geometry"])
        assert fp_file.exterior.is_ccw
        for f in fc["features"]:
            assert f["properties"]["confidence"] == 1.0
            if f["properties"]["kind"] == "door":
                door_line = shapely.geometry.shape(f["geometry"])
                assert fp_file.exterior.distance(door_line) < 1e-3
                assert (
                    door_line.hausdorff_distance(door_line.intersection(fp_file.exterior.buffer(1e-3))) < 1e-3
                )
    areas = np.array([s["area_m2"] for s in stats])
    fracs = np.array([s["fraction"] for s in stats])
    speeds = np.array([s["median_moving_speed_mps"] for s in stats])
    print(f"{args.n} rooms generated in {gen_s:.1f} s, all checks passed")
    print(f"area m2: min {areas.min():.1f} median {np.median(areas):.1f} max {areas.max():.1f}")
    print(f"furniture fraction: min {fracs.min():.2f} median {np.median(fracs):.2f} max {fracs.max():.2f}")
    print(
        f"median moving speed m/s: {speeds.min():.2f}-{speeds.max():.2f}; "
        f"max step speed {max(s['max_speed_mps'] for s in stats):.2f}"
    )
    print(
        f"walk samples inside furniture: max {max(s['in_furniture'] for s in stats):.3f} per room; "
        f"closest approach to a wall (away from doors) {min(s['min_wall_m'] for s in stats):.3f} m; "
        f"odometry residual after undoing the frame: max "
        f"{max(s['odometry_residual_m'] for s in stats):.2f} m"
    )
    print(f"duration s: median {np.median([s['duration_s'] for s in stats]):.0f}")
    fams = [r.family for r in rooms]
    behs = [r.behaviour for r in rooms]
    print(
        "families",
        {f: fams.count(f) for f in sorted(set(fams))},
        "behaviours",
        {b: behs.count(b) for b in sorted(set(behs))},
        "ends at doors",
        np.bincount([r.ends_at_doors for r in rooms], minlength=3).tolist(),
    )
    picks = [r for r in rooms if r.behaviour == "tour"][:2]
    picks += [r for r in rooms if r.behaviour == "visits"][:2]
    picks += [r for r in rooms if r.behaviour == "wander"][:2]
    _draw(picks, args.png)
    print(f"drawing: {args.png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
