"""The simulator's world model: a 2D plan with rooms, doors and furniture, and ground truth.

Everything is on one `GridGeometry` (0.05 m cells, row 0 at the smallest y). Layers are
numpy arrays of that grid's shape. The 3D scene is built from this model (`scene.py`); the
mission is scored against its ground-truth queries.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import ndimage

from mapping.geometry import GridGeometry, Pose2D
from mission.backends.sim.errors import PositionError
from perception.categories import CATEGORIES, category_index

CELL_M = 0.05
"""Resolution of every world plan [m]."""
ROBOT_RADIUS_M = 0.18
"""Radius of the TurtleBot2-like base used for reachability and collisions [m]."""
ROBOT_HEIGHT_M = 0.55
"""Height of the robot with its camera [m]: furniture entirely above it does not block it."""
ROBOT_GROUND_CLEARANCE_M = 0.01
"""Height [m] of what the base drives over: a floor drain's 4 mm lip does not block it."""
DOORWAY_RADIUS_M = 1.0
"""Distance from a door opening within which a place counts as a `doorway` [m]."""


@dataclass(frozen=True)
class Room:
    """A room: cells with `World.room_labels == id`; `category` is one of `CATEGORIES`
    (never `doorway`: doorway zones are derived from the doors)."""

    id: int
    category: str
    ceiling_m: float = 2.8

    def __post_init__(self) -> None:
        if self.id < 1:
            raise ValueError(f"room id {self.id} must be >= 1 (0 marks no room)")
        category_index(self.category)  # raises on an unknown category


@dataclass(frozen=True)
class Door:
    """A door opening: its centre [m], the wall's direction `along_rad` [rad], its clear
    width [m], and the ids of the two rooms it joins."""

    x_m: float
    y_m: float
    along_rad: float
    width_m: float
    rooms: tuple[int, int]


@dataclass(frozen=True)
class Primitive:
    """One solid of furniture or decoration, a box or an upright cylinder.

    `center_m` = (x, y, z) of its centre [m]; `half_size_m` = half extents (x, y, z) in its
    own frame for a box, (radius, radius, half height) for a cylinder; `yaw_rad` turns it
    about z. `material` names an entry of the scene's material palette; `group` names the
    piece of furniture it belongs to (for instance "desk").
    """

    shape: str
    center_m: tuple[float, float, float]
    half_size_m: tuple[float, float, float]
    yaw_rad: float
    material: str
    group: str

    def footprint_corners_m(self) -> np.ndarray:
        """(4, 2) corners [m] of the box (or of the cylinder's bounding square) seen from above."""
        hx, hy = self.half_size_m[0], self.half_size_m[1]
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array(self.center_m[:2])

    @property
    def bottom_m(self) -> float:
        """Height of the underside above the floor [m]."""
        return self.center_m[2] - self.half_size_m[2]

    @property
    def top_m(self) -> float:
        """Height of the top above the floor [m]."""
        return self.center_m[2] + self.half_size_m[2]


