"""The robot ports: what a behaviour may ask of a robot, whatever backend drives it.

Each backend (the embedded simulator, ROS 2) implements these `typing.Protocol`s; tests
implement them with fakes. Sensor types come from `perception`, poses from `mapping`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from mapping.geometry import Odometry, Pose2D
from perception.sensors import RgbdFrame


@runtime_checkable
class Camera(Protocol):
    """An RGB-D camera on the robot."""

    def capture(self) -> RgbdFrame:
        """The latest RGB-D frame (rgb uint8 H×W×3, depth float32 [m], 0 = invalid)."""
        ...


@runtime_checkable
class Base(Protocol):
    """A differential-drive base."""

    def command_velocity(self, linear_mps: float, angular_radps: float) -> None:
        """Drive at v [m/s] forward and ω [rad/s] counter-clockwise until the next command."""
        ...

    def stop(self) -> None:
        """Command zero velocity."""
        ...

    def is_bumped(self) -> bool:
        """True while the bumper reports contact (the last motion was stopped by a collision)."""
        ...


@runtime_checkable
class PoseSource(Protocol):
    """Where the robot is: localisation in the map frame and dead-reckoned odometry."""

    def pose_map(self) -> Pose2D:
        """The base pose in the `map` frame."""
        ...

    def odometry(self) -> Odometry:
        """The base pose in the `odom` frame with measured velocities."""
        ...


@runtime_checkable
class Clock(Protocol):
    """The backend's clock: simulated time in the simulator, ROS time on a robot."""

    def now_s(self) -> float:
        """Current time [s]."""
        ...


@dataclass(frozen=True)
class RobotPorts:
    """Everything a behaviour may use of the robot, handed to `tree.setup(robot=...)`."""

    camera: Camera
    base: Base
    pose: PoseSource
    clock: Clock
