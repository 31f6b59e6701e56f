"""The robot ports over ROS 2 messages, without rclpy: the node hands this class the CDR bytes
its subscriptions receive and a `publish` callable; everything else is tested here.

Callbacks (`on_message`) only store the latest bytes per topic under a lock (TF messages are
queued, since map → odom and odom → base_link come in separate messages); all decoding and
all work happen in the tree's ticks, through the port methods.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
import yaml

from behaviours import keys
from behaviours.ports import ObservedPlace, RobotPorts
from mapping.frontiers import frontier_mask
from mapping.geometry import Odometry, Pose2D
from mapping.occupancy import OccupancyGrid
from mission.backends.ros2 import conversions as conv
from mission.backends.ros2.errors import Ros2Error
from perception.categories import CATEGORIES
from perception.sensors import CameraMount, DepthFrame, LaserScan, RgbdFrame
from perception.yaml_io import safe_load

Publish = Callable[[str, str, Any], None]
"""publish(topic, msgtype, message of the rosbags typestore)."""


class SensorNotReady(Ros2Error, RuntimeError):
    """A port was asked for data that has not arrived or is too old (names the topic). A
    RuntimeError too, so the mission runner ends the mission with it instead of crashing."""


@dataclass(frozen=True)
class NodeTopics:
    """Topic names (defaults: common RGB-D drivers, Nav2, slam_toolbox)."""

    color: str = "/camera/color/image_raw"
    depth: str = "/camera/depth/image_raw"
    camera_info: str = "/camera/color/camera_info"
    odom: str = "/odom"
    tf: str = "/tf"
    bumper: str = ""
    """std_msgs/Bool, true on contact; empty: the robot has no bumper topic (never bumped)."""
    scan: str = ""
    """sensor_msgs/LaserScan of a real laser at the base (frame at base_link's origin and
    heading) used instead of the camera's virtual scan; empty: the virtual scan."""
    slam_map: str = ""
    """nav_msgs/OccupancyGrid from a SLAM node (slam_toolbox's /map) used instead of the
    tree's own grid; empty: the tree maps. Must differ from `map`, which the node publishes."""
    cmd_vel: str = "/cmd_vel"
    map: str = "/map"
    semantic_map: str = "/semantic_map"
    frontiers: str = "/semantic_explorer/frontiers"
    panorama: str = "/semantic_explorer/panorama"
    place: str = "/semantic_explorer/place"
    tree: str = "/semantic_explorer/tree"


