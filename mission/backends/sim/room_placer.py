"""Placing furniture within one room: a piece is kept only if it stands on free floor, off
the door zones, and the robot can still reach every door and circulate; the room's main
rectangle and which of its sides are walls."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from mapping.geometry import GridGeometry
from mission.backends.sim.rasterise import rasterise_primitives
from mission.backends.sim.world import ROBOT_HEIGHT_M, ROBOT_RADIUS_M, Primitive

CLEARANCE_M = ROBOT_RADIUS_M + 0.07
"""Clearance the robot's centre keeps from furniture when we check circulation [m]."""
MAX_POCKET_FRACTION = 0.12
"""Largest share of a room's navigable cells that furniture may cut off from its doors."""

_S8 = np.ones((3, 3), dtype=bool)


@dataclass
class RoomPlacer:
    """Tries pieces in one room and keeps those that leave doors and passages clear."""

    geometry: GridGeometry  # of the crop
    floor: np.ndarray  # (h, w) bool, the room's own cells
    blocked: np.ndarray  # (h, w) bool, furniture footprints so far
    keep: np.ndarray  # (h, w) bool, door approach zones
    targets: list[np.ndarray]  # per door, (h, w) bool cells the robot must still reach
    placed: list[Primitive] = field(default_factory=list)
    clear: np.ndarray = field(init=False)  # (h, w) float, distance to the nearest obstacle [m]

    def __post_init__(self) -> None:
        self.clear = ndimage.distance_transform_edt(self.floor & ~self.blocked) * self.res

    @property
    def res(self) -> float:
        return self.geometry.resolution_m

    def ok(self, clear: np.ndarray) -> bool:
        """Whether the navigable cells of a clearance map [m] reach every door and no more
        than `MAX_POCKET_FRACTION` of them is cut off."""
        nav = clear > CLEARANCE_M
        total = int(nav.sum())
        if total == 0:
            return False
        labels, n = ndimage.label(nav, structure=_S8)
        sizes = np.bincount(labels.ravel(), minlength=n + 1)
        sizes[0] = 0
        main = 0
        for target in self.targets:
            ids = np.unique(labels[target & nav])
            ids = ids[ids > 0]
            if ids.size == 0:
                return False
            if main == 0:
                main = int(ids[np.argmax(sizes[ids])])
            if main not in ids:
                return False
        if main == 0:
            main = int(np.argmax(sizes))
        return (total - int(sizes[main])) <= MAX_POCKET_FRACTION * total

    def try_place(self, prims: list[Primitive], check_flow: bool = True) -> bool:
        """Add `prims` (one piece) if it fits on free floor, off the door zones, and the room
        stays navigable; returns whether it was added."""
        low = [p for p in prims if p.bottom_m < ROBOT_HEIGHT_M]
        if low:
            for p in low:  # the outline of every low part must lie inside the crop
                corners = p.footprint_corners_m()
                rc = self.geometry.world_to_cell(corners[:, 0], corners[:, 1])
                if not self.geometry.contains(rc[:, 0], rc[:, 1]).all():
                    return False
            foot = rasterise_primitives(low, self.geometry)
            if (foot & (~self.floor | self.blocked | self.keep)).any():
                return False
            rows, cols = np.nonzero(foot)
            if rows.size == 0:
                self.placed += prims
                return True
            clear = self._clearance_with(foot, rows, cols)
            if check_flow and not self.ok(clear):
                return False
            self.blocked = self.blocked | foot
            self.clear = clear
        self.placed += prims
        return True

    def try_place_flat(self, prims: list[Primitive]) -> bool:
        """Add a flat piece on a wall (skirting, socket, tiles): its low parts may stand behind
        other furniture and their footprint off the room's floor (in the wall) is ignored,
        but they keep off door zones and the room stays navigable."""
        low = [p for p in prims if p.bottom_m < ROBOT_HEIGHT_M]
        if not low:
            self.placed += prims
            return True
        foot = rasterise_primitives(low, self.geometry) & self.floor & ~self.blocked
        if (foot & self.keep).any():
            return False
        rows, cols = np.nonzero(foot)
        if rows.size:
            clear = self._clearance_with(foot, rows, cols)
            if not self.ok(clear):
                return False
            # not added to `blocked`: a piece standing in front of it may share those cells
            self.clear = clear
        self.placed += prims
        return True

    def _clearance_with(self, foot: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """The clearance map [m] with footprint `foot` ((h, w) bool, its cells at `rows`,
        `cols`) added; recomputed only near it, where alone it can change."""
        m = int(math.ceil(CLEARANCE_M / self.res)) + 2
        r0, r1 = max(rows.min() - m, 0), min(rows.max() + m + 1, foot.shape[0])
        c0, c1 = max(cols.min() - m, 0), min(cols.max() + m + 1, foot.shape[1])
        local = ndimage.distance_transform_edt(~foot[r0:r1, c0:c1]) * self.res
        clear = self.clear.copy()
        clear[r0:r1, c0:c1] = np.minimum(clear[r0:r1, c0:c1], local)
        return clear

    def is_free(self, prims: list[Primitive], margin_m: float) -> bool:
        """Whether the boxes bounding `prims`, grown by `margin_m` [m] across the floor, touch
        nothing placed so far."""
        if not self.placed:
            return True
        have = np.array([_aabb(p) for p in self.placed])
        for p in prims:
            box = np.array(_aabb(p))
            box[:2] -= margin_m
            box[3:5] += margin_m
            hit = (
                (have[:, 0] < box[3])
                & (have[:, 3] > box[0])
                & (have[:, 1] < box[4])
                & (have[:, 4] > box[1])
                & (have[:, 2] < box[5])
                & (have[:, 5] > box[2])
            )
            if hit.any():
                return False
        return True


def _aabb(p: Primitive) -> tuple[float, float, float, float, float, float]:
    """(xmin, ymin, zmin, xmax, ymax, zmax) [m] bounding a primitive."""
    hx, hy, hz = p.half_size_m
    if p.shape == "box":
        c, s = abs(math.cos(p.yaw_rad)), abs(math.sin(p.yaw_rad))
        hx, hy = c * hx + s * hy, s * hx + c * hy
    x, y, z = p.center_m
    return (x - hx, y - hy, z - hz, x + hx, y + hy, z + hz)


@dataclass(frozen=True)
class Side:
    """A wall side of the room's main rectangle: pieces stand on `inward` of its line."""

    name: str
    x0: float
    y0: float
    x1: float
    y1: float
    facing_rad: float  # direction pointing into the room [rad]

    @property
    def length_m(self) -> float:
        return math.hypot(self.x1 - self.x0, self.y1 - self.y0)

    def point(self, along_m: float, depth_m: float) -> tuple[float, float]:
        ux, uy = (self.x1 - self.x0) / self.length_m, (self.y1 - self.y0) / self.length_m
        nx, ny = math.cos(self.facing_rad), math.sin(self.facing_rad)
        return self.x0 + ux * along_m + nx * depth_m, self.y0 + uy * along_m + ny * depth_m


def sides_of(rect: tuple[float, float, float, float]) -> list[Side]:
    """The four sides of a rectangle (xmin, ymin, xmax, ymax) [m], each facing into it."""
    x0, y0, x1, y1 = rect
    return [
        Side("S", x0, y0, x1, y0, math.pi / 2),
        Side("N", x1, y1, x0, y1, -math.pi / 2),
        Side("W", x0, y1, x0, y0, 0.0),
        Side("E", x1, y0, x1, y1, math.pi),
    ]


def largest_rectangle(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(row0, col0, row1, col1), half-open, of the largest all-True axis-aligned rectangle of
    a (H, W) bool mask (all zeros when the mask is empty)."""
    h, w = mask.shape
    heights = np.zeros(w, dtype=np.int64)
    best = (0, 0, 0, 0, 0)
    for r in range(h):
        heights = np.where(mask[r], heights + 1, 0)
        stack: list[int] = []
        hl = heights.tolist() + [0]
        for c in range(w + 1):
            while stack and hl[stack[-1]] >= hl[c]:
                top = stack.pop()
                height = hl[top]
                left = stack[-1] + 1 if stack else 0
                area = height * (c - left)
                if area > best[0]:
                    best = (area, r - height + 1, left, r + 1, c)
            stack.append(c)
    return best[1], best[2], best[3], best[4]


WALL_SIDE_PROBES_M = (0.08, 0.15, 0.25)
"""Depths outside a side of the room's main rectangle at which a wall is looked for [m]: the
rectangle of a scanned plan's slightly skewed room stops a cell or few short of its walls."""


def is_wall_side(side: Side, walls: np.ndarray, crop: GridGeometry) -> bool:
    """Whether a wall runs along most of this side of the rectangle, within
    `WALL_SIDE_PROBES_M` outside it."""
    n = max(int(side.length_m / 0.25), 2)
    along = np.linspace(0.1, side.length_m - 0.1, n)
    is_wall = np.zeros(n, dtype=bool)
    for depth in WALL_SIDE_PROBES_M:
        pts = np.array([side.point(a, -depth) for a in along])
        rc = crop.world_to_cell(pts[:, 0], pts[:, 1])
        inside = crop.contains(rc[:, 0], rc[:, 1])
        rows, cols = rc[inside, 0], rc[inside, 1]
        is_wall[np.nonzero(inside)[0]] |= walls[rows, cols]
    return side.length_m >= 1.0 and float(is_wall.mean()) >= 0.8


def is_exterior_side(
    side: Side,
    walls: np.ndarray,
    room_labels: np.ndarray,
    openings: np.ndarray | None,
    geometry: GridGeometry,
) -> bool:
    """Whether most of the band 0.4–0.6 m beyond this side lies outside the building."""
    n = max(int(side.length_m / 0.25), 2)
    along = np.linspace(0.1, side.length_m - 0.1, n)
    out = 0
    for a in along:
        cells = [geometry.world_to_cell(*side.point(float(a), -d)) for d in (0.4, 0.6)]
        for row, col in ((int(r), int(c)) for r, c in cells):
            inside = bool(geometry.contains(row, col))
            if not inside or (
                not walls[row, col]
                and room_labels[row, col] == 0
                and (openings is None or not openings[row, col])
            ):
                out += 1
    return side.length_m >= 1.0 and out >= 1.6 * n
