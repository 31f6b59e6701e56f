"""Recovery leaves run on the backend clock; the guard reads the bumper and drive failures."""

from __future__ import annotations

import math

import py_trees
import pytest
from fakes import FakeRobot
from py_trees.common import Status

from behaviours import keys
from behaviours.recovery import NeedsRecovery, back_up, spin, wait


def _tick_until_done(leaf: py_trees.behaviour.Behaviour, robot: FakeRobot) -> int:
    for n in range(1, 1000):
        leaf.tick_once()
        if leaf.status != Status.RUNNING:
            return n
        robot.advance(0.1)
    raise AssertionError("never finished")


def test_back_up_reverses_the_asked_distance() -> None:
    robot = FakeRobot()
    leaf = back_up(0.2, 0.1)
    leaf.setup(robot=robot.ports())
    _tick_until_done(leaf, robot)
    assert leaf.status == Status.SUCCESS
    assert robot.pose.x_m == pytest.approx(-0.2, abs=0.011)


def test_back_up_stays_put_when_the_map_leaves_no_room_behind() -> None:
    import numpy as np

    from mapping.geometry import GridGeometry, Pose2D
    from mapping.occupancy import OccupancyGrid

    log_odds = np.full((80, 80), -2.0, np.float32)  # seen free
    log_odds[:, 36] = 3.0  # a wall at x = −0.175 m, behind a robot at the origin facing +x
    bb = py_trees.blackboard.Client(name="map")
    bb.register_key(key=keys.MAP_OCCUPANCY, access=py_trees.common.Access.WRITE)
    bb.set(keys.MAP_OCCUPANCY, OccupancyGrid(GridGeometry(0.05, -2.0, -2.0, 80, 80), log_odds))
    robot = FakeRobot(Pose2D(0.0, 0.0, 0.0))
    leaf = back_up(0.2, 0.1)
    leaf.setup(robot=robot.ports())
    assert _tick_until_done(leaf, robot) == 1
    assert leaf.status == Status.SUCCESS and robot.pose == Pose2D(0.0, 0.0, 0.0)
    assert leaf.feedback_message == "no room behind: not backing up"
    robot.pose = Pose2D(0.0, 0.0, math.pi)  # facing the wall: room behind now
    leaf = back_up(0.2, 0.1)
    leaf.setup(robot=robot.ports())
    _tick_until_done(leaf, robot)
    assert robot.pose.x_m == pytest.approx(0.2, abs=0.02)
    log_odds[:, 44:] = 0.0  # now unseen behind: no backing into it either
    bb.set(keys.MAP_OCCUPANCY, OccupancyGrid(GridGeometry(0.05, -2.0, -2.0, 80, 80), log_odds))
    leaf = back_up(0.2, 0.1)
    leaf.setup(robot=robot.ports())
    assert _tick_until_done(leaf, robot) == 1 and robot.pose.x_m == pytest.approx(0.2, abs=0.02)


def test_spin_turns_and_wait_waits_on_simulated_time() -> None:
    robot = FakeRobot()
    leaf = spin(math.pi / 2, 0.8)
    leaf.setup(robot=robot.ports())
    _tick_until_done(leaf, robot)
    assert robot.pose.yaw_rad == pytest.approx(math.pi / 2, abs=0.09)
    start = robot.time_s
    pause = wait(1.5)
    pause.setup(robot=robot.ports())
    _tick_until_done(pause, robot)
    assert robot.time_s - start == pytest.approx(1.5, abs=0.11)
    assert robot.pose.yaw_rad == pytest.approx(math.pi / 2, abs=0.09)


def test_guard_reports_bumps_and_stuck_drives() -> None:
    robot = FakeRobot()
    guard = NeedsRecovery()
    guard.setup(robot=robot.ports())
    guard.tick_once()
    assert guard.status == Status.FAILURE and guard.feedback_message == "clear"
    robot.bumped = True
    guard.tick_once()
    assert guard.status == Status.SUCCESS and guard.feedback_message == "bumped"
    robot.bumped = False
    writer = py_trees.blackboard.Client(name="w")
    writer.register_key(key=keys.EXPLORE_FAILURE, access=py_trees.common.Access.WRITE)
    writer.set(keys.EXPLORE_FAILURE, "stuck")
    guard.tick_once()
    assert guard.status == Status.SUCCESS and guard.feedback_message == "stuck"


def test_a_robot_behaviour_ticked_without_setup_names_itself() -> None:
    with pytest.raises(RuntimeError, match="'Wait' was ticked before setup"):
        wait(1.0).tick_once()
    with pytest.raises(TypeError, match=r"Wait: setup\(\) needs robot=\.\.\., got .not a robot."):
        wait(1.0).setup(robot="not a robot")


