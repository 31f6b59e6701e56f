"""Open fronts: the fronts of a row of cubicles off a corridor are found, and get a doorway
zone in the semantic map; doors, rooms that go on, niches and gaps without a passage are not
fronts."""

from __future__ import annotations

import numpy as np
import pytest

from mapping.errors import MappingError
from mapping.geometry import GridGeometry, Pose2D
from mapping.map_files import MapFile
from mapping.open_fronts import OpenFrontParams, front_zones, fronts_on_corridors, open_fronts
from mapping.semantic import PlaceObservation
from mapping.semantic_map import SemanticMapParams, build_semantic_map
from perception.categories import CATEGORIES

RES = 0.05
FRONT_ROW = 41
"""The row of the partitions' tips: the cubicles' fronts."""


def _cubicles(width_m: float = 1.95, depth_m: float = 2.0, corridor_rows: int = 30) -> np.ndarray:
    """(H, W) bool free mask: a corridor (rows 11 .. 10 + corridor_rows) under a row of four
    cubicles `width_m` wide (between 1-cell partitions) and `depth_m` deep, open onto it at
    `FRONT_ROW`; everything else is occupied."""
    cells = round(width_m / RES)
    depth = round(depth_m / RES)
    left = 20
    right = left + 4 * (cells + 1)
    free = np.zeros((FRONT_ROW + depth + 40, right + 20), dtype=bool)
    free[11 : 11 + corridor_rows, 1:-1] = True
    free[FRONT_ROW : FRONT_ROW + depth, left:right] = True
    free[FRONT_ROW : FRONT_ROW + depth, left : right + 1 : cells + 1] = False  # partitions
    return free


def _fronts(free: np.ndarray, params: OpenFrontParams | None = None) -> np.ndarray:
    return open_fronts(free, ~free, RES, params or OpenFrontParams())


@pytest.mark.parametrize("width_m", [1.6, 1.95, 2.6])
def test_each_cubicle_front_is_found_on_the_row_of_the_partition_tips(width_m: float) -> None:
    """On the tips' row, and on the row inside it (a jamb ends where the second and third
    rows beyond it are clear, so that a tip ragged by a cell still ends)."""
    free = _cubicles(width_m)
    fronts = _fronts(free)
    rows, cols = np.nonzero(fronts)
    assert set(rows.tolist()) == {FRONT_ROW, FRONT_ROW + 1}
    cells = round(width_m / RES)
    expected = {20 + k * (cells + 1) + 1 + j for k in range(4) for j in range(cells)}
    assert set(cols.tolist()) == expected
    assert np.array_equal(fronts[FRONT_ROW], fronts[FRONT_ROW + 1])


def test_a_jamb_whose_tip_is_ragged_by_a_cell_still_ends() -> None:
    """lab_a seed 11: one occupied cell beyond the first partition's tip (a wall's edge in
    the grid), and the second partition one cell longer than the others."""
    free = _cubicles()
    free[FRONT_ROW - 1, 20] = False
    free[FRONT_ROW - 1, 60] = False
    fronts = open_fronts(free, ~free, RES, OpenFrontParams())
    assert fronts[FRONT_ROW, 21:60].all() and fronts[FRONT_ROW, 61:100].all()
    free[FRONT_ROW - 10 : FRONT_ROW, 20] = False  # a partition going on 0.5 m: no front
    fronts = open_fronts(free, ~free, RES, OpenFrontParams())
    assert not fronts[:, 21:60].any() and fronts[FRONT_ROW, 61:100].all()


def test_a_corridor_running_on_from_the_gap_is_no_front() -> None:
    """The end of a corridor past two facing doors (Freiburg52's west end): a dead end 1.95 m
    wide and 2 m deep between the walls that end at the doors, the doors' 0.9 m passage
    across, and the corridor running on 4.6 m. Ended 3 m out by a wall, as an aisle is by
    its other side, it is a front."""
    front = 110
    free = np.zeros((200, 120), dtype=bool)
    free[front : front + 40, 40:79] = True  # the dead end
    free[front - 18 : front, 1:119] = True  # the passage through the two doors
    free[10 : front - 18, 40:79] = True  # the corridor running on
    assert not open_fronts(free, ~free, RES, OpenFrontParams()).any()
    free[10 : front - 60, :] = False
    assert open_fronts(free, ~free, RES, OpenFrontParams())[front, 40:79].all()


