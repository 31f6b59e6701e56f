"""Semantic layer: log-probability fusion with a floor, room assignment, label images."""

from __future__ import annotations

import numpy as np
import pytest

from mapping.errors import MappingError
from mapping.geometry import GridGeometry, Pose2D
from mapping.semantic import (
    PlaceObservation,
    category_at,
    category_image,
    fuse_log_probabilities,
    fuse_rooms,
    room_of_place,
)
from perception.categories import CATEGORIES

GEO = GridGeometry(0.1, 0.0, 0.0, 40, 20)


def _rooms() -> np.ndarray:
    rooms = np.zeros(GEO.shape, np.int32)
    rooms[:, :19] = 1
    rooms[:, 21:] = 2
    return rooms


def _onehot(k: int, p: float = 0.9) -> np.ndarray:
    v = np.full(8, (1 - p) / 7)
    v[k] = p
    return v


def test_fusion_is_normalised_product_with_floor() -> None:
    a, b = _onehot(0, 0.6), _onehot(1, 0.7)
    post = fuse_log_probabilities(np.stack([a, b]))
    expect = a * b / (a * b).sum()
    assert np.allclose(post, expect)
    zero = np.zeros(8)
    zero[2] = 1.0
    # one certain view does not veto the category of three others
    post = fuse_log_probabilities(np.stack([zero, _onehot(4), _onehot(4), _onehot(4)]))
    assert CATEGORIES[int(np.argmax(post))] == "office"
    assert post[4] > 0 and post.sum() == pytest.approx(1.0)


def test_rooms_fused_separately_and_painted() -> None:
    obs = [
        PlaceObservation(Pose2D(0.5, 1.0, 0.0), _onehot(0)),
        PlaceObservation(Pose2D(1.0, 1.0, 0.0), _onehot(0, 0.5)),
        PlaceObservation(Pose2D(3.0, 1.0, 0.0), _onehot(7)),
        PlaceObservation(Pose2D(1.95, 1.0, 0.0), _onehot(0)),  # on the gap: nearest room
    ]
    beliefs = fuse_rooms(_rooms(), GEO, obs)
    assert beliefs[1].label == "corridor" and len(beliefs[1].observations) == 3
    assert beliefs[2].label == "water_room"
    assert 0.0 < beliefs[1].entropy_bits < beliefs[2].entropy_bits + 3.0
    img = category_image(_rooms(), beliefs)
    assert img.dtype == np.int16 and img[5, 5] == 0 and img[5, 30] == 7 and img[5, 20] == -1
    assert category_at(img, GEO, 3.0, 1.0) == "water_room"
    with pytest.raises(MappingError, match="no category"):
        category_at(img, GEO, 2.05, 1.0)


def test_bad_observations() -> None:
    with pytest.raises(MappingError, match="shape"):
        PlaceObservation(Pose2D(0, 0, 0), np.ones(7) / 7)
    with pytest.raises(MappingError, match="not a distribution"):
        PlaceObservation(Pose2D(0, 0, 0), np.ones(8))
    with pytest.raises(MappingError, match="outside"):
        room_of_place(_rooms(), GEO, 10.0, 1.0)


def test_a_place_far_from_every_room_waits_for_a_later_layout() -> None:
    # The start before the camera has seen the floor around it: no room within 1 m yet.
    far = np.zeros(GEO.shape, np.int32)
    far[:, :2] = 1
    start = PlaceObservation(Pose2D(3.5, 1.0, 0.0), _onehot(0))
    other = PlaceObservation(Pose2D(0.1, 1.0, 0.0), _onehot(7))
    assert room_of_place(far, GEO, 3.5, 1.0) is None
    beliefs = fuse_rooms(far, GEO, [start, other])
    assert list(beliefs) == [1] and beliefs[1].observations == (other,)
    # Once the map around it is segmented, the same place joins its room.
    beliefs = fuse_rooms(_rooms(), GEO, [start, other])
    assert beliefs[2].observations == (start,) and beliefs[2].label == "corridor"


def test_doorway_zones_surround_the_boundary_between_two_rooms() -> None:
    from mapping.semantic import doorway_zones

    rooms = np.zeros((10, 30), int)
    rooms[2:8, 1:14] = 1
    rooms[2:8, 14:29] = 2
    zones = doorway_zones(rooms, radius_m=0.2, resolution_m=0.05)
    assert np.nonzero(zones.any(axis=0))[0].tolist() == list(range(9, 19))
    assert not zones[rooms == 0].any()
    assert not doorway_zones(np.where(rooms == 2, 0, rooms), 0.2, 0.05).any()