@dataclass(frozen=True)
class NodeParams:
    """Everything the node reads from its params YAML (see params.yaml)."""

    topics: NodeTopics = field(default_factory=NodeTopics)
    map_frame: str = conv.MAP_FRAME
    odom_frame: str = conv.ODOM_FRAME
    base_frame: str = conv.BASE_FRAME
    use_map_frame: bool = True
    """Localise through map → odom (a SLAM node runs); false: map = odom (REP 105)."""
    twist_stamped: bool = False
    tick_rate_hz: float = 10.0
    map_rate_hz: float = 1.0
    tree_rate_hz: float = 2.0
    max_age_s: float = 0.5
    """Sensor data older than this [s] is not used (SensorNotReady)."""
    camera_mount: tuple[float, float, float, float, float] = (0.0, 0.0, 0.5, 0.0, 0.0)
    """x, y, z [m], yaw, pitch [rad] of the camera on the base (CameraMount)."""
    out_dir: str = "out/ros2"
    model: str = ""
    """Classifier checkpoint; empty: the shipped model."""
    mission_config: str = ""
    """A `run --config` YAML whose tree sections (tree, exploration, rotation, recovery,
    semantic_map, …) the node's tree takes; its `mission:` section is the simulator's and is
    not used. Empty: the defaults."""

    def __post_init__(self) -> None:
        for name in ("tick_rate_hz", "map_rate_hz", "tree_rate_hz", "max_age_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise Ros2Error(f"parameter {name} {value!r} must be a positive number")
        if len(self.camera_mount) != 5:
            raise Ros2Error(f"parameter camera_mount {self.camera_mount!r} needs 5 numbers")
        if self.topics.slam_map and self.topics.slam_map == self.topics.map:
            raise Ros2Error(
                f"topics.slam_map {self.topics.slam_map!r} is also topics.map, which the node "
                "publishes: give the node's map another name"
            )


def load_params(path: str | Path, node_name: str = "semantic_explorer") -> NodeParams:
    """NodeParams from a ROS 2 params file (`node_name: ros__parameters: {...}`, topics under
    `topics.NAME`); Ros2Error naming the file and the key for anything unknown or wrong."""
    src = Path(path)
    try:
        document = safe_load(src.read_text(encoding="utf-8")) or {}
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise Ros2Error(f"params {src}: cannot read it ({err})") from err
    try:
        values = dict(document[node_name]["ros__parameters"])
    except (KeyError, TypeError) as err:
        raise Ros2Error(f"params {src}: no {node_name}.ros__parameters mapping") from err
    topics_doc = values.pop("topics", {}) or {}
    known = {f.name for f in fields(NodeParams)} - {"topics"}
    topic_names = {f.name for f in fields(NodeTopics)}
    for key in values:
        if key not in known:
            raise Ros2Error(f"params {src}: unknown parameter {key!r}")
    for key, value in topics_doc.items():
        if key not in topic_names or not isinstance(value, str):
            raise Ros2Error(f"params {src}: topics.{key} {value!r} is not a known topic name")
    if "camera_mount" in values:
        mount = values["camera_mount"]
        try:
            if not isinstance(mount, list):
                raise TypeError("not a list")
            values["camera_mount"] = tuple(float(v) for v in mount)
        except (TypeError, ValueError) as err:
            raise Ros2Error(
                f"params {src}: camera_mount {mount!r} must be 5 numbers (x, y, z, yaw, pitch)"
            ) from err
    try:
        return NodeParams(topics=NodeTopics(**topics_doc), **values)
    except (TypeError, ValueError, Ros2Error) as err:
        raise Ros2Error(f"params {src}: {err}") from err


def subscriptions(params: NodeParams) -> dict[str, str]:
    """Topic → message type of everything the node subscribes to."""
    t = params.topics
    subs = {
        t.color: conv.IMAGE,
        t.depth: conv.IMAGE,
        t.camera_info: conv.CAMERA_INFO,
        t.odom: conv.ODOMETRY,
        t.tf: conv.TF_MESSAGE,
    }
    if t.bumper:
        subs[t.bumper] = conv.BOOL
    if t.scan:
        subs[t.scan] = conv.LASER_SCAN
    if t.slam_map:
        subs[t.slam_map] = conv.OCCUPANCY_GRID
    return subs


def publications(params: NodeParams) -> dict[str, str]:
    """Topic → message type of everything the node publishes."""
    t = params.topics
    twist = conv.TWIST_STAMPED if params.twist_stamped else conv.TWIST
    return {
        t.cmd_vel: twist,
        t.map: conv.OCCUPANCY_GRID,
        t.semantic_map: conv.MARKER_ARRAY,
        t.frontiers: conv.MARKER_ARRAY,
        t.panorama: conv.IMAGE,
        t.place: conv.STRING,
        t.tree: conv.STRING,
    }


def tree_snapshot(root: py_trees.behaviour.Behaviour, stamp_s: float) -> dict[str, Any]:
    """The tree snapshot JSON: {stamp_s, status, tip, nodes: [{name, status, feedback,
    depth}]} in depth-first order."""
    nodes = []

    def visit(node: py_trees.behaviour.Behaviour, depth: int) -> None:
        nodes.append(
            {
                "name": node.name,
                "status": node.status.value,
                "feedback": node.feedback_message,
                "depth": depth,
            }
        )
        for child in node.children:
            visit(child, depth + 1)

    visit(root, 0)
    tip = root.tip()
    return {
        "stamp_s": stamp_s,
        "status": root.status.value,
        "tip": tip.name if tip is not None else "",
        "nodes": nodes,
    }


class Ros2Ports:
    """Camera, Base, PoseSource, Clock and Recorder over cached ROS 2 messages.

    `publish(topic, msgtype, msg)` sends a message (the node serialises it); `now_s()` is
    the node's clock [s]. Feed subscriptions with `on_message(topic, cdr_bytes)`.
    """

    def __init__(
        self,
        params: NodeParams,
        publish: Publish,
        now_s: Callable[[], float],
        typestore: conv.Typestore | None = None,
    ) -> None:
        self.params = params
        self._publish = publish
        self._now = now_s
        self._ts = conv.typestore_for() if typestore is None else typestore
        self._subs = subscriptions(params)
        self._lock = threading.Lock()
        self._latest: dict[str, bytes] = {}
        self._tf_queue: deque[bytes] = deque(maxlen=1000)
        self._transforms: dict[tuple[str, str], conv.Transform2D] = {}
        self._next_map_s = -math.inf
        self._next_tree_s = -math.inf
        x, y, z, yaw, pitch = params.camera_mount
        self.mount = CameraMount(x, y, z, yaw, pitch)

    # ------------------------------------------------------------------ callbacks
    def on_message(self, topic: str, data: bytes) -> None:
        """A subscription callback: store the bytes, nothing else."""
        with self._lock:
            if topic == self.params.topics.tf:
                self._tf_queue.append(bytes(data))
            else:
                self._latest[topic] = bytes(data)

    def _decode(self, topic: str) -> Any:
        with self._lock:
            data = self._latest.get(topic)
        if data is None:
            raise SensorNotReady(f"no message on {topic} yet")
        return conv.from_cdr(data, self._subs[topic], self._ts)

    def _fresh(self, topic: str, stamp_s: float) -> None:
        age = self._now() - stamp_s
        if age > self.params.max_age_s:
            raise SensorNotReady(
                f"latest {topic} is {age:.2f} s old (max_age_s {self.params.max_age_s})"
            )

    def missing(self) -> list[str]:
        """Topics the mission needs that have sent nothing yet (the node waits for them)."""
        t = self.params.topics
        with self._lock:
            have = set(self._latest)
        needed = [t.color, t.depth, t.camera_info, t.scan, t.slam_map]
        out = [n for n in needed if n and n not in have]
        try:
            self.pose_map()
        except SensorNotReady:
            out.append(f"{t.tf} ({self._chain_text()})")
        return out

    def _chain_text(self) -> str:
        p = self.params
        chain = f"{p.odom_frame} -> {p.base_frame}"
        return f"{p.map_frame} -> {chain}" if p.use_map_frame else chain

    # ------------------------------------------------------------------ Camera
    def capture(self) -> RgbdFrame:
        """Latest colour + depth (registered to colour) + camera_info as an RgbdFrame."""
        t = self.params.topics
        colour = self._decode(t.color)
        stamp = conv.seconds_from_time(colour.header.stamp)
        self._fresh(t.color, stamp)
        rgb = conv.rgb_from_image(colour)
        depth = conv.depth_from_image(self._decode(t.depth))
        intr = conv.intrinsics_from_camera_info(self._decode(t.camera_info))
        if depth.shape != rgb.shape[:2]:
            raise Ros2Error(
                f"depth {depth.shape[1]}x{depth.shape[0]} is not registered to colour "
                f"{rgb.shape[1]}x{rgb.shape[0]}: use the driver's aligned depth topic"
            )
        return RgbdFrame(rgb, depth, intr, self.mount, stamp)

    def capture_depth(self) -> DepthFrame:
        """Latest depth image with the colour camera_info (depth registered to colour)."""
        t = self.params.topics
        msg = self._decode(t.depth)
        stamp = conv.seconds_from_time(msg.header.stamp)
        self._fresh(t.depth, stamp)
        depth = conv.depth_from_image(msg)
        intr = conv.intrinsics_from_camera_info(self._decode(t.camera_info))
        if depth.shape != (intr.height, intr.width):
            raise Ros2Error(
                f"depth {depth.shape[1]}x{depth.shape[0]} does not match camera_info "
                f"{intr.width}x{intr.height}"
            )
        return DepthFrame(depth, intr, self.mount, stamp)

    # ------------------------------------------------------------------ LaserSource, MapSource
    def scan(self) -> LaserScan:
        """The latest real laser scan (topics.scan), fresh within max_age_s."""
        msg = self._decode(self.params.topics.scan)
        stamp = conv.seconds_from_time(msg.header.stamp)
        self._fresh(self.params.topics.scan, stamp)
        return conv.laser_scan_from_msg(msg)

    def occupancy(self) -> OccupancyGrid:
        """The latest map of the SLAM node (topics.slam_map); maps come slowly, so no age
        limit."""
        return conv.occupancy_grid_from_msg(self._decode(self.params.topics.slam_map))

    def robot_ports(self) -> RobotPorts:
        """These ports as the tree's RobotPorts, with the laser and the mapper when their
        topics are set."""
        t = self.params.topics
        return RobotPorts(
            self, self, self, self, laser=self if t.scan else None, map=self if t.slam_map else None
        )

    # ------------------------------------------------------------------ PoseSource
    def _update_transforms(self) -> None:
        with self._lock:
            queued = list(self._tf_queue)
            self._tf_queue.clear()
        for data in queued:
            for t in conv.transforms_from_tf(conv.from_cdr(data, conv.TF_MESSAGE, self._ts)):
                key = (t.parent_frame, t.child_frame)
                old = self._transforms.get(key)
                if old is None or t.stamp_s >= old.stamp_s:
                    self._transforms[key] = t

    def _transform(self, parent: str, child: str) -> conv.Transform2D:
        t = self._transforms.get((parent, child))
        if t is None:
            raise SensorNotReady(f"no transform {parent} -> {child} on {self.params.topics.tf}")
        return t

    def pose_map(self) -> Pose2D:
        """map → base_link from TF (map → odom → base_link, or odom → base_link as map)."""
        self._update_transforms()
        p = self.params
        odom_base = self._transform(p.odom_frame, p.base_frame)
        self._fresh(f"{p.topics.tf} {p.odom_frame} -> {p.base_frame}", odom_base.stamp_s)
        if not p.use_map_frame:
            return odom_base.pose
        # map -> odom changes slowly and SLAM publishes it at a low rate: no freshness check.
        return self._transform(p.map_frame, p.odom_frame).pose.compose(odom_base.pose)

    def odometry(self) -> Odometry:
        """The latest nav_msgs/Odometry."""
        return conv.odometry_from_msg(self._decode(self.params.topics.odom))

    # ------------------------------------------------------------------ Base, Clock
    def command_velocity(self, linear_mps: float, angular_radps: float) -> None:
        """Publish cmd_vel (Twist, or TwistStamped in the base frame)."""
        topic = self.params.topics.cmd_vel
        if self.params.twist_stamped:
            msg = conv.twist_stamped_msg(
                linear_mps, angular_radps, self.params.base_frame, self._now(), self._ts
            )
            self._publish(topic, conv.TWIST_STAMPED, msg)
        else:
            self._publish(topic, conv.TWIST, conv.twist_msg(linear_mps, angular_radps, self._ts))

    def stop(self) -> None:
        self.command_velocity(0.0, 0.0)

    def is_bumped(self) -> bool:
        """The bumper topic's latest value; False when no bumper topic is configured."""
        topic = self.params.topics.bumper
        if not topic:
            return False
        with self._lock:
            if topic not in self._latest:
                return False
        return conv.bool_from_msg(self._decode(topic))

    def now_s(self) -> float:
        return self._now()

    # ------------------------------------------------------------------ outputs
    def publish_tick(
        self, blackboard: Mapping[str, Any], root: py_trees.behaviour.Behaviour
    ) -> None:
        """After a tick: /map and frontier markers (the chosen frontier's centroid and goal,
        and every frontier cell of the grid) at map_rate_hz, the tree at tree_rate_hz."""
        now = self._now()
        t, p = self.params.topics, self.params
        if now >= self._next_map_s:
            self._next_map_s = now + 1.0 / p.map_rate_hz
            grid = blackboard.get(keys.MAP_OCCUPANCY)
            if grid is not None:
                msg = conv.occupancy_grid_msg(grid, now, p.map_frame, self._ts)
                self._publish(t.map, conv.OCCUPANCY_GRID, msg)
                points = _frontier_points(blackboard.get(keys.EXPLORE_GOAL))
                markers = conv.frontier_markers(
                    points, now, p.map_frame, self._ts, cells_xy_m=frontier_cells_xy_m(grid)
                )
                self._publish(t.frontiers, conv.MARKER_ARRAY, markers)
        if now >= self._next_tree_s:
            self._next_tree_s = now + 1.0 / p.tree_rate_hz
            self._publish(t.tree, conv.STRING, conv.json_string_msg(tree_snapshot(root, now)))

    def place_observed(self, place: ObservedPlace, blackboard: dict[str, object]) -> None:
        """Recorder: the panorama, the place classification (JSON) and the semantic map."""
        t, p = self.params.topics, self.params
        now = self._now()
        pano = conv.image_from_rgb(place.panorama, p.base_frame, place.stamp_s, "rgb8", self._ts)
        self._publish(t.panorama, conv.IMAGE, pano)
        self._publish(t.place, conv.STRING, conv.json_string_msg(place_payload(place), self._ts))
        semantic = blackboard.get(keys.MAP_SEMANTIC)
        if semantic is not None:
            markers = conv.semantic_map_markers(semantic, now, p.map_frame, typestore=self._ts)  # type: ignore[arg-type]
            self._publish(t.semantic_map, conv.MARKER_ARRAY, markers)

    def mission_finished(self, blackboard: dict[str, object]) -> None:
        """Recorder: stop the base and publish the final map."""
        self.stop()
        self._next_map_s = -math.inf
        grid = blackboard.get(keys.MAP_OCCUPANCY)
        if grid is not None:
            msg = conv.occupancy_grid_msg(grid, self._now(), self.params.map_frame, self._ts)  # type: ignore[arg-type]
            self._publish(self.params.topics.map, conv.OCCUPANCY_GRID, msg)


def place_payload(place: ObservedPlace) -> dict[str, Any]:
    """The place classification JSON: index, stamp_s, pose {x, y, yaw}, label,
    distribution {category: p}."""
    return {
        "index": place.index,
        "stamp_s": place.stamp_s,
        "pose": {"x": place.pose.x_m, "y": place.pose.y_m, "yaw": place.pose.yaw_rad},
        "label": place.label,
        "distribution": {c: float(v) for c, v in zip(CATEGORIES, place.probabilities, strict=True)},
    }


def frontier_cells_xy_m(grid: OccupancyGrid) -> np.ndarray:
    """(N, 2) float64 [m, map frame]: the centres of the grid's frontier cells (free cells
    with an unknown 4-neighbour), what the frontier cell markers show."""
    rows, cols = np.nonzero(frontier_mask(grid.free_mask(), grid.unknown_mask()))
    return grid.geometry.cell_to_world(rows, cols).reshape(-1, 2).astype(np.float64)


def _frontier_points(goal: Any) -> np.ndarray:
    """(2, 2) [m, map frame]: the chosen frontier's centroid and its goal; (0, 2) when there
    is no goal (EXPLORE_GOAL holds a ScoredFrontier or None)."""
    frontier = getattr(goal, "frontier", None)
    if frontier is None:
        return np.zeros((0, 2))
    return np.array([frontier.centroid_xy_m, frontier.goal_xy_m], dtype=np.float64)
