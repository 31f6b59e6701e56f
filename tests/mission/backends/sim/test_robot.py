"""Kinematic differential drive: limits, collisions and the bumper, odometry, time."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from worlds3d import box_world

from mapping.geometry import Pose2D
from mission.backends.sim.errors import PositionError, SimError
from mission.backends.sim.robot import DiffDriveRobot, DriveLimits, OdometryNoise
from mission.backends.sim.world import (
    ROBOT_GROUND_CLEARANCE_M,
    ROBOT_RADIUS_M,
    Primitive,
    World,
)


def _robot(world: World, start: Pose2D, **kwargs: object) -> DiffDriveRobot:
    return DiffDriveRobot(world.obstacles, world.geometry, start, **kwargs)  # type: ignore[arg-type]


def test_a_collision_stops_the_robot_and_sets_the_bumper() -> None:
    world = box_world()  # wall face at x = 6
    robot = _robot(world, Pose2D(4.0, 2.0, 0.0))
    robot.command(0.5, 0.0)
    for _ in range(100):
        robot.step(0.1)
    assert robot.bumped and robot.collision_count == 1
    assert robot.velocity == (0.0, 0.0)
    x = robot.pose.x_m
    # The disc stops within half a cell of touching the wall cells' centres (x = 6.025).
    assert 6.025 - ROBOT_RADIUS_M - 0.1 < x < 6.025 - ROBOT_RADIUS_M + 0.025
    world.check_position(x, 2.0)
    robot.command(0.5, 0.0)  # pushing on creeps at most to the wall and counts no new press
    robot.step(1.0)
    assert x <= robot.pose.x_m < 6.025 - ROBOT_RADIUS_M + 0.025
    assert robot.bumped and robot.collision_count == 1
    robot.command(-0.2, 0.0)  # backing off frees the bumper
    robot.step(1.0)
    assert not robot.bumped and robot.pose.x_m < x


def test_a_spin_frees_the_bumper_and_a_wait_does_not() -> None:
    """Pressed means the last motion was stopped: standing still keeps the press, a turn in
    place (which a disc can always make) ends it, and pushing again is a new press."""
    robot = _robot(box_world(), Pose2D(5.0, 2.0, math.pi))  # backs into the wall at x = 6
    robot.command(-0.3, 0.0)
    for _ in range(50):
        robot.step(0.1)
    assert robot.bumped and robot.collision_count == 1
    robot.command(0.0, 0.0)
    robot.step(1.0)
    assert robot.bumped  # waiting says nothing new
    robot.command(0.0, 1.0)
    robot.step(0.5)
    assert not robot.bumped and robot.collision_count == 1
    robot.command(0.0, 0.0)
    robot.step(2.0)  # come to rest: the turn leaves the robot facing about 2.6 rad
    heading = robot.pose.yaw_rad
    robot.command(-0.3, 0.0)  # backing again, still towards the wall (cos 2.6 < 0)
    for _ in range(50):
        robot.step(0.1)
    assert math.cos(heading) < 0 and robot.bumped and robot.collision_count == 2


def test_furniture_stops_the_robot() -> None:
    crate = Primitive("box", (4.0, 2.0, 0.3), (0.3, 0.3, 0.3), 0.0, "wood_dark", "crate")
    robot = _robot(box_world(furniture=(crate,)), Pose2D(1.0, 2.0, 0.0))
    robot.command(0.5, 0.0)
    for _ in range(100):
        robot.step(0.1)
    assert robot.bumped
    assert 3.7 - ROBOT_RADIUS_M - 0.1 < robot.pose.x_m < 3.7 - ROBOT_RADIUS_M + 0.05


def test_the_robot_drives_over_a_floor_drain_but_not_a_stall_foot() -> None:
    # A 4 mm floor drain is under the base's ground clearance; a 2 cm foot is not.
    drain = Primitive("box", (2.5, 2.0, 0.002), (0.08, 0.08, 0.002), 0.0, "metal_dark", "drain")
    foot = Primitive("box", (4.0, 2.0, 0.01), (0.05, 0.05, 0.01), 0.0, "metal", "toilet_stall")
    world = box_world(furniture=(drain, foot))
    assert drain.top_m < ROBOT_GROUND_CLEARANCE_M < foot.top_m
    robot = _robot(world, Pose2D(1.0, 2.0, 0.0))
    robot.command(0.5, 0.0)
    for _ in range(100):
        robot.step(0.1)
    assert robot.bumped and robot.collision_count == 1
    assert 2.6 < robot.pose.x_m < 3.95 - ROBOT_RADIUS_M + 0.05  # past the drain, at the foot
    row, col = (int(v) for v in world.geometry.world_to_cell(2.5, 2.0))
    assert world.reachable_free[row, col]


def test_acceleration_and_velocity_limits() -> None:
    limits = DriveLimits(
        max_linear_mps=0.4,
        max_angular_radps=1.0,
        max_linear_accel_mps2=1.0,
        max_angular_accel_radps2=2.0,
    )
    robot = _robot(box_world(), Pose2D(1.0, 2.0, 0.0), limits=limits)
    robot.command(2.0, 5.0)
    robot.step(0.1)
    v, w = robot.velocity
    assert v == pytest.approx(0.1) and w == pytest.approx(0.2)
    robot.step(2.0)
    assert robot.velocity == pytest.approx((0.4, 1.0))


def test_turning_on_the_spot_moves_nothing_but_the_heading() -> None:
    robot = _robot(
        box_world(), Pose2D(3.0, 2.0, 0.0), limits=DriveLimits(max_angular_accel_radps2=1e9)
    )
    robot.command(0.0, 1.0)
    robot.step(math.pi / 2)
    assert robot.pose.x_m == 3.0 and robot.pose.y_m == 2.0
    assert robot.pose.yaw_rad == pytest.approx(math.pi / 2)
    assert robot.path_length_m == 0.0 and robot.time_s == pytest.approx(math.pi / 2)


def test_an_arc_matches_the_closed_form() -> None:
    robot = _robot(
        box_world(),
        Pose2D(3.0, 1.0, 0.0),
        limits=DriveLimits(max_linear_accel_mps2=1e9, max_angular_accel_radps2=1e9),
    )
    robot.command(0.5, 0.5)  # radius 1 m
    robot.step(2.0 * math.pi)  # half a circle
    assert robot.pose.x_m == pytest.approx(3.0, abs=1e-6)
    assert robot.pose.y_m == pytest.approx(3.0, abs=1e-6)
    assert robot.path_length_m == pytest.approx(math.pi)


def test_odometry_is_exact_without_noise_and_drifts_reproducibly_with_it() -> None:
    world = box_world()
    start = Pose2D(1.0, 1.0, 0.3)
    exact = _robot(world, start)
    noisy = [
        _robot(world, start, odometry_noise=OdometryNoise(), rng=np.random.default_rng(5))
        for _ in range(2)
    ]
    for robot in (exact, *noisy):
        robot.command(0.3, 0.2)
        for _ in range(50):
            robot.step(0.1)
    assert exact.odometry().pose_odom == exact.pose
    assert noisy[0].pose == exact.pose  # noise touches the estimate only
    assert noisy[0].odometry().pose_odom != exact.pose
    assert noisy[0].odometry().pose_odom == noisy[1].odometry().pose_odom
    assert noisy[0].odometry().pose_odom.distance_to(exact.pose) < 0.2
    assert exact.odometry().stamp_s == pytest.approx(5.0)


def test_bad_inputs_are_named() -> None:
    world = box_world()
    with pytest.raises(PositionError, match=r"\(0.05, 2.00\)"):
        _robot(world, Pose2D(0.05, 2.0, 0.0))
    robot = _robot(world, Pose2D(1.0, 1.0, 0.0))
    with pytest.raises(SimError, match="nan"):
        robot.command(float("nan"), 0.0)
    with pytest.raises(SimError, match="-1"):
        robot.step(-1.0)
    with pytest.raises(SimError, match="Generator"):
        _robot(world, Pose2D(1.0, 1.0, 0.0), odometry_noise=OdometryNoise())


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.5, 0.5), st.floats(-1.5, 1.5)), min_size=1, max_size=8))
def test_no_command_sequence_ends_inside_an_obstacle(commands: list[tuple[float, float]]) -> None:
    world = box_world(inner_x_m=3.0, inner_y_m=2.0)
    robot = _robot(world, Pose2D(1.5, 1.0, 0.0))
    for v, w in commands:
        robot.command(v, w)
        robot.step(1.5)
        world.check_position(robot.pose.x_m, robot.pose.y_m)  # raises when blocked
