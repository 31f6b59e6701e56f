"""Collision checking of velocity commands against the mapped obstacles (Nav2's regulated pure
pursuit does the same): follow a command's arc a short way ahead and ask whether the robot's
centre stays clear of every occupied cell.

The planner keeps paths out of the inflated zone, but a follower cuts corners and an
obstacle may be mapped only once the robot is already near it; this catches both before the
bumper does. Floor next to a mapped obstacle that no beam vouched for down to the floor
(`suspect_floor_near`) may hide the obstacle's foot: the follower steers clear of it when it
can, and so of unknown cells (`unseen_near`: a pocket no beam entered, which the planner
kept its margin from but pure pursuit may cut towards, can be a seat whose edge no beam hit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mapping.distance import distance_to_false
from mapping.geometry import Pose2D
from mapping.occupancy import OccupancyGrid
from motion.commands import VelocityCommand
from motion.errors import MotionError


@dataclass(frozen=True)
class SafetyParams:
    """clearance_m [m]: least distance from the robot's centre to the centre of an occupied
    cell: the robot's radius 0.18 m, plus a cell's worth of map error, plus what sticks out
    under the laser band (an office chair's star base reaches 5 cm past its seat).
    step_m [m]: spacing of the poses checked along an arc. A robot nearer than clearance_m
    (it arrived before the obstacle was mapped) may go on along or away from it on an arc
    that dips at most leave_tolerance_m [m] closer, never within contact_m [m] (the radius
    and 1 cm): a robot trapped by its own margin would give up every goal.
    skirt_m [m]: free floor that the grid's vouched layer does not vouch for, this near a
    mapped obstacle, may hide a part of it the camera never saw (`suspect_floor_near`): the
    follower keeps `clearance_m` from it where its path lets it (0 turns that off). 0.12 m: a
    star base's 5 cm beyond its seat plus the seat's edge mapped a cell or two short of it
    (Freiburg79 seed 3, bench/README.md).
    """

    clearance_m: float = 0.25
    step_m: float = 0.02
    leave_tolerance_m: float = 0.02
    contact_m: float = 0.19
    skirt_m: float = 0.12

    def __post_init__(self) -> None:
        for name in ("clearance_m", "step_m", "leave_tolerance_m", "contact_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise MotionError(f"safety parameter {name}={value} must be > 0")
        if not (math.isfinite(self.skirt_m) and self.skirt_m >= 0.0):
            raise MotionError(f"safety parameter skirt_m={self.skirt_m} must be ≥ 0")


def obstacles_near(
    grid: OccupancyGrid,
    x_m: float,
    y_m: float,
    radius_m: float,
    unknown: bool = False,
    swept_xy_m: np.ndarray | None = None,
    swept_radius_m: float = 0.0,
) -> np.ndarray:
    """(K, 2) float64 centres [m, map frame] of the grid's occupied cells — and, with
    `unknown`, its unknown ones as `unseen_near` gives them (`swept_xy_m`, `swept_radius_m`)
    — within a square of half-side `radius_m` around (x, y)."""
    box = _window(grid, x_m, y_m, radius_m)
    if box is None:
        return np.zeros((0, 2))
    # Thresholds on the window only: this runs every tick, the grid may be large.
    occupied = grid.log_odds[box] >= np.float32(grid.params.occupied_log_odds)
    points = _centres(grid, occupied, box)
    if not unknown:
        return points
    unseen = unseen_near(grid, x_m, y_m, radius_m, swept_xy_m, swept_radius_m)
    return np.concatenate([points, unseen])


def unseen_near(
    grid: OccupancyGrid,
    x_m: float,
    y_m: float,
    radius_m: float,
    swept_xy_m: np.ndarray | None = None,
    swept_radius_m: float = 0.0,
) -> np.ndarray:
    """(U, 2) float64 centres [m, map frame] of the grid's unknown cells (neither occupied nor
    free) within a square of half-side `radius_m` around (x, y): space no beam has shown
    free, such as the inside of a piece of furniture whose edge no beam hit.

    swept_xy_m: (N, 2) [m], the positions the robot's centre has passed (in order): unknown
    cells whose centre lies within `swept_radius_m` of that polyline are left out, since the
    robot's body has been there (the camera never sees the floor it drives over)."""
    box = _window(grid, x_m, y_m, radius_m)
    if box is None:
        return np.zeros((0, 2))
    # Thresholds on the window only: the follower calls this every tick.
    window = grid.log_odds[box]
    unknown = (window < np.float32(grid.params.occupied_log_odds)) & (
        window > np.float32(grid.params.free_log_odds)
    )
    unseen = _centres(grid, unknown, box)
    if swept_xy_m is not None and unseen.shape[0]:
        swept = np.asarray(swept_xy_m, dtype=np.float64).reshape(-1, 2)
        a, b = (swept[:-1], swept[1:]) if swept.shape[0] > 1 else (swept, swept)
        reach = radius_m + swept_radius_m
        centre = np.array([x_m, y_m])
        # segments whose bounding box meets the window grown by swept_radius_m
        near = np.all(
            (np.minimum(a, b) <= centre + reach) & (np.maximum(a, b) >= centre - reach), axis=1
        )
        if near.any():
            unseen = unseen[_distance_to_segments(unseen, a[near], b[near]) > swept_radius_m]
    return unseen


