"""One exploration decision: from the occupancy grid and the robot's pose to the next goal
and the path there (cost map → one wavefront → frontiers → scores → blacklist/hysteresis → A*).

Pure: the SelectFrontier and PlanPath behaviours call these and only move data around.
"""

from __future__ import annotations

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
    score_frontiers,
    select_goal,
)
from mapping.geometry import Pose2D
from mapping.occupancy import OccupancyGrid


@dataclass(frozen=True)
class ExplorationParams:
    """Everything the exploration decision depends on, with the strategy by name."""

    strategy: str = "utility"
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
) -> GoalChoice:
    """The next frontier to explore. Raises NoFrontierError when none is reachable or all
    reachable ones are blacklisted (the message says which)."""
    costmap = build_costmap_of(grid, params)
    robot_xy = (robot.x_m, robot.y_m)
    wave = cost_to_go(costmap, robot_xy)
    free, unknown = grid.free_mask(), grid.unknown_mask()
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
    chosen = select_goal(scored, blacklist, now_s, current_goal_xy_m, params.hysteresis)
    return GoalChoice(chosen, scored, costmap)


def plan_to(costmap: CostMap, robot: Pose2D, goal_xy_m: tuple[float, float]) -> PlannedPath:
    """A* from the robot to a goal on a cost map (NoPathError naming both when none)."""
    return plan_path(costmap, (robot.x_m, robot.y_m), goal_xy_m)