def test_a_doorway_zone_never_reaches_through_a_wall_into_a_third_room() -> None:
    from mapping.semantic import doorway_zones

    # Rooms 1 and 2 meet between columns 13 and 14 (rows 2–7); room 3 lies below both,
    # behind a one-cell wall (row 8), its cells 0.1 m from the boundary's end.
    rooms = np.zeros((14, 30), int)
    rooms[2:8, 1:14] = 1
    rooms[2:8, 14:29] = 2
    rooms[9:13, 1:29] = 3
    zones = doorway_zones(rooms, radius_m=0.3, resolution_m=0.05)
    assert not zones[rooms == 3].any()
    assert zones[2:8, 8:14].all() and zones[2:8, 14:20].all()  # both sides, 0.3 m deep
    assert not zones[:, :7].any() and not zones[:, 21:].any()
    # Two boundaries of one room, both painted on its side.
    rooms[2:8, 22:29] = 4
    zones = doorway_zones(rooms, radius_m=0.1, resolution_m=0.05)
    assert zones[2:8, 14:16].all() and zones[2:8, 20:24].all()


def test_a_border_longer_than_a_door_gets_no_doorway_zone() -> None:
    from mapping.semantic import doorway_zones

    # A 4 m x 3 m hall cut in two along a 3 m border, and beside it a room behind a 1 m door.
    rooms = np.zeros((60, 140), int)
    rooms[:, :40] = 1
    rooms[:, 40:80] = 2
    rooms[:, 82:] = 3
    rooms[:, 80:82] = 0  # the wall
    rooms[20:40, 80:82] = 3  # the door
    zones = doorway_zones(rooms, 0.5, 0.05, max_width_m=2.5)
    assert not zones[:, :65].any()  # the door's zone reaches 0.5 m into room 2 only
    assert zones[30, 70:90].all() and not zones[5, 70:90].any()
    assert doorway_zones(rooms, 0.5, 0.05)[:, 30:50].all()  # without a limit: the whole cut


def test_a_wide_border_between_rooms_of_one_category_is_no_door() -> None:
    from mapping.semantic import doorway_zones

    # Room 1 | room 2 along a 2 m border; room 2 | room 3 through a 1 m door.
    rooms = np.zeros((40, 120), int)
    rooms[:, :40] = 1
    rooms[:, 40:80] = 2
    rooms[:, 82:] = 3
    rooms[10:30, 80:82] = 3
    limits = {"max_width_m": 2.5, "same_label_max_width_m": 1.2}
    hall = {1: "great_hall", 2: "great_hall", 3: "great_hall"}
    zones = doorway_zones(rooms, 0.5, 0.05, labels=hall, **limits)
    assert not zones[:, 20:60].any()  # one hall cut in two
    assert zones[20, 75:90].all()  # a door between two rooms of one category stays
    mixed = {1: "great_hall", 2: "corridor", 3: "corridor"}
    assert doorway_zones(rooms, 0.5, 0.05, labels=mixed, **limits)[:, 30:50].all()
    unlabelled = {2: "great_hall", 3: "great_hall"}  # room 1 not observed yet
    assert doorway_zones(rooms, 0.5, 0.05, labels=unlabelled, **limits)[:, 30:50].all()


def test_painted_rooms_are_never_doorway_but_doorway_zones_are() -> None:
    from mapping.semantic import RoomBelief, paint_categories

    rooms = np.zeros((4, 6), int)
    rooms[:, :3] = 1
    rooms[:, 3:] = 2
    dist = np.full(8, 0.01)
    dist[CATEGORIES.index("doorway")] = 0.6
    dist[CATEGORIES.index("office")] = 0.33
    beliefs = {1: RoomBelief(room_id=1, distribution=dist / dist.sum(), observations=())}
    doorways = np.zeros((4, 6), bool)
    doorways[:, 2:4] = True
    painted = paint_categories(rooms, beliefs, doorways)
    assert (painted[:, :2] == CATEGORIES.index("office")).all()
    assert (painted[:, 2:4] == CATEGORIES.index("doorway")).all()
    assert (painted[:, 4:] == -1).all()  # room 2 was never observed
