"""The embedded simulator as a robot backend: camera, base, pose source and clock in one.

`SimBackend` implements the ports of `behaviours.ports` on a `World`; simulated time only
advances through `step(dt_s)`. The renderer starts on the first `capture()`, in the calling
thread (EGL contexts belong to their thread); close the backend to free it.
"""

from __future__ import annotations

import math
from types import TracebackType
from typing import Any

import numpy as np

from mapping.geometry import Odometry, Pose2D
from mission.backends.sim.camera import DEFAULT_SIZE, DepthNoise, RgbdCamera, load_model
from mission.backends.sim.robot import DiffDriveRobot, DriveLimits, OdometryNoise
from mission.backends.sim.scene import build_scene
from mission.backends.sim.world import ROBOT_HEIGHT_M, World
from perception.sensors import DepthFrame, RgbdFrame

SENSE_SIZE = (160, 120)
"""Size (width, height) [px] of the sensing depth frames: 0.36° a column, 2 cm at 3.5 m."""


class SimBackend:
    """A simulated TurtleBot2 with an Xtion in `world`, starting at `world.start`.

    `rng` drives the optional depth and odometry noise (needed when either is given).
    `capture()` gives width×height RGB-D views; `capture_depth()` gives the sensing frames,
    sense_width×sense_height depth only, exact below ROBOT_HEIGHT_M (the camera module
    leaves out what cannot change them).
    """

    def __init__(
        self,
        world: World,
        *,
        width: int = DEFAULT_SIZE[0],
        height: int = DEFAULT_SIZE[1],
        sense_width: int = SENSE_SIZE[0],
        sense_height: int = SENSE_SIZE[1],
        limits: DriveLimits | None = None,
        depth_noise: DepthNoise | None = None,
        odometry_noise: OdometryNoise | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.world = world
        self.robot = DiffDriveRobot(
            world.obstacles,
            world.geometry,
            world.start,
            limits=limits,
            odometry_noise=odometry_noise,
            rng=rng,
        )
        self._size = (width, height)
        self._sense_size = (sense_width, sense_height)
        self._depth_noise = depth_noise
        self._rng = rng
        self._model: Any = None
        self._camera: RgbdCamera | None = None
        self._sensing: RgbdCamera | None = None

    # Camera
    def capture(self) -> RgbdFrame:
        """An RGB-D frame from the robot's true pose, stamped with the simulated time."""
        camera = self._ensure_camera()
        camera.set_pose(self.robot.pose)
        return camera.render(self.robot.time_s)

    def capture_depth(self) -> DepthFrame:
        """A depth frame for sensing from the robot's true pose, stamped with the time."""
        if self._sensing is None:
            self._sensing = self._new_camera(self._sense_size, exact_below_m=ROBOT_HEIGHT_M)
        self._sensing.set_pose(self.robot.pose)
        return self._sensing.render_depth(self.robot.time_s)

    def _ensure_camera(self) -> RgbdCamera:
        if self._camera is None:
            self._camera = self._new_camera(self._size)
        return self._camera

    def _new_camera(self, size: tuple[int, int], exact_below_m: float = math.inf) -> RgbdCamera:
        """A camera on the one compiled scene (built on first use)."""
        if self._model is None:
            (w, h), (sw, sh) = self._size, self._sense_size
            scene = build_scene(self.world, max_size=(max(640, w, sw), max(480, h, sh)))
            self._model = load_model(scene)
        return RgbdCamera(
            self._model,
            width=size[0],
            height=size[1],
            depth_noise=self._depth_noise,
            rng=self._rng,
            exact_below_m=exact_below_m,
        )

    # Base
    def command_velocity(self, linear_mps: float, angular_radps: float) -> None:
        """Drive at v [m/s] and ω [rad/s] (clipped to the limits) until the next command."""
        self.robot.command(linear_mps, angular_radps)

    def stop(self) -> None:
        """Command zero velocity (the base decelerates within its limits)."""
        self.robot.command(0.0, 0.0)

    def is_bumped(self) -> bool:
        """True while the last motion was stopped by a collision."""
        return self.robot.bumped

    # PoseSource
    def pose_map(self) -> Pose2D:
        """Ground-truth base pose in the map frame."""
        return self.robot.pose

    def odometry(self) -> Odometry:
        """Dead-reckoned pose (odom frame = map frame at the start) and velocities."""
        return self.robot.odometry()

    # Clock
    def now_s(self) -> float:
        """Simulated time since the start [s]."""
        return self.robot.time_s

    # Simulation
    def step(self, dt_s: float) -> None:
        """Advance simulated time by `dt_s` [s]."""
        self.robot.step(dt_s)

    def teleport(self, pose: Pose2D) -> None:
        """Put the robot at rest at `pose` (PositionError when blocked); for data collection."""
        self.world.check_position(pose.x_m, pose.y_m)
        self.robot.teleport(pose)

    def close(self) -> None:
        """Free the renderer (idempotent)."""
        for camera in (self._camera, self._sensing):
            if camera is not None:
                camera.close()
        self._camera = self._sensing = None

    def __enter__(self) -> SimBackend:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