@dataclass
class World:
    """A building ready to simulate.

    walls: (H, W) bool, True where a wall stands (full height, door openings excluded).
    room_labels: (H, W) int32, the id of the room each floor cell belongs to, 0 elsewhere.
    openings: (H, W) bool or None, floor cells of door openings that belong to no room (the
        gap cut through a wall, or a floor plan's door line); None means no such cells.
    outside: (H, W) bool, True for cells outside the building (neither room, opening nor wall).
    """

    name: str
    geometry: GridGeometry
    walls: np.ndarray
    room_labels: np.ndarray
    rooms: tuple[Room, ...]
    doors: tuple[Door, ...]
    furniture: tuple[Primitive, ...]
    start: Pose2D
    seed: int
    wall_height_m: float = 2.8
    openings: np.ndarray | None = None

    def __post_init__(self) -> None:
        shape = self.geometry.shape
        if self.walls.shape != shape or self.room_labels.shape != shape:
            raise ValueError(
                f"world layers {self.walls.shape}/{self.room_labels.shape} differ from grid {shape}"
            )
        if self.openings is not None and self.openings.shape != shape:
            raise ValueError(f"openings layer {self.openings.shape} differs from grid {shape}")

    @cached_property
    def opening_mask(self) -> np.ndarray:
        """(H, W) bool: door-opening floor cells that belong to no room (all False if none)."""
        if self.openings is None:
            return np.zeros(self.geometry.shape, dtype=bool)
        return self.openings.astype(bool) & ~self.walls

    @cached_property
    def floor(self) -> np.ndarray:
        """(H, W) bool: every cell the robot may stand on: room floor and door openings."""
        return (self.room_labels > 0) | self.opening_mask

    @cached_property
    def outside(self) -> np.ndarray:
        """(H, W) bool: cells that are neither wall, room floor nor door opening."""
        return ~self.walls & ~self.floor

    def room(self, room_id: int) -> Room:
        """The room with this id (KeyError naming it when absent)."""
        for room in self.rooms:
            if room.id == room_id:
                return room
        raise KeyError(f"no room with id {room_id} in world {self.name!r}")

    @cached_property
    def furniture_obstacles(self) -> np.ndarray:
        """(H, W) bool: cells covered by furniture low enough to block the robot and higher
        than what it drives over (ROBOT_GROUND_CLEARANCE_M)."""
        from mission.backends.sim.rasterise import rasterise_primitives

        low = [
            p
            for p in self.furniture
            if p.bottom_m < ROBOT_HEIGHT_M and p.top_m > ROBOT_GROUND_CLEARANCE_M
        ]
        return rasterise_primitives(low, self.geometry)

    @cached_property
    def obstacles(self) -> np.ndarray:
        """(H, W) bool: walls, outside and blocking furniture; what the robot can hit."""
        return self.walls | self.outside | self.furniture_obstacles

    @cached_property
    def reachable_free(self) -> np.ndarray:
        """(H, W) bool: cells the robot's centre can reach from the start (radius 0.18 m)."""
        return self.reachable_from(self.start, ROBOT_RADIUS_M)

    def reachable_from(self, pose: Pose2D, radius_m: float) -> np.ndarray:
        """(H, W) bool: cells a disc of `radius_m` can reach from `pose` without touching an
        obstacle; raises PositionError when the pose itself is blocked."""
        clearance = ndimage.distance_transform_edt(~self.obstacles) * self.geometry.resolution_m
        free = clearance > radius_m
        row, col = self.geometry.world_to_cell(pose.x_m, pose.y_m)
        self.check_position(pose.x_m, pose.y_m, radius_m)
        labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
        return labels == labels[row, col]

    def check_position(self, x_m: float, y_m: float, radius_m: float = ROBOT_RADIUS_M) -> None:
        """Raise PositionError naming (x, y) when a disc there would touch an obstacle."""
        row, col = (int(v) for v in self.geometry.world_to_cell(x_m, y_m))
        if not bool(self.geometry.contains(row, col)):
            raise PositionError(f"position ({x_m:.2f}, {y_m:.2f}) m is outside world {self.name!r}")
        r = int(math.ceil(radius_m / self.geometry.resolution_m))
        rows, cols = np.ogrid[-r : r + 1, -r : r + 1]
        disc = rows**2 + cols**2 <= (radius_m / self.geometry.resolution_m) ** 2
        rr, cc = np.nonzero(disc)
        rr, cc = rr + row - r, cc + col - r
        inside = self.geometry.contains(rr, cc)
        if not inside.all() or self.obstacles[rr, cc].any():
            raise PositionError(
                f"position ({x_m:.2f}, {y_m:.2f}) m is inside a wall or furniture "
                f"in world {self.name!r}"
            )

    @cached_property
    def doorway_mask(self) -> np.ndarray:
        """(H, W) bool: floor cells within `DOORWAY_RADIUS_M` of a door opening (its centre or
        its opening cells), on either side of it: in the two rooms it joins or in the
        opening itself, never through a wall into a third room."""
        return doorway_zone(self.geometry, self.room_labels, self.opening_mask, self.doors)

    @cached_property
    def category_map(self) -> np.ndarray:
        """(H, W) int8: index into `CATEGORIES` of each floor cell's true category, -1 elsewhere."""
        lut = np.full(max((r.id for r in self.rooms), default=0) + 1, -1, dtype=np.int8)
        for room in self.rooms:
            lut[room.id] = category_index(room.category)
        cats = lut[self.room_labels]
        cats[self.doorway_mask] = CATEGORIES.index("doorway")
        return cats

    def category_at(self, x_m: float, y_m: float) -> str:
        """Ground-truth category at a point [m]; raises PositionError off the floor."""
        row, col = (int(v) for v in self.geometry.world_to_cell(x_m, y_m))
        if not bool(self.geometry.contains(row, col)) or self.category_map[row, col] < 0:
            raise PositionError(
                f"position ({x_m:.2f}, {y_m:.2f}) m is not on the floor of world {self.name!r}"
            )
        return CATEGORIES[int(self.category_map[row, col])]


def doorway_zone(
    geometry: GridGeometry, room_labels: np.ndarray, openings: np.ndarray, doors: Sequence[Door]
) -> np.ndarray:
    """(H, W) bool: floor cells within `DOORWAY_RADIUS_M` [m] of a door opening (its centre or
    its `openings` cells), on either side of it: in the two rooms it joins or in the opening
    itself, never through a wall into a third room. `room_labels` (H, W) int32 and `openings`
    (H, W) bool are on `geometry`'s grid."""
    res = geometry.resolution_m
    mask = np.zeros(geometry.shape, dtype=bool)
    reach = int(math.ceil(DOORWAY_RADIUS_M / res)) + 2
    for door in doors:
        row, col = (int(v) for v in geometry.world_to_cell(door.x_m, door.y_m))
        half = reach + int(math.ceil(door.width_m / 2 / res))
        r0, r1 = max(row - half, 0), min(row + half + 1, geometry.height)
        c0, c1 = max(col - half, 0), min(col + half + 1, geometry.width)
        if r0 >= r1 or c0 >= c1:
            continue
        seed = openings[r0:r1, c0:c1].copy()
        if geometry.contains(row, col):
            seed[row - r0, col - c0] = True
        near = ndimage.distance_transform_edt(~seed) * res <= DOORWAY_RADIUS_M
        sides = np.isin(room_labels[r0:r1, c0:c1], door.rooms) | openings[r0:r1, c0:c1]
        mask[r0:r1, c0:c1] |= near & sides
    return mask
