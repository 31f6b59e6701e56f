"""The robot ports: what a behaviour may ask of a robot, whatever backend drives it.

Each backend (the embedded simulator, ROS 2) implements these `typing.Protocol`s; tests
implement them with fakes. Sensor types come from `perception`, poses from `mapping`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from mapping.geometry import Odometry, Pose2D
from mapping.occupancy import OccupancyGrid
from perception.sensors import DepthFrame, LaserScan, RgbdFrame


@runtime_checkable
class Camera(Protocol):
    """An RGB-D camera on the robot."""

    def capture(self) -> RgbdFrame:
        """The latest RGB-D frame (rgb uint8 H×W×3, depth float32 [m], 0 = invalid)."""
        ...

    def capture_depth(self) -> DepthFrame:
        """The latest depth image for sensing, every tick (may be smaller than capture()'s)."""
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


@runtime_checkable
class LaserSource(Protocol):
    """A planar laser on the robot, used instead of the camera's virtual scan."""

    def scan(self) -> LaserScan:
        """The latest scan, in a frame at the base's origin and heading (REP 117 ranges:
        +inf no return, NaN invalid)."""
        ...


@runtime_checkable
class MapSource(Protocol):
    """A mapper on the robot (slam_toolbox's /map), used instead of the tree's own grid."""

    def occupancy(self) -> OccupancyGrid:
        """The latest occupancy grid in the map frame."""
        ...


@dataclass(frozen=True)
class RobotPorts:
    """Everything a behaviour may use of the robot, handed to `tree.setup(robot=...)`.

    `laser` and `map` are optional: without them the tree makes its scan from the camera's
    depth and its grid from the scans."""

    camera: Camera
    base: Base
    pose: PoseSource
    clock: Clock
    laser: LaserSource | None = None
    map: MapSource | None = None


@runtime_checkable
class PlaceClassifierPort(Protocol):
    """Anything that names a place from its views or panorama (perception's PlaceClassifier)."""

    def classify(
        self, views: list[np.ndarray] | None = None, panorama: np.ndarray | None = None
    ) -> object:
        """A result with `probabilities` ((8,) over CATEGORIES) and `label`."""
        ...


@runtime_checkable
class ViewListener(Protocol):
    """Told of each view as CaptureViews takes it (behaviours.early_views classifies it then)."""

    def views_started(self) -> None:
        """A place's capture starts: forget the views of one left unfinished."""
        ...

    def view_captured(self, rgb: np.ndarray) -> None:
        """The view `rgb` ((H, W, 3) uint8) was just taken."""
        ...


@dataclass(frozen=True, eq=False)
class ObservedPlace:
    """Everything observed at one place, as the Recorder receives it.

    index: 0-based place number; pose: where the views were taken (map frame); views: the 8
    frames in capture order; panorama: (H, W, 3) uint8; stitch: the stitcher's Panorama
    (diagnostics); probabilities: (8,) over CATEGORIES; label: argmax; stamp_s: backend time.
    """

    index: int
    pose: Pose2D
    views: tuple[RgbdFrame, ...]
    panorama: np.ndarray
    stitch: object
    probabilities: np.ndarray
    label: str
    stamp_s: float


@runtime_checkable
class Recorder(Protocol):
    """Where the mission's results go (files in the simulator, topics on a robot)."""

    def place_observed(self, place: ObservedPlace, blackboard: dict[str, object]) -> None:
        """Called once per place after annotation, with a snapshot of the mission's state
        (the blackboard's values by key) so that maps can be saved and the run resumed."""
        ...

    def mission_finished(self, blackboard: dict[str, object]) -> None:
        """Called once when the tree ends the mission, with the final blackboard snapshot."""
        ...