def suspect_floor_near(
    grid: OccupancyGrid, x_m: float, y_m: float, radius_m: float, skirt_m: float
) -> np.ndarray:
    """(S, 2) float64 centres [m, map frame] of the cells within a square of half-side
    `radius_m` around (x, y) that may hide an obstacle the main layer does not hold: those
    the grid's vouched layer holds occupied (and the main one not), and the main layer's
    free ones that the vouched layer does not hold free within `skirt_m` [m] of a cell
    either layer holds occupied (a chair's star base reaching past its seat, hidden behind
    the seat from afar and under the camera's view from near). Empty, (0, 2), without a
    vouched layer or with `skirt_m` 0."""
    vouched = grid.vouched_log_odds
    # The skirt is found on the window grown by skirt_m (an obstacle just outside it casts
    # its skirt inside), then cut back to obstacles_near's window.
    box = _window(grid, x_m, y_m, radius_m)
    grown = _window(grid, x_m, y_m, radius_m + skirt_m)
    if vouched is None or skirt_m <= 0.0 or box is None or grown is None:
        return np.zeros((0, 2))
    occupied_at = np.float32(grid.params.occupied_log_odds)
    free_at = np.float32(grid.params.free_log_odds)
    main, layer = grid.log_odds[grown], vouched[grown]
    occupied = main >= occupied_at
    suspect = (layer >= occupied_at) & ~occupied
    blocked = occupied | suspect
    if blocked.any():
        near = distance_to_false(~blocked) * grid.geometry.resolution_m <= skirt_m + 1e-9
        suspect |= near & (main <= free_at) & (layer > free_at)
    (rows, cols), (grown_rows, grown_cols) = box, grown
    inner = suspect[
        rows.start - grown_rows.start : rows.stop - grown_rows.start,
        cols.start - grown_cols.start : cols.stop - grown_cols.start,
    ]
    return _centres(grid, inner, box)


_Box = tuple[slice, slice]


def _window(grid: OccupancyGrid, x_m: float, y_m: float, half_m: float) -> _Box | None:
    """(rows, cols) slices of the grid's cells within a square of half-side `half_m` [m]
    around (x, y), clipped to the grid; None when it misses the grid."""
    g = grid.geometry
    r0, c0 = g.cell_at(x_m - half_m, y_m - half_m)
    r1, c1 = g.cell_at(x_m + half_m, y_m + half_m)
    r0, c0 = max(r0, 0), max(c0, 0)
    r1, c1 = min(r1 + 1, g.height), min(c1 + 1, g.width)
    if r0 >= r1 or c0 >= c1:
        return None
    return slice(r0, r1), slice(c0, c1)


def _centres(grid: OccupancyGrid, mask: np.ndarray, box: _Box) -> np.ndarray:
    """(K, 2) float64 centres [m] of the True cells of `mask`, a window `box` of the grid."""
    rows, cols = np.nonzero(mask)
    xy = grid.geometry.cell_to_world(rows + box[0].start, cols + box[1].start)
    return np.asarray(xy, dtype=np.float64).reshape(-1, 2)


def _distance_to_segments(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K,) least distance [m] from each of `points` (K, 2) to the segments a[i]–b[i] (S, 2)."""
    ab = b - a
    length2 = np.maximum((ab * ab).sum(axis=1), 1e-18)
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab[None]).sum(axis=2) / length2[None], 0.0, 1.0)
    closest = a[None] + t[:, :, None] * ab[None]
    return np.sqrt(((points[:, None, :] - closest) ** 2).sum(axis=2)).min(axis=1)


def arc_poses(pose: Pose2D, command: VelocityCommand, length_m: float, step_m: float) -> np.ndarray:
    """(N, 2) positions [m] every `step_m` along the arc that `command` drives from `pose`
    for `length_m` of travel (both directions of v; a turn on the spot gives the start)."""
    v, w = command.linear_mps, command.angular_radps
    if v == 0.0 or length_m <= 0.0:
        return np.array([[pose.x_m, pose.y_m]])
    s = np.linspace(0.0, length_m, max(2, int(math.ceil(length_m / step_m)) + 1))
    s = s * math.copysign(1.0, v)
    k = w / v  # curvature [1/m]
    if abs(k) < 1e-9:
        dx, dy = s, np.zeros_like(s)
    else:
        dx, dy = np.sin(k * s) / k, (1.0 - np.cos(k * s)) / k
    c, sn = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return np.stack([pose.x_m + c * dx - sn * dy, pose.y_m + sn * dx + c * dy], axis=1)


def arc_is_clear(
    pose: Pose2D,
    command: VelocityCommand,
    length_m: float,
    obstacles_xy: np.ndarray,
    params: SafetyParams | None = None,
) -> bool:
    """Whether driving `command` for `length_m` [m] keeps the centre `clearance_m` from every
    obstacle centre in `obstacles_xy` (K, 2) [m]. A robot already closer than that may still
    move on, along or away from the obstacle, on an arc that comes at most
    `leave_tolerance_m` closer than the start and never within `contact_m`."""
    p = params or SafetyParams()
    obstacles = np.asarray(obstacles_xy, dtype=np.float64).reshape(-1, 2)
    if obstacles.shape[0] == 0 or command.linear_mps == 0.0:
        return True
    poses = arc_poses(pose, command, length_m, p.step_m)
    d = np.sqrt(((poses[:, None, :] - obstacles[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    start, ahead = float(d[0]), d[1:]
    if start >= p.clearance_m:
        return bool(np.all(ahead >= p.clearance_m))
    floor = max(start - p.leave_tolerance_m, p.contact_m)
    return bool(np.all(ahead >= floor))
