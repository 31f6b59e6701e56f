"""`SimBackend`: every robot port on one simulated robot, driven by simulated time."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from worlds3d import box_world

from behaviours.ports import Base, Camera, Clock, PoseSource
from mapping.geometry import Pose2D
from mission.backends.sim.backend import SimBackend
from mission.backends.sim.errors import PositionError
from mission.backends.sim.world import ROBOT_RADIUS_M


@pytest.fixture(scope="module")
def backend() -> Iterator[SimBackend]:
    sim = SimBackend(box_world(start=Pose2D(3.0, 2.0, 0.0)))
    yield sim
    sim.close()


def test_it_implements_every_port(backend: SimBackend) -> None:
    for port in (Camera, Base, PoseSource, Clock):
        assert isinstance(backend, port)


def test_time_only_advances_with_step_and_drives_the_base(backend: SimBackend) -> None:
    backend.teleport(Pose2D(1.0, 2.0, 0.0))
    t0 = backend.now_s()
    backend.command_velocity(0.3, 0.0)
    assert backend.now_s() == t0 and backend.pose_map().x_m == 1.0
    for _ in range(20):
        backend.step(0.1)
    assert backend.now_s() == pytest.approx(t0 + 2.0)
    assert 1.3 < backend.pose_map().x_m < 1.0 + 0.6
    odom = backend.odometry()
    assert odom.pose_odom == backend.pose_map() and odom.linear_mps == pytest.approx(0.3)
    backend.stop()
    for _ in range(10):
        backend.step(0.1)
    assert backend.odometry().linear_mps == 0.0


def test_capture_sees_from_the_current_pose_at_the_current_time(backend: SimBackend) -> None:
    backend.teleport(Pose2D(3.0, 2.0, 0.0))  # wall face at x = 6: 3 m ahead
    backend.step(0.5)
    frame = backend.capture()
    assert frame.stamp_s == backend.now_s()
    assert abs(float(frame.depth_m[119, 160]) - 3.0) < 0.01
    backend.teleport(Pose2D(3.0, 2.0, math.pi / 2))  # wall face at y = 4: 2 m ahead
    assert abs(float(backend.capture().depth_m[119, 160]) - 2.0) < 0.01


def test_bumping_a_wall_sets_the_bumper(backend: SimBackend) -> None:
    backend.teleport(Pose2D(5.0, 2.0, 0.0))
    backend.command_velocity(0.5, 0.0)
    for _ in range(30):
        backend.step(0.1)
    assert backend.is_bumped()
    assert backend.pose_map().x_m < 6.025 - ROBOT_RADIUS_M + 0.025
    assert backend.robot.collision_count >= 1


def test_teleport_into_a_wall_is_refused(backend: SimBackend) -> None:
    with pytest.raises(PositionError, match="inside a wall"):
        backend.teleport(Pose2D(6.05, 2.0, 0.0))


def test_noise_needs_and_uses_a_generator() -> None:
    from mission.backends.sim.camera import DepthNoise

    world = box_world(start=Pose2D(3.0, 2.0, math.pi / 2))
    with SimBackend(world, depth_noise=DepthNoise(), rng=np.random.default_rng(0)) as sim:
        depth = sim.capture().depth_m
    wall = depth[100:140, 100:220]
    assert 0.001 < float(wall.std()) < 0.05 and abs(float(wall.mean()) - 2.0) < 0.01
