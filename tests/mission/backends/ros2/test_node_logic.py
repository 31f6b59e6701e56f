"""The node's caching and port logic without rclpy: callbacks store bytes, ticks decode them;
stale or missing data is refused by name; commands and outputs are published as messages."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
import pytest

from behaviours import keys
from behaviours.ports import Base, Camera, Clock, ObservedPlace, PoseSource, Recorder
from mapping.geometry import Odometry, Pose2D
from mapping.occupancy import OccupancyGrid
from mission.backends.ros2 import conversions as conv
from mission.backends.ros2.errors import Ros2Error
from mission.backends.ros2.ports import (
    NodeParams,
    NodeTopics,
    Ros2Ports,
    SensorNotReady,
    load_params,
    publications,
    subscriptions,
    tree_snapshot,
)
from perception.categories import CATEGORIES
from perception.sensors import CameraIntrinsics, LaserScan

PARAMS_YAML = Path(__file__).resolve().parents[4] / "mission/backends/ros2/params.yaml"


class Harness:
    def __init__(self, params: NodeParams | None = None) -> None:
        self.t = 10.0
        self.sent: list[tuple[str, str, Any]] = []
        self.params = params or NodeParams()
        self.ports = Ros2Ports(self.params, lambda *m: self.sent.append(m), lambda: self.t)

    def feed(self, topic: str, msg: Any, msgtype: str) -> None:
        self.ports.on_message(topic, conv.to_cdr(msg, msgtype))

    def feed_camera(self, stamp_s: float, size: tuple[int, int] = (8, 6)) -> None:
        w, h = size
        t = self.params.topics
        rgb = np.arange(w * h * 3, dtype=np.uint8).reshape(h, w, 3)
        self.feed(t.color, conv.image_from_rgb(rgb, "cam", stamp_s), conv.IMAGE)
        depth = np.full((h, w), 1.5, np.float32)
        self.feed(t.depth, conv.image_from_depth(depth, "cam", stamp_s), conv.IMAGE)
        info = conv.camera_info_from_intrinsics(CameraIntrinsics.from_fov(w, h, 58.0), "cam", 0)
        self.feed(t.camera_info, info, conv.CAMERA_INFO)

    def feed_tf(self, parent: str, child: str, pose: Pose2D, stamp_s: float) -> None:
        msg = conv.tf_message([conv.Transform2D(parent, child, pose, stamp_s)])
        self.feed(self.params.topics.tf, msg, conv.TF_MESSAGE)


def test_the_ports_implement_every_protocol() -> None:
    ports = Harness().ports
    for protocol in (Camera, Base, PoseSource, Clock, Recorder):
        assert isinstance(ports, protocol), protocol


def test_callbacks_only_store_bytes_and_ticks_decode_them() -> None:
    h = Harness()
    h.ports.on_message(h.params.topics.color, b"not a message")  # no decoding in the callback
    with pytest.raises(Ros2Error, match="sensor_msgs/msg/Image"):
        h.ports.capture()
    h.feed_camera(9.9)
    frame = h.ports.capture()
    assert frame.rgb.shape == (6, 8, 3) and frame.rgb[0, 0, 2] == 2
    assert np.allclose(frame.depth_m, 1.5) and frame.stamp_s == pytest.approx(9.9)
    depth = h.ports.capture_depth()
    assert depth.intrinsics.width == 8 and depth.mount.z_m == 0.5


def test_missing_and_stale_data_are_named() -> None:
    h = Harness()
    missing = h.ports.missing()
    assert "/camera/color/image_raw" in missing and any(
        "map -> odom -> base_link" in m for m in missing
    )
    with pytest.raises(SensorNotReady, match="no message on /camera/depth/image_raw"):
        h.ports.capture_depth()
    h.feed_camera(9.0)  # 1 s old, max_age_s 0.5
    with pytest.raises(SensorNotReady, match="1.00 s old"):
        h.ports.capture()
    assert isinstance(SensorNotReady("x"), RuntimeError)  # the runner ends the mission with it


def test_pose_is_the_tf_chain_from_separate_messages() -> None:
    h = Harness()
    h.feed_tf("map", "odom", Pose2D(1.0, 0.0, math.pi / 2), 5.0)
    h.feed_tf("odom", "base_link", Pose2D(2.0, 0.0, 0.0), 9.95)
    h.feed_tf("odom", "base_link", Pose2D(1.0, 0.0, 0.0), 9.9)  # older: ignored
    pose = h.ports.pose_map()
    assert (pose.x_m, pose.y_m, pose.yaw_rad) == pytest.approx((1.0, 2.0, math.pi / 2))
    no_slam = Harness(NodeParams(use_map_frame=False))
    no_slam.feed_tf("odom", "base_link", Pose2D(2.0, 0.0, 0.0), 9.95)
    assert no_slam.ports.pose_map().x_m == pytest.approx(2.0)
    h.feed_camera(9.95)
    assert h.ports.missing() == []


def test_odometry_and_bumper() -> None:
    h = Harness(NodeParams(topics=NodeTopics(bumper="/bumper")))
    h.feed(
        "/odom", conv.odometry_msg(Odometry(Pose2D(1.0, 2.0, 0.3), 0.2, -0.1, 9.9)), conv.ODOMETRY
    )
    odom = h.ports.odometry()
    assert odom.pose_odom.x_m == 1.0 and odom.linear_mps == pytest.approx(0.2)
    assert h.ports.is_bumped() is False  # nothing received yet
    h.feed("/bumper", conv.new_message("std_msgs/msg/Bool", data=True), "std_msgs/msg/Bool")
    assert h.ports.is_bumped() is True
    assert Harness().ports.is_bumped() is False  # no bumper topic configured


@pytest.mark.parametrize("stamped", [False, True])
def test_velocity_commands_are_published(stamped: bool) -> None:
    h = Harness(NodeParams(twist_stamped=stamped))
    h.ports.command_velocity(0.3, -0.5)
    h.ports.stop()
    assert [s[0] for s in h.sent] == ["/cmd_vel", "/cmd_vel"]
    topic, msgtype, msg = h.sent[0]
    assert msgtype == publications(h.params)[topic]
    twist = conv.from_cdr(conv.to_cdr(msg, msgtype), msgtype)
    twist = twist.twist if stamped else twist
    assert twist.linear.x == pytest.approx(0.3) and twist.angular.z == pytest.approx(-0.5)
    with pytest.raises(Ros2Error, match="nan"):
        h.ports.command_velocity(float("nan"), 0.0)


def test_outputs_are_published_at_their_rates() -> None:
    h = Harness()
    grid = OccupancyGrid.growing(0.1)
    scan = LaserScan(-1.0, 1.0, 0.01, 0.1, 4.0, np.full(201, 2.0, np.float32), 0.0)
    grid.update(scan, Pose2D(0.0, 0.0, 0.0))  # a wedge: free inside, frontier along its sides
    root = py_trees.behaviours.Success(name="Mission")
    root.tick_once()
    for step in range(11):  # 1 s at 10 Hz: /map at 1 Hz (twice: t=0 and t=1), tree at 2 Hz
        h.t = 10.0 + 0.1 * step
        h.ports.publish_tick({keys.MAP_OCCUPANCY: grid}, root)
    topics = [s[0] for s in h.sent]
    assert topics.count("/map") == 2 and topics.count("/semantic_explorer/frontiers") == 2
    assert topics.count("/semantic_explorer/tree") == 3
    tree = conv.json_from_string_msg(next(s[2] for s in h.sent if s[0].endswith("tree")))
    assert tree["status"] == "SUCCESS" and tree["nodes"][0]["name"] == "Mission"
    _, values = conv.occupancy_values_from_msg(next(s[2] for s in h.sent if s[0] == "/map"))
    assert np.array_equal(values, grid.to_ros())
    # Every frontier cell (free, next to unknown) is a marker point; no goal yet: DELETE.
    markers = next(s[2] for s in h.sent if s[0].endswith("frontiers"))
    cells = conv.frontiers_from_markers(markers, conv.FRONTIER_CELLS_NS)
    rows, cols = np.nonzero(grid.free_mask())
    free_xy = grid.geometry.cell_to_world(rows, cols)
    assert 0 < len(cells) < len(free_xy)
    assert {tuple(c) for c in cells} <= {tuple(c) for c in free_xy}
    assert markers.markers[0].ns == conv.FRONTIER_NS
    assert markers.markers[0].action == markers.markers[0].DELETE


def test_a_place_publishes_panorama_and_classification() -> None:
    h = Harness()
    p = np.full(8, 0.02)
    p[CATEGORIES.index("corridor")] = 0.86
    place = ObservedPlace(
        3, Pose2D(1, 2, 0), (), np.zeros((4, 16, 3), np.uint8), None, p, "corridor", 9.0
    )
    h.ports.place_observed(place, {})
    sent = {s[0]: s[2] for s in h.sent}
    payload = conv.json_from_string_msg(sent["/semantic_explorer/place"])
    assert payload["label"] == "corridor" and payload["index"] == 3
    assert payload["distribution"]["corridor"] == pytest.approx(0.86)
    assert conv.rgb_from_image(sent["/semantic_explorer/panorama"]).shape == (4, 16, 3)


def test_the_shipped_params_file_loads_and_bad_keys_are_named(tmp_path: Path) -> None:
    params = load_params(PARAMS_YAML)
    assert params.topics.depth == "/camera/aligned_depth_to_color/image_raw"
    assert set(subscriptions(params)) >= {"/tf", "/odom", "/camera/color/camera_info"}
    bad = tmp_path / "p.yaml"
    bad.write_text("semantic_explorer:\n  ros__parameters:\n    tick_rate: 5\n")
    with pytest.raises(Ros2Error, match="unknown parameter 'tick_rate'"):
        load_params(bad)
    bad.write_text("semantic_explorer:\n  ros__parameters:\n    tick_rate_hz: -1\n")
    with pytest.raises(Ros2Error, match="tick_rate_hz -1"):
        load_params(bad)
    for mount in ("3", "[a, 1, 2, 3, 4]", "'12345'"):
        bad.write_text(f"semantic_explorer:\n  ros__parameters:\n    camera_mount: {mount}\n")
        with pytest.raises(Ros2Error, match="camera_mount .* must be 5 numbers"):
            load_params(bad)
    bad.write_bytes(b"\xff\xfe binary")
    with pytest.raises(Ros2Error, match="cannot read it"):
        load_params(bad)


def test_tree_snapshot_lists_every_node() -> None:
    root = py_trees.composites.Sequence(
        "Root", memory=False, children=[py_trees.behaviours.Running("A")]
    )
    root.tick_once()
    snap = tree_snapshot(root, 1.5)
    assert snap["tip"] == "A" and [n["depth"] for n in snap["nodes"]] == [0, 1]


def test_without_ros2_the_command_says_what_to_install(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    # Hide any installed rclpy behind one that fails to import, so this runs everywhere.
    (tmp_path / "rclpy").mkdir()
    (tmp_path / "rclpy" / "__init__.py").write_text("raise ImportError('no rclpy')\n")
    root = Path(__file__).resolve().parents[4]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(root)])}
    done = subprocess.run(
        [sys.executable, "-m", "mission.cli", "ros2", "run", "--params", str(PARAMS_YAML)],
        capture_output=True, text=True, check=False, env=env,
    )  # fmt: skip
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and "source /opt/ros" in lines[0]


def test_the_node_builds_its_tree_from_the_mission_config_it_names(tmp_path: Path) -> None:
    from mission.commands.ros2_cmd import node_tree_params
    from trees.exploration import TreeParams

    assert node_tree_params(load_params(PARAMS_YAML)) == TreeParams()
    config = tmp_path / "mission.yaml"
    config.write_text(
        "mission: {world: office:3}\nexploration: {strategy: nearest}\n"
        "semantic_map: {doorway_radius_m: 0.8}\n"
    )
    tree = node_tree_params(NodeParams(mission_config=str(config)))
    assert tree.exploration.strategy == "nearest"
    assert tree.semantic_map.doorway_radius_m == 0.8
    assert tree.rotation == TreeParams().rotation


def test_a_bad_mission_config_or_model_is_named_before_ros2_is_needed(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    (tmp_path / "rclpy").mkdir()  # as above: no rclpy, whatever is installed
    (tmp_path / "rclpy" / "__init__.py").write_text("raise ImportError('no rclpy')\n")
    config = tmp_path / "mission.yaml"
    config.write_text("semantic_map: {door_max_width_m: -2}\n")
    root = Path(__file__).resolve().parents[4]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(root)])}
    cases = {
        f"mission_config: {str(config)!r}": "semantic_map.door_max_width_m -2",
        f"model: {str(tmp_path / 'none.safetensors')!r}": "none.safetensors' does not exist",
    }
    for entry, expected in cases.items():
        params = tmp_path / "params.yaml"
        params.write_text(f"semantic_explorer:\n  ros__parameters:\n    {entry}\n")
        done = subprocess.run(
            [sys.executable, "-m", "mission.cli", "ros2", "run", "--params", str(params)],
            capture_output=True, text=True, check=False, env=env,
        )  # fmt: skip
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert done.returncode == 1 and len(lines) == 1  # as `run --config` with that file
        assert expected in lines[0] and "source /opt/ros" not in lines[0]


def test_message_classes_resolve_with_rclpy() -> None:
    pytest.importorskip("rclpy")
    from mission.backends.ros2.node import message_class

    for msgtype in {**subscriptions(NodeParams()), **publications(NodeParams())}.values():
        assert message_class(msgtype).__name__ == msgtype.rsplit("/", 1)[1]


def test_a_real_laser_and_a_slam_map_become_ports_when_their_topics_are_set() -> None:
    from behaviours.ports import LaserSource, MapSource
    from mapping.geometry import GridGeometry
    from mapping.occupancy import OccupancyGrid

    assert Harness().ports.robot_ports().laser is None  # off by default: the virtual scan
    h = Harness(NodeParams(topics=NodeTopics(scan="/scan", slam_map="/slam/map")))
    ports = h.ports.robot_ports()
    assert isinstance(ports.laser, LaserSource) and isinstance(ports.map, MapSource)
    assert "/scan" in h.ports.missing() and "/slam/map" in h.ports.missing()
    scan = LaserScan(-1.0, 1.0, 1.0, 0.1, 8.0, np.array([1.0, np.inf, 2.5], np.float32), 9.9)
    h.feed("/scan", conv.laser_scan_msg(scan), conv.LASER_SCAN)
    got = h.ports.scan()
    np.testing.assert_array_equal(got.ranges, scan.ranges)
    assert got.range_max == pytest.approx(8.0)
    log_odds = np.zeros((4, 5), np.float32)
    log_odds[1, 2] = 3.0
    grid = OccupancyGrid(GridGeometry(0.05, 1.0, 2.0, 5, 4), log_odds)
    h.feed("/slam/map", conv.occupancy_grid_msg(grid, 9.0), conv.OCCUPANCY_GRID)
    slam = h.ports.occupancy()
    assert slam.geometry == grid.geometry
    np.testing.assert_array_equal(slam.occupied_mask(), grid.occupied_mask())
    h.t = 20.0  # the scan is now stale, the map is not held to an age
    with pytest.raises(SensorNotReady, match="/scan"):
        h.ports.scan()
    assert h.ports.occupancy().geometry == grid.geometry
    with pytest.raises(Ros2Error, match="slam_map '/map' is also topics.map"):
        NodeParams(topics=NodeTopics(slam_map="/map"))
