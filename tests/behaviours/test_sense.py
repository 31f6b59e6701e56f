"""Sensing leaves: the pose and path, and depth → virtual scan → occupancy on every tick."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import py_trees
from fakes import FakeRobot
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.sense import IntegrateDepth, UpdatePose
from mapping.geometry import GridGeometry, Pose2D
from mapping.occupancy import OccupancyGrid
from perception.sensors import CameraIntrinsics, CameraMount, DepthFrame, LaserScan


class WallCamera(FakeRobot):
    """A level camera 0.5 m up in front of a wall 2 m ahead (depth along the optical axis)."""

    exact_below_m = math.inf

    def capture_depth(self) -> DepthFrame:
        intr = CameraIntrinsics.from_fov(64, 48, 58.0)
        depth = np.full((48, 64), 2.0, np.float32)
        return DepthFrame(depth, intr, CameraMount(), 0.0, self.exact_below_m)


def test_pose_sets_start_and_path() -> None:
    robot = FakeRobot(Pose2D(1.0, 2.0, 0.3))
    leaf = UpdatePose()
    leaf.setup(robot=robot.ports())
    leaf.tick_once()
    robot.pose = Pose2D(1.5, 2.0, 0.3)
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS
    assert leaf.bb.get(keys.MISSION_START) == Pose2D(1.0, 2.0, 0.3)
    assert leaf.bb.get(keys.ROBOT_PATH) == [(1.0, 2.0), (1.5, 2.0)]


def test_depth_of_a_wall_marks_the_wall_and_clears_before_it_vouching_only_from_afar() -> None:
    robot = WallCamera()
    writer = py_trees.blackboard.Client(name="w")
    writer.register_key(key=keys.ROBOT_POSE, access=Access.WRITE)
    writer.set(keys.ROBOT_POSE, Pose2D(0.0, 0.0, 0.0))
    leaf = IntegrateDepth()
    leaf.setup(robot=robot.ports())
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS
    grid = leaf.bb.get(keys.MAP_OCCUPANCY)
    g = grid.geometry
    wall = g.world_to_cell(2.02, 0.0)
    before = g.world_to_cell(1.0, 0.0)
    assert grid.occupied_mask()[wall[0], wall[1]]
    assert grid.free_mask()[before[0], before[1]]
    assert "beams integrated" in leaf.feedback_message
    # The camera, 0.5 m up, looks over anything lower than 9 cm 1 m ahead (its bottom row
    # meets the band's 3 cm only 1.15 m ahead): free there, but not vouched for; 1.5 m ahead
    # it is both.
    assert grid.unvouched_mask()[before[0], before[1]]
    farther = g.world_to_cell(1.5, 0.0)
    assert grid.free_mask()[farther[0], farther[1]]
    assert not grid.unvouched_mask()[farther[0], farther[1]]
    assert grid.vouched_occupied_mask()[wall[0], wall[1]]


def test_depth_frames_not_exact_up_to_the_band_top_fail_with_the_heights() -> None:
    robot = WallCamera()
    robot.exact_below_m = 0.4
    writer = py_trees.blackboard.Client(name="w")
    writer.register_key(key=keys.ROBOT_POSE, access=Access.WRITE)
    writer.set(keys.ROBOT_POSE, Pose2D(0.0, 0.0, 0.0))
    leaf = IntegrateDepth(band_m=(0.08, 0.55))
    leaf.setup(robot=robot.ports())
    leaf.tick_once()
    assert leaf.status == Status.FAILURE
    assert "0.4 m" in leaf.feedback_message and "0.55 m" in leaf.feedback_message


class LaserRobot(FakeRobot):
    """A robot with a planar laser: one beam ahead hitting at 1 m, one to the left with no
    return; its camera must not be used."""

    def capture_depth(self) -> DepthFrame:
        raise AssertionError("the camera is not used when a laser is given")

    def scan(self) -> LaserScan:
        ranges = np.array([1.0, np.inf], np.float32)
        return LaserScan(0.0, math.pi / 2, math.pi / 2, 0.1, 3.0, ranges)


class MapperRobot(FakeRobot):
    """A robot whose SLAM node publishes the map."""

    grid = OccupancyGrid(GridGeometry(0.05, 0.0, 0.0, 10, 10), np.full((10, 10), 3.0, np.float32))

    def capture_depth(self) -> DepthFrame:
        raise AssertionError("the camera is not used when a mapper is given")

    def occupancy(self) -> OccupancyGrid:
        return self.grid


def test_a_laser_port_replaces_the_virtual_scan_and_a_mapper_the_grid() -> None:
    writer = py_trees.blackboard.Client(name="w")
    writer.register_key(key=keys.ROBOT_POSE, access=Access.WRITE)
    writer.set(keys.ROBOT_POSE, Pose2D(0.0, 0.0, 0.0))
    robot = LaserRobot()
    leaf = IntegrateDepth()
    leaf.setup(robot=replace(robot.ports(), laser=robot))
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS
    grid = leaf.bb.get(keys.MAP_OCCUPANCY)
    g = grid.geometry
    hit, before, left = (
        g.world_to_cell(1.02, 0.0),
        g.world_to_cell(0.5, 0.0),
        g.world_to_cell(0.0, 2.5),
    )
    assert grid.occupied_mask()[hit[0], hit[1]] and grid.free_mask()[before[0], before[1]]
    assert grid.free_mask()[left[0], left[1]]  # the no-return beam cleared to range_max
    assert grid.vouched_log_odds is None  # a planar laser vouches for all its plane holds
    mapper = MapperRobot()
    leaf = IntegrateDepth(name="with mapper")
    leaf.setup(robot=replace(mapper.ports(), map=mapper))
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS
    assert leaf.bb.get(keys.MAP_OCCUPANCY) is MapperRobot.grid


def test_the_bumpers_contacts_outlive_the_mappers_new_grids() -> None:
    writer = py_trees.blackboard.Client(name="w")
    writer.register_key(key=keys.MAP_OCCUPANCY, access=Access.WRITE)
    felt = OccupancyGrid.growing(0.05)
    felt.mark_contacts(np.array([[0.22, 0.22], [9.0, 9.0]]))  # the second lies off the map
    writer.set(keys.MAP_OCCUPANCY, felt)
    mapper = MapperRobot()
    mapper.grid = OccupancyGrid(
        GridGeometry(0.05, 0.0, 0.0, 10, 10), np.full((10, 10), -2.0, np.float32)
    )
    leaf = IntegrateDepth(name="with mapper and contacts")
    leaf.setup(robot=replace(mapper.ports(), map=mapper))
    leaf.tick_once()
    grid = leaf.bb.get(keys.MAP_OCCUPANCY)
    assert grid.contacts.tolist() == [[0.22, 0.22]]
    assert grid.occupied_mask().sum() == 1 and grid.occupied_mask()[4, 4]
