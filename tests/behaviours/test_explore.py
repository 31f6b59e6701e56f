"""Exploration leaves on a small known map: select, plan, blacklist, and the finish condition."""

from __future__ import annotations

import math

import numpy as np
import py_trees
import pytest
from fakes import FakeRobot
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.explore import BlacklistGoal, NoFrontierLeft, PlanPath, SelectFrontier
from mapping.exploration import build_costmap_of
from mapping.geometry import GridGeometry, Pose2D
from mapping.occupancy import OccupancyGrid
from perception.sensors import LaserScan


def _grid(open_east: bool) -> OccupancyGrid:
    """A 4 m × 3 m room seen from (1, 1.5); its east wall has a gap when `open_east`."""
    grid = OccupancyGrid.fixed(GridGeometry(0.05, -1.0, -1.0, 160, 100))
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    for x0 in (1.0, 2.5):
        ranges = []
        for a in angles:
            c, s = math.cos(a), math.sin(a)
            tx = (4.0 - x0) / c if c > 1e-9 else ((0.0 - x0) / c if c < -1e-9 else math.inf)
            ty = (3.0 - 1.5) / s if s > 1e-9 else ((0.0 - 1.5) / s if s < -1e-9 else math.inf)
            t = min(tx, ty)
            if open_east and t == tx and c > 0 and 1.0 < 1.5 + t * s < 2.0:
                t += 1.0
            ranges.append(t)
        scan = LaserScan(
            -math.pi, math.pi, angles[1] - angles[0], 0.05, 9.0, np.array(ranges, np.float32)
        )
        grid.update(scan, Pose2D(x0, 1.5, 0.0))
    return grid


def _board(grid: OccupancyGrid, pose: Pose2D) -> py_trees.blackboard.Client:
    bb = py_trees.blackboard.Client(name="test")
    for key in (keys.MAP_OCCUPANCY, keys.ROBOT_POSE, keys.EXPLORE_GOAL, keys.MISSION_START):
        bb.register_key(key=key, access=Access.WRITE)
    bb.set(keys.MAP_OCCUPANCY, grid)
    bb.set(keys.ROBOT_POSE, pose)
    bb.set(keys.MISSION_START, Pose2D(1.0, 1.5, 0.0))
    return bb


def test_select_plan_blacklist_and_run_out() -> None:
    robot = FakeRobot(Pose2D(1.0, 1.5, 0.0))
    bb = _board(_grid(open_east=True), robot.pose)
    select, plan, blacklist, left = SelectFrontier(), PlanPath(), BlacklistGoal(), NoFrontierLeft()
    for leaf in (select, plan, blacklist):
        leaf.setup(robot=robot.ports())
    select.tick_once()
    assert select.status == Status.SUCCESS and "goal (" in select.feedback_message
    assert bb.get(keys.EXPLORE_GOAL).frontier.goal_xy_m[0] > 4.0  # through the gap
    left.tick_once()
    assert left.status == Status.FAILURE
    plan.tick_once()
    assert plan.status == Status.SUCCESS
    path = plan.bb.get(keys.EXPLORE_PATH)
    assert path.shape[1] == 2 and np.allclose(path[0], (1.0, 1.5), atol=0.05)
    # Blacklisting every goal leaves none: the selection fails and says why.
    for _ in range(20):
        select.tick_once()
        if select.status == Status.FAILURE:
            break
        blacklist.tick_once()
        assert blacklist.feedback_message.startswith("blacklisted")
    assert select.status == Status.FAILURE and bb.get(keys.EXPLORE_GOAL) is None
    left.tick_once()
    assert left.status == Status.SUCCESS and left.feedback_message == "all_blacklisted"


def test_a_closed_room_has_no_frontier_and_an_unreachable_goal_fails_planning() -> None:
    robot = FakeRobot(Pose2D(1.0, 1.5, 0.0))
    _board(_grid(open_east=False), robot.pose)
    select = SelectFrontier()
    select.setup(robot=robot.ports())
    select.tick_once()
    assert select.status == Status.FAILURE
    home = PlanPath(to_start=True)
    home.setup(robot=robot.ports())
    home.tick_once()
    assert home.status == Status.SUCCESS  # the start is where the robot is
    bb = py_trees.blackboard.Client(name="move-start")
    bb.register_key(key=keys.MISSION_START, access=Access.WRITE)
    bb.set(keys.MISSION_START, Pose2D(8.0, 1.5, 0.0))  # outside the room: no path
    home.tick_once()
    assert home.status == Status.FAILURE and "(8.00, 1.50)" in home.feedback_message


def test_after_finding_no_frontier_the_selection_waits_before_looking_again() -> None:
    robot = FakeRobot(Pose2D(1.0, 1.5, 0.0))
    bb = _board(_grid(open_east=False), robot.pose)
    select = SelectFrontier()  # reselect_after_s 5 s
    select.setup(robot=robot.ports())
    select.tick_once()
    assert select.status == Status.FAILURE
    why = select.feedback_message
    bb.set(keys.MAP_OCCUPANCY, _grid(open_east=True))  # a gap appears in the east wall
    robot.advance(4.0)
    select.tick_once()
    assert select.status == Status.FAILURE and select.feedback_message == why
    robot.advance(1.5)
    select.tick_once()
    assert select.status == Status.SUCCESS
    assert bb.get(keys.EXPLORE_GOAL).frontier.goal_xy_m[0] > 4.0


