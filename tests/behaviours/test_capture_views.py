"""CaptureViews: 8 frames at 8 yaws, timeout when blocked, stop on pre-emption."""

from __future__ import annotations

import math

from fakes import FakeRobot
from py_trees.common import Status

from behaviours import keys
from behaviours.capture import CaptureViews
from mapping.geometry import Pose2D, wrap_angle


def _run(leaf: CaptureViews, robot: FakeRobot, ticks: int) -> tuple[list[Status], list[float]]:
    statuses, yaws_at_capture = [], []
    for _ in range(ticks):
        before = robot.frames_taken
        leaf.tick_once()
        if robot.frames_taken > before:
            yaws_at_capture.append(robot.pose.yaw_rad)
        statuses.append(leaf.status)
        if leaf.status != Status.RUNNING:
            break
        robot.advance(0.05)
    return statuses, yaws_at_capture


def test_captures_eight_views_45_degrees_apart() -> None:
    robot = FakeRobot(Pose2D(1.0, 2.0, 0.4))
    leaf = CaptureViews()
    leaf.setup(robot=robot.ports())
    statuses, yaws = _run(leaf, robot, 2000)
    assert statuses[0] == Status.RUNNING and statuses[-1] == Status.SUCCESS
    assert len(leaf.bb.get(keys.PLACE_VIEWS)) == 8 and robot.frames_taken == 8
    for i, yaw in enumerate(yaws):
        assert abs(wrap_angle(yaw - (0.4 + i * math.pi / 4))) <= math.radians(1.5)
    assert (robot.pose.x_m, robot.pose.y_m) == (1.0, 2.0)  # turned on the spot
    assert leaf.feedback_message == "captured 8 views"


def test_a_blocked_turn_times_out() -> None:
    robot = FakeRobot()
    robot.blocked = True
    leaf = CaptureViews(turn_timeout_s=2.0)
    leaf.setup(robot=robot.ports())
    statuses, _ = _run(leaf, robot, 1000)
    assert statuses[-1] == Status.FAILURE and "timed out" in leaf.feedback_message
    assert robot.frames_taken == 1  # the first view needs no turn


def test_pre_emption_stops_turning() -> None:
    robot = FakeRobot()
    leaf = CaptureViews()
    leaf.setup(robot=robot.ports())
    for _ in range(10):
        leaf.tick_once()
        robot.advance(0.05)
    leaf.stop(Status.INVALID)
    assert robot.command == (0.0, 0.0)
