"""Furniture per room category, as `Primitive`s, placed so that every door stays clear and the
robot can still reach and circulate in every room.

`furnish_world` takes a bare plan (walls, room labels, doors) and returns door frames and
leaves for every opening plus the furniture of every room. Pieces are tried one at a time;
a piece that would overlap another, stand in front of a door or cut the room's free space
apart is dropped. Layout, counts, sizes and materials come from the `np.random.Generator`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from mapping.geometry import GridGeometry
from mission.backends.sim.rasterise import rasterise_primitives
from mission.backends.sim.world import (
    ROBOT_HEIGHT_M,
    ROBOT_RADIUS_M,
    Door,
    Primitive,
    Room,
)

DOOR_HEIGHT_M = 2.05
"""Clear height of a door opening [m]; the lintel above it is part of the frame."""
DOOR_KEEP_CLEAR_M = 0.9
"""No furniture within this distance of a door's centre [m]."""
CLEARANCE_M = ROBOT_RADIUS_M + 0.07
"""Clearance the robot's centre keeps from furniture when we check circulation [m]."""
MAX_POCKET_FRACTION = 0.12
"""Largest share of a room's navigable cells that furniture may cut off from its doors."""

_S8 = np.ones((3, 3), dtype=bool)

# A local primitive: shape, centre (x, y, z) [m] in the piece's frame (+x = its front), half
# sizes [m], yaw [rad] in the piece's frame, material.
_Local = tuple[str, tuple[float, float, float], tuple[float, float, float], float, str]
# A piece: its local parts, depth along its facing [m] and width across it [m].
_Piece = tuple[list[_Local], float, float]
_Maker = Callable[[np.random.Generator], _Piece]


def _box(
    x: float, y: float, z0: float, sx: float, sy: float, sz: float, material: str, yaw: float = 0.0
) -> _Local:
    """A box with its bottom at z0 and full sizes (sx, sy, sz) [m]."""
    return ("box", (x, y, z0 + sz / 2), (sx / 2, sy / 2, sz / 2), yaw, material)


def _cyl(x: float, y: float, z0: float, radius: float, height: float, material: str) -> _Local:
    """An upright cylinder with its bottom at z0 [m]."""
    return ("cylinder", (x, y, z0 + height / 2), (radius, radius, height / 2), 0.0, material)


def _pick(rng: np.random.Generator, options: Sequence[str]) -> str:
    return options[int(rng.integers(len(options)))]


def _u(rng: np.random.Generator, lo: float, hi: float, step: float = 0.05) -> float:
    """A uniform size in [lo, hi] rounded to `step` [m]."""
    return round(float(rng.uniform(lo, hi)) / step) * step


# ---------------------------------------------------------------------------------------------
# Piece templates: lists of local primitives, the piece's front facing +x, centred on (0, 0).
# Each returns (parts, depth along x [m], width along y [m]).


def _chair(rng: np.random.Generator, fabric: str) -> tuple[list[_Local], float, float]:
    seat = 0.46
    parts = [
        _cyl(0.0, 0.0, 0.0, 0.24, 0.05, "metal_dark"),
        _cyl(0.0, 0.0, 0.05, 0.035, 0.37, "metal"),
        _box(0.0, 0.0, 0.42, seat, seat, 0.07, fabric),
        _box(-seat / 2 + 0.04, 0.0, 0.49, 0.06, seat, 0.45, fabric),
    ]
    return parts, seat, seat


def _monitor(x: float, y: float, z0: float, yaw: float = 0.0) -> list[_Local]:
    return [
        _box(x, y, z0, 0.18, 0.2, 0.02, "plastic_black", yaw),
        _box(x, y, z0 + 0.02, 0.04, 0.05, 0.16, "plastic_black", yaw),
        _box(x + 0.03, y, z0 + 0.14, 0.03, 0.55, 0.34, "screen", yaw),
    ]


def _desk(rng: np.random.Generator, with_monitor: bool) -> tuple[list[_Local], float, float]:
    w, d, h = _u(rng, 1.2, 1.8), _u(rng, 0.7, 0.85), 0.74
    top = _pick(rng, ("wood_light", "wood_dark", "plastic_white"))
    parts = [
        _box(0.0, 0.0, h - 0.03, d, w, 0.03, top),
        _box(0.0, w / 2 - 0.02, 0.0, d, 0.04, h - 0.03, "metal_dark"),
        _box(0.0, -w / 2 + 0.02, 0.0, d, 0.04, h - 0.03, "metal_dark"),
        _box(-d / 2 + 0.02, 0.0, 0.3, 0.02, w - 0.08, h - 0.33, "metal_dark"),
    ]
    if rng.random() < 0.6:  # a drawer pedestal under one side
        side = 1.0 if rng.random() < 0.5 else -1.0
        parts.append(_box(-0.05, side * (w / 2 - 0.25), 0.0, d - 0.15, 0.4, 0.6, "metal"))
    if with_monitor:
        parts += _monitor(-d / 2 + 0.15, float(rng.uniform(-0.15, 0.15)) * w, h)
        if rng.random() < 0.5:
            parts += _monitor(-d / 2 + 0.17, -0.32 * w, h, 0.35)
        parts.append(_box(0.1, 0.0, h, 0.15, 0.45, 0.02, "plastic_black"))  # keyboard
    return parts, d, w


