"""One exploration decision: from the occupancy grid and the robot's pose to the next goal
and the path there (cost map → one wavefront → frontiers → scores → blacklist/hysteresis → A*).

Pure: the SelectFrontier and PlanPath behaviours call these and only move data around.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mapping.astar import PlannedPath, cost_to_go, plan_path
from mapping.costmap import CostMap, CostmapParams, build_costmap
from mapping.errors import NoFrontierError
from mapping.frontiers import (
    Blacklist,
    FrontierParams,
    Hysteresis,
    ScoredFrontier,
    find_frontiers,
    open_unknown,
    score_frontiers,
    select_goal,
)
from mapping.geometry import Pose2D
from mapping.occupancy import OccupancyGrid


@dataclass(frozen=True)
class ExplorationParams:
    """Everything the exploration decision depends on, with the strategy by name.

    visited_radius_m [m]: a frontier goal this close to a place already observed is not
    chosen again — the 360° sweep there has seen all it can, and going back would repeat it.
    """

    strategy: str = "utility"
    visited_radius_m: float = 0.75
    costmap: CostmapParams = field(default_factory=CostmapParams)
    frontiers: FrontierParams = field(default_factory=FrontierParams)
    hysteresis: Hysteresis = field(default_factory=Hysteresis)


@dataclass(frozen=True, eq=False)
class GoalChoice:
    """The chosen frontier, every candidate (best first) and the cost map it was chosen on."""

    chosen: ScoredFrontier
    candidates: list[ScoredFrontier]
    costmap: CostMap


def build_costmap_of(grid: OccupancyGrid, params: ExplorationParams) -> CostMap:
    """The inflated cost map of the grid's current belief."""
    return build_costmap(grid.occupied_mask(), grid.unknown_mask(), grid.geometry, params.costmap)


def choose_goal(
    grid: OccupancyGrid,
    robot: Pose2D,
    blacklist: Blacklist,
    now_s: float,
    params: ExplorationParams,
    current_goal_xy_m: tuple[float, float] | None = None,
    visited_xy_m: tuple[tuple[float, float], ...] = (),
) -> GoalChoice:
    """The next frontier to explore, away from the places already observed (`visited_xy_m`).
    Raises NoFrontierError when none is reachable or all reachable ones are blacklisted or
    visited (the message says which)."""
    costmap = build_costmap_of(grid, params)
    robot_xy = (robot.x_m, robot.y_m)
    wave = cost_to_go(costmap, robot_xy)
    free = grid.free_mask()
    unknown = open_unknown(
        grid.unknown_mask(), grid.geometry.resolution_m, params.frontiers.min_unknown_area_m2
    )
    frontiers = find_frontiers(free, unknown, costmap, np.isfinite(wave), params.frontiers)
    scored = score_frontiers(
        frontiers,
        params.strategy,
        robot_xy,
        wave,
        unknown,
        grid.occupied_mask(),
        grid.geometry,
        params.frontiers,
    )
    if not scored:
        raise NoFrontierError("no reachable frontier left to explore")
    fresh = [
        s
        for s in scored
        if all(
            math.hypot(s.frontier.goal_xy_m[0] - x, s.frontier.goal_xy_m[1] - y)
            > params.visited_radius_m
            for x, y in visited_xy_m
        )
    ]
    if not fresh:
        raise NoFrontierError(
            f"no frontier left to explore ({len(scored)} scored, all at places already observed)"
        )
    chosen = select_goal(fresh, blacklist, now_s, current_goal_xy_m, params.hysteresis)
    return GoalChoice(chosen, fresh, costmap)


def plan_to(costmap: CostMap, robot: Pose2D, goal_xy_m: tuple[float, float]) -> PlannedPath:
    """A* from the robot to a goal on a cost map (NoPathError naming both when none)."""
    return plan_path(costmap, (robot.x_m, robot.y_m), goal_xy_m)
