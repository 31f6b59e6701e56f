"""A seeded procedural office building: wings of rooms on both sides of a corridor, and a
great hall at one end or between two wings, every room opening onto a corridor by a door.
Its narrow form has the small rooms of older buildings (offices 2.0–2.8 m wide, like
lab_d_scan's), which a classifier trained on the ordinary form alone names corridor.

All geometry is on the 0.05 m grid. The same seed always gives the same `World`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from mapping.geometry import GridGeometry, Pose2D
from mission.backends.sim.errors import WorldSpecError
from mission.backends.sim.furnish import furnish_world
from mission.backends.sim.world import CELL_M, ROBOT_RADIUS_M, Door, Room, World

DEFAULT_SEED = 0
"""Seed of the `default` world: a medium building holding every category."""

_MARGIN = 10  # cells of outside around the building
_INNER_HALF = 1  # interior walls are 2·_INNER_HALF cells thick (0.10 m)
_OUTER = 3  # exterior walls are _OUTER cells thick (0.15 m)

# Room widths along the corridor [cells] per category (0.05 m cells): (lowest, highest) in
# the ordinary form, then in the narrow form (small rooms 2.0–2.8 m wide, labs 3.0–4.5 m,
# seminar rooms 3.5–5.0 m).
_WIDTH_CELLS = {
    "office": ((64, 96), (40, 56)),
    "laboratory": ((120, 180), (60, 90)),
    "seminar_room": ((150, 220), (70, 100)),
    "study_room": ((84, 130), (40, 56)),
    "water_room": ((50, 76), (40, 56)),
}


@dataclass(frozen=True)
class _Rect:
    """A half-open cell rectangle [r0, r1) × [c0, c1) holding room `room_id`."""

    r0: int
    c0: int
    r1: int
    c1: int
    room_id: int


def _cells(rng: np.random.Generator, lo_m: float, hi_m: float) -> int:
    return int(rng.integers(round(lo_m / CELL_M), round(hi_m / CELL_M) + 1))


def _room_mix(rng: np.random.Generator) -> list[str]:
    """The categories of the rooms along the wings (the hall and corridors come apart)."""
    mix = ["seminar_room", "study_room"]
    mix += ["office"] * int(rng.integers(5, 9))
    mix += ["laboratory"] * int(rng.integers(2, 5))
    mix += ["water_room"] * int(rng.integers(1, 3))
    order = rng.permutation(len(mix))
    return [mix[i] for i in order]


def generate_office(seed: int, narrow: bool = False) -> World:
    """The procedural office building of `seed` (any integer ≥ 0), furnished, with its start
    pose in a corridor; `narrow` gives it the narrow rooms of `_WIDTH_CELLS` (named
    `office-narrow:SEED`, `office:SEED` otherwise)."""
    if seed < 0:
        raise WorldSpecError(f"office seed {seed} must be >= 0")
    rng = np.random.default_rng(seed)
    wall_height = round(float(rng.uniform(2.6, 3.0)) / CELL_M) * CELL_M
    hall_ceiling = round(float(rng.uniform(3.6, 4.6)) / CELL_M) * CELL_M
    corridor_w = _cells(rng, 1.8, 2.5)
    depth_s = _cells(rng, 4.5, 6.5)
    depth_n = _cells(rng, 4.5, 6.5)
    layout = ("hall_west", "hall_east", "hall_middle")[int(rng.integers(3))]
    rooms_mix = _room_mix(rng)
    n_wings = 2 if layout == "hall_middle" else 1

    # Split the rooms into wings and the two sides of each wing, balancing their lengths.
    widths = [_cells(rng, *(_c * CELL_M for _c in _WIDTH_CELLS[c][narrow])) for c in rooms_mix]
    wings: list[list[list[tuple[str, int]]]] = [[[], []] for _ in range(n_wings)]
    lengths = np.zeros((n_wings, 2), dtype=np.int64)
    for cat, w in zip(rooms_mix, widths, strict=True):
        wing_i, side_i = (int(v) for v in np.unravel_index(int(np.argmin(lengths)), lengths.shape))
        wings[wing_i][side_i].append((cat, w))
        lengths[wing_i, side_i] += w

    hall_w = _cells(rng, 10.0, 15.0)
    hall_extra = _cells(rng, 0.0, 3.0)  # the hall may stand out beyond the wings
    rects: list[_Rect] = []
    rooms: list[Room] = []
    door_specs: list[tuple[int, int, int, int, str]] = []  # (room, corridor, row|col, pos, axis)

    def new_room(category: str, ceiling: float) -> int:
        rooms.append(Room(len(rooms) + 1, category, ceiling))
        return len(rooms)

    row_s0 = _MARGIN + _OUTER + hall_extra
    row_c0 = row_s0 + depth_s
    row_n0 = row_c0 + corridor_w
    row_top = row_n0 + depth_n
    col = _MARGIN + _OUTER
    # blocks along x: the hall (-1) and the wings (their index)
    blocks = {"hall_west": [-1, 0], "hall_east": [0, -1], "hall_middle": [0, -1, 1]}[layout]
    hall_id = 0
    corridor_spans: list[tuple[int, int, int]] = []  # (corridor id, c0, c1)
    for block in blocks:
        if block < 0:
            hall_id = new_room("great_hall", hall_ceiling)
            rects.append(
                _Rect(row_s0 - hall_extra, col, row_top + hall_extra, col + hall_w, hall_id)
            )
            col += hall_w
            continue
        wing = wings[block]
        length = int(max(sum(w for _, w in side) for side in wing))
        cid = new_room("corridor", wall_height)
        rects.append(_Rect(row_c0, col, row_n0, col + length, cid))
        corridor_spans.append((cid, col, col + length))
        for side_index, side in enumerate(wing):
            c: int = col
            slack = length - sum(w for _, w in side)
            for k, (cat, w) in enumerate(side):
                if k == len(side) - 1:
                    w += slack  # the last room fills the row up to the corridor's end
                rid = new_room(cat, wall_height)
                if side_index == 0:
                    rects.append(_Rect(row_s0, c, row_c0, c + w, rid))
                    door_specs.append((rid, cid, row_c0, c + _door_pos(rng, w), "h"))
                else:
                    rects.append(_Rect(row_n0, c, row_top, c + w, rid))
                    door_specs.append((rid, cid, row_n0, c + _door_pos(rng, w), "h"))
                c += w
        col += length
    # Each corridor meets the hall through a door in the wall at its end.
    for cid, c0, c1 in corridor_spans:
        hall_rect = next(r for r in rects if r.room_id == hall_id)
        boundary = c0 if hall_rect.c1 == c0 else c1
        pos = row_c0 + (corridor_w - 22) // 2 + int(rng.integers(-2, 3))
        door_specs.append((hall_id, cid, boundary, pos, "v"))

    height = max(r.r1 for r in rects) + _OUTER + _MARGIN
    width = max(r.c1 for r in rects) + _OUTER + _MARGIN
    labels = np.zeros((height, width), dtype=np.int32)
    for r in rects:
        labels[r.r0 : r.r1, r.c0 : r.c1] = r.room_id
    # outer walls grow outward from the footprint; inner walls straddle shared edges
    footprint = labels > 0
    outer = (
        ndimage.binary_dilation(footprint, np.ones((3, 3), bool), iterations=_OUTER) & ~footprint
    )
    size = 2 * _INNER_HALF + 1
    hi = ndimage.maximum_filter(labels, size=size, mode="nearest", origin=0)
    lo = ndimage.minimum_filter(labels, size=size, mode="nearest", origin=0)
    inner = footprint & ((hi != labels) | (lo != labels))
    inner |= footprint & ~ndimage.binary_erosion(footprint, np.ones((3, 3), bool), border_value=0)
    walls = outer | inner
    geometry = GridGeometry(CELL_M, 0.0, 0.0, width, height)

    openings = np.zeros_like(walls)
    doors: list[Door] = []
    for rid, cid, line, pos, axis in door_specs:
        w_cells = int(rng.integers(18, 25))  # 0.90–1.20 m
        if axis == "h":
            band = walls[line - 3 : line + 3, pos : pos + w_cells]
            openings[line - 3 : line + 3, pos : pos + w_cells] |= band
            walls[line - 3 : line + 3, pos : pos + w_cells] = False
            x, y, along = (pos + w_cells / 2) * CELL_M, line * CELL_M, 0.0
        else:
            band = walls[pos : pos + w_cells, line - 3 : line + 3]
            openings[pos : pos + w_cells, line - 3 : line + 3] |= band
            walls[pos : pos + w_cells, line - 3 : line + 3] = False
            x, y, along = line * CELL_M, (pos + w_cells / 2) * CELL_M, math.pi / 2
        doors.append(Door(x, y, along, w_cells * CELL_M, (rid, cid)))
    room_labels = np.where(walls | openings, 0, labels).astype(np.int32)

    boxes = ndimage.find_objects(room_labels)
    room_rects = {
        i + 1: (s[1].start * CELL_M, s[0].start * CELL_M, s[1].stop * CELL_M, s[0].stop * CELL_M)
        for i, s in enumerate(boxes)
        if s is not None
    }
    furniture = furnish_world(geometry, walls, room_labels, rooms, doors, rng, room_rects, openings)
    world = World(
        name=f"office-narrow:{seed}" if narrow else f"office:{seed}",
        geometry=geometry,
        walls=walls,
        room_labels=room_labels,
        rooms=tuple(rooms),
        doors=tuple(doors),
        furniture=furniture,
        start=Pose2D(0.0, 0.0, 0.0),
        seed=seed,
        wall_height_m=wall_height,
        openings=openings,
    )
    world.start = pick_start(world, rng, prefer="corridor")
    return world


def _door_pos(rng: np.random.Generator, room_w: int) -> int:
    """Offset [cells] of a door's first opening cell along a room of `room_w` cells."""
    lo, hi = 8, max(room_w - 8 - 24, 9)
    if rng.random() < 0.6:  # most doors sit near one end of the room, as in real offices
        return int(lo if rng.random() < 0.5 else hi)
    return int(rng.integers(lo, hi + 1))


