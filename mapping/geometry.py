"""Planar poses and the geometry of a regular grid (world metres ↔ cell indices).

The map frame follows REP 103/105: x right, y up on the page, yaw counter-clockwise from +x.
Cells are indexed (row, col) with row 0 at the *bottom* (smallest y), as in a ROS
OccupancyGrid; images written to disk flip rows so north is up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mapping.errors import MappingError


def wrap_angle(angle_rad: float) -> float:
    """Angle wrapped to [-π, π)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position [m] and heading yaw [rad] in some frame (usually `map`)."""

    x_m: float
    y_m: float
    yaw_rad: float

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.x_m, self.y_m, self.yaw_rad)):
            raise MappingError(f"pose ({self.x_m}, {self.y_m}, {self.yaw_rad}) is not finite")

    def compose(self, other: Pose2D) -> Pose2D:
        """self ⊕ other: `other` expressed in self's frame, returned in self's parent frame."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return Pose2D(
            self.x_m + c * other.x_m - s * other.y_m,
            self.y_m + s * other.x_m + c * other.y_m,
            wrap_angle(self.yaw_rad + other.yaw_rad),
        )

    def distance_to(self, other: Pose2D) -> float:
        """Euclidean distance between the two positions [m]."""
        return math.hypot(other.x_m - self.x_m, other.y_m - self.y_m)


@dataclass(frozen=True)
class Odometry:
    """Dead-reckoned pose in the `odom` frame with the base's measured velocities."""

    pose_odom: Pose2D
    linear_mps: float
    angular_radps: float
    stamp_s: float


@dataclass(frozen=True)
class GridGeometry:
    """A `height` × `width` grid of square cells of `resolution_m`.

    (origin_x_m, origin_y_m) is the world position of the outer corner of cell (0, 0), as in
    the `origin` of a ROS map YAML. Cell (row, col) covers
    x ∈ [origin_x + col·res, origin_x + (col+1)·res), likewise y with row.
    """

    resolution_m: float
    origin_x_m: float
    origin_y_m: float
    width: int
    height: int

    def __post_init__(self) -> None:
        if not (math.isfinite(self.resolution_m) and self.resolution_m > 0.0):
            raise MappingError(f"grid resolution {self.resolution_m} m must be > 0")
        if self.width < 0 or self.height < 0:
            raise MappingError(f"grid size {self.width}x{self.height} must not be negative")

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width), the numpy shape of a layer on this grid."""
        return (self.height, self.width)

    def world_to_cell(self, x_m: np.ndarray | float, y_m: np.ndarray | float) -> np.ndarray:
        """World positions [m] → integer (row, col) as an (..., 2) int64 array (may be outside)."""
        col = np.floor((np.asarray(x_m, dtype=np.float64) - self.origin_x_m) / self.resolution_m)
        row = np.floor((np.asarray(y_m, dtype=np.float64) - self.origin_y_m) / self.resolution_m)
        return np.stack([row, col], axis=-1).astype(np.int64)

    def cell_at(self, x_m: float, y_m: float) -> tuple[int, int]:
        """One world position [m] → its (row, col) as Python ints (may be outside), with
        world_to_cell's arithmetic but without arrays: for the callers that look up one cell
        at a time, several times a tick. MappingError naming the position when it is not
        finite (world_to_cell would give a meaningless cell)."""
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            raise MappingError(f"position ({x_m}, {y_m}) m is not finite")
        res = self.resolution_m
        return math.floor((y_m - self.origin_y_m) / res), math.floor((x_m - self.origin_x_m) / res)

    def cell_to_world(self, row: np.ndarray | int, col: np.ndarray | int) -> np.ndarray:
        """Cell indices → world position [m] of the cell centres as an (..., 2) array (x, y)."""
        x = self.origin_x_m + (np.asarray(col, dtype=np.float64) + 0.5) * self.resolution_m
        y = self.origin_y_m + (np.asarray(row, dtype=np.float64) + 0.5) * self.resolution_m
        return np.stack([x, y], axis=-1)

    def contains(self, row: np.ndarray | int, col: np.ndarray | int) -> np.ndarray:
        """Boolean mask (or bool) of which cells lie inside the grid."""
        r, c = np.asarray(row), np.asarray(col)
        return (r >= 0) & (r < self.height) & (c >= 0) & (c < self.width)
