"""Open fronts: the fronts of a row of cubicles off a corridor are found, and get a doorway
zone in the semantic map; doors, rooms that go on, niches and gaps without a passage are not
fronts."""

from __future__ import annotations

import numpy as np
import pytest

from mapping.errors import MappingError
from mapping.geometry import GridGeometry, Pose2D
from mapping.map_files import MapFile
from mapping.open_fronts import OpenFrontParams, front_zones, open_fronts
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
    free = _cubicles(width_m)
    fronts = _fronts(free)
    rows, cols = np.nonzero(fronts)
    assert set(rows.tolist()) == {FRONT_ROW}
    cells = round(width_m / RES)
    expected = {20 + k * (cells + 1) + 1 + j for k in range(4) for j in range(cells)}
    assert set(cols.tolist()) == expected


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
    """The open side is a pocket as wide as one cubicle: no passage runs along the front."""
    free = _cubicles()
    free[11:FRONT_ROW, :] = False
    free[11:FRONT_ROW, 21:60] = True  # the first cubicle's width only
    assert not _fronts(free).any()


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


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("min_gap_m", 3.0, "front width range"),
        ("passage_m", 0.0, "passage_m 0.0"),
        ("min_depth_m", 4.0, "min_depth_m 4.0"),
    ],
)
def test_bad_params_are_refused_naming_them(field: str, value: float, message: str) -> None:
    with pytest.raises(MappingError, match=message):
        OpenFrontParams(**{field: value})
