"""One exploration decision on a grid built from scans of a known room."""

from __future__ import annotations

import math

import numpy as np
import pytest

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
