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


def build_semantic_map(
    grid: OccupancyGrid,
    observations: tuple[PlaceObservation, ...] | list[PlaceObservation],
    rooms_params: RoomSegmentationParams | None = None,
) -> SemanticMap:
    """Segment the grid's free space into rooms and paint each with its places' belief."""
    geometry = grid.geometry
    rooms = segment_rooms(grid.free_mask(), geometry.resolution_m, rooms_params)
    beliefs = fuse_rooms(rooms, geometry, list(observations))
    doorways = doorway_zones(rooms, DOORWAY_RADIUS_M, geometry.resolution_m)
    categories = paint_categories(rooms, beliefs, doorways)
    return SemanticMap(geometry, rooms, beliefs, categories, doorways, tuple(observations))