def pick_start(world: World, rng: np.random.Generator, prefer: str | None) -> Pose2D:
    """A start pose on free floor of the largest navigable area, in a `prefer` room when one
    offers enough clearance; raises WorldSpecError when no such place exists."""
    res = world.geometry.resolution_m
    clearance = ndimage.distance_transform_edt(~world.obstacles) * res
    free = clearance > ROBOT_RADIUS_M
    labels, n = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        raise WorldSpecError(f"world {world.name!r} has no free floor for the robot")
    biggest = int(np.argmax(np.bincount(labels.ravel())[1:]) + 1)
    region = (labels == biggest) & (clearance > ROBOT_RADIUS_M + 0.25)
    region &= ~world.doorway_mask
    if prefer is not None:
        ids = [r.id for r in world.rooms if r.category == prefer]
        preferred = region & np.isin(world.room_labels, ids)
        if preferred.any():
            region = preferred
    if not region.any():
        region = labels == biggest
    # among the best-cleared tenth of the candidates, one at random
    rows, cols = np.nonzero(region)
    values = clearance[rows, cols]
    good = np.nonzero(values >= np.quantile(values, 0.9))[0]
    k = int(good[int(rng.integers(good.size))])
    x, y = world.geometry.cell_to_world(rows[k], cols[k])
    yaw = float(rng.integers(8)) * math.pi / 4 - math.pi
    return Pose2D(float(x), float(y), yaw)
