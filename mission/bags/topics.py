"""Topic names and frame ids of a mission bag, with the usual ROS 2 driver defaults."""

from __future__ import annotations

from dataclasses import astuple, dataclass

from mission.backends.ros2 import conversions as conv


@dataclass(frozen=True)
class BagTopics:
    """Where each stream goes; defaults follow common ROS 2 drivers (RealSense/OpenNI, Nav2)."""

    tf: str = "/tf"
    odom: str = "/odom"
    color: str = "/camera/color/image_raw"
    depth: str = "/camera/depth/image_raw"
    camera_info: str = "/camera/color/camera_info"
    scan: str = "/scan"
    map: str = "/map"
    semantic_map: str = "/semantic_map"

    def all(self) -> tuple[str, ...]:
        """Every topic name, in field order."""
        return tuple(str(t) for t in astuple(self))


@dataclass(frozen=True)
class BagFrames:
    """Frame ids written into the headers (REP 105 names by default)."""

    map: str = conv.MAP_FRAME
    odom: str = conv.ODOM_FRAME
    base: str = conv.BASE_FRAME
    camera: str = conv.CAMERA_FRAME
    laser: str = conv.LASER_FRAME