def test_a_bump_marks_an_arc_ahead_of_the_robot_and_being_stuck_marks_nothing() -> None:
    import numpy as np

    from behaviours.recovery import MarkContact
    from mapping.geometry import GridGeometry, Pose2D
    from mapping.occupancy import OccupancyGrid

    grid = OccupancyGrid(
        GridGeometry(0.05, -2.0, -2.0, 80, 80), np.full((80, 80), -2.0, np.float32)
    )
    bb = py_trees.blackboard.Client(name="map")
    for key in (keys.MAP_OCCUPANCY, keys.ROBOT_BUMPED):
        bb.register_key(key=key, access=py_trees.common.Access.WRITE)
    bb.set(keys.MAP_OCCUPANCY, grid)
    bb.set(keys.ROBOT_BUMPED, False)
    robot = FakeRobot(Pose2D(0.5, 0.0, math.pi / 2))  # facing +y
    leaf = MarkContact()
    leaf.setup(robot=robot.ports())
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS and leaf.feedback_message == "no contact to mark"
    assert grid.contacts.shape == (0, 2)
    bb.set(keys.ROBOT_BUMPED, True)
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS
    points = grid.contacts
    assert points.shape == (9, 2)
    reach = np.hypot(points[:, 0] - 0.5, points[:, 1])
    assert np.allclose(reach, 0.19 + 0.025)
    bearing = np.arctan2(points[:, 1], points[:, 0] - 0.5) - math.pi / 2
    assert np.isclose(bearing.min(), -math.pi / 3) and np.isclose(bearing.max(), math.pi / 3)
    cells = grid.geometry.world_to_cell(points[:, 0], points[:, 1])
    assert grid.occupied_mask()[cells[:, 0], cells[:, 1]].all()
    behind = grid.geometry.world_to_cell(0.5, -0.215)
    assert grid.free_mask()[behind[0], behind[1]]


def test_back_up_retraces_the_unseen_floor_it_drove_over() -> None:
    import numpy as np

    from mapping.geometry import GridGeometry, Pose2D
    from mapping.occupancy import OccupancyGrid

    log_odds = np.full((80, 80), -2.0, np.float32)  # seen free ...
    log_odds[:, :40] = 0.0  # ... but unseen behind a robot at the origin facing +x
    bb = py_trees.blackboard.Client(name="map")
    for key in (keys.MAP_OCCUPANCY, keys.ROBOT_PATH):
        bb.register_key(key=key, access=py_trees.common.Access.WRITE)
    bb.set(keys.MAP_OCCUPANCY, OccupancyGrid(GridGeometry(0.05, -2.0, -2.0, 80, 80), log_odds))
    bb.set(keys.ROBOT_PATH, [(-1.0, 0.5), (-1.0, 0.0)])  # a trail that never came near
    robot = FakeRobot(Pose2D(0.0, 0.0, 0.0))
    leaf = back_up(0.2, 0.1)
    leaf.setup(robot=robot.ports())
    assert _tick_until_done(leaf, robot) == 1 and robot.pose.x_m == 0.0  # no room
    bb.set(keys.ROBOT_PATH, [(-0.5, 0.0), (-0.25, 0.0), (0.0, 0.0)])  # it came from behind
    leaf = back_up(0.2, 0.1)
    leaf.setup(robot=robot.ports())
    _tick_until_done(leaf, robot)
    assert robot.pose.x_m == pytest.approx(-0.2, abs=0.011)


def test_recovery_after_recovery_in_one_place_ends_the_mission_as_wedged() -> None:
    from behaviours.errors import WedgedError
    from mapping.geometry import Pose2D

    robot = FakeRobot(Pose2D(2.0, 1.0, 0.0))
    robot.bumped = True
    guard = NeedsRecovery(max_in_place=3, in_place_m=0.1)
    guard.setup(robot=robot.ports())

    def recoveries(n: int) -> None:
        for _ in range(n):
            guard.tick_once()
            assert guard.status == Status.SUCCESS
            robot.pose = Pose2D(robot.pose.x_m + 0.05, 1.0, 0.0)  # backed up a little

    recoveries(3)
    robot.pose = Pose2D(3.0, 1.0, 0.0)  # bumped elsewhere: the count starts again
    recoveries(3)
    robot.bumped = False
    robot.pose = Pose2D(3.5, 1.0, 0.0)  # free, it drove away between two recoveries ...
    guard.tick_once()
    assert guard.status == Status.FAILURE
    robot.pose, robot.bumped = Pose2D(3.15, 1.0, 0.0), True  # ... and came back: anew
    recoveries(3)
    with pytest.raises(WedgedError, match=r"wedged at \(3\.30, 1\.00\): 3 recoveries"):
        guard.tick_once()
