"""Record a mission as a standard rosbag2 folder (metadata.yaml + one .mcap, CDR messages),
which `ros2 bag info/play` and Foxglove open. Written with rosbags' Writer."""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterable, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Literal

import numpy as np
from rosbags.interfaces import (
    Connection,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError

from mapping.geometry import Odometry
from mapping.occupancy import OccupancyGrid
from mapping.semantic_map import SemanticMap
from mission.backends.ros2 import conversions as conv
from mission.bags.errors import BagError
from mission.bags.topics import BagFrames, BagTopics
from perception.sensors import LaserScan, RgbdFrame

BAG_VERSION: Literal[8, 9] = 9
"""rosbag2 metadata version written (Jazzy's; rosbags writes 8 or 9)."""

_DEFAULT_TIME = QosTime(sec=2147483647, nsec=4294967295)
_LATCHED = Qos(
    history=QosHistory.KEEP_LAST,
    depth=1,
    reliability=QosReliability.RELIABLE,
    durability=QosDurability.TRANSIENT_LOCAL,
    deadline=_DEFAULT_TIME,
    lifespan=_DEFAULT_TIME,
    liveliness=QosLiveliness.AUTOMATIC,
    liveliness_lease_duration=_DEFAULT_TIME,
    avoid_ros_namespace_conventions=False,
)
"""The QoS map_server and slam_toolbox offer on /map, so `ros2 bag play` latches the maps."""


class BagWriter:
    """A rosbag2 (MCAP) recorder for one mission; use it as a context manager.

        with BagWriter(out / "bag") as bag:
            bag.write_frame(frame)            # colour, depth and camera_info
            bag.write_odometry(odom)
            bag.write_transforms([Transform2D("odom", "base_link", pose, t)])
            bag.write_scan(scan); bag.write_map(grid, t); bag.write_semantic_map(smap, t)

    Each message's bag timestamp is its header stamp. A topic's connection is added on its
    first message, so a bag holds only what was written. `path` must not exist yet.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        topics: BagTopics | None = None,
        frames: BagFrames | None = None,
        *,
        depth_encoding: str = "16UC1",
        typestore: conv.Typestore | None = None,
        version: Literal[8, 9] = BAG_VERSION,
    ) -> None:
        if depth_encoding not in conv.DEPTH_ENCODINGS:
            raise BagError(
                f"depth encoding {depth_encoding!r} is not one of {conv.DEPTH_ENCODINGS}"
            )
        if version not in (8, 9):
            raise BagError(f"rosbag2 version {version} is not 8 or 9")
        self.path = Path(path)
        self.topics = topics or BagTopics()
        self.frames = frames or BagFrames()
        self.depth_encoding = depth_encoding
        self._ts = conv.typestore_for() if typestore is None else typestore
        self._version = version
        self._writer: Writer | None = None
        self._connections: dict[tuple[str, str], Connection] = {}
        self.counts: Counter[str] = Counter()
        """Messages written per topic."""

    # ------------------------------------------------------------------ lifetime
    def open(self) -> BagWriter:
        """Create the bag folder; raises BagError when it exists or cannot be made."""
        if self.path.exists():
            raise BagError(f"{self.path}: a bag folder must not exist yet")
        if not self.path.parent.is_dir():
            raise BagError(f"{self.path.parent}: parent folder of the bag does not exist")
        writer = Writer(self.path, version=self._version, storage_plugin=StoragePlugin.MCAP)
        try:
            writer.open()
        except (WriterError, OSError) as err:
            raise BagError(f"{self.path}: cannot create the bag ({err})") from err
        self._writer = writer
        return self

    def close(self) -> None:
        """Write metadata.yaml and close the .mcap (idempotent)."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            try:
                writer.close()
            except (WriterError, OSError) as err:
                raise BagError(f"{self.path}: cannot finish the bag ({err})") from err

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        # Closed on errors too: everything written before the failure stays readable.
        self.close()

    # ------------------------------------------------------------------ generic
    def write_message(
        self, topic: str, msgtype: str, msg: Any, stamp_s: float, log_time_s: float | None = None
    ) -> None:
        """Serialise and store one message of `msgtype` on `topic`, logged at `log_time_s` [s]
        (when it was received; `stamp_s`, its header stamp, unless given)."""
        if self._writer is None:
            raise BagError(f"{self.path}: the bag is not open (use it as a context manager)")
        key = (topic, msgtype)
        connection = self._connections.get(key)
        if connection is None:
            if any(t == topic for t, _ in self._connections):
                raise BagError(f"{self.path}: topic {topic} already carries another type")
            t = self.topics
            latched = (t.map, t.semantic_map, t.mission, t.tf_static)
            qos = [_LATCHED] if topic in latched else []
            connection = self._writer.add_connection(
                topic, msgtype, typestore=self._ts, offered_qos_profiles=qos
            )
            self._connections[key] = connection
        data = conv.to_cdr(msg, msgtype, self._ts)
        logged = stamp_s if log_time_s is None else log_time_s
        self._writer.write(connection, conv.stamp_ns(logged), data)
        self.counts[topic] += 1

    def write_json(self, topic: str, payload: dict[str, Any], stamp_s: float) -> None:
        """A JSON object as std_msgs/String on `topic` (place events, tree snapshots, …)."""
        self.write_message(topic, conv.STRING, conv.json_string_msg(payload, self._ts), stamp_s)

    # ------------------------------------------------------------------ mission streams
    def write_frame(self, frame: RgbdFrame, log_time_s: float | None = None) -> None:
        """One RGB-D frame: colour (rgb8), depth (`depth_encoding`) and camera_info, all in
        the camera's optical frame (depth is registered to colour), stamped `frame.stamp_s`
        and logged at `log_time_s` (the stamp unless given)."""
        t, cam = frame.stamp_s, self.frames.camera
        self.write_message(
            self.topics.color,
            conv.IMAGE,
            conv.image_from_rgb(frame.rgb, cam, t, "rgb8", self._ts),
            t,
            log_time_s,
        )
        depth = conv.image_from_depth(frame.depth_m, cam, t, self.depth_encoding, self._ts)
        self.write_message(self.topics.depth, conv.IMAGE, depth, t, log_time_s)
        info = conv.camera_info_from_intrinsics(frame.intrinsics, cam, t, self._ts)
        self.write_message(self.topics.camera_info, conv.CAMERA_INFO, info, t, log_time_s)

    def write_odometry(self, odometry: Odometry) -> None:
        """nav_msgs/Odometry on the odom topic (odom → base frames)."""
        msg = conv.odometry_msg(odometry, self.frames.odom, self.frames.base, self._ts)
        self.write_message(self.topics.odom, conv.ODOMETRY, msg, odometry.stamp_s)

    def write_transforms(self, transforms: Sequence[conv.Transform2D]) -> None:
        """One tf2_msgs/TFMessage with these transforms, stamped with the latest of them."""
        if not transforms:
            raise BagError("write_transforms needs at least one transform")
        stamp = max(t.stamp_s for t in transforms)
        self.write_message(
            self.topics.tf, conv.TF_MESSAGE, conv.tf_message(transforms, self._ts), stamp
        )

    def write_static_transforms(self, transforms: Sequence[Any], stamp_s: float) -> None:
        """One latched tf2_msgs/TFMessage of 3D geometry_msgs/TransformStamped messages
        (conv.static_transform_msg) on the tf_static topic."""
        if not transforms:
            raise BagError("write_static_transforms needs at least one transform")
        msg = conv.new_message(conv.TF_MESSAGE, self._ts, transforms=list(transforms))
        self.write_message(self.topics.tf_static, conv.TF_MESSAGE, msg, stamp_s)

    def write_scan(self, scan: LaserScan) -> None:
        """sensor_msgs/LaserScan in the laser frame at `scan.stamp_s`."""
        msg = conv.laser_scan_msg(scan, self.frames.laser, self._ts)
        self.write_message(self.topics.scan, conv.LASER_SCAN, msg, scan.stamp_s)

    def write_map(self, grid: OccupancyGrid, stamp_s: float) -> None:
        """nav_msgs/OccupancyGrid of `grid` in the map frame (latched QoS)."""
        msg = conv.occupancy_grid_msg(grid, stamp_s, self.frames.map, self._ts)
        self.write_message(self.topics.map, conv.OCCUPANCY_GRID, msg, stamp_s)

    def write_semantic_map(self, semantic: SemanticMap, stamp_s: float) -> None:
        """visualization_msgs/MarkerArray of the semantic map (see semantic_map_markers)."""
        msg = conv.semantic_map_markers(semantic, stamp_s, self.frames.map, typestore=self._ts)
        self.write_message(self.topics.semantic_map, conv.MARKER_ARRAY, msg, stamp_s)

    def write_frontiers(
        self,
        topic: str,
        points_xy_m: Iterable[tuple[float, float]] | np.ndarray,
        stamp_s: float,
    ) -> None:
        """Frontier goals (x, y) [m, map frame] as a POINTS MarkerArray on `topic`."""
        msg = conv.frontier_markers(points_xy_m, stamp_s, self.frames.map, self._ts)
        self.write_message(topic, conv.MARKER_ARRAY, msg, stamp_s)
