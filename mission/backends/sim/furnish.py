"""Furniture per room category, as `Primitive`s, placed so that every door stays clear and the
robot can still reach and circulate in every room.

`furnish_world` takes a bare plan (walls, room labels, doors) and returns door frames and
leaves for every opening plus the furniture of every room. Pieces are tried one at a time;
a piece that would overlap another, stand in front of a door or cut the room's free space
apart is dropped. Layout, counts, sizes and materials come from the `np.random.Generator`.
The pieces are in `furniture`, the checks a piece must pass in `room_placer`, each
category's layout in `room_furnisher`, door frames and leaves in `door_frames`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from mapping.geometry import GridGeometry
from mission.backends.sim.door_frames import door_primitives, leaf_fits, walls_beside
from mission.backends.sim.rasterise import rasterise_primitives
from mission.backends.sim.room_furnisher import SIGNATURE_GROUPS, RoomFurnisher
from mission.backends.sim.room_placer import (
    CLEARANCE_M,
    RoomPlacer,
    is_exterior_side,
    is_wall_side,
    largest_rectangle,
    sides_of,
)
from mission.backends.sim.world import ROBOT_HEIGHT_M, Door, Primitive, Room

DOOR_KEEP_CLEAR_M = 0.9
"""No furniture within this distance of a door's centre [m]."""


def furnish_world(
    geometry: GridGeometry,
    walls: np.ndarray,
    room_labels: np.ndarray,
    rooms: Sequence[Room],
    doors: Sequence[Door],
    rng: np.random.Generator,
    rects: dict[int, tuple[float, float, float, float]] | None = None,
    openings: np.ndarray | None = None,
) -> tuple[Primitive, ...]:
    """Door frames and leaves for every door, then the furniture of every room.

    walls: (H, W) bool; room_labels: (H, W) int32 room ids (0 = no room); openings: (H, W)
    bool door-opening cells (kept clear like the doors' centres), all on `geometry`.
    rects: optional main rectangle (xmin, ymin, xmax, ymax) [m] of the floor of each room id;
    computed as the largest inscribed rectangle when absent.
    """
    res = geometry.resolution_m
    categories = {r.id: r.category for r in rooms}
    out: list[Primitive] = []
    door_parts: list[Primitive] = []
    for door in doors:
        beside = walls_beside(walls, geometry, door)
        a, b = door.rooms
        # the leaf opens onto the corridor when there is one, else onto the second room
        target = b if categories.get(b) == "corridor" or categories.get(a) != "corridor" else a
        nx, ny = -math.sin(door.along_rad), math.cos(door.along_rad)
        probe = max((w.far_m for w in beside.values()), default=0.0) + 0.3
        row, col = (
            int(v) for v in geometry.world_to_cell(door.x_m + nx * probe, door.y_m + ny * probe)
        )
        side_plus = bool(geometry.contains(row, col)) and room_labels[row, col] == target
        parts = door_primitives(door, beside, 1.0 if side_plus else -1.0, rng)
        door_parts += [
            q
            for q in parts
            if q.material not in ("door", "metal") or leaf_fits(q, walls, openings, geometry)
        ]
    out += door_parts
    door_low = rasterise_primitives(
        [p for p in door_parts if p.bottom_m < ROBOT_HEIGHT_M], geometry
    )
    objects = ndimage.find_objects(room_labels)
    for room in rooms:
        sl = objects[room.id - 1] if room.id - 1 < len(objects) else None
        if sl is None:
            continue
        pad = 2
        r0, r1 = max(sl[0].start - pad, 0), min(sl[0].stop + pad, geometry.height)
        c0, c1 = max(sl[1].start - pad, 0), min(sl[1].stop + pad, geometry.width)
        crop = GridGeometry(
            res, geometry.origin_x_m + c0 * res, geometry.origin_y_m + r0 * res, c1 - c0, r1 - r0
        )
        floor = room_labels[r0:r1, c0:c1] == room.id
        blocked = door_low[r0:r1, c0:c1] & floor
        seeds = np.zeros_like(floor) if openings is None else openings[r0:r1, c0:c1].copy()
        targets = []
        room_doors = [d for d in doors if room.id in d.rooms]
        rr, cc = np.mgrid[r0:r1, c0:c1]
        centres = geometry.cell_to_world(rr, cc)
        for d in room_doors:
            dist = np.hypot(centres[..., 0] - d.x_m, centres[..., 1] - d.y_m)
            seeds |= dist <= res
            targets.append((dist <= DOOR_KEEP_CLEAR_M) & floor)
        keep = floor & (ndimage.distance_transform_edt(~seeds) * res <= DOOR_KEEP_CLEAR_M)
        placer = RoomPlacer(crop, floor, blocked, keep, targets)
        if not placer.ok(placer.clear):  # doors the bare room cannot reach bind nothing
            nav = placer.clear > CLEARANCE_M
            placer.targets = [t for t in targets if (t & nav).any()]
        if rects is not None and room.id in rects:
            rect = rects[room.id]
        else:
            q0, p0, q1, p1 = largest_rectangle(floor)
            rect = (
                crop.origin_x_m + p0 * res,
                crop.origin_y_m + q0 * res,
                crop.origin_x_m + p1 * res,
                crop.origin_y_m + q1 * res,
            )
        wall_sides = [s for s in sides_of(rect) if is_wall_side(s, walls[r0:r1, c0:c1], crop)]
        furnisher = RoomFurnisher(
            placer,
            rect,
            wall_sides,
            room_doors,
            room.ceiling_m,
            rng,
            walls[r0:r1, c0:c1],
            lambda side: is_exterior_side(side, walls, room_labels, openings, geometry),
        )
        getattr(furnisher, room.category)()
        signature = SIGNATURE_GROUPS.get(room.category)
        if signature and not signature & {q.group for q in placer.placed}:
            furnisher.free_standing(room.category)
        furnisher.wall_detail()
        out += placer.placed
    return tuple(out)
