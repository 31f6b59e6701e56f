"""Topic names and frame ids of a mission bag, with the usual ROS 2 driver defaults."""

from __future__ import annotations

from dataclasses import dataclass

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
    place: str = "/semantic_explorer/place"
    """std_msgs/String JSON, one per place (see mission.recording)."""
    mission: str = "/semantic_explorer/mission"
    """std_msgs/String JSON, once at the start: the mission's mapping parameters."""
    scan_geometry: str = "/semantic_explorer/scan_geometry"
    """std_msgs/String JSON: the scan's angles and limits in float64, on change."""
    scan_clearing: str = "/semantic_explorer/scan_clearing"
    """std_msgs/String JSON per scan whose beams clear only from some range on."""
    contact: str = "/semantic_explorer/contact"
    """std_msgs/String JSON when the bumper's contacts were marked in the grid (only in the bags
    of missions that bumped into something)."""
    tf_static: str = "/tf_static"
    """tf2_msgs/TFMessage, latched, once: base → laser and base → camera optical frame, so
    Foxglove and RViz place /scan and the images (replay does not need it)."""

    def all(self) -> tuple[str, ...]:
        """The eight standard ROS streams (tf … semantic_map)."""
        return (
            self.tf,
            self.odom,
            self.color,
            self.depth,
            self.camera_info,
            self.scan,
            self.map,
            self.semantic_map,
        )

    def replayed_types(self) -> dict[str, tuple[str, str]]:
        """Field name → (topic, message type) of every stream `replay` reads."""
        types = {
            "tf": conv.TF_MESSAGE,
            "odom": conv.ODOMETRY,
            "color": conv.IMAGE,
            "depth": conv.IMAGE,
            "camera_info": conv.CAMERA_INFO,
            "scan": conv.LASER_SCAN,
            "place": conv.STRING,
            "mission": conv.STRING,
            "scan_geometry": conv.STRING,
            "scan_clearing": conv.STRING,
            "contact": conv.STRING,
        }
        return {name: (getattr(self, name), msgtype) for name, msgtype in types.items()}

    def events(self) -> tuple[str, ...]:
        """Our own JSON event topics that every bag of ours has (place, mission, scan_geometry,
        scan_clearing; `contact` only a mission that bumped into something)."""
        return (self.place, self.mission, self.scan_geometry, self.scan_clearing)


@dataclass(frozen=True)
class BagFrames:
    """Frame ids written into the headers (REP 105 names by default)."""

    map: str = conv.MAP_FRAME
    odom: str = conv.ODOM_FRAME
    base: str = conv.BASE_FRAME
    camera: str = conv.CAMERA_FRAME
    laser: str = conv.LASER_FRAME
