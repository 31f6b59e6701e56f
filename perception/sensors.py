"""Sensor data types shared by every backend: camera intrinsics and mount, RGB-D frames, scans.

Frames follow REP 103: the robot base has x forward, y left, z up; the camera's optical
frame has z forward (along the optical axis), x right, y down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.errors import SensorDataError


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of an image of `width` × `height` pixels; focal lengths in pixels."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @staticmethod
    def from_fov(width: int, height: int, hfov_deg: float) -> CameraIntrinsics:
        """Square-pixel intrinsics with the given horizontal field of view [deg]."""
        if width <= 0 or height <= 0:
            raise SensorDataError(f"image size {width}x{height} must be positive")
        if not 0.0 < hfov_deg < 180.0:
            raise SensorDataError(f"horizontal field of view {hfov_deg} deg not in (0, 180)")
        f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return CameraIntrinsics(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height)

    @property
    def hfov_deg(self) -> float:
        """Horizontal field of view [deg]."""
        return math.degrees(2.0 * math.atan(self.width / 2.0 / self.fx))

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view [deg]."""
        return math.degrees(2.0 * math.atan(self.height / 2.0 / self.fy))

    def matrix(self) -> np.ndarray:
        """The 3×3 camera matrix K, float64."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


XTION_HFOV_DEG = 58.0
"""ASUS Xtion Pro Live horizontal field of view [deg] (the paper's camera)."""
XTION_DEPTH_RANGE_M = (0.8, 3.5)
"""Range [m] within which the Xtion's depth is reliable; outside it reads 0 (invalid)."""


@dataclass(frozen=True)
class CameraMount:
    """Pose of the camera's optical frame in the robot base frame.

    `x_m, y_m, z_m` locate the optical centre in the base frame [m]; `yaw_rad` turns the
    camera about the base z axis (positive to the left) and `pitch_rad` tilts it down.
    """

    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.5
    yaw_rad: float = 0.0
    pitch_rad: float = 0.0

    def rotation_base_from_optical(self) -> np.ndarray:
        """3×3 rotation taking optical-frame vectors into the base frame."""
        # Optical axes expressed in a level, forward-looking base frame.
        optical_to_level = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        cp, sp = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        pitch_down = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
        cy, sy = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        return yaw @ pitch_down @ optical_to_level

    def translation_m(self) -> np.ndarray:
        """Optical centre in the base frame, shape (3,) [m]."""
        return np.array([self.x_m, self.y_m, self.z_m])


@dataclass(frozen=True, eq=False)
class RgbdFrame:
    """One registered RGB-D image.

    rgb: (H, W, 3) uint8, RGB order. depth_m: (H, W) float32, metres along the optical axis,
    0 where invalid. `stamp_s` is the capture time on the backend's clock [s].
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    intrinsics: CameraIntrinsics
    mount: CameraMount
    stamp_s: float

    def __post_init__(self) -> None:
        h, w = self.intrinsics.height, self.intrinsics.width
        if self.rgb.dtype != np.uint8 or self.rgb.shape != (h, w, 3):
            raise SensorDataError(
                f"rgb must be uint8 of shape {(h, w, 3)}, got {self.rgb.dtype} {self.rgb.shape}"
            )
        _check_depth(self.depth_m, h, w)


@dataclass(frozen=True, eq=False)
class DepthFrame:
    """One depth image for sensing (the virtual laser), possibly smaller than the RGB-D views.

    depth_m: (H, W) float32, metres along the optical axis, 0 where invalid. `stamp_s` is the
    capture time on the backend's clock [s]. exact_below_m [m, above the floor]: the image is
    exact for every surface below this height; a backend may leave out what lies wholly above
    it (the simulator does, to render faster), inf when nothing is left out.
    """

    depth_m: np.ndarray
    intrinsics: CameraIntrinsics
    mount: CameraMount
    stamp_s: float
    exact_below_m: float = math.inf

    def __post_init__(self) -> None:
        _check_depth(self.depth_m, self.intrinsics.height, self.intrinsics.width)


def _check_depth(depth_m: np.ndarray, h: int, w: int) -> None:
    if depth_m.dtype != np.float32 or depth_m.shape != (h, w):
        raise SensorDataError(
            f"depth must be float32 of shape {(h, w)}, got {depth_m.dtype} {depth_m.shape}"
        )


@dataclass(frozen=True, eq=False)
class LaserScan:
    """A planar range scan with ROS sensor_msgs/LaserScan semantics.

    Beam i points at angle_min + i·angle_increment [rad] in the scan's frame (x forward,
    y left). ranges: (N,) float32 [m]; +inf (or range_max + inf_epsilon) where no return.
    """

    angle_min: float
    angle_max: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: np.ndarray
    stamp_s: float = 0.0

    def __post_init__(self) -> None:
        if self.ranges.ndim != 1:
            raise SensorDataError(f"scan ranges must be 1-D, got shape {self.ranges.shape}")
        if not self.angle_increment > 0.0:
            raise SensorDataError(f"angle_increment {self.angle_increment} must be > 0")

    def angles_rad(self) -> np.ndarray:
        """(N,) float64 beam angles [rad]."""
        return self.angle_min + self.angle_increment * np.arange(self.ranges.size)
