"""Furniture pieces as primitives in the piece's own frame (+x its front, centred on (0, 0)).

Each template draws its sizes and materials from an `np.random.Generator` and returns (parts,
depth along x [m], width along y [m]); `to_world` places the parts in the map frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from mission.backends.sim.world import Primitive

DOOR_HEIGHT_M = 2.05
"""Clear height of a door opening [m]; the lintel above it is part of the frame."""

# A local primitive: shape, centre (x, y, z) [m] in the piece's frame (+x = its front), half
# sizes [m], yaw [rad] in the piece's frame, material.
Local = tuple[str, tuple[float, float, float], tuple[float, float, float], float, str]
# A piece: its local parts, depth along its facing [m] and width across it [m].
Piece = tuple[list[Local], float, float]
Maker = Callable[[np.random.Generator], Piece]


def box(
    x: float, y: float, z0: float, sx: float, sy: float, sz: float, material: str, yaw: float = 0.0
) -> Local:
    """A box with its bottom at z0 and full sizes (sx, sy, sz) [m]."""
    return ("box", (x, y, z0 + sz / 2), (sx / 2, sy / 2, sz / 2), yaw, material)


def cylinder(x: float, y: float, z0: float, radius: float, height: float, material: str) -> Local:
    """An upright cylinder with its bottom at z0 [m]."""
    return ("cylinder", (x, y, z0 + height / 2), (radius, radius, height / 2), 0.0, material)


def pick(rng: np.random.Generator, options: Sequence[str]) -> str:
    """One of `options`, uniformly."""
    return options[int(rng.integers(len(options)))]


def rounded_size(rng: np.random.Generator, lo: float, hi: float, step: float = 0.05) -> float:
    """A uniform size in [lo, hi] rounded to `step` [m]."""
    return round(float(rng.uniform(lo, hi)) / step) * step


# ---------------------------------------------------------------------------------------------
# Piece templates: lists of local primitives, the piece's front facing +x, centred on (0, 0).
# Each returns (parts, depth along x [m], width along y [m]).


def chair(rng: np.random.Generator, fabric: str) -> tuple[list[Local], float, float]:
    """A swivel chair on a star base; its seat 0.46 m square."""
    seat = 0.46
    parts = [
        cylinder(0.0, 0.0, 0.0, 0.24, 0.05, "metal_dark"),
        cylinder(0.0, 0.0, 0.05, 0.035, 0.37, "metal"),
        box(0.0, 0.0, 0.42, seat, seat, 0.07, fabric),
        box(-seat / 2 + 0.04, 0.0, 0.49, 0.06, seat, 0.45, fabric),
    ]
    return parts, seat, seat


def monitor(x: float, y: float, z0: float, yaw: float = 0.0) -> list[Local]:
    """A flat screen on its stand at (x, y, z0) [m], facing +x turned by `yaw` [rad]."""
    return [
        box(x, y, z0, 0.18, 0.2, 0.02, "plastic_black", yaw),
        box(x, y, z0 + 0.02, 0.04, 0.05, 0.16, "plastic_black", yaw),
        box(x + 0.03, y, z0 + 0.14, 0.03, 0.55, 0.34, "screen", yaw),
    ]


def desk(rng: np.random.Generator, with_monitor: bool) -> tuple[list[Local], float, float]:
    """A desk 1.2–1.8 m wide on metal legs, sometimes with a drawer pedestal, and a monitor
    when asked."""
    w, d, h = rounded_size(rng, 1.2, 1.8), rounded_size(rng, 0.7, 0.85), 0.74
    top = pick(rng, ("wood_light", "wood_dark", "plastic_white"))
    parts = [
        box(0.0, 0.0, h - 0.03, d, w, 0.03, top),
        box(0.0, w / 2 - 0.02, 0.0, d, 0.04, h - 0.03, "metal_dark"),
        box(0.0, -w / 2 + 0.02, 0.0, d, 0.04, h - 0.03, "metal_dark"),
        box(-d / 2 + 0.02, 0.0, 0.3, 0.02, w - 0.08, h - 0.33, "metal_dark"),
    ]
    if rng.random() < 0.6:  # a drawer pedestal under one side
        side = 1.0 if rng.random() < 0.5 else -1.0
        parts.append(box(-0.05, side * (w / 2 - 0.25), 0.0, d - 0.15, 0.4, 0.6, "metal"))
    if with_monitor:
        parts += monitor(-d / 2 + 0.15, float(rng.uniform(-0.15, 0.15)) * w, h)
        if rng.random() < 0.5:
            parts += monitor(-d / 2 + 0.17, -0.32 * w, h, 0.35)
        parts.append(box(0.1, 0.0, h, 0.15, 0.45, 0.02, "plastic_black"))  # keyboard
    return parts, d, w


def cabinet(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A closed cabinet 1.0–2.0 m high with a handle every 0.4 m."""
    w, d, h = rounded_size(rng, 0.8, 1.2), rounded_size(rng, 0.4, 0.5), rounded_size(rng, 1.0, 2.0)
    mat = pick(rng, ("metal", "metal_dark", "wood_light", "plastic_white"))
    parts = [box(0.0, 0.0, 0.0, d, w, h, mat)]
    for k in range(int(h // 0.4)):  # drawer or door handles
        parts.append(box(d / 2 + 0.01, 0.0, 0.25 + 0.4 * k, 0.02, 0.2, 0.02, "metal"))
    return parts, d, w


def bookshelf(
    rng: np.random.Generator,
    height_m: float | None = None,
    fill: tuple[float, float] = (0.6, 0.95),
) -> tuple[list[Local], float, float]:
    """A bookshelf `height_m` tall (random 1.6–2.2 m when None), each shelf filled with books
    over a share `fill` (lo, hi) of its width."""
    w, d = rounded_size(rng, 0.8, 1.6), rounded_size(rng, 0.3, 0.4)
    h = rounded_size(rng, 1.6, 2.2) if height_m is None else height_m
    wood = pick(rng, ("wood_light", "wood_dark"))
    parts = [
        box(-d / 2 + 0.01, 0.0, 0.0, 0.02, w, h, wood),
        box(0.0, w / 2 - 0.015, 0.0, d, 0.03, h, wood),
        box(0.0, -w / 2 + 0.015, 0.0, d, 0.03, h, wood),
        box(0.0, 0.0, 0.0, d, w, 0.08, wood),
    ]
    shelves = max(3, int(h / 0.38))
    pitch = (h - 0.1) / shelves
    for k in range(shelves):
        z = 0.08 + k * pitch
        parts.append(box(0.0, 0.0, z + pitch - 0.02, d, w - 0.06, 0.02, wood))
        share = float(rng.uniform(*fill))
        bw = (w - 0.06) * share
        parts.append(box(-0.02, -(w - 0.06 - bw) / 2, z, d - 0.08, bw, pitch * 0.75, "books"))
    return parts, d, w


def shelf_unit(rng: np.random.Generator, h: float) -> tuple[list[Local], float, float]:
    """A low office shelf of `h` [m] with binders and a few books."""
    return bookshelf(rng, height_m=h, fill=(0.4, 0.8))


def lab_bench(rng: np.random.Generator, w: float) -> tuple[list[Local], float, float]:
    """A laboratory bench `w` [m] long: cupboards under a worktop, a shelf of equipment above."""
    d, h = rounded_size(rng, 0.75, 0.9), 0.9
    top = pick(rng, ("plastic_black", "metal", "plastic_white"))
    parts = [
        box(
            0.0,
            0.0,
            0.0,
            d - 0.06,
            w,
            h - 0.04,
            pick(rng, ("wood_light", "metal", "plastic_white")),
        ),
        box(0.0, 0.0, h - 0.04, d, w, 0.04, top),
    ]
    y = -w / 2 + 0.15
    while y < w / 2 - 0.3:
        kind = rng.random()
        if kind < 0.45:  # an instrument box with a small screen
            ew, ed, eh = (
                rounded_size(rng, 0.3, 0.6),
                rounded_size(rng, 0.3, 0.5),
                rounded_size(rng, 0.2, 0.5),
            )
            parts.append(box(-d / 2 + ed / 2 + 0.05, y + ew / 2, h, ed, ew, eh, "equipment"))
            parts.append(
                box(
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
                r = rounded_size(rng, 0.03, 0.06, 0.01)
                parts.append(
                    cylinder(
                        -0.05 + 0.12 * (k % 2),
                        y + 0.08 * k,
                        h,
                        r,
                        rounded_size(rng, 0.12, 0.3),
                        "glass",
                    )
                )
            y += 0.4
        else:  # a microscope-like stack
            parts += [
                box(-0.1, y + 0.15, h, 0.3, 0.25, 0.05, "plastic_white"),
                box(-0.2, y + 0.15, h + 0.05, 0.06, 0.08, 0.35, "plastic_white"),
                cylinder(-0.05, y + 0.15, h + 0.15, 0.04, 0.25, "metal_dark"),
            ]
            y += 0.45
    return parts, d, w


def instrument_shelf(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """An open metal rack of four shelves holding boxes of equipment."""
    w, d, h = rounded_size(rng, 1.0, 1.6), rounded_size(rng, 0.45, 0.6), rounded_size(rng, 1.8, 2.1)
    parts = [
        box(0.0, w / 2 - 0.02, 0.0, d, 0.04, h, "metal"),
        box(0.0, -w / 2 + 0.02, 0.0, d, 0.04, h, "metal"),
    ]
    for z in np.linspace(0.1, h - 0.05, 4):
        parts.append(box(0.0, 0.0, float(z), d, w, 0.03, "metal"))
        y = -w / 2 + 0.08
        while y < w / 2 - 0.25 and z < h - 0.3:
            ew = rounded_size(rng, 0.2, 0.45)
            eh = rounded_size(rng, 0.15, 0.35)
            mat = pick(rng, ("equipment", "plastic_white", "metal_dark", "plastic_black"))
            parts.append(box(0.0, y + ew / 2, float(z) + 0.03, d * 0.8, ew, eh, mat))
            y += ew + rounded_size(rng, 0.05, 0.2)
    return parts, d, w


def fume_hood(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A fume hood: a cabinet base, a glazed sash and a hood on top."""
    w, d = rounded_size(rng, 1.2, 1.8), 0.85
    body = pick(rng, ("plastic_white", "metal"))
    return (
        [
            box(0.0, 0.0, 0.0, d, w, 0.9, body),
            box(0.0, 0.0, 0.9, d, w, 0.03, "plastic_black"),
            box(0.0, w / 2 - 0.04, 0.9, d, 0.08, 1.5, body),
            box(0.0, -w / 2 + 0.04, 0.9, d, 0.08, 1.5, body),
            box(-d / 2 + 0.03, 0.0, 0.9, 0.06, w, 1.5, "metal_dark"),
            box(0.0, 0.0, 1.95, d, w, 0.45, body),
            box(d / 2 - 0.03, 0.0, 1.25, 0.02, w - 0.16, 0.7, "glass"),
            box(d / 2 - 0.02, 0.0, 1.95, 0.01, w * 0.4, 0.12, "screen"),
        ],
        d,
        w,
    )


def counter(rng: np.random.Generator, w: float, washroom: bool) -> tuple[list[Local], float, float]:
    """A counter `w` [m] long with tiles behind it and sinks (mirrors above for a washroom)."""
    d, h = 0.62, 0.9
    parts = [
        box(-0.02, 0.0, 0.0, d - 0.04, w, h - 0.04, pick(rng, ("wood_light", "plastic_white"))),
        box(0.0, 0.0, h - 0.04, d, w, 0.04, pick(rng, ("metal", "plastic_black", "ceramic"))),
        # tiles on the wall behind the counter
        box(-d / 2 - 0.005, 0.0, h, 0.01, w, rounded_size(rng, 0.6, 1.2), "tiles"),
    ]
    sinks = 1 if w < 1.6 else int(rng.integers(1, 1 + max(1, int(w / 0.9))))
    for k in range(sinks):
        y = -w / 2 + (k + 0.5) * w / sinks
        parts += [
            box(0.02, y, h - 0.02, 0.4, 0.45, 0.03, "ceramic"),
            box(0.02, y, h - 0.005, 0.3, 0.35, 0.01, "metal_dark"),
            cylinder(-d / 2 + 0.08, y, h, 0.02, 0.28, "metal"),
            box(-d / 2 + 0.16, y, h + 0.24, 0.16, 0.03, 0.03, "metal"),
        ]
        if washroom:  # a mirror above each sink
            parts.append(box(-d / 2 - 0.005, y, h + 0.35, 0.012, 0.6, 0.8, "glass"))
    return parts, d, w


def dispenser(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A water dispenser with its bottle on top."""
    body = pick(rng, ("plastic_white", "metal"))
    return (
        [
            box(0.0, 0.0, 0.0, 0.34, 0.32, 1.0, body),
            box(0.17, 0.0, 0.72, 0.02, 0.14, 0.12, "plastic_black"),
            cylinder(0.0, 0.0, 1.0, 0.14, 0.45, "water"),
        ],
        0.34,
        0.34,
    )


def fridge(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A fridge 1.4–1.9 m high."""
    h = rounded_size(rng, 1.4, 1.9)
    return (
        [
            box(0.0, 0.0, 0.0, 0.62, 0.6, h, pick(rng, ("plastic_white", "metal"))),
            box(0.32, 0.22, h * 0.45, 0.03, 0.03, 0.4, "metal_dark"),
        ],
        0.62,
        0.6,
    )


def waste_bin(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A round waste bin."""
    r = rounded_size(rng, 0.14, 0.22, 0.01)
    return [cylinder(0.0, 0.0, 0.0, r, rounded_size(rng, 0.45, 0.75), "bin")], 2 * r, 2 * r


def plant(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A potted plant: pot, stem and foliage."""
    r = rounded_size(rng, 0.18, 0.3, 0.01)
    h = rounded_size(rng, 0.9, 1.7)
    return (
        [
            cylinder(0.0, 0.0, 0.0, r, 0.4, "pot"),
            cylinder(0.0, 0.0, 0.4, r * 0.25, h * 0.4, "wood_dark"),
            cylinder(0.0, 0.0, 0.4 + h * 0.3, r * 1.5, h * 0.7, "plant"),
        ],
        2 * r,
        2 * r,
    )


def bench(rng: np.random.Generator, backrest: bool) -> tuple[list[Local], float, float]:
    """A bench 1.4–2.2 m long, with or without a backrest."""
    w, d = rounded_size(rng, 1.4, 2.2), 0.5
    mat = pick(rng, ("wood_light", "wood_dark", "fabric_red", "fabric_blue"))
    parts = [
        box(0.0, w / 2 - 0.1, 0.0, d - 0.05, 0.06, 0.42, "metal_dark"),
        box(0.0, -w / 2 + 0.1, 0.0, d - 0.05, 0.06, 0.42, "metal_dark"),
        box(0.0, 0.0, 0.42, d, w, 0.05, mat),
    ]
    if backrest:
        parts.append(box(-d / 2 + 0.03, 0.0, 0.47, 0.05, w, 0.4, mat))
    return parts, d, w


def pillar(rng: np.random.Generator, height: float) -> tuple[list[Local], float, float]:
    """A round or square pillar `height` [m] high."""
    if rng.random() < 0.5:
        r = rounded_size(rng, 0.2, 0.32, 0.01)
        return [cylinder(0.0, 0.0, 0.0, r, height, "plastic_white")], 2 * r, 2 * r
    s = rounded_size(rng, 0.4, 0.6)
    return [box(0.0, 0.0, 0.0, s, s, height, "plastic_white")], s, s


def reception(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A reception desk 2.2–3.4 m wide with a raised front and a monitor behind."""
    w, d = rounded_size(rng, 2.2, 3.4), 0.7
    wood = pick(rng, ("wood_light", "wood_dark"))
    parts = [
        box(0.25, 0.0, 0.0, 0.1, w, 1.1, wood),
        box(0.25, 0.0, 1.1, 0.3, w, 0.04, "plastic_white"),
        box(-0.1, 0.0, 0.0, d - 0.2, w, 0.74, "plastic_white"),
        box(0.0, w / 2 - 0.05, 0.0, d, 0.1, 1.1, wood),
    ]
    parts += monitor(-0.05, 0.3, 0.74, math.pi)
    return parts, d, w


def table(rng: np.random.Generator, w: float, d: float) -> tuple[list[Local], float, float]:
    """A four-legged table `w` × `d` [m]."""
    h = 0.74
    top = pick(rng, ("wood_light", "wood_dark", "plastic_white"))
    parts = [box(0.0, 0.0, h - 0.03, d, w, 0.03, top)]
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            parts.append(
                box(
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


def wall_board(rng: np.random.Generator, kind: str, w: float) -> tuple[list[Local], float, float]:
    """Something flat on a wall: notice board, whiteboard or projection screen."""
    if kind == "screen":
        h = w * 0.6
        return [box(0.0, 0.0, 0.9, 0.03, w, h, "screen")], 0.03, w
    if kind == "whiteboard":
        return (
            [
                box(0.0, 0.0, 0.85, 0.03, w, 1.2, "whiteboard"),
                box(0.03, 0.0, 0.83, 0.06, w, 0.03, "metal"),
            ],
            0.03,
            w,
        )
    parts = [box(0.0, 0.0, 1.0, 0.02, w, 0.9, "notice_board")]
    for _ in range(int(rng.integers(2, 6))):  # notes pinned on it
        parts.append(
            box(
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


def closed_door(width: float) -> tuple[list[Local], float, float]:
    """A closed door leaf flat on a wall, with its frame (for doors along corridors)."""
    return (
        [
            box(0.0, 0.0, 0.0, 0.04, width, DOOR_HEIGHT_M, "door"),
            box(0.01, width / 2 + 0.04, 0.0, 0.06, 0.08, DOOR_HEIGHT_M + 0.08, "door_frame"),
            box(0.01, -width / 2 - 0.04, 0.0, 0.06, 0.08, DOOR_HEIGHT_M + 0.08, "door_frame"),
            box(0.01, 0.0, DOOR_HEIGHT_M, 0.06, width + 0.16, 0.08, "door_frame"),
            box(0.04, width / 2 - 0.1, 1.0, 0.04, 0.12, 0.03, "metal"),
        ],
        0.04,
        width + 0.16,
    )


def office_chair(rng: np.random.Generator, fabric: str) -> tuple[list[Local], float, float]:
    """A swivel office chair: five-star base, gas lift, seat, tall back and armrests."""
    parts, d, w = chair(rng, fabric)
    parts[0] = cylinder(0.0, 0.0, 0.0, 0.05, 0.08, "metal_dark")
    for a in (0.0, math.pi / 2):  # the star base's legs, seen from the side
        parts.append(box(0.0, 0.0, 0.03, 0.56, 0.04, 0.03, "metal_dark", a))
    for side in (-1.0, 1.0):  # armrests
        parts.append(box(0.0, side * (w / 2 - 0.02), 0.6, 0.28, 0.05, 0.1, "plastic_black"))
    return parts, d, w


def wood_chair(rng: np.random.Generator, wood: str) -> tuple[list[Local], float, float]:
    """A four-legged wooden chair (study and kitchen tables)."""
    s = 0.44
    parts = [box(0.0, 0.0, 0.43, s, s, 0.04, wood)]
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            parts.append(box(sx * (s / 2 - 0.03), sy * (s / 2 - 0.03), 0.0, 0.04, 0.04, 0.43, wood))
    parts.append(box(-s / 2 + 0.02, 0.0, 0.47, 0.03, s, 0.42, wood))
    return parts, s, s


def stool(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A laboratory stool: round seat at bench height on a post with a foot ring."""
    seat = pick(rng, ("plastic_black", "fabric_grey", "metal_dark"))
    return (
        [
            cylinder(0.0, 0.0, 0.0, 0.2, 0.04, "metal_dark"),
            cylinder(0.0, 0.0, 0.04, 0.025, 0.6, "metal"),
            cylinder(0.0, 0.0, 0.3, 0.16, 0.02, "metal"),
            cylinder(0.0, 0.0, 0.64, 0.17, 0.06, seat),
        ],
        0.4,
        0.4,
    )


def lamp(x: float, y: float, z0: float, kind: str) -> list[Local]:
    """A desk lamp (arm and head) or a reading lamp (stem and shade) standing at z0 [m]."""
    if kind == "desk":
        return [
            cylinder(x, y, z0, 0.07, 0.02, "metal_dark"),
            box(x, y, z0 + 0.02, 0.02, 0.02, 0.35, "metal_dark"),
            box(x + 0.1, y, z0 + 0.35, 0.22, 0.02, 0.02, "metal_dark"),
            box(x + 0.2, y, z0 + 0.27, 0.1, 0.08, 0.08, "lamp"),
        ]
    return [
        box(x, y, z0, 0.16, 0.1, 0.03, "wood_dark"),
        box(x, y, z0 + 0.03, 0.02, 0.02, 0.3, "metal"),
        box(x + 0.04, y, z0 + 0.3, 0.12, 0.32, 0.08, "fabric_green"),
        box(x + 0.04, y, z0 + 0.29, 0.1, 0.28, 0.01, "lamp"),
    ]


def carrel(rng: np.random.Generator, wood: str) -> tuple[list[Local], float, float]:
    """A study carrel: a desk with side and front screens, a shelf and a reading lamp."""
    w, d, h = 0.95, 0.7, 0.74
    parts = [
        box(0.0, 0.0, h - 0.03, d, w, 0.03, wood),
        box(0.0, w / 2 - 0.015, 0.0, d, 0.03, 1.35, wood),
        box(0.0, -w / 2 + 0.015, 0.0, d, 0.03, 1.35, wood),
        box(-d / 2 + 0.015, 0.0, 0.3, 0.03, w, 1.05, "fabric_grey"),
        box(-d / 2 + 0.12, 0.0, 1.12, 0.22, w - 0.06, 0.02, wood),
        box(-d / 2 + 0.1, -0.1, 1.14, 0.16, 0.45, 0.2, "books"),
    ]
    parts += lamp(-d / 2 + 0.12, w / 2 - 0.15, h, "reading")
    return parts, d, w


def filing_cabinet(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A filing cabinet of three or four drawers with handles and label holders."""
    drawers = int(rng.integers(3, 5))
    h, w, d = 0.34 * drawers, 0.47, 0.62
    mat = pick(rng, ("metal", "metal_dark", "plastic_white"))
    parts = [box(0.0, 0.0, 0.0, d, w, h, mat)]
    for k in range(drawers):
        z = 0.34 * k
        parts.append(box(d / 2 + 0.01, 0.0, z + 0.2, 0.02, 0.14, 0.025, "metal_dark"))
    return parts, d, w


def stall_block(
    rng: np.random.Generator, length: float, laminate: str
) -> tuple[list[Local], float, float]:
    """A row of toilet stalls against a wall: partitions and fronts raised off the floor,
    each front with a door (handle, engaged/vacant mark), a top rail, and a WC in each.
    A low tiled plinth covers the block's floor so the closed stalls are not open floor."""
    depth = 1.5
    n = max(1, min(4, int((length - 0.05) / 0.9)))
    pitch = 0.9
    w = n * pitch
    x_front = depth / 2 - 0.02
    parts = [box(0.0, 0.0, 0.0, depth, w, 0.02, "tiles")]
    for k in range(n + 1):  # partitions
        y = -w / 2 + k * pitch
        parts.append(box(-0.02, y, 0.15, depth - 0.06, 0.03, 1.8, laminate))
    for k in range(n):
        yc = -w / 2 + (k + 0.5) * pitch
        door = laminate if rng.random() < 0.5 else pick(rng, ("laminate_grey", "plastic_white"))
        parts += [
            box(x_front, yc - 0.37, 0.0, 0.04, 0.16, 1.95, laminate),  # pilaster
            box(x_front, yc + 0.06, 0.15, 0.03, 0.62, 1.8, door),  # door leaf
            box(x_front + 0.03, yc - 0.18, 0.95, 0.03, 0.1, 0.04, "metal"),  # handle
            box(
                x_front + 0.02,
                yc - 0.18,
                1.1,
                0.01,
                0.05,
                0.03,
                "red" if rng.random() < 0.3 else "plant",
            ),  # engaged / vacant
            box(-0.1, yc, 0.0, 0.5, 0.36, 0.42, "ceramic"),  # WC
            box(-depth / 2 + 0.1, yc, 0.42, 0.18, 0.4, 0.35, "ceramic"),  # cistern
        ]
    parts.append(box(x_front, w / 2 - 0.02, 0.0, 0.04, 0.04, 1.95, laminate))
    parts.append(box(x_front, 0.0, 1.95, 0.05, w, 0.04, "metal"))  # head rail
    return parts, depth, w


def urinal(rng: np.random.Generator, screen: bool) -> tuple[list[Local], float, float]:
    """A wall-hung urinal with its flush pipe, and a privacy screen on one side."""
    parts = [
        box(0.0, 0.0, 0.42, 0.3, 0.36, 0.62, "ceramic"),
        box(0.08, 0.0, 0.5, 0.12, 0.26, 0.4, "metal_dark"),  # the bowl's dark inside
        box(-0.13, 0.0, 1.04, 0.04, 0.04, 0.3, "steel"),
        box(-0.1, 0.0, 1.3, 0.1, 0.12, 0.1, "steel"),
    ]
    if screen:
        parts.append(box(0.05, 0.33, 0.45, 0.4, 0.02, 0.85, "laminate_grey"))
    return parts, 0.3, 0.68 if screen else 0.4


def washbasin(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A wall-hung washbasin with tap, chrome trap, soap dispenser and a mirror above."""
    w = 0.55
    return (
        [
            box(0.0, 0.0, 0.72, 0.45, w, 0.15, "ceramic"),
            box(0.03, 0.0, 0.84, 0.3, 0.4, 0.02, "metal_dark"),  # the bowl
            cylinder(-0.16, 0.0, 0.87, 0.02, 0.18, "steel"),
            box(-0.1, 0.0, 1.02, 0.14, 0.03, 0.03, "steel"),
            cylinder(-0.1, 0.0, 0.45, 0.025, 0.27, "steel"),  # trap
            box(-0.17, 0.0, 0.45, 0.12, 0.05, 0.05, "steel"),
            box(-0.21, 0.0, 1.05, 0.02, w + 0.05, 0.8, "mirror"),
            box(-0.18, w / 2 - 0.05, 1.1, 0.08, 0.1, 0.2, "plastic_white"),  # soap
        ],
        0.45,
        w,
    )


def hand_dryer(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A wall-mounted hand dryer at hand height."""
    body = pick(rng, ("steel", "plastic_white"))
    return (
        [
            box(0.0, 0.0, 1.0, 0.2, 0.28, 0.3, body),
            box(0.06, 0.0, 0.96, 0.08, 0.1, 0.04, "metal_dark"),
            box(0.101, 0.0, 1.2, 0.002, 0.12, 0.04, "plastic_black"),
        ],
        0.2,
        0.28,
    )


def towel_dispenser(rng: np.random.Generator) -> tuple[list[Local], float, float]:
    """A wall-mounted paper-towel dispenser."""
    body = pick(rng, ("steel", "plastic_white", "plastic_black"))
    return (
        [
            box(0.0, 0.0, 1.05, 0.13, 0.3, 0.42, body),
            box(0.07, 0.0, 1.05, 0.02, 0.22, 0.03, "plastic_white"),  # paper
            box(0.066, 0.0, 1.32, 0.002, 0.16, 0.08, "plastic_black"),
        ],
        0.13,
        0.3,
    )


def kitchen(rng: np.random.Generator, w: float) -> tuple[list[Local], float, float]:
    """A kitchenette run: base cabinets with doors and handles, worktop with a steel sink and
    tap, tiled splash-back, upper cabinets, a microwave, a coffee machine and a kettle."""
    d, h = 0.62, 0.9
    body = pick(rng, ("plastic_white", "laminate_grey", "laminate_beige", "wood_light"))
    top = pick(rng, ("wood_dark", "plastic_black", "steel", "laminate_grey"))
    parts = [
        box(-0.03, 0.0, 0.1, d - 0.06, w, h - 0.14, body),
        box(-0.06, 0.0, 0.0, d - 0.12, w, 0.1, "plastic_black"),  # plinth
        box(0.0, 0.0, h - 0.04, d, w, 0.04, top),
        box(-d / 2 - 0.005, 0.0, h, 0.012, w, 0.55, "tiles"),  # splash-back
        box(-d / 2 + 0.175, 0.0, 1.45, 0.35, w, 0.7, body),  # upper cabinets
    ]
    doors = max(1, int(round(w / 0.6)))
    dw = w / doors
    for k in range(doors):
        y = -w / 2 + (k + 0.5) * dw
        parts.append(box(d / 2 - 0.025, y, 0.14, 0.012, dw - 0.02, h - 0.22, body))
        parts.append(box(d / 2 - 0.01, y + dw / 2 - 0.08, 0.62, 0.02, 0.02, 0.14, "steel"))
        parts.append(box(d / 2 - 0.17, y, 1.47, 0.012, dw - 0.02, 0.66, body))
        parts.append(box(d / 2 - 0.16, y + dw / 2 - 0.08, 1.5, 0.02, 0.02, 0.12, "steel"))
    sink_y = float(rng.uniform(-w / 2 + 0.4, w / 2 - 0.4)) if w > 1.0 else 0.0
    parts += [
        box(0.02, sink_y, h - 0.035, 0.45, 0.5, 0.01, "steel"),
        box(0.03, sink_y, h - 0.03, 0.36, 0.38, 0.01, "metal_dark"),
        cylinder(-d / 2 + 0.08, sink_y, h, 0.02, 0.3, "steel"),
        box(-d / 2 + 0.16, sink_y, h + 0.27, 0.18, 0.03, 0.03, "steel"),
    ]
    free = [y for y in (-w / 2 + 0.3, w / 2 - 0.3) if abs(y - sink_y) > 0.55]
    if free:  # a microwave
        y = free[0]
        parts += [
            box(-0.05, y, h, 0.36, 0.5, 0.3, pick(rng, ("steel", "plastic_white"))),
            box(0.131, y - 0.05, h + 0.05, 0.002, 0.32, 0.2, "screen"),
            box(0.131, y + 0.19, h + 0.05, 0.002, 0.08, 0.2, "plastic_black"),
        ]
    if len(free) > 1:  # a coffee machine and a kettle
        y = free[1]
        parts += [
            box(-0.1, y, h, 0.36, 0.28, 0.42, "plastic_black"),
            box(0.04, y, h + 0.1, 0.1, 0.14, 0.02, "steel"),
            cylinder(0.06, y, h + 0.02, 0.04, 0.09, "plastic_white"),  # a cup
            cylinder(-0.1, y - 0.3 if y > 0 else y + 0.3, h, 0.08, 0.22, "steel"),
        ]
    return parts, d, w


def decor_box(
    x: float, z0: float, sy: float, sz: float, depth: float, material: str, y: float = 0.0
) -> Local:
    """A flat thing on a wall: its back at local x = 0 (the wall), `depth` thick [m]."""
    return box(x + depth / 2, y, z0, depth, sy, sz, material)


def to_world(parts: Iterable[Local], x: float, y: float, yaw: float, group: str) -> list[Primitive]:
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
