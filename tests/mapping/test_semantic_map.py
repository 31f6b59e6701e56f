"""The semantic map: a room whose places disagree splits at its door; one whose places agree
stays whole."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from scipy import ndimage

from mapping import semantic_map
from mapping.errors import MappingError
from mapping.geometry import GridGeometry, Pose2D
from mapping.map_files import MapFile
from mapping.occupancy import OccupancyGrid
from mapping.semantic import PlaceObservation
from mapping.semantic_map import (
    RoomLayout,
    SemanticMapParams,
    annotate_layout,
    build_semantic_map,
    segment_layout,
    split_disagreeing_rooms,
)
from perception.categories import CATEGORIES

Offices = Callable[[int], np.ndarray]

GEO = GridGeometry(0.05, 0.0, 0.0, 240, 80)
CORRIDOR_XY = [(1.0, 1.0), (4.0, 1.0), (9.0, 1.0)]
OFFICE_XY = (5.8, 2.9)


def _grid(free: np.ndarray) -> OccupancyGrid:
    """The `corridor_with_offices` mask as a map: offices at x 5.0–6.6 m (and 8.0–9.6 m)."""
    return MapFile(np.where(free, 0, 100).astype(np.int8), GEO).to_grid()


def _layout(free: np.ndarray) -> RoomLayout:
    return segment_layout(_grid(free))


def _no_split(*args: object, **kwargs: object) -> np.ndarray:
    raise AssertionError("split_room was called")


def _place(xy: tuple[float, float], category: str, p: float = 0.8) -> PlaceObservation:
    v = np.full(8, (1 - p) / 7)
    v[CATEGORIES.index(category)] = p
    return PlaceObservation(Pose2D(xy[0], xy[1], 0.0), v)


def _at(image: np.ndarray, xy: tuple[float, float]) -> int:
    row, col = (int(v) for v in GEO.world_to_cell(*xy))
    return int(image[row, col])


def test_the_layout_keeps_the_office_with_its_corridor(corridor_with_offices: Offices) -> None:
    layout = _layout(corridor_with_offices(1))
    assert int(layout.rooms.max()) == 1 and layout.distance_m.shape == GEO.shape


def test_an_office_whose_place_disagrees_splits_at_its_door(corridor_with_offices: Offices) -> None:
    layout = _layout(corridor_with_offices(1))
    places = [_place(xy, "corridor") for xy in CORRIDOR_XY] + [_place(OFFICE_XY, "office")]
    semantic = annotate_layout(layout, places)
    office = _at(semantic.rooms, OFFICE_XY)
    assert office != _at(semantic.rooms, (1.0, 1.0))
    assert {_at(semantic.rooms, xy) for xy in CORRIDOR_XY} == {_at(semantic.rooms, (1.0, 1.0))}
    assert (semantic.rooms[42:74, 100:132] == office).all()
    assert np.array_equal(semantic.rooms > 0, layout.rooms > 0)
    # each side painted with its own places' category, and a doorway at the door
    cats = semantic.categories
    assert CATEGORIES[_at(cats, (5.8, 3.5))] == "office"
    assert CATEGORIES[_at(cats, (1.0, 1.0))] == "corridor"
    assert CATEGORIES[_at(cats, (5.8, 1.9))] == "doorway"
    assert not semantic.doorways[:, :80].any()  # no doorway far from the door
    assert {b.label for b in semantic.beliefs.values()} == {"corridor", "office"}


def test_a_room_whose_places_agree_is_not_segmented_again(
    monkeypatch: pytest.MonkeyPatch, corridor_with_offices: Offices
) -> None:
    layout = _layout(corridor_with_offices(1))
    places = [_place(xy, "corridor") for xy in CORRIDOR_XY] + [_place(OFFICE_XY, "corridor")]
    monkeypatch.setattr(semantic_map, "split_room", _no_split)
    assert split_disagreeing_rooms(layout, places) is layout.rooms
    semantic = annotate_layout(layout, places)
    assert not semantic.doorways.any()  # one room: no border, no doorway
    assert CATEGORIES[_at(semantic.categories, (5.8, 3.5))] == "corridor"


def test_parts_that_fuse_to_one_category_stay_one_room(corridor_with_offices: Offices) -> None:
    # The corridor's places disagree, but the corridor part fuses to corridor, and so does the
    # office part with a weak office vote beside a strong corridor one.
    layout = _layout(corridor_with_offices(1))
    places = [
        _place((1.0, 1.0), "corridor"),
        _place((9.0, 1.0), "laboratory", 0.3),
        _place(OFFICE_XY, "corridor", 0.9),
        _place((5.6, 3.2), "office", 0.3),
    ]
    assert split_disagreeing_rooms(layout, places) is layout.rooms


def test_a_doorway_place_does_not_split_a_room(
    monkeypatch: pytest.MonkeyPatch, corridor_with_offices: Offices
) -> None:
    # doorway is never a room's category: a place named doorway votes with its runner-up
    layout = _layout(corridor_with_offices(1))
    v = np.full(8, 0.02)
    v[CATEGORIES.index("doorway")] = 0.6
    v[CATEGORIES.index("corridor")] = 0.28
    door = PlaceObservation(Pose2D(5.8, 1.9, 0.0), v)
    # and a place all but sure of doorway (every other category floored) has no vote at all
    sure = np.full(8, 1e-4)
    sure[CATEGORIES.index("office")] = 9e-4
    sure[CATEGORIES.index("doorway")] = 1.0 - sure.sum() + 1e-4
    in_door = PlaceObservation(Pose2D(*OFFICE_XY, 0.0), sure)
    assert in_door.label == "doorway"
    places = [_place(xy, "corridor") for xy in CORRIDOR_XY] + [door, in_door]
    monkeypatch.setattr(semantic_map, "split_room", _no_split)
    assert split_disagreeing_rooms(layout, places) is layout.rooms


def test_three_categories_make_three_rooms(corridor_with_offices: Offices) -> None:
    layout = _layout(corridor_with_offices(2))
    assert int(layout.rooms.max()) == 1
    second = (8.8, 2.9)
    places = [_place(xy, "corridor") for xy in CORRIDOR_XY]
    places += [_place(OFFICE_XY, "office"), _place(second, "water_room")]
    semantic = annotate_layout(layout, places)
    ids = {_at(semantic.rooms, xy) for xy in ((1.0, 1.0), OFFICE_XY, second)}
    assert len(ids) == 3 and int(semantic.rooms.max()) == 3
    painted = {CATEGORIES[_at(semantic.categories, xy)] for xy in ((1.0, 1.0), (5.8, 3.5))}
    assert painted == {"corridor", "office"}
    assert CATEGORIES[_at(semantic.categories, (8.8, 3.5))] == "water_room"


def test_two_offices_of_one_category_stay_two_rooms(corridor_with_offices: Offices) -> None:
    # Both offices name office: one category, but two rooms, never one spread over the corridor.
    layout = _layout(corridor_with_offices(2))
    places = [_place(xy, "corridor") for xy in CORRIDOR_XY]
    places += [_place(OFFICE_XY, "office"), _place((8.8, 2.9), "office")]
    rooms = split_disagreeing_rooms(layout, places)
    first, second, corridor = (_at(rooms, xy) for xy in (OFFICE_XY, (8.8, 2.9), (1.0, 1.0)))
    assert len({first, second, corridor}) == 3
    for rid in (first, second, corridor):
        _, pieces = ndimage.label(rooms == rid, structure=np.ones((3, 3), bool))
        assert pieces == 1


def test_build_semantic_map_is_segment_then_annotate(corridor_with_offices: Offices) -> None:
    places = [_place(xy, "corridor") for xy in CORRIDOR_XY] + [_place(OFFICE_XY, "office")]
    built = build_semantic_map(_grid(corridor_with_offices(1)), places)
    assert np.array_equal(
        built.categories, annotate_layout(_layout(corridor_with_offices(1)), places).categories
    )
    assert int(built.rooms.max()) == 2


def test_the_params_set_the_doorway_zone_and_the_widest_door(
    corridor_with_offices: Offices,
) -> None:
    free = corridor_with_offices(1)
    places = [_place(xy, "corridor") for xy in CORRIDOR_XY] + [_place(OFFICE_XY, "office")]
    default = annotate_layout(_layout(free), places)
    narrow = annotate_layout(
        segment_layout(_grid(free), SemanticMapParams(doorway_radius_m=0.5)), places
    )
    assert 0 < narrow.doorways.sum() < 0.5 * default.doorways.sum()
    assert not narrow.doorways[_row_col((5.8, 2.8))] and default.doorways[_row_col((5.8, 2.8))]
    # the office's door is 1 m wide: a widest door of 0.5 m paints no doorway at all
    shut = annotate_layout(
        segment_layout(_grid(free), SemanticMapParams(door_max_width_m=0.5)), places
    )
    assert not shut.doorways.any()
    assert CATEGORIES[_at(shut.categories, (5.8, 3.5))] == "office"


def _row_col(xy: tuple[float, float]) -> tuple[int, int]:
    row, col = (int(v) for v in GEO.world_to_cell(*xy))
    return row, col


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("doorway_radius_m", 0.0),
        ("door_max_width_m", -1.0),
        ("split_min_core_m2", -0.1),
        ("split_min_core_m2", 5.0),
    ],
)
def test_bad_params_are_refused_naming_them(field: str, value: float) -> None:
    with pytest.raises(MappingError, match=f"{field} {value}"):
        SemanticMapParams(**{field: value})
