"""A fake robot for behaviour tests: a kinematic unicycle on a manual clock, with a wall
that sets the bumper, and a camera that returns numbered frames."""

from __future__ import annotations

import math

import numpy as np

from behaviours.ports import RobotPorts
from mapping.geometry import Odometry, Pose2D
from perception.sensors import CameraIntrinsics, CameraMount, DepthFrame, RgbdFrame


class FakeRobot:
    """Implements Camera, Base, PoseSource and Clock. `advance(dt)` integrates the last
    command; a wall at x = `wall_x_m` stops the robot and presses the bumper."""

    def __init__(self, pose: Pose2D | None = None, wall_x_m: float = math.inf) -> None:
        self.pose = pose or Pose2D(0.0, 0.0, 0.0)
        self.wall_x_m = wall_x_m
        self.time_s = 0.0
        self.command = (0.0, 0.0)
        self.bumped = False
        self.frames_taken = 0
        self.stops = 0
        self.blocked = False  # when True the wheels slip: commands do nothing

    # Base
    def command_velocity(self, linear_mps: float, angular_radps: float) -> None:
        self.command = (linear_mps, angular_radps)

    def stop(self) -> None:
        self.command = (0.0, 0.0)
        self.stops += 1

    def is_bumped(self) -> bool:
        return self.bumped

    # PoseSource
    def pose_map(self) -> Pose2D:
        return self.pose

    def odometry(self) -> Odometry:
        return Odometry(self.pose, self.command[0], self.command[1], self.time_s)

    # Clock
    def now_s(self) -> float:
        return self.time_s

    # Camera
    def capture(self) -> RgbdFrame:
        self.frames_taken += 1
        intr = CameraIntrinsics.from_fov(32, 24, 58.0)
        rgb = np.full((24, 32, 3), self.frames_taken, np.uint8)
        return RgbdFrame(rgb, np.ones((24, 32), np.float32), intr, CameraMount(), self.time_s)

    def capture_depth(self) -> DepthFrame:
        intr = CameraIntrinsics.from_fov(32, 24, 58.0)
        return DepthFrame(np.ones((24, 32), np.float32), intr, CameraMount(), self.time_s)

    def advance(self, dt_s: float = 0.1) -> None:
        self.time_s += dt_s
        if self.blocked:
            return
        v, w = self.command
        yaw = self.pose.yaw_rad + w * dt_s / 2
        x = self.pose.x_m + v * dt_s * math.cos(yaw)
        y = self.pose.y_m + v * dt_s * math.sin(yaw)
        if x >= self.wall_x_m:
            self.bumped = True
            self.command = (0.0, 0.0)
            return
        self.bumped = False if v < 0 else self.bumped
        self.pose = Pose2D(x, y, self.pose.yaw_rad + w * dt_s)

    def ports(self) -> RobotPorts:
        return RobotPorts(camera=self, base=self, pose=self, clock=self)
