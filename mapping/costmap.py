"""An inflated cost map for planning a disc robot on an occupancy grid.

Cells closer to an obstacle than the robot radius plus a margin are lethal (cost +inf); the rest
cost 1 per metre travelled, plus an optional extra cost near walls that decays exponentially
with the clearance, so paths keep to the middle of corridors when asked to. Along the robot's
own trail only the robot's radius and 1 cm count: where its body has been, it fits (and so
around its start, before it has moved: `start_zone`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from mapping.distance import distance_to_false
from mapping.errors import MappingError
from mapping.geometry import GridGeometry

MAX_ROBOT_RADIUS_M = 0.6
"""The largest base radius [m] the costmap takes: beyond it no door of a building lets the
robot through (a 1.2 m door needs radius + inflation margin < 0.6 m)."""


@dataclass(frozen=True)
class CostmapParams:
    """How obstacles are inflated and how much nearness to a wall costs.

    robot_radius_m [m]: the disc's radius (TurtleBot2 Kobuki base: 0.354 m / 2 ≈ 0.18 m).
    inflation_margin_m [m]: safety distance added to the radius. A cell is lethal when the
    distance from its centre to the centre of the nearest occupied cell is
    ≤ robot_radius_m + inflation_margin_m.
    wall_cost_scale [dimensionless]: extra cost per metre at the edge of the lethal zone; it
    decays as exp(−(clearance − inflation radius) / wall_cost_decay_m), so at
    wall_cost_decay_m [m] beyond the edge it is scale / e. 0 switches the wall cost off.
    unknown_is_lethal: plan through known free space only (True) or through unknown too.
    unknown_margin_m [m]: with unknown_is_lethal, cells this close to an unknown cell are
    lethal too — unseen space may hold furniture, and a depth camera cannot see what is
    nearer than its minimum range, so the robot keeps off what it has not seen.
    trail_clearance_m [m]: along the robot's own trail a cell is lethal only when an occupied
    cell lies within this (at least the follower's SafetyParams.contact_m, the radius and
    1 cm; trees.exploration.TreeParams refuses less), so that whatever is planned there the
    follower will drive.
    start_unseen_radius_m [m]: a depth camera sees nothing nearer than its minimum range (the
    Xtion's 0.8 m), so a robot started in a corridor narrower than twice that has mapped
    neither the walls beside it nor the floor between; its sweep leaves it at the waist of
    two cones of seen floor, shut in by the unknown margin. Until it has left its start (no
    point of its trail farther than its radius from the first), the cells within this
    distance of the start count as trail (`start_zone`). 0 switches it off.
    unvouched_cost [dimensionless]: extra cost per metre on the free cells no beam has
    vouched for down to the floor (OccupancyGrid.unvouched_mask: a depth camera looks over a
    chair's star base near the robot), so that plans keep to floor seen from afar where they
    can. 0 switches it off.
    """

    robot_radius_m: float = 0.18
    inflation_margin_m: float = 0.05
    wall_cost_scale: float = 0.0
    wall_cost_decay_m: float = 0.25
    unknown_is_lethal: bool = True
    unknown_margin_m: float = 0.0
    trail_clearance_m: float = 0.19
    start_unseen_radius_m: float = 0.8
    unvouched_cost: float = 0.0

    def __post_init__(self) -> None:
        names = ("robot_radius_m", "inflation_margin_m", "wall_cost_scale", "unknown_margin_m")
        for name in (*names, "trail_clearance_m", "start_unseen_radius_m", "unvouched_cost"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise MappingError(f"{name} {value} must be finite and ≥ 0")
        if not (math.isfinite(self.wall_cost_decay_m) and self.wall_cost_decay_m > 0.0):
            raise MappingError(f"wall_cost_decay_m {self.wall_cost_decay_m} must be > 0")
        if not 0.0 < self.robot_radius_m <= MAX_ROBOT_RADIUS_M:
            raise MappingError(
                f"robot_radius_m {self.robot_radius_m} must be in (0, {MAX_ROBOT_RADIUS_M}] m: "
                "an indoor base that passes doors"
            )

    @property
    def inflation_radius_m(self) -> float:
        """Robot radius plus margin [m]."""
        return self.robot_radius_m + self.inflation_margin_m


@dataclass(frozen=True, eq=False)
class CostMap:
    """Per-cell travel cost on a grid.

    cost: (H, W) float64, cost per metre travelled in that cell (≥ 1), +inf where lethal.
    clearance_m: (H, W) float64, distance [m] from each cell centre to the nearest occupied
    cell centre (+inf when the map has no obstacle). Moving between neighbouring cells a and b
    costs step_length_m · (cost[a] + cost[b]) / 2, the rule of skimage's MCP_Geometric.
    unvouched: (H, W) bool, the open cells that cost params.unvouched_cost more, or None when
    none do (a planner's shortcuts should not cut across them where its path did not go).
    """

    geometry: GridGeometry
    cost: np.ndarray
    clearance_m: np.ndarray
    params: CostmapParams
    unvouched: np.ndarray | None = None

    @property
    def traversable(self) -> np.ndarray:
        """(H, W) bool: True where the robot's centre may be."""
        return np.isfinite(self.cost)

    def cell_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """(row, col) of a map position [m]; MappingError when it lies outside the grid."""
        row, col = self.geometry.cell_at(x_m, y_m)
        if not bool(self.geometry.contains(row, col)):
            raise MappingError(
                f"position ({x_m:.3f}, {y_m:.3f}) m lies outside the {self.geometry.width}x"
                f"{self.geometry.height} grid"
            )
        return row, col


def build_costmap(
    occupied: np.ndarray,
    unknown: np.ndarray,
    geometry: GridGeometry,
    params: CostmapParams | None = None,
    trail: np.ndarray | None = None,
    unvouched: np.ndarray | None = None,
) -> CostMap:
    """Inflate the obstacles of an occupancy grid.

    occupied, unknown: (H, W) bool masks on `geometry` (row 0 at the smallest y).
    trail: optional (H, W) bool, the cells the robot's centre has been in (`trail_mask`).
    unvouched: optional (H, W) bool, free cells that cost params.unvouched_cost more per
    metre where open (OccupancyGrid.unvouched_mask).
    Returns the CostMap; unknown cells are lethal when params.unknown_is_lethal. A trail cell
    is lethal only when an occupied cell lies within params.trail_clearance_m: the inflation
    margin, unknown space and its margin are waived where the robot has already been (a gap
    it entered, seen better from inside, can look narrower than radius + margin and would
    shut it in). Such cells cost the most an open cell can (1 + wall_cost_scale), so plans
    use them only where nothing else leads.
    """
    p = params or CostmapParams()
    occupied = _mask(occupied, "occupied", geometry)
    unknown = _mask(unknown, "unknown", geometry)
    res = geometry.resolution_m
    clearance_cells = distance_to_false(~occupied)  # √ of an integer; +inf without obstacles
    clearance = clearance_cells * res
    lethal = occupied | (clearance <= p.inflation_radius_m + 1e-9)
    if p.unknown_is_lethal:
        lethal |= unknown
        if p.unknown_margin_m > 0.0 and unknown.any():
            lethal |= _near(unknown, p.unknown_margin_m, res)
    squeezed = np.zeros(geometry.shape, dtype=bool)
    if trail is not None:
        trail = _mask(trail, "trail", geometry)
        squeezed = lethal & trail & (clearance > p.trail_clearance_m + 1e-9)
        lethal &= ~squeezed
    cost = np.ones(geometry.shape, dtype=np.float64)
    open_cells = ~lethal & np.isfinite(clearance_cells)
    if p.wall_cost_scale > 0.0 and open_cells.any():
        # A cell's clearance is √k · res for an integer k, so its wall cost is looked up by k
        # in a table for k = 0 … the largest (the same numbers as computed per cell, with one
        # exp per k instead of one per cell: k stays below (largest clearance / res)²).
        squares = np.rint(clearance_cells[open_cells] ** 2).astype(np.int64)
        table_clearance = np.sqrt(np.arange(int(squares.max()) + 1, dtype=np.float64)) * res
        beyond = np.maximum(table_clearance - p.inflation_radius_m, 0.0)
        table = 1.0 + p.wall_cost_scale * np.exp(-beyond / p.wall_cost_decay_m)
        cost[open_cells] = table[squares]
    dearer = None
    if unvouched is not None:
        dearer = _mask(unvouched, "unvouched", geometry) & open_cells & ~squeezed
        if p.unvouched_cost > 0.0 and dearer.any():
            cost[dearer] += p.unvouched_cost
        else:
            dearer = None
    cost[squeezed] = 1.0 + p.wall_cost_scale
    cost[lethal] = np.inf
    return CostMap(geometry=geometry, cost=cost, clearance_m=clearance, params=p, unvouched=dearer)


def trail_mask(path_xy_m: np.ndarray, geometry: GridGeometry) -> np.ndarray:
    """(H, W) bool: the cells that the polyline `path_xy_m` ((N, 2) [m], map frame: the
    positions the robot drove through) passes, sampled every half cell along each segment;
    points off the grid are left out."""
    points = np.asarray(path_xy_m, dtype=np.float64).reshape(-1, 2)
    mask = np.zeros(geometry.shape, dtype=bool)
    if points.shape[0] == 0:
        return mask
    if points.shape[0] > 1:
        step = 0.5 * geometry.resolution_m
        seg = np.diff(points, axis=0)
        n = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / step).astype(np.int64), 1)
        index = np.repeat(np.arange(seg.shape[0]), n)
        # fraction along its segment of every sample: 0, 1/n, …, (n−1)/n
        frac = (np.arange(index.size) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
        points = np.concatenate([points[index] + frac[:, None] * seg[index], points[-1:]])
    cells = geometry.world_to_cell(points[:, 0], points[:, 1])
    cells = cells[geometry.contains(cells[:, 0], cells[:, 1])]
    mask[cells[:, 0], cells[:, 1]] = True
    return mask


def start_zone(path_xy_m: np.ndarray, geometry: GridGeometry, params: CostmapParams) -> np.ndarray:
    """(H, W) bool: while the robot has not left its start (every point of `path_xy_m`, (N, 2)
    [m], within params.robot_radius_m of the first), the cells whose centre lies within
    params.start_unseen_radius_m of the centre of the first point's cell; else none."""
    points = np.asarray(path_xy_m, dtype=np.float64).reshape(-1, 2)
    zone = np.zeros(geometry.shape, dtype=bool)
    if points.shape[0] == 0 or params.start_unseen_radius_m <= 0.0:
        return zone
    x0, y0 = points[0]
    if np.hypot(points[:, 0] - x0, points[:, 1] - y0).max() > params.robot_radius_m:
        return zone
    row, col = geometry.cell_at(float(x0), float(y0))
    if not bool(geometry.contains(row, col)):
        return zone
    zone[row, col] = True
    return _near(zone, params.start_unseen_radius_m, geometry.resolution_m)


def _near(mask: np.ndarray, radius_m: float, resolution_m: float) -> np.ndarray:
    """(H, W) bool: cells whose centre lies within `radius_m` [m] of the centre of a cell of
    `mask` (H, W) bool: a dilation by the disc of cell offsets within that distance, the same
    cells as thresholding the distance transform of ~mask, at a fraction of its cost."""
    r = int(math.ceil(radius_m / resolution_m))
    rows, cols = np.mgrid[-r : r + 1, -r : r + 1]
    disc = np.sqrt((rows * rows + cols * cols).astype(np.float64)) * resolution_m
    kernel = (disc <= radius_m + 1e-9).astype(np.uint8)
    # Outside the grid counts as not in `mask` (OpenCV's default border for dilation).
    return cv2.dilate(mask.view(np.uint8), kernel).astype(bool)


def _mask(mask: np.ndarray, name: str, geometry: GridGeometry) -> np.ndarray:
    arr = np.asarray(mask)
    if arr.dtype != np.bool_:
        raise MappingError(f"{name} mask must be bool, got dtype {arr.dtype}")
    if arr.shape != geometry.shape:
        raise MappingError(f"{name} mask has shape {arr.shape}, the grid is {geometry.shape}")
    return arr
