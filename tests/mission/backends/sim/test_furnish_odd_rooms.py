"""Rooms the rectangle-and-walls furnishing fits badly still get their category's pieces: a
round room (its main rectangle meets no wall) and a scanned room whose floor stops a few
cells short of its walls."""

from __future__ import annotations

import numpy as np
import pytest

from mapping.geometry import GridGeometry
from mission.backends.sim.furnish import furnish_world
from mission.backends.sim.world import Door, Room

RES = 0.05
SIZE = 140  # cells (7 m)


def _grid() -> tuple[GridGeometry, np.ndarray]:
    geo = GridGeometry(RES, 0.0, 0.0, SIZE, SIZE)
    rr, cc = np.mgrid[0:SIZE, 0:SIZE]
    return geo, np.stack([cc, rr], axis=-1) * RES + RES / 2  # (H, W, 2) cell centres [m]


def _groups(prims: tuple, room_labels: np.ndarray, geo: GridGeometry, room: int) -> set[str]:
    out = set()
    for p in prims:
        row, col = (int(v) for v in geo.world_to_cell(p.center_m[0], p.center_m[1]))
        if geo.contains(row, col) and room_labels[row, col] == room:
            out.add(p.group)
    return out


def _door_gap(walls: np.ndarray, labels: np.ndarray, row: int, col0: int, col1: int) -> None:
    """Open the wall rows around `row` between two columns (a door to room 2 below)."""
    walls[row - 3 : row + 4, col0:col1] = False
    labels[row - 3 : row + 4, col0:col1] = 0
    labels[: row - 3, col0:col1] = 2


@pytest.mark.parametrize(
    ("category", "wanted"),
    [("study_room", {"carrel", "bookshelf"}), ("office", {"desk"}), ("laboratory", {"lab_bench"})],
)
def test_a_round_room_gets_free_standing_pieces(category: str, wanted: set[str]) -> None:
    geo, xy = _grid()
    r = np.hypot(xy[..., 0] - 3.5, xy[..., 1] - 3.5)
    labels = np.where(r < 2.8, 1, 0).astype(np.int32)
    walls = (r >= 2.8) & (r < 3.0)
    _door_gap(walls, labels, 14, 62, 78)  # the ring's bottom, at y = 0.7 m
    door = Door(3.5, 0.7, 0.0, 0.8, (1, 2))
    rooms = [Room(1, category), Room(2, "corridor")]
    prims = furnish_world(geo, walls, labels, rooms, [door], np.random.default_rng(3))
    have = _groups(prims, labels, geo, 1)
    assert wanted & have, f"round {category} holds only {sorted(have)}"


def test_a_room_whose_floor_stops_short_of_its_walls_is_furnished_along_them() -> None:
    geo, _ = _grid()
    walls = np.zeros((SIZE, SIZE), dtype=bool)
    walls[10:14, 10:130] = walls[126:130, 10:130] = True
    walls[10:130, 10:14] = walls[10:130, 126:130] = True
    labels = np.zeros((SIZE, SIZE), dtype=np.int32)
    labels[17:123, 17:123] = 1  # 3 cells (0.15 m) of unlabelled floor inside every wall
    _door_gap(walls, labels, 12, 62, 78)
    labels[14:17, 62:78] = 1
    door = Door(3.5, 0.6, 0.0, 0.8, (1, 2))
    rooms = [Room(1, "office"), Room(2, "corridor")]
    prims = furnish_world(geo, walls, labels, rooms, [door], np.random.default_rng(2))
    have = _groups(prims, labels, geo, 1)
    # the board goes on the longest wall side, so only an office whose walls were found has it
    assert {"whiteboard", "notice_board"} & have and "desk" in have, sorted(have)
