"""Door frames and open leaves: posts where a wall stands beside an opening, a lintel when
both do, and a leaf lying flat against the wall."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mapping.geometry import GridGeometry
from mission.backends.sim import furniture as pieces
from mission.backends.sim.furniture import DOOR_HEIGHT_M
from mission.backends.sim.rasterise import rasterise_primitives
from mission.backends.sim.world import Door, Primitive


@dataclass(frozen=True)
class WallBeside:
    """The wall found beside one end of a door opening: its extent across the wall, from
    `near_m` to `far_m` along the door's normal (left of `along_rad`) [m]."""

    near_m: float
    far_m: float


def walls_beside(walls: np.ndarray, geometry: GridGeometry, door: Door) -> dict[int, WallBeside]:
    """Walls at the two ends of a door's opening, keyed by end (-1, +1 along `along_rad`);
    an end with no wall (an open passage) is absent."""
    res = geometry.resolution_m
    ux, uy = math.cos(door.along_rad), math.sin(door.along_rad)
    nx, ny = -uy, ux
    found: dict[int, WallBeside] = {}
    for end in (-1, 1):
        offs = []
        for along in (door.width_m / 2 + 0.12, door.width_m / 2 + 0.3):
            for k in range(-14, 15):
                x = door.x_m + end * ux * along + nx * k * res
                y = door.y_m + end * uy * along + ny * k * res
                row, col = (int(v) for v in geometry.world_to_cell(x, y))
                if bool(geometry.contains(row, col)) and walls[row, col]:
                    offs.append(k * res)
        if len(offs) >= 4:
            # the run of wall cells nearest to the door line, at most 0.5 m deep
            ks = sorted({round(o / res) for o in offs})
            k0 = min(ks, key=abs)
            lo = hi = k0
            while lo - 1 in ks and (hi - lo) * res < 0.5:
                lo -= 1
            while hi + 1 in ks and (hi - lo) * res < 0.5:
                hi += 1
            found[end] = WallBeside(lo * res - res / 2, hi * res + res / 2)
    return found


def door_primitives(
    door: Door, beside: dict[int, WallBeside], leaf_side: float, rng: np.random.Generator
) -> list[Primitive]:
    """Frame posts (where a wall stands beside the opening), a lintel (when both do) and an
    open leaf lying flat against the wall on the side `leaf_side` (+1 = left of `along_rad`)."""
    half_w = door.width_m / 2
    parts: list[pieces.Local] = []
    # Local frame of the door: +x along its normal (left of `along`), +y along -`along`.
    for end, wall in beside.items():
        t = wall.far_m - wall.near_m + 0.06
        mid = (wall.far_m + wall.near_m) / 2
        parts.append(
            pieces.box(
                mid, -end * (half_w + 0.04), 0.0, t, 0.08, DOOR_HEIGHT_M + 0.08, "door_frame"
            )
        )
    if len(beside) == 2:
        near = min(w.near_m for w in beside.values())
        far = max(w.far_m for w in beside.values())
        parts.append(
            pieces.box(
                (near + far) / 2,
                0.0,
                DOOR_HEIGHT_M,
                far - near + 0.06,
                door.width_m + 0.16,
                0.1,
                "door_frame",
            )
        )
    ends = list(beside)
    if ends:
        end = ends[int(rng.integers(len(ends)))]
        wall = beside[end]
        face = wall.far_m if leaf_side > 0 else wall.near_m
        leaf_x = face + leaf_side * 0.045
        leaf_y = -end * (half_w + 0.08 + half_w)
        parts.append(
            pieces.box(leaf_x, leaf_y, 0.01, 0.04, door.width_m, DOOR_HEIGHT_M - 0.02, "door")
        )
        parts.append(
            pieces.box(
                leaf_x + leaf_side * 0.04,
                leaf_y + end * (half_w - 0.1),
                1.0,
                0.04,
                0.12,
                0.03,
                "metal",
            )
        )
    yaw = door.along_rad + math.pi / 2
    return pieces.to_world(parts, door.x_m, door.y_m, yaw, "door")


def leaf_fits(
    leaf: Primitive, walls: np.ndarray, openings: np.ndarray | None, geometry: GridGeometry
) -> bool:
    """Whether an open door leaf (or its handle) lies flat against a wall along its whole
    length and off every opening."""
    yaw = leaf.yaw_rad
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = leaf.half_size_m[0], leaf.half_size_m[1]
    for side in (-1.0, 1.0):  # the wall is on one side of the leaf's thin axis
        ok = True
        for t in np.linspace(-hy, hy, 7):
            lx = side * (hx + 0.04)
            x = leaf.center_m[0] + c * lx - s * t
            y = leaf.center_m[1] + s * lx + c * t
            row, col = (int(v) for v in geometry.world_to_cell(x, y))
            if not (bool(geometry.contains(row, col)) and walls[row, col]):
                ok = False
                break
        if ok:
            break
    else:
        return False
    if openings is not None:
        foot = rasterise_primitives([leaf], geometry)
        if (foot & openings).any():
            return False
    return True