@pytest.mark.parametrize("width_m", [0.9, 1.2, 3.0])
def test_a_door_or_an_opening_wider_than_a_front_is_none(width_m: float) -> None:
    assert not _fronts(_cubicles(width_m)).any()


def test_a_room_that_goes_on_beyond_the_box_is_no_alcove() -> None:
    assert not _fronts(_cubicles(depth_m=4.0)).any()
    assert _fronts(_cubicles(depth_m=3.0)).any()


def test_a_niche_shallower_than_the_least_depth_is_none() -> None:
    assert not _fronts(_cubicles(depth_m=0.7)).any()
    params = OpenFrontParams(min_depth_m=0.5)
    assert _fronts(_cubicles(depth_m=0.7), params).any()


def test_a_gap_with_no_passage_along_it_is_none() -> None:
    """The open side is a pocket only 0.1 m wider than one cubicle's front on each side: the
    jambs end and the front's columns stay free, but no passage runs along it."""
    free = _cubicles()
    free[11:FRONT_ROW, :] = False
    free[11:FRONT_ROW, 18:63] = True
    assert not _fronts(free).any()
    free[11:FRONT_ROW, 8:73] = True  # 0.6 m beyond each jamb: a passage
    assert _fronts(free)[FRONT_ROW, 21:60].all()


def test_a_front_mostly_unseen_is_none() -> None:
    """A few unknown cells on the front are allowed, half of it unknown is not."""
    free = _cubicles()
    occupied = ~free
    free[FRONT_ROW, 21:24] = False
    occupied[FRONT_ROW, 21:24] = False
    assert open_fronts(free, occupied, RES, OpenFrontParams())[FRONT_ROW, 24:60].all()
    free[FRONT_ROW, 21:40] = False
    occupied[FRONT_ROW, 21:40] = False
    assert not open_fronts(free, occupied, RES, OpenFrontParams())[:, :60].any()


def test_a_front_whose_open_side_is_blocked_is_none() -> None:
    """A bench 0.75 m in front of the first cubicle, as wide as its front."""
    free = _cubicles()
    free[FRONT_ROW - 15, 21:60] = False
    fronts = _fronts(free)
    assert not fronts[:, :60].any() and fronts[FRONT_ROW, 61:100].all()


def test_an_alcove_that_opens_into_its_neighbour_is_none() -> None:
    """A hole at the back of the first partition joins two cubicles: the flood through one
    front reaches the other's front row, so neither is an alcove (even in a box wide enough
    to hold both)."""
    free = _cubicles()
    free[FRONT_ROW + 30 : FRONT_ROW + 35, 60] = True
    fronts = _fronts(free, OpenFrontParams(side_m=3.0))
    assert not fronts[:, :100].any() and fronts[FRONT_ROW, 101:140].all()


def test_an_alcove_wider_than_its_box_is_none() -> None:
    """The last cubicle's back half widens 0.9 m beyond its right jamb, under a wall."""
    free = _cubicles()
    free[FRONT_ROW + 20 : FRONT_ROW + 40, 180:199] = True
    assert _fronts(free)[FRONT_ROW, 141:180].all()  # the box reaches 1 m beyond the jambs
    narrow = _fronts(free, OpenFrontParams(side_m=0.5))
    assert not narrow[:, 141:].any() and narrow[FRONT_ROW, 101:140].all()


def test_an_alcove_on_the_other_side_is_found_the_same() -> None:
    free = _cubicles()
    assert np.array_equal(_fronts(free[::-1].copy()), _fronts(free)[::-1])


def test_columns_are_searched_as_rows() -> None:
    free = _cubicles()
    assert np.array_equal(_fronts(free.T.copy()), _fronts(free).T)


