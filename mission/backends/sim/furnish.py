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


def _bookshelf(
    rng: np.random.Generator,
    height_m: float | None = None,
    fill: tuple[float, float] = (0.6, 0.95),
) -> tuple[list[_Local], float, float]:
    """A bookshelf `height_m` tall (random 1.6–2.2 m when None), each shelf filled with books
    over a share `fill` (lo, hi) of its width."""
    w, d = _u(rng, 0.8, 1.6), _u(rng, 0.3, 0.4)
    h = _u(rng, 1.6, 2.2) if height_m is None else height_m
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
        share = float(rng.uniform(*fill))
        bw = (w - 0.06) * share
        parts.append(_box(-0.02, -(w - 0.06 - bw) / 2, z, d - 0.08, bw, pitch * 0.75, "books"))
    return parts, d, w


def _shelf_unit(rng: np.random.Generator, h: float) -> tuple[list[_Local], float, float]:
    """A low office shelf of `h` [m] with binders and a few books."""
    return _bookshelf(rng, height_m=h, fill=(0.4, 0.8))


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


def _office_chair(rng: np.random.Generator, fabric: str) -> tuple[list[_Local], float, float]:
    """A swivel office chair: five-star base, gas lift, seat, tall back and armrests."""
    parts, d, w = _chair(rng, fabric)
    parts[0] = _cyl(0.0, 0.0, 0.0, 0.05, 0.08, "metal_dark")
    for a in (0.0, math.pi / 2):  # the star base's legs, seen from the side
        parts.append(_box(0.0, 0.0, 0.03, 0.56, 0.04, 0.03, "metal_dark", a))
    for side in (-1.0, 1.0):  # armrests
        parts.append(_box(0.0, side * (w / 2 - 0.02), 0.6, 0.28, 0.05, 0.1, "plastic_black"))
    return parts, d, w


def _wood_chair(rng: np.random.Generator, wood: str) -> tuple[list[_Local], float, float]:
    """A four-legged wooden chair (study and kitchen tables)."""
    s = 0.44
    parts = [_box(0.0, 0.0, 0.43, s, s, 0.04, wood)]
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            parts.append(
                _box(sx * (s / 2 - 0.03), sy * (s / 2 - 0.03), 0.0, 0.04, 0.04, 0.43, wood)
            )
    parts.append(_box(-s / 2 + 0.02, 0.0, 0.47, 0.03, s, 0.42, wood))
    return parts, s, s


