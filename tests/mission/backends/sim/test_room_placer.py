"""The parts furnishing is built from: the largest rectangle of a room, the checks a piece must
pass in a room, door frames found from the walls beside an opening, pieces put in the world."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mapping.geometry import GridGeometry
from mission.backends.sim.door_frames import door_primitives, walls_beside
from mission.backends.sim.furniture import box, to_world
from mission.backends.sim.room_placer import RoomPlacer, largest_rectangle
from mission.backends.sim.world import Door, Primitive

RES = 0.05


def test_largest_rectangle_of_an_l_shaped_room() -> None:
    mask = np.zeros((10, 12), dtype=bool)
    mask[0:10, 0:4] = True  # the L's upright, 10 × 4 = 40 cells
    mask[6:10, 0:12] = True  # its foot, 4 × 12 = 48 cells
    assert largest_rectangle(mask) == (6, 0, 10, 12)
    assert largest_rectangle(np.zeros((3, 3), dtype=bool)) == (0, 0, 0, 0)


def test_to_world_turns_and_moves_the_parts() -> None:
    part = box(1.0, 0.0, 0.0, 0.2, 0.4, 0.5, "wood")
    (p,) = to_world([part], 2.0, 3.0, math.pi / 2, "desk")
    assert p.center_m == pytest.approx((2.0, 4.0, 0.25))
    assert p.half_size_m == pytest.approx((0.1, 0.2, 0.25))
    assert p.yaw_rad == pytest.approx(math.pi / 2)
    assert p.group == "desk"


def _room(door_zone: bool) -> RoomPlacer:
    """A 3 m × 2 m room, its door in the middle of the west wall (the robot must reach it and
    the east end)."""
    geo = GridGeometry(RES, 0.0, 0.0, 60, 40)
    floor = np.ones((40, 60), dtype=bool)
    keep = np.zeros_like(floor)
    if door_zone:
        keep[14:26, 0:12] = True
    west = np.zeros_like(floor)
    west[18:22, 0:2] = True
    east = np.zeros_like(floor)
    east[18:22, 58:60] = True
    return RoomPlacer(geo, floor, np.zeros_like(floor), keep, [west, east])


def _piece(x: float, y: float, sx: float, sy: float) -> list[Primitive]:
    return to_world([box(0.0, 0.0, 0.0, sx, sy, 0.7, "wood")], x, y, 0.0, "cabinet")


def test_a_piece_in_a_corner_is_kept() -> None:
    placer = _room(door_zone=True)
    assert placer.try_place(_piece(2.7, 1.7, 0.4, 0.4))
    assert len(placer.placed) == 1
    assert placer.blocked.any()


def test_a_piece_in_front_of_the_door_is_dropped() -> None:
    placer = _room(door_zone=True)
    assert not placer.try_place(_piece(0.3, 1.0, 0.3, 0.3))
    assert placer.placed == [] and not placer.blocked.any()


def test_a_piece_that_cuts_the_room_in_two_is_dropped() -> None:
    placer = _room(door_zone=False)
    # 0.3 m thick, 1.9 m of the 2 m width: the east end can no longer be reached
    wall_like = _piece(1.5, 1.0, 0.3, 1.9)
    assert not placer.try_place(wall_like)
    assert placer.placed == []
    # half as long it leaves a passage wider than the robot
    assert placer.try_place(_piece(1.5, 0.5, 0.3, 1.0))
    # and the long one fits the floor: only the circulation check drops it
    assert _room(door_zone=False).try_place(wall_like, check_flow=False)


def test_a_door_in_a_straight_wall_gets_two_posts_a_lintel_and_a_leaf() -> None:
    geo = GridGeometry(RES, 0.0, 0.0, 80, 40)
    walls = np.zeros((40, 80), dtype=bool)
    walls[19:22, :] = True  # a wall along x at y ≈ 1.0 m, 0.15 m thick
    walls[19:22, 31:49] = False  # a 0.9 m opening centred at x = 2.0 m
    door = Door(2.0, 1.025, 0.0, 0.9, (1, 2))
    beside = walls_beside(walls, geo, door)
    assert set(beside) == {-1, 1}
    for wall in beside.values():
        assert wall.far_m - wall.near_m == pytest.approx(0.15, abs=RES)
    parts = door_primitives(door, beside, 1.0, np.random.default_rng(0))
    assert [p.material for p in parts] == ["door_frame"] * 3 + ["door", "metal"]
    posts_x = sorted(p.center_m[0] for p in parts[:2])
    assert posts_x == pytest.approx([2.0 - 0.49, 2.0 + 0.49], abs=0.01)


def test_an_opening_without_walls_beside_it_gets_no_frame() -> None:
    geo = GridGeometry(RES, 0.0, 0.0, 80, 40)
    door = Door(2.0, 1.0, 0.0, 0.9, (1, 2))
    beside = walls_beside(np.zeros((40, 80), dtype=bool), geo, door)
    assert beside == {}
    assert door_primitives(door, beside, 1.0, np.random.default_rng(0)) == []
