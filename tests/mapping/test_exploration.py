"""One exploration decision on a grid built from scans of a known room."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mapping.costmap import CostmapParams
from mapping.errors import NoFrontierError, NoPathError
from mapping.exploration import ExplorationParams, choose_goal, plan_to
from mapping.frontiers import Blacklist
from mapping.geometry import GridGeometry, Pose2D
from mapping.occupancy import OccupancyGrid
from perception.sensors import LaserScan


def _room_grid(open_east: bool) -> OccupancyGrid:
    """A 6 m × 4 m room seen from its middle; with `open_east` its east wall has a 1.2 m gap
    leading into unseen space."""
    geo = GridGeometry(0.05, -1.0, -1.0, 240, 120)
    grid = OccupancyGrid.fixed(geo)
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    for x0 in (1.0, 3.0, 5.0):
        ranges = []
        for a in angles:
            c, s = math.cos(a), math.sin(a)
            # distance to the walls x = 0, x = 6, y = 0, y = 4 from (x0, 2)
            ts = [
                t
                for t in (
                    (0 - x0) / c if c < 0 else math.inf,
                    (6 - x0) / c if c > 0 else math.inf,
                    (0 - 2) / s if s < 0 else math.inf,
                    (4 - 2) / s if s > 0 else math.inf,
                )
            ]
            t = min(ts)
            hit_y = 2 + t * s
            if open_east and c > 0 and t == ts[1] and 1.4 < hit_y < 2.6:
                t = min(t + 1.5, 9.0)  # through the gap: the space beyond is 1.5 m deep, unseen
            ranges.append(t)
        scan = LaserScan(
            -math.pi, math.pi, angles[1] - angles[0], 0.05, 12.0, np.array(ranges, np.float32)
        )
        grid.update(scan, Pose2D(x0, 2.0, 0.0))
    return grid


def test_the_goal_is_the_gap_and_a_path_leads_there() -> None:
    grid = _room_grid(open_east=True)
    robot = Pose2D(1.0, 2.0, 0.0)
    choice = choose_goal(grid, robot, Blacklist(), 0.0, ExplorationParams())
    gx, gy = choice.chosen.frontier.goal_xy_m
    assert gx > 6.0  # beyond the east wall, through the gap
    assert all(c.frontier.goal_xy_m[0] > 6.0 for c in choice.candidates)
    path = plan_to(choice.costmap, robot, (gx, gy))
    assert path.length_m >= math.hypot(gx - 1.0, gy - 2.0) - 1e-9
    assert np.allclose(path.points_m[-1], (gx, gy), atol=0.05)


def test_a_gap_given_up_leaves_nothing_and_a_closed_room_has_no_frontier() -> None:
    grid = _room_grid(open_east=True)
    robot = Pose2D(1.0, 2.0, 0.0)
    blacklist = Blacklist(max_attempts=1)
    for candidate in choose_goal(grid, robot, blacklist, 0.0, ExplorationParams()).candidates:
        blacklist = blacklist.add(candidate.frontier.goal_xy_m, 0.0)
    with pytest.raises(NoFrontierError, match="blacklisted"):
        choose_goal(grid, robot, blacklist, 1.0, ExplorationParams())
    with pytest.raises(NoFrontierError):
        choose_goal(_room_grid(open_east=False), robot, Blacklist(), 0.0, ExplorationParams())


def test_no_path_into_a_wall_names_the_goal() -> None:
    grid = _room_grid(open_east=False)
    choice_map = ExplorationParams()
    from mapping.exploration import build_costmap_of

    with pytest.raises(NoPathError, match=r"\(6\.00, 2\.00\)"):
        plan_to(build_costmap_of(grid, choice_map), Pose2D(1.0, 2.0, 0.0), (6.0, 2.0))


def test_plans_keep_to_vouched_floor_and_round_what_only_the_vouched_layer_holds() -> None:
    """An open 4 m × 5 m floor seen by a planar laser, then a camera's beams from near x = 1 m
    that vouch for the floor only from 2.4 m on: a patch between is free but unvouched; a seat
    at (2.5, 2.5), seen from afar, was then cleared by beams that passed over it."""
    geo = GridGeometry(0.05, 0.0, 0.0, 80, 100)
    log_odds = np.full(geo.shape, -2.0, np.float32)
    log_odds[[0, -1], :] = 3.0
    log_odds[:, [0, -1]] = 3.0
    vouched = log_odds.copy()
    vouched[30:70, 20:47] = 0.0  # x 1.0–2.35 m, y 1.5–3.5 m: looked over, never vouched for
    vouched[49:51, 49:51] = 3.0  # the seat
    params = replace(
        ExplorationParams(), costmap=replace(ExplorationParams().costmap, unvouched_cost=2.0)
    )
    from mapping.exploration import build_costmap_of

    costmap = build_costmap_of(OccupancyGrid(geo, log_odds, vouched_log_odds=vouched), params)
    assert not costmap.traversable[costmap.cell_of(2.5, 2.5)]  # the main layer holds it free
    robot, goal = Pose2D(0.5, 2.5, 0.0), (3.5, 2.5)
    path = _dense(plan_to(costmap, robot, goal).points_m)
    inside = (path[:, 0] > 1.1) & (path[:, 0] < 2.3)
    assert inside.any() and np.all(np.abs(path[inside, 1] - 2.5) > 1.0)  # round the patch
    laser_only = build_costmap_of(OccupancyGrid(geo, log_odds), params)
    assert np.all(np.abs(_dense(plan_to(laser_only, robot, goal).points_m)[:, 1] - 2.5) < 0.05)


def _dense(points_m: np.ndarray) -> np.ndarray:
    """(K, 2) [m]: 50 points along each segment of the polyline (N, 2) [m]."""
    t = np.linspace(0.0, 1.0, 50)[None, :, None]
    segments = points_m[:-1, None, :] + t * (points_m[1:, None, :] - points_m[:-1, None, :])
    return segments.reshape(-1, 2)


def test_shut_in_by_the_margin_the_robot_leaves_along_its_trail(
    room_with_narrow_exit: OccupancyGrid,
) -> None:
    grid = room_with_narrow_exit
    robot = Pose2D(1.5, 1.525, 0.0)
    params = ExplorationParams()
    with pytest.raises(NoFrontierError, match="no reachable frontier"):
        choose_goal(grid, robot, Blacklist(), 0.0, params)
    elsewhere = np.array([[0.5, 0.5], [1.5, 1.525]])  # a trail that never left the room
    with pytest.raises(NoFrontierError, match="no reachable frontier"):
        choose_goal(grid, robot, Blacklist(), 0.0, params, trail_xy_m=elsewhere)
    came_in = np.array([[4.0, 1.525], [1.5, 1.525]])  # in through the gap
    choice = choose_goal(grid, robot, Blacklist(), 0.0, params, trail_xy_m=came_in)
    assert choice.squeeze
    gx, gy = choice.chosen.frontier.goal_xy_m
    assert gx > 3.75
    path = plan_to(choice.costmap, robot, (gx, gy))
    pts = path.points_m
    t = np.linspace(0.0, 1.0, 50)[None, :, None]
    dense = (pts[:-1, None, :] + t * (pts[1:, None, :] - pts[:-1, None, :])).reshape(-1, 2)
    in_wall = dense[(dense[:, 0] >= 3.0) & (dense[:, 0] <= 3.05)]  # the wall's column
    assert in_wall.shape[0] > 0
    assert np.all((in_wall[:, 1] >= 1.35) & (in_wall[:, 1] <= 1.70))  # through the gap


def test_with_a_frontier_in_reach_the_trail_changes_nothing() -> None:
    grid = _room_grid(open_east=True)
    robot = Pose2D(1.0, 2.0, 0.0)
    trail = np.array([[5.0, 2.0], [1.0, 2.0]])
    plain = choose_goal(grid, robot, Blacklist(), 0.0, ExplorationParams())
    along = choose_goal(grid, robot, Blacklist(), 0.0, ExplorationParams(), trail_xy_m=trail)
    assert not plain.squeeze and not along.squeeze
    assert along.chosen.frontier.goal_xy_m == plain.chosen.frontier.goal_xy_m
    assert np.array_equal(along.costmap.cost, plain.costmap.cost)


def test_deep_in_a_passage_too_narrow_for_the_margin_the_trail_leads_out() -> None:
    """A 0.35 m passage 2 m long (its middle 0.20 m from the walls, under radius + margin,
    0.23 m) between a seen room and seen space with a frontier; the robot stands in its middle,
    more than 0.5 m from any cell the margin leaves open."""
    geo = GridGeometry(0.05, 0.0, 0.0, 120, 40)
    log_odds = np.zeros(geo.shape, np.float32)
    log_odds[1:39, 1:101] = -2.0
    log_odds[[0, 39], :101] = 3.0
    log_odds[:, 0] = 3.0
    log_odds[:16, 40:81] = 3.0
    log_odds[24:, 40:81] = 3.0
    grid = OccupancyGrid(geo, log_odds)
    robot = Pose2D(3.025, 1.025, 0.0)
    with pytest.raises(NoFrontierError, match="inflated obstacle"):
        choose_goal(grid, robot, Blacklist(), 0.0, ExplorationParams())
    trail = np.array([[4.5, 1.025], [3.025, 1.025]])  # it drove in from the east
    choice = choose_goal(grid, robot, Blacklist(), 0.0, ExplorationParams(), trail_xy_m=trail)
    assert choice.squeeze and choice.chosen.frontier.goal_xy_m[0] > 4.5


def _narrow_corridor_start() -> tuple[OccupancyGrid, Pose2D]:
    """A corridor 1.05 m wide along x, as the first 8-view sweep leaves it: the robot's camera
    sees nothing nearer than 0.8 m, so the walls beside it are unmapped and the floor it has
    seen is two cones, 43° either side of the corridor's axis, meeting at the robot; the walls
    are mapped from 0.6 m along the axis on. 2 m west the corridor ends; 3 m east it goes on
    unseen."""
    geo = GridGeometry(0.05, 0.0, -1.0, 160, 61)
    log_odds = np.zeros(geo.shape, np.float32)
    robot = Pose2D(4.025, 0.525, 0.0)
    rows, cols = np.mgrid[0 : geo.height, 0 : geo.width]
    xy = geo.cell_to_world(rows, cols)
    dx, y = xy[..., 0] - robot.x_m, xy[..., 1]
    inside = (y > 0.0) & (y < 1.05)
    seen = inside & (np.abs(y - robot.y_m) <= np.tan(np.radians(43.0)) * np.abs(dx) + 0.03)
    log_odds[seen & (dx >= -2.0) & (dx <= 3.0)] = -2.0
    walls = ((y > -0.05) & (y < 0.0)) | ((y > 1.05) & (y < 1.1))
    log_odds[walls & (np.abs(dx) >= 0.6) & (dx >= -2.05) & (dx <= 3.0)] = 3.0
    log_odds[(dx >= -2.05) & (dx < -2.0) & (y > -0.05) & (y < 1.1)] = 3.0  # the west end
    return OccupancyGrid(geo, log_odds), robot


def test_started_in_a_corridor_narrower_than_the_camera_sees_the_robot_drives_out() -> None:
    grid, robot = _narrow_corridor_start()
    # The mission's margins (trees.exploration): 0.10 m on obstacles, 0.25 m on unknown.
    params = ExplorationParams(
        costmap=CostmapParams(inflation_margin_m=0.10, unknown_margin_m=0.25)
    )
    start = np.array([[robot.x_m, robot.y_m]])
    visited = ((robot.x_m, robot.y_m),)
    with pytest.raises(NoFrontierError):
        choose_goal(grid, robot, Blacklist(), 0.0, params, visited_xy_m=visited)
    choice = choose_goal(
        grid, robot, Blacklist(), 0.0, params, visited_xy_m=visited, trail_xy_m=start
    )
    assert choice.squeeze
    gx, gy = choice.chosen.frontier.goal_xy_m
    assert gx - robot.x_m > 2.0 and 0.2 < gy < 0.85  # down the corridor, not at the start
    path = plan_to(choice.costmap, robot, (gx, gy))
    assert np.allclose(path.points_m[-1], (gx, gy), atol=0.05)
    off = replace(params, costmap=replace(params.costmap, start_unseen_radius_m=0.0))
    with pytest.raises(NoFrontierError):
        choose_goal(grid, robot, Blacklist(), 0.0, off, visited_xy_m=visited, trail_xy_m=start)