def test_a_cubicle_whose_back_is_unseen_is_still_an_alcove() -> None:
    """The desks at a cubicle's back are seen from the corridor as unknown space: it bounds
    the alcove as a wall does (the flood runs over free cells only)."""
    free = _cubicles()
    occupied = ~free
    free[FRONT_ROW + 25 :, :] = False
    occupied[FRONT_ROW + 25 :, :] = False
    assert np.array_equal(open_fronts(free, occupied, RES, OpenFrontParams()), _fronts(_cubicles()))


def test_switched_off_there_are_none() -> None:
    assert not _fronts(_cubicles(), OpenFrontParams(enabled=False)).any()


def test_the_zone_reaches_the_radius_on_both_sides() -> None:
    free = _cubicles()
    zones = front_zones(_fronts(free), free, RES, 1.0)
    col = 40  # the first cubicle's middle
    for rows_off, inside in ((-19, True), (19, True), (-23, False), (23, False)):
        assert bool(zones[FRONT_ROW + rows_off, col]) is inside, rows_off
    assert not (zones & ~free).any()


def test_the_zone_does_not_reach_through_a_wall() -> None:
    """A room behind the first cubicle's left partition, with no opening to it, 0.5 m from
    the front: free cells within the radius, but not joined to the front."""
    free = _cubicles()
    free[FRONT_ROW + 2 : FRONT_ROW + 30, 2:19] = True
    fronts = _fronts(free)
    assert fronts[FRONT_ROW, 21:60].all()
    zones = front_zones(fronts, free, RES, 1.0)
    assert zones[FRONT_ROW + 5, 21] and not zones[FRONT_ROW + 5, 18]


def test_the_semantic_map_paints_a_doorway_at_each_front() -> None:
    free = _cubicles()
    geometry = GridGeometry(RES, 0.0, 0.0, free.shape[1], free.shape[0])
    grid = MapFile(np.where(free, 0, 100).astype(np.int8), geometry).to_grid()
    probabilities = np.full(8, 0.2 / 7)
    probabilities[CATEGORIES.index("corridor")] = 0.8
    places = [PlaceObservation(Pose2D(x, 1.25, 0.0), probabilities) for x in (2.0, 5.0, 8.0)]
    doorway = CATEGORIES.index("doorway")
    painted = build_semantic_map(grid, places).categories
    assert painted[FRONT_ROW - 10, 40] == doorway and painted[FRONT_ROW + 10, 40] == doorway
    off = SemanticMapParams(fronts=OpenFrontParams(enabled=False))
    assert build_semantic_map(grid, places, off).categories[FRONT_ROW - 10, 40] != doorway
    # the same gaps inside a room painted office are furniture or a narrowing, not fronts
    probabilities = np.roll(
        probabilities, CATEGORIES.index("office") - CATEGORIES.index("corridor")
    )
    offices = [PlaceObservation(p.pose, probabilities) for p in places]
    assert build_semantic_map(grid, offices).categories[FRONT_ROW - 10, 40] != doorway


def test_only_fronts_mostly_in_corridor_rooms_are_kept() -> None:
    fronts = np.zeros((5, 12), dtype=bool)
    fronts[2, 1:5] = True  # in room 1 (corridor)
    fronts[2, 7:11] = True  # three cells in room 2 (office), one in room 1
    rooms = np.zeros((5, 12), dtype=np.int32)
    rooms[:, :8] = 1
    rooms[:, 8:] = 2
    kept = fronts_on_corridors(fronts, rooms, {1: "corridor", 2: "office"})
    assert kept[2, 1:5].all() and not kept[2, 7:11].any()
    assert not fronts_on_corridors(fronts, np.zeros_like(rooms), {1: "corridor"}).any()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("min_gap_m", 3.0, "front width range"),
        ("passage_m", 0.0, "passage_m 0.0"),
        ("min_depth_m", 4.0, "min_depth_m 4.0"),
        ("far_m", 0.8, "far_m 0.8"),
    ],
)
def test_bad_params_are_refused_naming_them(field: str, value: float, message: str) -> None:
    with pytest.raises(MappingError, match=message):
        OpenFrontParams(**{field: value})
