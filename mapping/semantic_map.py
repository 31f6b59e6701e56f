"""The semantic map of a mission: rooms segmented from the occupancy grid, the places'
beliefs fused per room, doorway zones, and the category painted on every room cell.

Rebuilt from scratch after each place (the rooms change as the map grows); pure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mapping.geometry import GridGeometry
from mapping.occupancy import OccupancyGrid
from mapping.rooms import RoomSegmentationParams, segment_rooms
from mapping.semantic import (
    PlaceObservation,
    RoomBelief,
    doorway_zones,
    fuse_rooms,
    paint_categories,
)

DOORWAY_RADIUS_M = 1.0
"""A doorway is the zone within about 1 m of a door opening, on either side."""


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
    `geometry` (0 = none) and doorways (H, W) bool."""

    geometry: GridGeometry
    rooms: np.ndarray
    doorways: np.ndarray


def segment_layout(
    grid: OccupancyGrid, rooms_params: RoomSegmentationParams | None = None
) -> RoomLayout:
    """Segment the grid's free space into rooms and find the doorway zones between them (the
    costly half of the semantic map; it does not depend on the places)."""
    geometry = grid.geometry
    rooms = segment_rooms(grid.free_mask(), geometry.resolution_m, rooms_params)
    doorways = doorway_zones(rooms, DOORWAY_RADIUS_M, geometry.resolution_m)
    return RoomLayout(geometry, rooms, doorways)


def annotate_layout(
    layout: RoomLayout, observations: tuple[PlaceObservation, ...] | list[PlaceObservation]
) -> SemanticMap:
    """Fuse the places' beliefs per room of `layout` and paint each room with its belief."""
    beliefs = fuse_rooms(layout.rooms, layout.geometry, list(observations))
    categories = paint_categories(layout.rooms, beliefs, layout.doorways)
    return SemanticMap(
        layout.geometry, layout.rooms, beliefs, categories, layout.doorways, tuple(observations)
    )


def build_semantic_map(
    grid: OccupancyGrid,
    observations: tuple[PlaceObservation, ...] | list[PlaceObservation],
    rooms_params: RoomSegmentationParams | None = None,
) -> SemanticMap:
    """Segment the grid's free space into rooms and paint each with its places' belief."""
    return annotate_layout(segment_layout(grid, rooms_params), observations)
