"""`sim show`: a world's top-down plan (`world.png`) and its rooms as JSON (`world.json`)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from mapping.semantic_map_files import CATEGORY_COLOURS as MAP_COLOURS
from mission.backends.sim.world import World
from mission.backends.sim.worldspec import load_world
from perception.categories import CATEGORIES, display_name

# The semantic map's palette, so a world's truth and a mission's map read alike.
CATEGORY_COLOURS: dict[str, tuple[float, float, float]] = {
    name: (r / 255.0, g / 255.0, b / 255.0) for name, (r, g, b) in MAP_COLOURS.items()
}
"""Plan colour of each category (RGB in [0, 1])."""


def world_summary(world: World) -> dict[str, Any]:
    """The JSON description of a world: rooms (id, category, area_m2, bbox_m), doorway zones
    (one entry per door, category "doorway"), doors and the start pose."""
    res = world.geometry.resolution_m
    ox, oy = world.geometry.origin_x_m, world.geometry.origin_y_m
    cell_area = res * res

    def bbox(mask: np.ndarray) -> list[float]:
        rows, cols = np.nonzero(mask)
        return [
            round(ox + cols.min() * res, 3),
            round(oy + rows.min() * res, 3),
            round(ox + (cols.max() + 1) * res, 3),
            round(oy + (rows.max() + 1) * res, 3),
        ]

    entries: list[dict[str, Any]] = []
    objects = ndimage.find_objects(world.room_labels)
    for room in world.rooms:
        sl = objects[room.id - 1] if room.id - 1 < len(objects) else None
        if sl is None:
            continue
        mask = np.zeros(world.geometry.shape, dtype=bool)
        mask[sl] = world.room_labels[sl] == room.id
        entries.append(
            {
                "id": room.id,
                "category": room.category,
                "area_m2": round(float(mask.sum()) * cell_area, 2),
                "bbox_m": bbox(mask),
                "ceiling_m": room.ceiling_m,
            }
        )
    # doorway zones: the part of the doorway mask nearest to each door
    zones = world.doorway_mask
    if world.doors and zones.any():
        rows, cols = np.nonzero(zones)
        pts = world.geometry.cell_to_world(rows, cols)
        centres = np.array([[d.x_m, d.y_m] for d in world.doors])
        nearest = np.argmin(((pts[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2), axis=1)
        next_id = max((r.id for r in world.rooms), default=0) + 1
        for k, door in enumerate(world.doors):
            mine = nearest == k
            if not mine.any():
                continue
            mask = np.zeros(world.geometry.shape, dtype=bool)
            mask[rows[mine], cols[mine]] = True
            entries.append(
                {
                    "id": next_id + k,
                    "category": "doorway",
                    "area_m2": round(float(mine.sum()) * cell_area, 2),
                    "bbox_m": bbox(mask),
                    "rooms": list(door.rooms),
                }
            )
    return {
        "name": world.name,
        "seed": world.seed,
        "resolution_m": res,
        "size_m": [round(world.geometry.width * res, 3), round(world.geometry.height * res, 3)],
        "floor_area_m2": round(float(world.floor.sum()) * cell_area, 2),
        "wall_height_m": world.wall_height_m,
        "rooms": entries,
        "doors": [
            {
                "x": round(d.x_m, 3),
                "y": round(d.y_m, 3),
                "along_rad": round(d.along_rad, 6),
                "width_m": round(d.width_m, 3),
                "rooms": list(d.rooms),
            }
            for d in world.doors
        ],
        "furniture_count": len(world.furniture),
        "start": {
            "x": round(world.start.x_m, 3),
            "y": round(world.start.y_m, 3),
            "yaw": round(world.start.yaw_rad, 6),
        },
    }


def plan_image(world: World) -> np.ndarray:
    """(H, W, 3) float RGB in [0, 1] of the plan, row 0 at the smallest y: categories in
    colour, walls black, outside white."""
    rgb = np.ones((*world.geometry.shape, 3))
    cats = world.category_map
    for index, name in enumerate(CATEGORIES):
        rgb[cats == index] = CATEGORY_COLOURS[name]
    rgb[world.walls] = (0.1, 0.1, 0.1)
    return rgb


def write_plan_png(world: World, path: Path) -> None:
    """Draw the plan with furniture, the start pose and a legend into `path` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Patch, Polygon

    geo = world.geometry
    w_m, h_m = geo.width * geo.resolution_m, geo.height * geo.resolution_m
    scale = min(16.0 / w_m, 12.0 / h_m, 0.5)
    fig, ax = plt.subplots(
        figsize=(max(w_m * scale, 6.0) + 2.6, max(h_m * scale, 4.0) + 0.8), dpi=110
    )
    extent = (geo.origin_x_m, geo.origin_x_m + w_m, geo.origin_y_m, geo.origin_y_m + h_m)
    ax.imshow(plan_image(world), origin="lower", extent=extent, interpolation="nearest")
    for prim in world.furniture:
        if prim.group in ("tiles",):
            continue
        colour = (0.35, 0.35, 0.38) if prim.bottom_m < 0.55 else (0.55, 0.55, 0.6)
        if prim.shape == "cylinder":
            ax.add_patch(
                Circle(prim.center_m[:2], prim.half_size_m[0], fc=colour, ec="none", alpha=0.9)
            )
        else:
            ax.add_patch(
                Polygon(prim.footprint_corners_m(), closed=True, fc=colour, ec="none", alpha=0.9)
            )
    s = world.start
    ax.add_patch(Circle((s.x_m, s.y_m), 0.35, fc="red", ec="black", lw=0.8, zorder=5))
    ax.annotate(
        "",
        xy=(s.x_m + 1.2 * math.cos(s.yaw_rad), s.y_m + 1.2 * math.sin(s.yaw_rad)),
        xytext=(s.x_m, s.y_m),
        arrowprops={"arrowstyle": "->", "color": "red", "lw": 2.0},
        zorder=6,
    )
    handles = [Patch(fc=CATEGORY_COLOURS[c], ec="black", label=display_name(c)) for c in CATEGORIES]
    handles.append(Patch(fc=(0.35, 0.35, 0.38), label="furniture"))
    handles.append(Patch(fc="red", ec="black", label="start"))
    ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False
    )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{world.name}: {len(world.rooms)} rooms, {len(world.doors)} doors", fontsize=10)
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def show_world(spec: str, out_dir: str | Path, seed: int = 0) -> World:
    """Load the world of `spec` and write `out_dir/world.png` and `out_dir/world.json`."""
    world = load_world(spec, seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_plan_png(world, out / "world.png")
    (out / "world.json").write_text(json.dumps(world_summary(world), indent=2) + "\n")
    return world
