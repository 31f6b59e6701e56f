"""The semantic map of a mission: rooms segmented from the occupancy grid, the places'
beliefs fused per room, doorway zones, and the category painted on every room cell.

Rebuilt from scratch after each place (the rooms change as the map grows); pure.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from mapping.errors import MappingError
from mapping.geometry import GridGeometry
from mapping.occupancy import OccupancyGrid
from mapping.open_fronts import (
    OpenFrontParams,
    front_zones,
    fronts_on_corridors,
    open_fronts,
)
from mapping.rooms import (
    RoomSegmentationParams,
    grow_parts,
    room_distance_m,
    segment_rooms,
    split_room,
)
from mapping.semantic import (
    PlaceObservation,
    RoomBelief,
    doorway_zones,
    fuse_rooms,
    has_room_vote,
    paint_categories,
    room_category,
    room_label,
    room_of_place,
)


@dataclass(frozen=True)
class SemanticMapParams:
    """How the semantic map cuts rooms and paints doorways; lengths in metres, areas in m².

    rooms: the segmentation of the grid's free space (`segment_rooms`).
    doorway_radius_m: a doorway is the zone within this distance of a door, on either side.
    door_max_width_m: the longest border between two rooms that is a door. The shared plans'
    doors are 0.8–1.2 m wide, their labs' open cubicle fronts 2.0–2.6 m; a longer border is
    where the segmentation cut a hall or a corridor through open space.
    same_category_door_max_width_m: the same between two rooms painted one category: the
    widest ordinary door (the plans' and the generated buildings' are 0.8–1.2 m). Wider, it
    is where the segmentation cut one room in two.
    split_min_core_m2: a room whose places disagree is segmented again with this core area
    instead of `rooms.split_min_core_m2`: an office that the coarse hierarchy kept with its
    corridor (its core too small beside furniture) comes apart at its door.
    fronts: the open fronts of alcoves (`open_fronts`), which get a doorway zone although no
    border of the rooms runs there, where they lie in a room painted corridor
    (`fronts_on_corridors`).
    """

    rooms: RoomSegmentationParams = field(default_factory=RoomSegmentationParams)
    fronts: OpenFrontParams = field(default_factory=OpenFrontParams)
    doorway_radius_m: float = 1.0
    door_max_width_m: float = 2.5
    same_category_door_max_width_m: float = 1.2
    split_min_core_m2: float = 0.35

    def __post_init__(self) -> None:
        for name in ("doorway_radius_m", "door_max_width_m", "same_category_door_max_width_m"):
            value = getattr(self, name)
            if not value > 0.0:
                raise MappingError(f"{name} {value} must be > 0")
        if not 0.0 <= self.split_min_core_m2 <= self.rooms.split_min_core_m2:
            raise MappingError(
                f"split_min_core_m2 {self.split_min_core_m2} must be in 0..rooms.split_min_core_m2 "
                f"({self.rooms.split_min_core_m2}): the second segmentation is the finer one"
            )


@dataclass(frozen=True, eq=False)
class SemanticMap:
    """rooms: (H, W) int32 room ids on `geometry` (0 = none); beliefs: per observed room;
    categories: (H, W) int16 painted category index (−1 = unknown); doorways: (H, W) bool."""

    geometry: GridGeometry
    rooms: np.ndarray
    beliefs: dict[int, RoomBelief]
    categories: np.ndarray
    doorways: np.ndarray
    observations: tuple[PlaceObservation, ...]


@dataclass(frozen=True, eq=False)
class RoomLayout:
    """The rooms of a grid before any place is fused in: rooms (H, W) int32 ids on
    `geometry` (0 = none), distance_m (H, W) float64, the `room_distance_m` map the rooms
    were segmented on [m], fronts (H, W) bool, the grid's `open_fronts`, and the params they
    were found with (and are annotated with)."""

    geometry: GridGeometry
    rooms: np.ndarray
    distance_m: np.ndarray
    fronts: np.ndarray
    params: SemanticMapParams


def segment_layout(grid: OccupancyGrid, params: SemanticMapParams | None = None) -> RoomLayout:
    """Segment the grid's free space into rooms and find its open fronts (the costly half of
    the semantic map; it does not depend on the places)."""
    geometry = grid.geometry
    params = params or SemanticMapParams()
    free = grid.free_mask()
    distance_m = room_distance_m(free, geometry.resolution_m, params.rooms)
    rooms = segment_rooms(free, geometry.resolution_m, params.rooms, distance_m)
    fronts = open_fronts(free, grid.occupied_mask(), geometry.resolution_m, params.fronts)
    return RoomLayout(geometry, rooms, distance_m, fronts, params)


def annotate_layout(
    layout: RoomLayout, observations: tuple[PlaceObservation, ...] | list[PlaceObservation]
) -> SemanticMap:
    """Split the rooms of `layout` whose places disagree (`split_disagreeing_rooms`), fuse the
    places' beliefs per room, paint each room with its belief and the doorway zones at its
    doors (`layout.params`: door_max_width_m; same_category_door_max_width_m between rooms of
    one category) and at the layout's open fronts that lie in rooms painted corridor."""
    p = layout.params
    rooms = split_disagreeing_rooms(layout, observations)
    beliefs = fuse_rooms(rooms, layout.geometry, list(observations))
    labels = {rid: room_label(b) for rid, b in beliefs.items()}
    resolution_m = layout.geometry.resolution_m
    doorways = doorway_zones(
        rooms,
        p.doorway_radius_m,
        resolution_m,
        p.door_max_width_m,
        labels,
        p.same_category_door_max_width_m,
    )
    fronts = fronts_on_corridors(layout.fronts, rooms, labels)
    doorways |= front_zones(fronts, rooms > 0, resolution_m, p.doorway_radius_m)
    categories = paint_categories(rooms, beliefs, doorways)
    return SemanticMap(layout.geometry, rooms, beliefs, categories, doorways, tuple(observations))


