"""One exploration decision: from the occupancy grid and the robot's pose to the next goal
and the path there (cost map → one wavefront → frontiers → scores → the route term of the
utility → blacklist/hysteresis → A*).

Pure: the SelectFrontier and PlanPath behaviours call these and only move data around.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mapping.astar import PlannedPath, cost_to_go, plan_path
from mapping.costmap import CostMap, CostmapParams, build_costmap, start_zone, trail_mask
from mapping.errors import NoFrontierError, NoPathError
from mapping.frontier_route import with_routes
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
    """The chosen frontier, every candidate (best first) and the cost map it was chosen on.
    `squeeze`: no frontier was reachable on the inflated cost map, this one is along the
    robot's trail with the margins waived there (see `choose_goal`)."""

    chosen: ScoredFrontier
    candidates: list[ScoredFrontier]
    costmap: CostMap
    squeeze: bool = False


def build_costmap_of(
    grid: OccupancyGrid, params: ExplorationParams, trail_xy_m: np.ndarray | None = None
) -> CostMap:
    """The inflated cost map of the grid's current belief, with the margins waived along
    `trail_xy_m` ((N, 2) [m], the positions the robot drove through) when given, and on the
    unseen cells around the start while the robot has not left it (costmap.start_zone).
    What the grid's vouched layer holds occupied is an obstacle too (a seat seen from afar,
    then looked over from too near), and its unvouched free cells cost more
    (OccupancyGrid.unvouched_mask)."""
    trail = None
    if trail_xy_m is not None:
        trail = trail_mask(trail_xy_m, grid.geometry)
        trail |= start_zone(trail_xy_m, grid.geometry, params.costmap)
    occupied = grid.occupied_mask() | grid.vouched_occupied_mask()
    return build_costmap(
        occupied,
        grid.unknown_mask() & ~occupied,
        grid.geometry,
        params.costmap,
        trail,
        grid.unvouched_mask(),
    )


def choose_goal(
    grid: OccupancyGrid,
    robot: Pose2D,
    blacklist: Blacklist,
    now_s: float,
    params: ExplorationParams,
    current_goal_xy_m: tuple[float, float] | None = None,
    visited_xy_m: tuple[tuple[float, float], ...] = (),
    trail_xy_m: np.ndarray | None = None,
) -> GoalChoice:
    """The next frontier to explore, away from the places already observed (`visited_xy_m`).

    When no frontier is reachable on the inflated cost map and the robot's trail
    (`trail_xy_m`, (N, 2) [m]) is given, the frontiers are scored again on the cost map with
    the margins waived along the trail: a gap the robot came in through can look narrower
    from inside, and would shut it in. So they are, too, when the robot has not left its
    start and every reachable frontier lies at a place already observed: it may stand in a
    corridor too narrow for its camera to see the walls beside it (costmap.start_zone). Such
    a choice has `squeeze` set. The utility strategy's scores then take the route term
    (mapping.frontier_route) among the unvisited frontiers.
    Raises NoFrontierError when none is reachable or all reachable ones are blacklisted or
    visited (the message says which)."""
    masks = _Masks(
        free=grid.free_mask(),
        unknown=open_unknown(
            grid.unknown_mask(), grid.geometry.resolution_m, params.frontiers.min_unknown_area_m2
        ),
        occupied=grid.occupied_mask(),
    )
    costmap = build_costmap_of(grid, params)
    scored, why = _score_from(grid, robot, costmap, params, masks)
    fresh = _unvisited(scored, visited_xy_m, params.visited_radius_m)
    squeeze = False
    if trail_xy_m is not None and (
        not scored or (not fresh and _at_start(grid, trail_xy_m, params))
    ):
        costmap = build_costmap_of(grid, params, trail_xy_m)
        scored, why = _score_from(grid, robot, costmap, params, masks)
        fresh = _unvisited(scored, visited_xy_m, params.visited_radius_m)
        squeeze = True
    if not scored:
        raise NoFrontierError("no reachable frontier left to explore" + why)
    if not fresh:
        raise NoFrontierError(
            f"no frontier left to explore ({len(scored)} scored, all at places already observed)"
        )
    if params.strategy == "utility":
        fresh = with_routes(fresh, costmap, blacklist, now_s, params.frontiers)
    chosen = select_goal(fresh, blacklist, now_s, current_goal_xy_m, params.hysteresis)
    return GoalChoice(chosen, fresh, costmap, squeeze)


def _at_start(grid: OccupancyGrid, trail_xy_m: np.ndarray, params: ExplorationParams) -> bool:
    """Whether the robot has not left its start and has unseen cells around it there."""
    zone = start_zone(trail_xy_m, grid.geometry, params.costmap)
    return bool((zone & grid.unknown_mask()).any())


def _unvisited(
    scored: list[ScoredFrontier], visited_xy_m: tuple[tuple[float, float], ...], radius_m: float
) -> list[ScoredFrontier]:
    """The scored frontiers whose goal lies farther than radius_m [m] from every visited place."""
    return [
        s
        for s in scored
        if all(
            math.hypot(s.frontier.goal_xy_m[0] - x, s.frontier.goal_xy_m[1] - y) > radius_m
            for x, y in visited_xy_m
        )
    ]


@dataclass(frozen=True, eq=False)
class _Masks:
    """(H, W) bool masks of one grid: free, open unknown (no pockets), occupied."""

    free: np.ndarray
    unknown: np.ndarray
    occupied: np.ndarray


def _score_from(
    grid: OccupancyGrid,
    robot: Pose2D,
    costmap: CostMap,
    params: ExplorationParams,
    masks: _Masks,
) -> tuple[list[ScoredFrontier], str]:
    """The frontiers reachable from the robot on `costmap`, scored, best first; none, with
    the reason as a suffix for the message, when the robot has no way out of an obstacle's
    inflation."""
    robot_xy = (robot.x_m, robot.y_m)
    try:
        wave = cost_to_go(costmap, robot_xy)
    except NoPathError as err:
        return [], f" ({err})"
    frontiers = find_frontiers(
        masks.free, masks.unknown, costmap, np.isfinite(wave), params.frontiers
    )
    scored = score_frontiers(
        frontiers,
        params.strategy,
        robot_xy,
        wave,
        masks.unknown,
        masks.occupied,
        grid.geometry,
        params.frontiers,
    )
    return scored, ""


def plan_to(costmap: CostMap, robot: Pose2D, goal_xy_m: tuple[float, float]) -> PlannedPath:
    """A* from the robot to a goal on a cost map (NoPathError naming both when none)."""
    return plan_path(costmap, (robot.x_m, robot.y_m), goal_xy_m)