def _cabinet(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    w, d, h = _u(rng, 0.8, 1.2), _u(rng, 0.4, 0.5), _u(rng, 1.0, 2.0)
    mat = _pick(rng, ("metal", "metal_dark", "wood_light", "plastic_white"))
    parts = [_box(0.0, 0.0, 0.0, d, w, h, mat)]
    for k in range(int(h // 0.4)):  # drawer or door handles
        parts.append(_box(d / 2 + 0.01, 0.0, 0.25 + 0.4 * k, 0.02, 0.2, 0.02, "metal"))
    return parts, d, w


def _bookshelf(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    w, d, h = _u(rng, 0.8, 1.6), _u(rng, 0.3, 0.4), _u(rng, 1.6, 2.2)
    wood = _pick(rng, ("wood_light", "wood_dark"))
    parts = [
        _box(-d / 2 + 0.01, 0.0, 0.0, 0.02, w, h, wood),
        _box(0.0, w / 2 - 0.015, 0.0, d, 0.03, h, wood),
        _box(0.0, -w / 2 + 0.015, 0.0, d, 0.03, h, wood),
        _box(0.0, 0.0, 0.0, d, w, 0.08, wood),
    ]
    shelves = max(3, int(h / 0.38))
    pitch = (h - 0.1) / shelves
    for k in range(shelves):
        z = 0.08 + k * pitch
        parts.append(_box(0.0, 0.0, z + pitch - 0.02, d, w - 0.06, 0.02, wood))
        fill = float(rng.uniform(0.6, 0.95))
        bw = (w - 0.06) * fill
        parts.append(_box(-0.02, -(w - 0.06 - bw) / 2, z, d - 0.08, bw, pitch * 0.75, "books"))
    return parts, d, w


def _lab_bench(rng: np.random.Generator, w: float) -> tuple[list[_Local], float, float]:
    d, h = _u(rng, 0.75, 0.9), 0.9
    top = _pick(rng, ("plastic_black", "metal", "plastic_white"))
    parts = [
        _box(
            0.0,
            0.0,
            0.0,
            d - 0.06,
            w,
            h - 0.04,
            _pick(rng, ("wood_light", "metal", "plastic_white")),
        ),
        _box(0.0, 0.0, h - 0.04, d, w, 0.04, top),
    ]
    y = -w / 2 + 0.15
    while y < w / 2 - 0.3:
        kind = rng.random()
        if kind < 0.45:  # an instrument box with a small screen
            ew, ed, eh = _u(rng, 0.3, 0.6), _u(rng, 0.3, 0.5), _u(rng, 0.2, 0.5)
            parts.append(_box(-d / 2 + ed / 2 + 0.05, y + ew / 2, h, ed, ew, eh, "equipment"))
            parts.append(
                _box(
                    -d / 2 + ed + 0.06,
                    y + ew / 2,
                    h + eh * 0.4,
                    0.01,
                    ew * 0.5,
                    eh * 0.35,
                    "screen",
                )
            )
            y += ew + 0.15
        elif kind < 0.75:  # bottles and flasks
            for k in range(int(rng.integers(2, 5))):
                r = _u(rng, 0.03, 0.06, 0.01)
                parts.append(
                    _cyl(-0.05 + 0.12 * (k % 2), y + 0.08 * k, h, r, _u(rng, 0.12, 0.3), "glass")
                )
            y += 0.4
        else:  # a microscope-like stack
            parts += [
                _box(-0.1, y + 0.15, h, 0.3, 0.25, 0.05, "plastic_white"),
                _box(-0.2, y + 0.15, h + 0.05, 0.06, 0.08, 0.35, "plastic_white"),
                _cyl(-0.05, y + 0.15, h + 0.15, 0.04, 0.25, "metal_dark"),
            ]
            y += 0.45
    return parts, d, w


def _instrument_shelf(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    w, d, h = _u(rng, 1.0, 1.6), _u(rng, 0.45, 0.6), _u(rng, 1.8, 2.1)
    parts = [
        _box(0.0, w / 2 - 0.02, 0.0, d, 0.04, h, "metal"),
        _box(0.0, -w / 2 + 0.02, 0.0, d, 0.04, h, "metal"),
    ]
    for z in np.linspace(0.1, h - 0.05, 4):
        parts.append(_box(0.0, 0.0, float(z), d, w, 0.03, "metal"))
        y = -w / 2 + 0.08
        while y < w / 2 - 0.25 and z < h - 0.3:
            ew = _u(rng, 0.2, 0.45)
            eh = _u(rng, 0.15, 0.35)
            mat = _pick(rng, ("equipment", "plastic_white", "metal_dark", "plastic_black"))
            parts.append(_box(0.0, y + ew / 2, float(z) + 0.03, d * 0.8, ew, eh, mat))
            y += ew + _u(rng, 0.05, 0.2)
    return parts, d, w


def _fume_hood(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    w, d = _u(rng, 1.2, 1.8), 0.85
    body = _pick(rng, ("plastic_white", "metal"))
    return (
        [
            _box(0.0, 0.0, 0.0, d, w, 0.9, body),
            _box(0.0, 0.0, 0.9, d, w, 0.03, "plastic_black"),
            _box(0.0, w / 2 - 0.04, 0.9, d, 0.08, 1.5, body),
            _box(0.0, -w / 2 + 0.04, 0.9, d, 0.08, 1.5, body),
            _box(-d / 2 + 0.03, 0.0, 0.9, 0.06, w, 1.5, "metal_dark"),
            _box(0.0, 0.0, 1.95, d, w, 0.45, body),
            _box(d / 2 - 0.03, 0.0, 1.25, 0.02, w - 0.16, 0.7, "glass"),
            _box(d / 2 - 0.02, 0.0, 1.95, 0.01, w * 0.4, 0.12, "screen"),
        ],
        d,
        w,
    )


def _counter(
    rng: np.random.Generator, w: float, washroom: bool
) -> tuple[list[_Local], float, float]:
    d, h = 0.62, 0.9
    parts = [
        _box(-0.02, 0.0, 0.0, d - 0.04, w, h - 0.04, _pick(rng, ("wood_light", "plastic_white"))),
        _box(0.0, 0.0, h - 0.04, d, w, 0.04, _pick(rng, ("metal", "plastic_black", "ceramic"))),
        # tiles on the wall behind the counter
        _box(-d / 2 - 0.005, 0.0, h, 0.01, w, _u(rng, 0.6, 1.2), "tiles"),
    ]
    sinks = 1 if w < 1.6 else int(rng.integers(1, 1 + max(1, int(w / 0.9))))
    for k in range(sinks):
        y = -w / 2 + (k + 0.5) * w / sinks
        parts += [
            _box(0.02, y, h - 0.02, 0.4, 0.45, 0.03, "ceramic"),
            _box(0.02, y, h - 0.005, 0.3, 0.35, 0.01, "metal_dark"),
            _cyl(-d / 2 + 0.08, y, h, 0.02, 0.28, "metal"),
            _box(-d / 2 + 0.16, y, h + 0.24, 0.16, 0.03, 0.03, "metal"),
        ]
        if washroom:  # a mirror above each sink
            parts.append(_box(-d / 2 - 0.005, y, h + 0.35, 0.012, 0.6, 0.8, "glass"))
    return parts, d, w


def _dispenser(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    body = _pick(rng, ("plastic_white", "metal"))
    return (
        [
            _box(0.0, 0.0, 0.0, 0.34, 0.32, 1.0, body),
            _box(0.17, 0.0, 0.72, 0.02, 0.14, 0.12, "plastic_black"),
            _cyl(0.0, 0.0, 1.0, 0.14, 0.45, "water"),
        ],
        0.34,
        0.34,
    )


def _fridge(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    h = _u(rng, 1.4, 1.9)
    return (
        [
            _box(0.0, 0.0, 0.0, 0.62, 0.6, h, _pick(rng, ("plastic_white", "metal"))),
            _box(0.32, 0.22, h * 0.45, 0.03, 0.03, 0.4, "metal_dark"),
        ],
        0.62,
        0.6,
    )


def _bin(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    r = _u(rng, 0.14, 0.22, 0.01)
    return [_cyl(0.0, 0.0, 0.0, r, _u(rng, 0.45, 0.75), "bin")], 2 * r, 2 * r


def _plant(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    r = _u(rng, 0.18, 0.3, 0.01)
    h = _u(rng, 0.9, 1.7)
    return (
        [
            _cyl(0.0, 0.0, 0.0, r, 0.4, "pot"),
            _cyl(0.0, 0.0, 0.4, r * 0.25, h * 0.4, "wood_dark"),
            _cyl(0.0, 0.0, 0.4 + h * 0.3, r * 1.5, h * 0.7, "plant"),
        ],
        2 * r,
        2 * r,
    )


def _bench(rng: np.random.Generator, backrest: bool) -> tuple[list[_Local], float, float]:
    w, d = _u(rng, 1.4, 2.2), 0.5
    mat = _pick(rng, ("wood_light", "wood_dark", "fabric_red", "fabric_blue"))
    parts = [
        _box(0.0, w / 2 - 0.1, 0.0, d - 0.05, 0.06, 0.42, "metal_dark"),
        _box(0.0, -w / 2 + 0.1, 0.0, d - 0.05, 0.06, 0.42, "metal_dark"),
        _box(0.0, 0.0, 0.42, d, w, 0.05, mat),
    ]
    if backrest:
        parts.append(_box(-d / 2 + 0.03, 0.0, 0.47, 0.05, w, 0.4, mat))
    return parts, d, w


def _pillar(rng: np.random.Generator, height: float) -> tuple[list[_Local], float, float]:
    if rng.random() < 0.5:
        r = _u(rng, 0.2, 0.32, 0.01)
        return [_cyl(0.0, 0.0, 0.0, r, height, "plastic_white")], 2 * r, 2 * r
    s = _u(rng, 0.4, 0.6)
    return [_box(0.0, 0.0, 0.0, s, s, height, "plastic_white")], s, s


def _reception(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    w, d = _u(rng, 2.2, 3.4), 0.7
    wood = _pick(rng, ("wood_light", "wood_dark"))
    parts = [
        _box(0.25, 0.0, 0.0, 0.1, w, 1.1, wood),
        _box(0.25, 0.0, 1.1, 0.3, w, 0.04, "plastic_white"),
        _box(-0.1, 0.0, 0.0, d - 0.2, w, 0.74, "plastic_white"),
        _box(0.0, w / 2 - 0.05, 0.0, d, 0.1, 1.1, wood),
    ]
    parts += _monitor(-0.05, 0.3, 0.74, math.pi)
    return parts, d, w


def _table(rng: np.random.Generator, w: float, d: float) -> tuple[list[_Local], float, float]:
    h = 0.74
    top = _pick(rng, ("wood_light", "wood_dark", "plastic_white"))
    parts = [_box(0.0, 0.0, h - 0.03, d, w, 0.03, top)]
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            parts.append(
                _box(
                    sx * (d / 2 - 0.05),
                    sy * (w / 2 - 0.05),
                    0.0,
                    0.05,
                    0.05,
                    h - 0.03,
                    "metal_dark",
                )
            )
    return parts, d, w


def _wall_board(rng: np.random.Generator, kind: str, w: float) -> tuple[list[_Local], float, float]:
    """Something flat on a wall: notice board, whiteboard or projection screen."""
    if kind == "screen":
        h = w * 0.6
        return [_box(0.0, 0.0, 0.9, 0.03, w, h, "screen")], 0.03, w
    if kind == "whiteboard":
        return (
            [
                _box(0.0, 0.0, 0.85, 0.03, w, 1.2, "whiteboard"),
                _box(0.03, 0.0, 0.83, 0.06, w, 0.03, "metal"),
            ],
            0.03,
            w,
        )
    parts = [_box(0.0, 0.0, 1.0, 0.02, w, 0.9, "notice_board")]
    for _ in range(int(rng.integers(2, 6))):  # notes pinned on it
        parts.append(
            _box(
                0.012,
                float(rng.uniform(-w / 2 + 0.15, w / 2 - 0.15)),
                float(rng.uniform(1.05, 1.65)),
                0.004,
                0.21,
                0.28,
                "plastic_white",
            )
        )
    return parts, 0.02, w


def _closed_door(width: float) -> tuple[list[_Local], float, float]:
    """A closed door leaf flat on a wall, with its frame (for doors along corridors)."""
    return (
        [
            _box(0.0, 0.0, 0.0, 0.04, width, DOOR_HEIGHT_M, "door"),
            _box(0.01, width / 2 + 0.04, 0.0, 0.06, 0.08, DOOR_HEIGHT_M + 0.08, "door_frame"),
            _box(0.01, -width / 2 - 0.04, 0.0, 0.06, 0.08, DOOR_HEIGHT_M + 0.08, "door_frame"),
            _box(0.01, 0.0, DOOR_HEIGHT_M, 0.06, width + 0.16, 0.08, "door_frame"),
            _box(0.04, width / 2 - 0.1, 1.0, 0.04, 0.12, 0.03, "metal"),
        ],
        0.04,
        width + 0.16,
    )


def _to_world(
    parts: Iterable[_Local], x: float, y: float, yaw: float, group: str
) -> list[Primitive]:
    """Place local parts at (x, y) [m] facing `yaw` [rad] as world primitives."""
    c, s = math.cos(yaw), math.sin(yaw)
    out = []
    for shape, (lx, ly, lz), half, lyaw, material in parts:
        out.append(
            Primitive(
                shape=shape,
                center_m=(
                    round(x + c * lx - s * ly, 4),
                    round(y + s * lx + c * ly, 4),
                    round(lz, 4),
                ),
                half_size_m=(round(half[0], 4), round(half[1], 4), round(half[2], 4)),
                yaw_rad=round(yaw + lyaw, 6),
                material=material,
                group=group,
            )
        )
    return out


# ---------------------------------------------------------------------------------------------
# Door frames and leaves.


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
    parts: list[_Local] = []
    # Local frame of the door: +x along its normal (left of `along`), +y along -`along`.
    for end, wall in beside.items():
        t = wall.far_m - wall.near_m + 0.06
        mid = (wall.far_m + wall.near_m) / 2
        parts.append(
            _box(mid, -end * (half_w + 0.04), 0.0, t, 0.08, DOOR_HEIGHT_M + 0.08, "door_frame")
        )
    if len(beside) == 2:
        near = min(w.near_m for w in beside.values())
        far = max(w.far_m for w in beside.values())
        parts.append(
            _box(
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
        parts.append(_box(leaf_x, leaf_y, 0.01, 0.04, door.width_m, DOOR_HEIGHT_M - 0.02, "door"))
        parts.append(
            _box(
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
    return _to_world(parts, door.x_m, door.y_m, yaw, "door")


# ---------------------------------------------------------------------------------------------
# Placement within a room.


@dataclass
class _RoomPlacer:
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
            # clearance changes only near the new footprint
            m = int(math.ceil(CLEARANCE_M / self.res)) + 2
            r0, r1 = max(rows.min() - m, 0), min(rows.max() + m + 1, foot.shape[0])
            c0, c1 = max(cols.min() - m, 0), min(cols.max() + m + 1, foot.shape[1])
            local = ndimage.distance_transform_edt(~foot[r0:r1, c0:c1]) * self.res
            clear = self.clear.copy()
            clear[r0:r1, c0:c1] = np.minimum(clear[r0:r1, c0:c1], local)
            if check_flow and not self.ok(clear):
                return False
            self.blocked = self.blocked | foot
            self.clear = clear
        self.placed += prims
        return True


@dataclass(frozen=True)
class _Side:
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


def _sides(rect: tuple[float, float, float, float]) -> list[_Side]:
    x0, y0, x1, y1 = rect
    return [
        _Side("S", x0, y0, x1, y0, math.pi / 2),
        _Side("N", x1, y1, x0, y1, -math.pi / 2),
        _Side("W", x0, y1, x0, y0, 0.0),
        _Side("E", x1, y0, x1, y1, math.pi),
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


class _Furnisher:
    """Furnishes one room of a category into a `_RoomPlacer`."""

    def __init__(
        self,
        placer: _RoomPlacer,
        rect: tuple[float, float, float, float],
        wall_sides: list[_Side],
        doors: list[Door],
        ceiling_m: float,
        rng: np.random.Generator,
    ) -> None:
        self.p = placer
        self.rect = rect
        self.sides = wall_sides
        self.doors = doors
        self.ceiling_m = ceiling_m
        self.rng = rng

    def _put(
        self,
        piece: tuple[list[_Local], float, float],
        x: float,
        y: float,
        yaw: float,
        group: str,
        check_flow: bool = True,
    ) -> bool:
        return self.p.try_place(_to_world(piece[0], x, y, yaw, group), check_flow)

    def along_wall(
        self,
        make: _Maker,
        group: str,
        count: int,
        gap_m: float = 0.02,
        spacing_m: tuple[float, float] = (0.1, 0.6),
        sides: list[_Side] | None = None,
    ) -> int:
        """Put up to `count` pieces from `make(rng)` with their backs against wall sides."""
        placed = 0
        sides = list(sides if sides is not None else self.sides)
        sides = [sides[int(i)] for i in self.rng.permutation(len(sides))]
        for side in sides:
            pos = float(self.rng.uniform(0.1, 0.8))
            while placed < count:
                piece = make(self.rng)
                _, d, w = piece
                if pos + w > side.length_m - 0.05:
                    break
                x, y = side.point(pos + w / 2, d / 2 + gap_m)
                if self._put(piece, x, y, side.facing_rad, group):
                    placed += 1
                    pos += w + float(self.rng.uniform(*spacing_m))
                else:
                    pos += 0.3
            if placed >= count:
                break
        return placed

    def scatter(
        self, make: _Maker, group: str, count: int, margin_m: float, tries: int = 40
    ) -> int:
        """Put up to `count` pieces at random free spots at least `margin_m` from walls."""
        placed = 0
        x0, y0, x1, y1 = self.rect
        for _ in range(tries):
            if placed >= count or x1 - x0 < 2 * margin_m or y1 - y0 < 2 * margin_m:
                break
            x = float(self.rng.uniform(x0 + margin_m, x1 - margin_m))
            y = float(self.rng.uniform(y0 + margin_m, y1 - margin_m))
            yaw = float(self.rng.integers(4)) * math.pi / 2
            if self._put(make(self.rng), x, y, yaw, group):
                placed += 1
        return placed

    # -- categories ----------------------------------------------------------------------------

    def office(self) -> None:
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        area = (x1 - x0) * (y1 - y0)
        desks = max(1, min(6, int(area / float(rng.uniform(5.0, 9.0)))))
        fabric = _pick(rng, ("fabric_blue", "fabric_grey", "fabric_red"))
        sides = sorted(self.sides, key=lambda s: -s.length_m)
        n = 0
        for side in sides:
            pos = float(rng.uniform(0.15, 0.6))
            while n < desks:
                desk = _desk(rng, with_monitor=True)
                _, d, w = desk
                if pos + w > side.length_m - 0.1:
                    break
                x, y = side.point(pos + w / 2, d / 2 + 0.02)
                chair = _chair(rng, fabric)
                cx, cy = side.point(pos + w / 2 + float(rng.uniform(-0.2, 0.2)), d + 0.3)
                prims = _to_world(desk[0], x, y, side.facing_rad, "desk") + _to_world(
                    chair[0],
                    cx,
                    cy,
                    side.facing_rad + math.pi + float(rng.uniform(-0.4, 0.4)),
                    "chair",
                )
                if self.p.try_place(prims):
                    n += 1
                    pos += w + float(rng.uniform(0.1, 0.5))
                else:
                    pos += 0.3
            if n >= desks:
                break
        self.along_wall(_cabinet, "cabinet", int(rng.integers(1, 3)))
        if rng.random() < 0.5:
            self.along_wall(_bookshelf, "bookshelf", 1)
        if rng.random() < 0.5:
            self.along_wall(_plant, "plant", 1)
        self.along_wall(_bin, "bin", 1)

    def laboratory(self) -> None:
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        self.along_wall(_fume_hood, "fume_hood", 1 if rng.random() < 0.8 else 2)
        benches = int(rng.integers(2, 5))
        self.along_wall(lambda r: _lab_bench(r, _u(r, 1.6, 3.0)), "lab_bench", benches)
        short = min(x1 - x0, y1 - y0)
        if short >= 5.2:  # an island bench down the middle, with aisles on both sides
            along_x = (x1 - x0) >= (y1 - y0)
            length = (max(x1 - x0, y1 - y0)) * float(rng.uniform(0.35, 0.55))
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            self._put(
                _lab_bench(rng, round(length, 1)),
                cx,
                cy,
                math.pi / 2 if along_x else 0.0,
                "lab_bench",
            )
        self.along_wall(_instrument_shelf, "instrument_shelf", int(rng.integers(1, 3)))
        fabric = _pick(rng, ("fabric_grey", "fabric_blue"))
        self.scatter(lambda r: _chair(r, fabric), "chair", int(rng.integers(1, 4)), 1.0)
        self.along_wall(_bin, "bin", 1)

    def seminar_room(self) -> None:
        rng = self.rng
        x0, y0, x1, y1 = self.rect

        # the front is the wall side farthest from the doors (or a long side otherwise)
        def door_dist(side: _Side) -> float:
            mx, my = side.point(side.length_m / 2, 0.0)
            return min((math.hypot(d.x_m - mx, d.y_m - my) for d in self.doors), default=0.0)

        front = (
            max(self.sides, key=lambda s: (door_dist(s), s.length_m))
            if self.sides
            else _sides(self.rect)[0]
        )
        kind = "screen" if rng.random() < 0.6 else "whiteboard"
        board_w = min(front.length_m * 0.6, _u(rng, 1.8, 3.0))
        bx, by = front.point(front.length_m / 2, 0.02)
        self._put(_wall_board(rng, kind, board_w), bx, by, front.facing_rad, kind)
        if kind == "screen" and rng.random() < 0.6:
            wx, wy = front.point(front.length_m * 0.15 + 0.6, 0.02)
            self._put(_wall_board(rng, "whiteboard", 1.2), wx, wy, front.facing_rad, "whiteboard")
        lx, ly = front.point(front.length_m * float(rng.choice([0.15, 0.85])), 0.9)
        self._put(
            (
                [_box(0.0, 0.0, 0.0, 0.45, 0.6, 1.1, _pick(rng, ("wood_dark", "wood_light")))],
                0.45,
                0.6,
            ),
            lx,
            ly,
            front.facing_rad + math.pi,
            "lectern",
        )
        with_tables = rng.random() < 0.7
        fabric = _pick(rng, ("fabric_blue", "fabric_red", "fabric_grey"))
        pitch = _u(rng, 1.0, 1.25) if with_tables else _u(rng, 0.85, 1.0)
        depth = 2.2
        aisle = _u(rng, 1.1, 1.4)
        span = front.length_m - 0.9  # leave a side aisle of ~0.9 m at one end
        depth_limit = (y1 - y0) if front.name in ("S", "N") else (x1 - x0)
        rows = 0
        while depth + 0.6 < depth_limit - 0.9 and rows < 12:
            pos = 0.45
            while pos + 1.2 <= span:
                block = min(span - pos, _u(rng, 2.4, 4.2))
                seats = max(1, int(block / 0.6))
                block = seats * 0.6
                cx, cy = front.point(pos + block / 2, depth)
                prims: list[Primitive] = []
                if with_tables:
                    tx, ty = front.point(pos + block / 2, depth - 0.4)
                    prims += _to_world(
                        _table(rng, block, 0.5)[0], tx, ty, front.facing_rad, "table"
                    )
                for k in range(seats):
                    sx, sy = front.point(pos + 0.3 + 0.6 * k, depth)
                    prims += _to_world(
                        _chair(rng, fabric)[0], sx, sy, front.facing_rad + math.pi, "seat"
                    )
                self.p.try_place(prims)
                pos += block + aisle
            depth += pitch
            rows += 1
        self.along_wall(_bin, "bin", 1)

    def study_room(self) -> None:
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        self.along_wall(
            _bookshelf, "bookshelf", int(rng.integers(2, 6)), gap_m=0.02, spacing_m=(0.0, 0.2)
        )
        fabric = _pick(rng, ("fabric_blue", "fabric_grey", "fabric_red"))
        area = (x1 - x0) * (y1 - y0)
        tables = max(1, min(4, int(area / 12.0)))
        for _ in range(tables * 6):
            if tables <= 0:
                break
            w, d = _u(rng, 1.2, 2.0), _u(rng, 0.8, 1.0)
            margin = d / 2 + 0.95
            if x1 - x0 < 2 * margin or y1 - y0 < 2 * margin:
                break
            x = float(rng.uniform(x0 + margin, x1 - margin))
            y = float(rng.uniform(y0 + margin, y1 - margin))
            yaw = 0.0 if rng.random() < 0.5 else math.pi / 2
            prims = _to_world(_table(rng, w, d)[0], x, y, yaw, "table")
            per_side = max(1, int(w / 0.7))
            for side in (-1.0, 1.0):
                for k in range(per_side):
                    if rng.random() < 0.15:
                        continue
                    ly = -w / 2 + (k + 0.5) * w / per_side
                    lx = side * (d / 2 + 0.2)
                    c, s = math.cos(yaw), math.sin(yaw)
                    prims += _to_world(
                        _chair(rng, fabric)[0],
                        x + c * lx - s * ly,
                        y + s * lx + c * ly,
                        yaw + (math.pi if side > 0 else 0.0),
                        "chair",
                    )
            if self.p.try_place(prims):
                tables -= 1
        if rng.random() < 0.6:
            self.along_wall(_plant, "plant", 1)

    def water_room(self) -> None:
        rng = self.rng
        washroom = rng.random() < 0.4
        self.along_wall(lambda r: _counter(r, _u(r, 1.2, 2.8), washroom), "counter", 1)
        if not washroom:
            self.along_wall(_fridge, "fridge", 1)
        self.along_wall(_dispenser, "water_dispenser", 1)
        self.along_wall(_bin, "bin", int(rng.integers(1, 4)), spacing_m=(0.05, 0.3))
        # tiles on the free stretches of every wall side, in panels of about a metre
        h = _u(rng, 1.2, 1.8)
        for side in self.sides:
            panels = max(1, int(side.length_m / 1.0))
            pw = (side.length_m - 0.04) / panels
            for k in range(panels):
                x, y = side.point(0.02 + (k + 0.5) * pw, 0.006)
                tile = [_box(0.0, 0.0, 0.0, 0.012, pw, h, "tiles")]
                self.p.try_place(_to_world(tile, x, y, side.facing_rad, "tiles"), check_flow=False)

    def great_hall(self) -> None:
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        # reception desk near the door nearest to the rectangle's centre
        if self.doors:
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            door = min(self.doors, key=lambda d: math.hypot(d.x_m - cx, d.y_m - cy))
            for _ in range(30):
                ang = float(rng.uniform(0, 2 * math.pi))
                r = float(rng.uniform(2.2, 4.5))
                x, y = door.x_m + r * math.cos(ang), door.y_m + r * math.sin(ang)
                yaw = math.atan2(door.y_m - y, door.x_m - x)
                yaw = round(yaw / (math.pi / 2)) * (math.pi / 2)
                if self._put(_reception(rng), x, y, yaw, "reception_desk"):
                    break
        # pillars on a regular grid, far from the walls so the floor stays wide open
        pitch = _u(rng, 4.0, 6.0)
        inset = _u(rng, 2.2, 3.2)
        nx = int(max(x1 - x0 - 2 * inset, 0.0) // pitch) + 1
        ny = int(max(y1 - y0 - 2 * inset, 0.0) // pitch) + 1
        height = self.ceiling_m
        for i in range(nx):
            for j in range(ny):
                x = x0 + (x1 - x0 - (nx - 1) * pitch) / 2 + i * pitch
                y = y0 + (y1 - y0 - (ny - 1) * pitch) / 2 + j * pitch
                self._put(_pillar(rng, height), x, y, 0.0, "pillar")
        self.along_wall(
            lambda r: _bench(r, r.random() < 0.5),
            "bench",
            int(rng.integers(2, 6)),
            spacing_m=(1.0, 3.0),
        )
        # a few free-standing benches and planters between the pillars
        self.scatter(lambda r: _bench(r, False), "bench", int(rng.integers(1, 4)), 2.0)
        self.scatter(_plant, "plant", int(rng.integers(1, 4)), 1.5)
        self.along_wall(_plant, "plant", int(rng.integers(2, 6)), spacing_m=(0.5, 4.0))
        self.along_wall(_bin, "bin", int(rng.integers(1, 3)), spacing_m=(2.0, 6.0))
        if rng.random() < 0.6:
            self.along_wall(
                lambda r: _wall_board(r, "notice_board", _u(r, 1.0, 1.6)), "notice_board", 1
            )

    def corridor(self) -> None:
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        width = min(x1 - x0, y1 - y0)
        long_sides = [s for s in self.sides if s.length_m >= 2.5]
        length = sum(s.length_m for s in long_sides)
        boards = max(1, int(length / float(rng.uniform(8.0, 16.0))))
        self.along_wall(
            lambda r: _wall_board(r, "notice_board", _u(r, 0.8, 1.4)),
            "notice_board",
            boards,
            spacing_m=(2.0, 8.0),
            sides=long_sides,
        )
        self.along_wall(
            lambda r: _closed_door(_u(r, 0.85, 1.0)),
            "door",
            max(1, int(length / 12.0)),
            gap_m=0.005,
            spacing_m=(3.0, 9.0),
            sides=long_sides,
        )
        if width >= 1.5:
            self.along_wall(
                _bin, "bin", max(1, int(length / 15.0)), spacing_m=(4.0, 10.0), sides=long_sides
            )
        if width >= 2.2 and rng.random() < 0.6:
            self.along_wall(lambda r: _bench(r, True), "bench", 1, sides=long_sides)
        if width >= 1.8 and rng.random() < 0.5:
            self.along_wall(_plant, "plant", 1, sides=long_sides)


# ---------------------------------------------------------------------------------------------
# Whole world.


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
            if q.material not in ("door", "metal") or _leaf_fits(q, walls, openings, geometry)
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
        placer = _RoomPlacer(crop, floor, blocked, keep, targets)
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
        wall_sides = [s for s in _sides(rect) if _is_wall_side(s, walls[r0:r1, c0:c1], crop)]
        furnisher = _Furnisher(placer, rect, wall_sides, room_doors, room.ceiling_m, rng)
        getattr(furnisher, room.category)()
        out += placer.placed
    return tuple(out)


def _leaf_fits(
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


def _is_wall_side(side: _Side, walls: np.ndarray, crop: GridGeometry) -> bool:
    """Whether most of the strip just outside this side of the rectangle is wall."""
    n = max(int(side.length_m / 0.25), 2)
    along = np.linspace(0.1, side.length_m - 0.1, n)
    pts = np.array([side.point(a, -0.08) for a in along])
    rc = crop.world_to_cell(pts[:, 0], pts[:, 1])
    inside = crop.contains(rc[:, 0], rc[:, 1])
    rows, cols = rc[inside, 0], rc[inside, 1]
    is_wall = np.zeros(n, dtype=bool)
    is_wall[np.nonzero(inside)[0]] = walls[rows, cols]
    return side.length_m >= 1.0 and float(is_wall.mean()) >= 0.8