def _stool(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    """A laboratory stool: round seat at bench height on a post with a foot ring."""
    seat = _pick(rng, ("plastic_black", "fabric_grey", "metal_dark"))
    return (
        [
            _cyl(0.0, 0.0, 0.0, 0.2, 0.04, "metal_dark"),
            _cyl(0.0, 0.0, 0.04, 0.025, 0.6, "metal"),
            _cyl(0.0, 0.0, 0.3, 0.16, 0.02, "metal"),
            _cyl(0.0, 0.0, 0.64, 0.17, 0.06, seat),
        ],
        0.4,
        0.4,
    )


def _lamp(x: float, y: float, z0: float, kind: str) -> list[_Local]:
    """A desk lamp (arm and head) or a reading lamp (stem and shade) standing at z0 [m]."""
    if kind == "desk":
        return [
            _cyl(x, y, z0, 0.07, 0.02, "metal_dark"),
            _box(x, y, z0 + 0.02, 0.02, 0.02, 0.35, "metal_dark"),
            _box(x + 0.1, y, z0 + 0.35, 0.22, 0.02, 0.02, "metal_dark"),
            _box(x + 0.2, y, z0 + 0.27, 0.1, 0.08, 0.08, "lamp"),
        ]
    return [
        _box(x, y, z0, 0.16, 0.1, 0.03, "wood_dark"),
        _box(x, y, z0 + 0.03, 0.02, 0.02, 0.3, "metal"),
        _box(x + 0.04, y, z0 + 0.3, 0.12, 0.32, 0.08, "fabric_green"),
        _box(x + 0.04, y, z0 + 0.29, 0.1, 0.28, 0.01, "lamp"),
    ]


def _carrel(rng: np.random.Generator, wood: str) -> tuple[list[_Local], float, float]:
    """A study carrel: a desk with side and front screens, a shelf and a reading lamp."""
    w, d, h = 0.95, 0.7, 0.74
    parts = [
        _box(0.0, 0.0, h - 0.03, d, w, 0.03, wood),
        _box(0.0, w / 2 - 0.015, 0.0, d, 0.03, 1.35, wood),
        _box(0.0, -w / 2 + 0.015, 0.0, d, 0.03, 1.35, wood),
        _box(-d / 2 + 0.015, 0.0, 0.3, 0.03, w, 1.05, "fabric_grey"),
        _box(-d / 2 + 0.12, 0.0, 1.12, 0.22, w - 0.06, 0.02, wood),
        _box(-d / 2 + 0.1, -0.1, 1.14, 0.16, 0.45, 0.2, "books"),
    ]
    parts += _lamp(-d / 2 + 0.12, w / 2 - 0.15, h, "reading")
    return parts, d, w


def _filing_cabinet(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    """A filing cabinet of three or four drawers with handles and label holders."""
    drawers = int(rng.integers(3, 5))
    h, w, d = 0.34 * drawers, 0.47, 0.62
    mat = _pick(rng, ("metal", "metal_dark", "plastic_white"))
    parts = [_box(0.0, 0.0, 0.0, d, w, h, mat)]
    for k in range(drawers):
        z = 0.34 * k
        parts.append(_box(d / 2 + 0.01, 0.0, z + 0.2, 0.02, 0.14, 0.025, "metal_dark"))
    return parts, d, w


def _stall_block(
    rng: np.random.Generator, length: float, laminate: str
) -> tuple[list[_Local], float, float]:
    """A row of toilet stalls against a wall: partitions and fronts raised off the floor,
    each front with a door (handle, engaged/vacant mark), a top rail, and a WC in each.
    A low tiled plinth covers the block's floor so the closed stalls are not open floor."""
    depth = 1.5
    n = max(1, min(4, int((length - 0.05) / 0.9)))
    pitch = 0.9
    w = n * pitch
    x_front = depth / 2 - 0.02
    parts = [_box(0.0, 0.0, 0.0, depth, w, 0.02, "tiles")]
    for k in range(n + 1):  # partitions
        y = -w / 2 + k * pitch
        parts.append(_box(-0.02, y, 0.15, depth - 0.06, 0.03, 1.8, laminate))
    for k in range(n):
        yc = -w / 2 + (k + 0.5) * pitch
        door = laminate if rng.random() < 0.5 else _pick(rng, ("laminate_grey", "plastic_white"))
        parts += [
            _box(x_front, yc - 0.37, 0.0, 0.04, 0.16, 1.95, laminate),  # pilaster
            _box(x_front, yc + 0.06, 0.15, 0.03, 0.62, 1.8, door),  # door leaf
            _box(x_front + 0.03, yc - 0.18, 0.95, 0.03, 0.1, 0.04, "metal"),  # handle
            _box(
                x_front + 0.02,
                yc - 0.18,
                1.1,
                0.01,
                0.05,
                0.03,
                "red" if rng.random() < 0.3 else "plant",
            ),  # engaged / vacant
            _box(-0.1, yc, 0.0, 0.5, 0.36, 0.42, "ceramic"),  # WC
            _box(-depth / 2 + 0.1, yc, 0.42, 0.18, 0.4, 0.35, "ceramic"),  # cistern
        ]
    parts.append(_box(x_front, w / 2 - 0.02, 0.0, 0.04, 0.04, 1.95, laminate))
    parts.append(_box(x_front, 0.0, 1.95, 0.05, w, 0.04, "metal"))  # head rail
    return parts, depth, w


def _urinal(rng: np.random.Generator, screen: bool) -> tuple[list[_Local], float, float]:
    """A wall-hung urinal with its flush pipe, and a privacy screen on one side."""
    parts = [
        _box(0.0, 0.0, 0.42, 0.3, 0.36, 0.62, "ceramic"),
        _box(0.08, 0.0, 0.5, 0.12, 0.26, 0.4, "metal_dark"),  # the bowl's dark inside
        _box(-0.13, 0.0, 1.04, 0.04, 0.04, 0.3, "steel"),
        _box(-0.1, 0.0, 1.3, 0.1, 0.12, 0.1, "steel"),
    ]
    if screen:
        parts.append(_box(0.05, 0.33, 0.45, 0.4, 0.02, 0.85, "laminate_grey"))
    return parts, 0.3, 0.68 if screen else 0.4


def _washbasin(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    """A wall-hung washbasin with tap, chrome trap, soap dispenser and a mirror above."""
    w = 0.55
    return (
        [
            _box(0.0, 0.0, 0.72, 0.45, w, 0.15, "ceramic"),
            _box(0.03, 0.0, 0.84, 0.3, 0.4, 0.02, "metal_dark"),  # the bowl
            _cyl(-0.16, 0.0, 0.87, 0.02, 0.18, "steel"),
            _box(-0.1, 0.0, 1.02, 0.14, 0.03, 0.03, "steel"),
            _cyl(-0.1, 0.0, 0.45, 0.025, 0.27, "steel"),  # trap
            _box(-0.17, 0.0, 0.45, 0.12, 0.05, 0.05, "steel"),
            _box(-0.21, 0.0, 1.05, 0.02, w + 0.05, 0.8, "mirror"),
            _box(-0.18, w / 2 - 0.05, 1.1, 0.08, 0.1, 0.2, "plastic_white"),  # soap
        ],
        0.45,
        w,
    )


def _hand_dryer(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    body = _pick(rng, ("steel", "plastic_white"))
    return (
        [
            _box(0.0, 0.0, 1.0, 0.2, 0.28, 0.3, body),
            _box(0.06, 0.0, 0.96, 0.08, 0.1, 0.04, "metal_dark"),
            _box(0.101, 0.0, 1.2, 0.002, 0.12, 0.04, "plastic_black"),
        ],
        0.2,
        0.28,
    )


def _towel_dispenser(rng: np.random.Generator) -> tuple[list[_Local], float, float]:
    body = _pick(rng, ("steel", "plastic_white", "plastic_black"))
    return (
        [
            _box(0.0, 0.0, 1.05, 0.13, 0.3, 0.42, body),
            _box(0.07, 0.0, 1.05, 0.02, 0.22, 0.03, "plastic_white"),  # paper
            _box(0.066, 0.0, 1.32, 0.002, 0.16, 0.08, "plastic_black"),
        ],
        0.13,
        0.3,
    )


def _kitchen(rng: np.random.Generator, w: float) -> tuple[list[_Local], float, float]:
    """A kitchenette run: base cabinets with doors and handles, worktop with a steel sink and
    tap, tiled splash-back, upper cabinets, a microwave, a coffee machine and a kettle."""
    d, h = 0.62, 0.9
    body = _pick(rng, ("plastic_white", "laminate_grey", "laminate_beige", "wood_light"))
    top = _pick(rng, ("wood_dark", "plastic_black", "steel", "laminate_grey"))
    parts = [
        _box(-0.03, 0.0, 0.1, d - 0.06, w, h - 0.14, body),
        _box(-0.06, 0.0, 0.0, d - 0.12, w, 0.1, "plastic_black"),  # plinth
        _box(0.0, 0.0, h - 0.04, d, w, 0.04, top),
        _box(-d / 2 - 0.005, 0.0, h, 0.012, w, 0.55, "tiles"),  # splash-back
        _box(-d / 2 + 0.175, 0.0, 1.45, 0.35, w, 0.7, body),  # upper cabinets
    ]
    doors = max(1, int(round(w / 0.6)))
    dw = w / doors
    for k in range(doors):
        y = -w / 2 + (k + 0.5) * dw
        parts.append(_box(d / 2 - 0.025, y, 0.14, 0.012, dw - 0.02, h - 0.22, body))
        parts.append(_box(d / 2 - 0.01, y + dw / 2 - 0.08, 0.62, 0.02, 0.02, 0.14, "steel"))
        parts.append(_box(d / 2 - 0.17, y, 1.47, 0.012, dw - 0.02, 0.66, body))
        parts.append(_box(d / 2 - 0.16, y + dw / 2 - 0.08, 1.5, 0.02, 0.02, 0.12, "steel"))
    sink_y = float(rng.uniform(-w / 2 + 0.4, w / 2 - 0.4)) if w > 1.0 else 0.0
    parts += [
        _box(0.02, sink_y, h - 0.035, 0.45, 0.5, 0.01, "steel"),
        _box(0.03, sink_y, h - 0.03, 0.36, 0.38, 0.01, "metal_dark"),
        _cyl(-d / 2 + 0.08, sink_y, h, 0.02, 0.3, "steel"),
        _box(-d / 2 + 0.16, sink_y, h + 0.27, 0.18, 0.03, 0.03, "steel"),
    ]
    free = [y for y in (-w / 2 + 0.3, w / 2 - 0.3) if abs(y - sink_y) > 0.55]
    if free:  # a microwave
        y = free[0]
        parts += [
            _box(-0.05, y, h, 0.36, 0.5, 0.3, _pick(rng, ("steel", "plastic_white"))),
            _box(0.131, y - 0.05, h + 0.05, 0.002, 0.32, 0.2, "screen"),
            _box(0.131, y + 0.19, h + 0.05, 0.002, 0.08, 0.2, "plastic_black"),
        ]
    if len(free) > 1:  # a coffee machine and a kettle
        y = free[1]
        parts += [
            _box(-0.1, y, h, 0.36, 0.28, 0.42, "plastic_black"),
            _box(0.04, y, h + 0.1, 0.1, 0.14, 0.02, "steel"),
            _cyl(0.06, y, h + 0.02, 0.04, 0.09, "plastic_white"),  # a cup
            _cyl(-0.1, y - 0.3 if y > 0 else y + 0.3, h, 0.08, 0.22, "steel"),
        ]
    return parts, d, w


def _decor_box(
    x: float, z0: float, sy: float, sz: float, depth: float, material: str, y: float = 0.0
) -> _Local:
    """A flat thing on a wall: its back at local x = 0 (the wall), `depth` thick [m]."""
    return _box(x + depth / 2, y, z0, depth, sy, sz, material)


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
            m = int(math.ceil(CLEARANCE_M / self.res)) + 2
            r0, r1 = max(rows.min() - m, 0), min(rows.max() + m + 1, foot.shape[0])
            c0, c1 = max(cols.min() - m, 0), min(cols.max() + m + 1, foot.shape[1])
            local = ndimage.distance_transform_edt(~foot[r0:r1, c0:c1]) * self.res
            clear = self.clear.copy()
            clear[r0:r1, c0:c1] = np.minimum(clear[r0:r1, c0:c1], local)
            if not self.ok(clear):
                return False
            # not added to `blocked`: a piece standing in front of it may share those cells
            self.clear = clear
        self.placed += prims
        return True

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
        walls: np.ndarray | None = None,
        exterior: Callable[[_Side], bool] | None = None,
    ) -> None:
        self.p = placer
        self.rect = rect
        self.sides = wall_sides
        self.doors = doors
        self.ceiling_m = ceiling_m
        self.rng = rng
        self.walls = walls  # (h, w) bool walls on the placer's crop
        self.exterior: Callable[[_Side], bool] = exterior or (lambda side: False)
        self.wall_offset_m = 0.0  # what wall-mounted pieces stand off the wall (tiles) [m]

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

    # -- shared wall detail --------------------------------------------------------------------
    # Every category gets the same kinds of wall detail at the same rates, so none is told by
    # it; it gives a feature matcher corners on every stretch of wall.

    def _wall_runs(self, side: _Side, min_m: float = 0.3) -> list[tuple[float, float]]:
        """Stretches (from, to) [m] along `side` with solid wall behind and no door near."""
        step = 0.05
        n = int(side.length_m / step)
        if n < 2 or self.walls is None:
            return []
        along = (np.arange(n) + 0.5) * step
        pts = np.array([side.point(a, -0.08) for a in along])
        rc = self.p.geometry.world_to_cell(pts[:, 0], pts[:, 1])
        inside = self.p.geometry.contains(rc[:, 0], rc[:, 1])
        solid = np.zeros(n, dtype=bool)
        solid[inside] = self.walls[rc[inside, 0], rc[inside, 1]]
        for d in self.doors:
            dist = np.hypot(pts[:, 0] - d.x_m, pts[:, 1] - d.y_m)
            solid &= dist > d.width_m / 2 + 0.15
        runs = []
        k = 0
        while k < n:
            if not solid[k]:
                k += 1
                continue
            j = k
            while j < n and solid[j]:
                j += 1
            if (j - k) * step - 0.04 >= min_m:  # the run as returned, 2 cm in at each end
                runs.append((k * step + 0.02, j * step - 0.02))
            k = j
        return runs

    def _mount(
        self,
        side: _Side,
        along_m: float,
        parts: list[_Local],
        group: str,
        margin_m: float = 0.15,
    ) -> bool:
        """Hang `parts` (backs at local x = 0) on `side` at `along_m` [m] if nothing is near."""
        x, y = side.point(along_m, self.wall_offset_m)
        prims = _to_world(parts, x, y, side.facing_rad, group)
        if not self.p.is_free(prims, margin_m):
            return False
        if any(p.bottom_m < ROBOT_HEIGHT_M for p in prims):
            return self.p.try_place_flat(prims)
        self.p.placed += prims
        return True

    def wall_detail(self) -> None:
        rng = self.rng
        for side in self.sides:
            exterior = self.exterior(side)
            for a, b in self._wall_runs(side):
                # skirting board along the whole stretch (hidden where furniture stands)
                x, y = side.point((a + b) / 2, self.wall_offset_m)
                skirting = [_decor_box(0.0, 0.0, b - a, 0.08, 0.015, "skirting")]
                self.p.try_place_flat(_to_world(skirting, x, y, side.facing_rad, "skirting"))
                pos = a + float(rng.uniform(0.2, 1.2))
                while pos < b - 0.2:  # sockets low on the wall
                    socket = [_decor_box(0.0, 0.25, 0.16, 0.08, 0.015, "socket")]
                    self._mount(side, pos, socket, "socket", margin_m=0.02)
                    pos += float(rng.uniform(1.8, 3.6))
                pos = a + float(rng.uniform(0.4, 1.5))
                while pos < b - 0.5:
                    if exterior and rng.random() < 0.75:  # a window with a radiator below
                        w = min(_u(rng, 1.0, 1.8), b - pos - 0.1)
                        if w >= 0.8 and self._window(side, pos + w / 2, w):
                            pos += w + float(rng.uniform(0.6, 1.6))
                            continue
                    w = _u(rng, 0.4, 0.9)
                    if pos + w < b and rng.random() < 0.6:
                        self._picture(side, pos + w / 2, w)
                    pos += w + float(rng.uniform(1.0, 3.0))
        for door in self.doors:
            self._door_plates(door)
        if self.sides and rng.random() < 0.5:
            side = self.sides[int(rng.integers(len(self.sides)))]
            runs = self._wall_runs(side, 0.6)
            if runs:
                a, b = runs[int(rng.integers(len(runs)))]
                self._extinguisher(side, float(rng.uniform(a + 0.3, b - 0.3)))
        self._ceiling_lights()

    def _window(self, side: _Side, along_m: float, w: float) -> bool:
        z0, h = 0.9, min(1.35, self.ceiling_m - 1.25)
        parts = [
            _decor_box(0.0, z0, w, h, 0.01, "window"),
            _decor_box(0.0, z0 - 0.06, w + 0.1, 0.06, 0.08, "window_frame"),  # sill
            _decor_box(0.0, z0 + h, w + 0.1, 0.06, 0.04, "window_frame"),
            _decor_box(0.0, z0, 0.05, h, 0.04, "window_frame", -w / 2 - 0.025),
            _decor_box(0.0, z0, 0.05, h, 0.04, "window_frame", w / 2 + 0.025),
            _decor_box(0.0, z0, 0.04, h, 0.03, "window_frame"),  # mullion
        ]
        if not self._mount(side, along_m, parts, "window", margin_m=0.2):
            return False
        radiator = [
            _decor_box(0.0, 0.12, w * 0.8, 0.6, 0.1, "radiator"),
            _decor_box(0.0, 0.02, 0.04, 0.1, 0.05, "metal", -w * 0.35),
            _decor_box(0.0, 0.02, 0.04, 0.1, 0.05, "metal", w * 0.35),
        ]
        x, y = side.point(along_m, self.wall_offset_m + 0.03)
        prims = _to_world(radiator, x, y, side.facing_rad, "radiator")
        if self.p.is_free(prims, 0.05):
            self.p.try_place(prims)
        return True

    def _picture(self, side: _Side, along_m: float, w: float) -> bool:
        rng = self.rng
        h = round(w * float(rng.uniform(0.7, 1.4)), 2)
        z0 = float(rng.uniform(1.15, 1.45))
        if z0 + h > self.ceiling_m - 0.3:
            return False
        poster = _pick(rng, ("poster_a", "poster_b", "poster_c", "poster_d"))
        parts = [
            _decor_box(0.0, z0 - 0.03, w + 0.06, h + 0.06, 0.02, "picture_frame"),
            _decor_box(0.02, z0, w, h, 0.003, poster),
        ]
        return self._mount(side, along_m, parts, "picture")

    def _door_plates(self, door: Door) -> None:
        """A light switch beside a door on this room's side, and a name sign on the other."""
        ux, uy = math.cos(door.along_rad), math.sin(door.along_rad)
        nx, ny = -uy, ux
        geo, floor = self.p.geometry, self.p.floor
        for sign in (1.0, -1.0):
            for k in range(1, 12):  # the first floor cell of this room in front of the door
                x, y = door.x_m + sign * nx * k * 0.05, door.y_m + sign * ny * k * 0.05
                row, col = (int(v) for v in geo.world_to_cell(x, y))
                if bool(geo.contains(row, col)) and floor[row, col]:
                    break
            else:
                continue
            face = (k - 0.5) * 0.05
            facing = math.atan2(sign * ny, sign * nx)
            for end, _z0, parts, group in (
                (
                    1.0,
                    1.05,
                    [_decor_box(0.0, 1.05, 0.08, 0.08, 0.012, "plastic_white")],
                    "switch",
                ),
                (
                    -1.0,
                    1.45,
                    [_decor_box(0.0, 1.45, 0.3, 0.2, 0.01, "sign")],
                    "door_sign",
                ),
            ):
                off = door.width_m / 2 + 0.25
                wx = door.x_m + sign * nx * face + end * ux * off
                wy = door.y_m + sign * ny * face + end * uy * off
                behind_r, behind_c = (
                    int(v) for v in geo.world_to_cell(wx - sign * nx * 0.08, wy - sign * ny * 0.08)
                )
                if not (
                    bool(geo.contains(behind_r, behind_c))
                    and self.walls is not None
                    and self.walls[behind_r, behind_c]
                ):
                    continue
                prims = _to_world(parts, wx, wy, facing, group)
                if self.p.is_free(prims, 0.05):
                    self.p.placed += prims
            return

    def _extinguisher(self, side: _Side, along_m: float) -> bool:
        parts = [
            _cyl(0.11, 0.0, 0.12, 0.08, 0.5, "red"),
            _cyl(0.11, 0.0, 0.62, 0.03, 0.08, "metal_dark"),
            _box(0.15, 0.04, 0.5, 0.1, 0.02, 0.03, "plastic_black"),
            _decor_box(0.0, 0.9, 0.15, 0.15, 0.005, "sign"),
        ]
        x, y = side.point(along_m, self.wall_offset_m)
        prims = _to_world(parts, x, y, side.facing_rad, "fire_extinguisher")
        return self.p.is_free(prims, 0.1) and self.p.try_place(prims)

    def _ceiling_lights(self) -> None:
        x0, y0, x1, y1 = self.rect
        pitch = 2.4 if self.ceiling_m < 3.2 else 3.6
        nx, ny = max(int((x1 - x0) / pitch), 1), max(int((y1 - y0) / pitch), 1)
        for i in range(nx):
            for j in range(ny):
                x = x0 + (i + 0.5) * (x1 - x0) / nx
                y = y0 + (j + 0.5) * (y1 - y0) / ny
                panel = _to_world(
                    [
                        _box(0.0, 0.0, self.ceiling_m - 0.03, 0.6, 0.6, 0.03, "light_panel"),
                    ],
                    x,
                    y,
                    0.0,
                    "ceiling_light",
                )
                if self.p.is_free(panel, 0.0):
                    self.p.placed += panel

    # -- categories ----------------------------------------------------------------------------

    def office(self) -> None:
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        area = (x1 - x0) * (y1 - y0)
        desks = max(1, min(6, int(area / float(rng.uniform(5.0, 9.0)))))
        fabric = _pick(rng, ("fabric_blue", "fabric_grey", "fabric_red"))
        # a whiteboard or pin board first, on the longest wall, above where desks will stand
        if self.sides:
            side = max(self.sides, key=lambda s: s.length_m)
            kind = "whiteboard" if rng.random() < 0.5 else "notice_board"
            bw = min(side.length_m * 0.5, _u(rng, 1.2, 2.0))
            bx, by = side.point(side.length_m * float(rng.uniform(0.3, 0.7)), 0.02)
            board = _wall_board(rng, kind, bw)
            lifted = [
                (sh, (cx, cy, cz + 0.35), hs, yw, m) for sh, (cx, cy, cz), hs, yw, m in board[0]
            ]
            self._put((lifted, board[1], board[2]), bx, by, side.facing_rad, kind)
        sides = sorted(self.sides, key=lambda s: -s.length_m)
        n = 0
        for side in sides:
            pos = float(rng.uniform(0.15, 0.6))
            while n < desks:
                desk = _desk(rng, with_monitor=True)
                _, d, w = desk
                if pos + w > side.length_m - 0.1:
                    break
                parts = list(desk[0])
                parts += _lamp(-d / 2 + 0.12, w / 2 - 0.15, 0.74, "desk")
                parts.append(_box(-0.05, -w / 2 + 0.2, 0.0, 0.45, 0.2, 0.45, "plastic_black"))
                x, y = side.point(pos + w / 2, d / 2 + 0.02)
                chair = _office_chair(rng, fabric)
                cx, cy = side.point(pos + w / 2 + float(rng.uniform(-0.2, 0.2)), d + 0.3)
                prims = _to_world(parts, x, y, side.facing_rad, "desk") + _to_world(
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
        self.along_wall(_filing_cabinet, "filing_cabinet", int(rng.integers(1, 4)))
        if rng.random() < 0.5:
            self.along_wall(_cabinet, "cabinet", 1)
        if rng.random() < 0.6:  # a low shelf, not a library
            self.along_wall(lambda r: _shelf_unit(r, _u(r, 0.8, 1.2)), "bookshelf", 1)
        if rng.random() < 0.5:
            self.along_wall(_plant, "plant", 1)
        self.along_wall(_bin, "bin", 1)

    def laboratory(self) -> None:
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        self.along_wall(_fume_hood, "fume_hood", 1 if rng.random() < 0.7 else 2)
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
        # stools at the benches
        benches_placed = [
            q for q in self.p.placed if q.group == "lab_bench" and q.half_size_m[2] > 0.4
        ]
        for bench in benches_placed[:6]:
            yaw = bench.yaw_rad
            c, s = math.cos(yaw), math.sin(yaw)
            hx, hy = bench.half_size_m[0], bench.half_size_m[1]
            for k in range(max(1, int(hy * 2 / 1.0))):
                t = -hy + (k + 0.5) * (2 * hy) / max(1, int(hy * 2 / 1.0))
                for front in (1.0, -1.0):
                    lx = front * (hx + 0.3)
                    x = bench.center_m[0] + c * lx - s * t
                    y = bench.center_m[1] + s * lx + c * t
                    if self._put(_stool(rng), x, y, 0.0, "stool"):
                        break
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
        wood = _pick(rng, ("wood_light", "wood_dark"))
        # carrels along the longest wall, then tall full bookshelves lining the other walls
        sides = sorted(self.sides, key=lambda s: -s.length_m)
        if sides:
            self.along_wall(
                lambda r: _carrel(r, wood),
                "carrel",
                int(rng.integers(2, 6)),
                gap_m=0.02,
                spacing_m=(0.0, 0.05),
                sides=[sides[0]],
            )
        self.along_wall(
            lambda r: _bookshelf(r, height_m=_u(r, 1.9, 2.3), fill=(0.85, 1.0)),
            "bookshelf",
            40,
            gap_m=0.02,
            spacing_m=(0.0, 0.05),
            sides=sides[1:] or sides,
        )
        area = (x1 - x0) * (y1 - y0)
        tables = max(1, min(4, int(area / 10.0)))
        for _ in range(tables * 8):
            if tables <= 0:
                break
            w, d = _u(rng, 1.8, 3.0), _u(rng, 1.0, 1.2)
            margin = d / 2 + 0.75
            if x1 - x0 < 2 * margin or y1 - y0 < 2 * margin:
                w, d, margin = 1.4, 0.9, 0.45 + 0.75
                if x1 - x0 < 2 * margin or y1 - y0 < 2 * margin:
                    break
            x = float(rng.uniform(x0 + margin, x1 - margin))
            y = float(rng.uniform(y0 + margin, y1 - margin))
            yaw = 0.0 if rng.random() < 0.5 else math.pi / 2
            parts = _table(rng, w, d)[0]
            for k in range(max(1, int(w / 1.2))):  # reading lamps down the middle
                ly = -w / 2 + (k + 0.5) * w / max(1, int(w / 1.2))
                parts += _lamp(0.0, ly, 0.74, "reading")
                parts.append(_box(0.15, ly + 0.3, 0.74, 0.22, 0.3, 0.03, "books"))
            prims = _to_world(parts, x, y, yaw, "table")
            per_side = max(2, int(w / 0.6))
            c, s = math.cos(yaw), math.sin(yaw)
            for side in (-1.0, 1.0):
                for k in range(per_side):
                    ly = -w / 2 + (k + 0.5) * w / per_side
                    lx = side * (d / 2 + 0.12)
                    prims += _to_world(
                        _wood_chair(rng, wood)[0],
                        x + c * lx - s * ly,
                        y + s * lx + c * ly,
                        yaw + (math.pi if side > 0 else 0.0),
                        "chair",
                    )
            if self.p.try_place(prims):
                tables -= 1

    def water_room(self) -> None:
        if self.rng.random() < 0.5:
            self.washroom()
        else:
            self.kitchenette()

    def _tile_walls(self, height_m: float) -> None:
        """Tiles on every stretch of wall up to `height_m` [m], in panels of about a metre."""
        for side in self.sides:
            for a, b in self._wall_runs(side):
                panels = max(1, int(round((b - a) / 1.0)))
                pw = (b - a) / panels
                for k in range(panels):
                    x, y = side.point(a + (k + 0.5) * pw, 0.0)
                    tile = [_decor_box(0.0, 0.0, pw, height_m, 0.012, "tiles")]
                    self.p.try_place_flat(_to_world(tile, x, y, side.facing_rad, "tiles"))
        self.wall_offset_m = 0.012

    def _far_side(self) -> list[_Side]:
        """Wall sides ordered from the farthest from the doors to the nearest."""

        def door_dist(side: _Side) -> float:
            mx, my = side.point(side.length_m / 2, 0.0)
            return min((math.hypot(d.x_m - mx, d.y_m - my) for d in self.doors), default=0.0)

        return sorted(self.sides, key=lambda s: -door_dist(s))

    def washroom(self) -> None:
        rng = self.rng
        self._tile_walls(_u(rng, 1.3, 2.0))
        laminate = _pick(rng, ("laminate_grey", "laminate_beige", "laminate_blue"))
        order = self._far_side()
        stalls_on = None
        for side in order:  # the stalls against the wall farthest from the door
            if side.length_m < 1.0:
                continue
            length = min(side.length_m - 0.1, 3.6)
            block = _stall_block(rng, length, laminate)
            for along in (0.05 + block[2] / 2, side.length_m - 0.05 - block[2] / 2):
                x, y = side.point(along, block[1] / 2 + self.wall_offset_m)
                if self._put(block, x, y, side.facing_rad, "toilet_stall"):
                    stalls_on = side
                    break
            if stalls_on is not None:
                break
        rest = [s for s in order if s is not stalls_on]
        longs = sorted(rest, key=lambda s: -s.length_m)
        sinks = self.along_wall(
            _washbasin,
            "washbasin",
            int(rng.integers(2, 5)),
            gap_m=self.wall_offset_m,
            spacing_m=(0.1, 0.25),
            sides=longs[:1],
        )
        if sinks == 0:
            self.along_wall(_washbasin, "washbasin", 2, gap_m=self.wall_offset_m, sides=longs)
        if rng.random() < 0.6 and len(longs) > 1:
            n = int(rng.integers(2, 4))
            self.along_wall(
                lambda r: _urinal(r, True),
                "urinal",
                n,
                gap_m=self.wall_offset_m,
                spacing_m=(0.05, 0.15),
                sides=longs[1:2],
            )
        self.along_wall(_hand_dryer, "hand_dryer", 1, gap_m=self.wall_offset_m, sides=longs)
        self.along_wall(_towel_dispenser, "towel_dispenser", 1, gap_m=self.wall_offset_m)
        self.along_wall(_bin, "bin", int(rng.integers(1, 3)), gap_m=self.wall_offset_m + 0.02)
        # a floor drain close to a wall: 4 mm high, the robot drives over it
        # (world.ROBOT_GROUND_CLEARANCE_M), the band of the virtual laser starts above it
        drain = [_box(0.0, 0.0, 0.0, 0.16, 0.16, 0.004, "metal_dark")]
        self.along_wall(
            lambda r: (drain, 0.16, 0.16), "floor_drain", 1, gap_m=self.wall_offset_m + 0.04
        )

    def kitchenette(self) -> None:
        rng = self.rng
        longs = sorted(self.sides, key=lambda s: -s.length_m)
        placed = self.along_wall(
            lambda r: _kitchen(r, _u(r, 1.8, 3.0)), "kitchen_counter", 1, sides=longs[:2]
        )
        if placed == 0:
            self.along_wall(lambda r: _kitchen(r, _u(r, 1.2, 1.6)), "kitchen_counter", 1)
        self.along_wall(_fridge, "fridge", 1)
        self.along_wall(_dispenser, "water_dispenser", 1)
        # a small table with chairs, against a wall or in the middle
        wood = _pick(rng, ("wood_light", "wood_dark", "plastic_white"))
        for side in longs[1:] + longs[:1]:
            w = _u(rng, 0.8, 1.2)
            parts = _table(rng, w, 0.7)[0]
            for k, ly in enumerate((-w / 4, w / 4)):
                parts += [
                    (sh, (cx + 0.65, cy + ly, cz), hs, yw + math.pi, m)
                    for sh, (cx, cy, cz), hs, yw, m in _wood_chair(rng, wood)[0]
                ]
                if k == 0:
                    parts.append(_cyl(0.1, ly, 0.74, 0.045, 0.1, "plastic_white"))
            x, y = side.point(side.length_m / 2 + float(rng.uniform(-0.5, 0.5)), 0.37)
            if self._put((parts, 1.4, w), x, y, side.facing_rad, "table"):
                break
        self.along_wall(_bin, "bin", int(rng.integers(1, 3)), spacing_m=(0.05, 0.3))
        if rng.random() < 0.6:
            self.along_wall(
                lambda r: _wall_board(r, "notice_board", _u(r, 0.8, 1.2)), "notice_board", 1
            )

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

    def free_standing(self, category: str) -> None:
        """The category's pieces scattered away from the walls, for a room its own furnishing
        left without any of its `SIGNATURE_GROUPS`: a round or irregular room whose main
        rectangle meets no wall."""
        wood = _pick(self.rng, ("wood_light", "wood_dark"))
        makers: dict[str, list[tuple[_Maker, str]]] = {
            "office": [
                (lambda r: _desk(r, with_monitor=True), "desk"),
                (_filing_cabinet, "filing_cabinet"),
            ],
            "laboratory": [
                (lambda r: _lab_bench(r, _u(r, 1.4, 2.0)), "lab_bench"),
                (_instrument_shelf, "instrument_shelf"),
            ],
            "seminar_room": [
                (lambda r: _table(r, _u(r, 1.6, 2.4), 0.5), "table"),
                (lambda r: _chair(r, "fabric_blue"), "seat"),
            ],
            "study_room": [
                (lambda r: _carrel(r, wood), "carrel"),
                (lambda r: _bookshelf(r, height_m=_u(r, 1.6, 2.0), fill=(0.85, 1.0)), "bookshelf"),
            ],
            "water_room": [(_washbasin, "washbasin"), (_fridge, "fridge")],
            "great_hall": [(lambda r: _bench(r, False), "bench"), (_plant, "plant")],
        }
        x0, y0, x1, y1 = self.rect
        count = max(2, int((x1 - x0) * (y1 - y0) / 3.0))
        for make, group in makers[category]:
            self.scatter(make, group, count, margin_m=0.5, tries=20 * count)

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
        furnisher = _Furnisher(
            placer,
            rect,
            wall_sides,
            room_doors,
            room.ceiling_m,
            rng,
            walls[r0:r1, c0:c1],
            lambda side: _is_exterior_side(side, walls, room_labels, openings, geometry),
        )
        getattr(furnisher, room.category)()
        signature = SIGNATURE_GROUPS.get(room.category)
        if signature and not signature & {q.group for q in placer.placed}:
            furnisher.free_standing(room.category)
        furnisher.wall_detail()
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


SIGNATURE_GROUPS: dict[str, set[str]] = {
    "office": {"desk"},
    "laboratory": {"lab_bench", "fume_hood"},
    "seminar_room": {"seat"},
    "study_room": {"bookshelf", "carrel"},
    "water_room": {"toilet_stall", "washbasin", "kitchen_counter"},
    "great_hall": {"pillar", "reception_desk", "bench"},
}
"""The pieces that tell a room's category: a room whose category furnishing placed none of
them gets free-standing ones (`_Furnisher.free_standing`)."""
WALL_SIDE_PROBES_M = (0.08, 0.15, 0.25)
"""Depths outside a side of the room's main rectangle at which a wall is looked for [m]: the
rectangle of a scanned plan's slightly skewed room stops a cell or few short of its walls."""


def _is_wall_side(side: _Side, walls: np.ndarray, crop: GridGeometry) -> bool:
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


def _is_exterior_side(
    side: _Side,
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