def split_disagreeing_rooms(
    layout: RoomLayout, observations: tuple[PlaceObservation, ...] | list[PlaceObservation]
) -> np.ndarray:
    """(H, W) int32 room ids: `layout.rooms`, except that a room whose places disagree is
    split into the parts of a finer segmentation (`split_room` with the params'
    split_min_core_m2), when those parts' fused places name different categories. The parts
    that name one category are grown back over the room's cells with no place (so each
    border settles in the doorway between them), and each connected piece of the result is a
    room; the first keeps the room's id. Returns `layout.rooms` itself when no room splits.

    Only places with a say in a room's category vote (`has_room_vote`: a place all but sure
    of doorway adds the same to every room category). If every voting place of a room names
    one category (`room_category`), so does the fusion of any of its parts, so only rooms
    whose voters name different categories are segmented again.
    """
    geometry = layout.geometry
    by_room: dict[int, list[PlaceObservation]] = {}
    for obs in observations:
        rid = room_of_place(layout.rooms, geometry, obs.pose.x_m, obs.pose.y_m)
        if rid is not None and has_room_vote(obs.probabilities):
            by_room.setdefault(rid, []).append(obs)
    rooms = layout.rooms
    boxes = ndimage.find_objects(layout.rooms)
    next_id = int(layout.rooms.max(initial=0)) + 1
    for rid, voters in sorted(by_room.items()):
        if len({room_category(o.probabilities) for o in voters}) < 2:
            continue
        box = boxes[rid - 1]
        cells = layout.rooms[box] == rid
        parts = np.zeros(layout.rooms.shape, dtype=np.int32)
        parts[box] = split_room(
            layout.distance_m[box],
            cells,
            geometry.resolution_m,
            layout.params.split_min_core_m2,
            layout.params.rooms,
        )
        if parts.max() < 2:
            continue
        beliefs = fuse_rooms(parts, geometry, voters)
        categories = sorted({room_label(b) for b in beliefs.values()})
        if len(categories) < 2:
            continue
        markers = np.zeros(cells.shape, dtype=np.int32)
        for part, belief in beliefs.items():
            markers[parts[box] == part] = categories.index(room_label(belief)) + 1
        grown = grow_parts(layout.distance_m[box], cells, markers)
        if rooms is layout.rooms:
            rooms = layout.rooms.copy()
        window = rooms[box]
        first = True
        for k in range(1, len(categories) + 1):
            pieces, n = ndimage.label(grown == k, structure=np.ones((3, 3), dtype=bool))
            for piece in range(1, n + 1):
                if first:  # keeps rid
                    first = False
                    continue
                window[pieces == piece] = next_id
                next_id += 1
    return rooms


def build_semantic_map(
    grid: OccupancyGrid,
    observations: tuple[PlaceObservation, ...] | list[PlaceObservation],
    params: SemanticMapParams | None = None,
) -> SemanticMap:
    """Segment the grid's free space into rooms and paint each with its places' belief."""
    return annotate_layout(segment_layout(grid, params), observations)