def test_planning_reuses_the_choices_cost_map_until_the_grid_changes(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import behaviours.explore as explore

    built: list[int] = []

    def counting(grid: OccupancyGrid, params: object, trail: object = None) -> object:
        built.append(grid.revision)
        return build_costmap_of(grid, params, trail)  # type: ignore[arg-type]

    monkeypatch.setattr(explore, "build_costmap_of", counting)
    robot = FakeRobot(Pose2D(1.0, 1.5, 0.0))
    grid = _grid(open_east=True)
    bb = _board(grid, robot.pose)
    select, plan = SelectFrontier(), PlanPath()
    for leaf in (select, plan):
        leaf.setup(robot=robot.ports())
    select.tick_once()
    plan.tick_once()
    assert plan.status == Status.SUCCESS and built == []  # the choice's cost map
    before = grid.revision
    scan = LaserScan(-0.5, 0.5, 0.1, 0.05, 9.0, np.full(11, 2.0, np.float32))
    grid.update(scan, Pose2D(1.0, 1.5, 0.0))
    assert grid.revision == before + 1
    plan.tick_once()
    assert plan.status == Status.SUCCESS and built == [before + 1]  # a new one
    # Another grid object (a mapper's, made anew each tick) at the chosen one's revision.
    select.tick_once()
    other = grid.copy()
    for _ in range(grid.revision):
        other.update(scan, Pose2D(1.0, 1.5, 0.0))
    assert other.revision == grid.revision
    bb.set(keys.MAP_OCCUPANCY, other)
    plan.tick_once()
    assert plan.status == Status.SUCCESS and built == [before + 1, other.revision]


def test_shut_in_by_the_margin_the_goal_and_its_plan_follow_the_trail(
    room_with_narrow_exit: OccupancyGrid,
) -> None:
    robot = FakeRobot(Pose2D(1.5, 1.525, 0.0))
    grid = room_with_narrow_exit
    bb = _board(grid, robot.pose)
    for key in (keys.ROBOT_PATH, keys.EXPLORE_SQUEEZE):
        bb.register_key(key=key, access=Access.WRITE)
    select, plan = SelectFrontier(), PlanPath()
    for leaf in (select, plan):
        leaf.setup(robot=robot.ports())
    select.tick_once()
    assert select.status == Status.FAILURE  # no trail yet: shut in
    assert not bb.get(keys.EXPLORE_SQUEEZE)
    bb.set(keys.ROBOT_PATH, [(4.0, 1.525), (1.5, 1.525)])  # it came in through the gap
    robot.advance(6.0)
    select.tick_once()
    assert select.status == Status.SUCCESS and bb.get(keys.EXPLORE_SQUEEZE)
    assert select.feedback_message.endswith("only along the trail")
    grid.update(LaserScan(-0.1, 0.1, 0.1, 0.05, 9.0, np.full(3, 1.0, np.float32)), robot.pose)
    plan.tick_once()  # the grid has changed: a new cost map, with the trail
    assert plan.status == Status.SUCCESS
    assert plan.bb.get(keys.EXPLORE_PATH)[:, 0].max() > 3.75
    bb.set(keys.EXPLORE_SQUEEZE, False)
    plan.tick_once()
    assert plan.status == Status.FAILURE  # without it the gap is shut


def test_shut_in_at_the_end_the_robot_goes_home_along_its_trail(
    room_with_narrow_exit: OccupancyGrid,
) -> None:
    robot = FakeRobot(Pose2D(1.5, 1.525, 0.0))
    bb = _board(room_with_narrow_exit, robot.pose)
    bb.set(keys.MISSION_START, Pose2D(4.5, 1.525, 0.0))  # beyond the gap
    bb.register_key(key=keys.ROBOT_PATH, access=Access.WRITE)
    home = PlanPath(to_start=True)
    home.setup(robot=robot.ports())
    home.tick_once()
    assert home.status == Status.FAILURE  # no trail yet: shut in
    bb.set(keys.ROBOT_PATH, [(4.5, 1.525), (1.5, 1.525)])
    home.tick_once()
    assert home.status == Status.SUCCESS and home.feedback_message.endswith("along the trail")
    assert home.bb.get(keys.EXPLORE_PATH)[-1, 0] > 4.4 and home.bb.get(keys.EXPLORE_SQUEEZE)
    # with the margins enough (the robot already outside), the trail is not needed
    bb.set(keys.ROBOT_POSE, Pose2D(4.0, 1.525, 0.0))
    home.tick_once()
    assert home.status == Status.SUCCESS and not home.bb.get(keys.EXPLORE_SQUEEZE)
