"""Small hand-made worlds for the 3D scene, camera, robot and capture tests."""

from __future__ import annotations

import numpy as np

from mapping.geometry import GridGeometry, Pose2D
from mission.backends.sim.world import CELL_M, Door, Primitive, Room, World


def box_world(
    *,
    inner_x_m: float = 6.0,
    inner_y_m: float = 4.0,
    wall_cells: int = 3,
    furniture: tuple[Primitive, ...] = (),
    category: str = "office",
    seed: int = 0,
    start: Pose2D | None = None,
) -> World:
    """One rectangular room whose inner floor spans x ∈ [0, inner_x], y ∈ [0, inner_y] [m],
    walled by `wall_cells` cells on every side, with nothing outside the walls."""
    nx, ny = round(inner_x_m / CELL_M), round(inner_y_m / CELL_M)
    w = wall_cells
    geometry = GridGeometry(CELL_M, -w * CELL_M, -w * CELL_M, nx + 2 * w, ny + 2 * w)
    walls = np.ones(geometry.shape, dtype=bool)
    walls[w : w + ny, w : w + nx] = False
    labels = np.zeros(geometry.shape, dtype=np.int32)
    labels[w : w + ny, w : w + nx] = 1
    return World(
        name="box",
        geometry=geometry,
        walls=walls,
        room_labels=labels,
        rooms=(Room(1, category),),
        doors=(),
        furniture=furniture,
        start=start or Pose2D(inner_x_m / 2.0, inner_y_m / 2.0, 0.0),
        seed=seed,
    )


def two_room_world(seed: int = 0) -> World:
    """Two 4 × 4 m rooms side by side (x ∈ [0, 4] and [4.15, 8.15]) joined by a 0.9 m door
    centred at y = 2, with a desk and a pillar in the first room."""
    w = 3
    n = round(4.0 / CELL_M)
    nx, ny = 2 * n + w, n
    geometry = GridGeometry(CELL_M, -w * CELL_M, -w * CELL_M, nx + 2 * w, ny + 2 * w)
    walls = np.ones(geometry.shape, dtype=bool)
    walls[w : w + ny, w : w + nx] = False
    labels = np.zeros(geometry.shape, dtype=np.int32)
    labels[w : w + ny, w : w + n] = 1
    labels[w : w + ny, w + n + w : w + nx] = 2
    walls[w : w + ny, w + n : w + n + w] = True
    door_rows = slice(w + 40 - 9, w + 40 + 9)
    walls[door_rows, w + n : w + n + w] = False
    labels[door_rows, w + n : w + n + w] = 1
    furniture = (
        Primitive("box", (1.0, 3.2, 0.37), (0.6, 0.35, 0.37), 0.0, "wood_light", "desk"),
        Primitive("cylinder", (2.5, 1.0, 1.4), (0.2, 0.2, 1.4), 0.0, "metal", "pillar"),
        Primitive("box", (3.75, 3.5, 0.9), (0.2, 0.45, 0.9), 0.0, "books", "bookshelf"),
    )
    return World(
        name="two_rooms",
        geometry=geometry,
        walls=walls,
        room_labels=labels,
        rooms=(Room(1, "office"), Room(2, "laboratory", ceiling_m=3.5)),
        doors=(Door(4.075, 2.0, np.pi / 2.0, 0.9, (1, 2)),),
        furniture=furniture,
        start=Pose2D(1.0, 1.0, 0.0),
        seed=seed,
    )
