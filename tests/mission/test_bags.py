"""A mission bag is a standard rosbag2 MCAP folder; reading it back gives what was written,
and bad bags are read to the end with their problems counted."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from mapping.geometry import Odometry, Pose2D
from mapping.occupancy import OccupancyGrid
from mapping.semantic import PlaceObservation, RoomBelief
from mapping.semantic_map import SemanticMap
from mission.backends.ros2 import conversions as conv
from mission.bags import BagError, BagTopics, BagWriter, read_bag
from mission.bags.reader import (
    MISSING_TOPIC,
    OUT_OF_ORDER,
    TF_GAP,
    UNDECODABLE,
    UNKNOWN_ENCODING,
)
from perception.categories import CATEGORIES
from perception.sensors import CameraIntrinsics, CameraMount, LaserScan, RgbdFrame


def _frame(stamp_s: float, seed: int) -> RgbdFrame:
    rng = np.random.default_rng(seed)
    intr = CameraIntrinsics.from_fov(16, 12, 58.0)
    rgb = rng.integers(0, 256, (12, 16, 3), dtype=np.uint8)
    depth = (rng.integers(0, 4000, (12, 16)).astype(np.float32) / np.float32(1000.0)).astype(
        np.float32
    )
    return RgbdFrame(rgb, depth, intr, CameraMount(), stamp_s)


def _scan(stamp_s: float) -> LaserScan:
    ranges = np.array([1.0, 2.0, np.inf, 1.5], dtype=np.float32)
    return LaserScan(-0.75, 0.75, 0.5, 0.25, 3.5, ranges, stamp_s)


def _grid() -> OccupancyGrid:
    grid = OccupancyGrid.growing(0.1)
    grid.update(_scan(0.0), Pose2D(0.3, -0.2, 0.5))
    return grid


def _semantic(grid: OccupancyGrid) -> SemanticMap:
    g = grid.geometry
    rooms = grid.free_mask().astype(np.int32)
    categories = np.where(rooms > 0, CATEGORIES.index("laboratory"), -1).astype(np.int16)
    p = np.full(8, 0.05)
    p[CATEGORIES.index("laboratory")] = 0.65
    place = PlaceObservation(Pose2D(0.3, -0.2, 0.5), p)
    beliefs = {1: RoomBelief(1, place.probabilities, (place,))}
    return SemanticMap(g, rooms, beliefs, categories, np.zeros(g.shape, bool), (place,))


def _record(path: Path) -> dict[str, object]:
    """A short mission: 3 steps of every stream; returns what was written."""
    frames = [_frame(0.5 * i, i) for i in range(3)]
    odoms = [Odometry(Pose2D(0.1 * i, 0.0, 0.05 * i), 0.2, 0.1, 0.5 * i) for i in range(3)]
    grid = _grid()
    smap = _semantic(grid)
    with BagWriter(path) as bag:
        for i in range(3):
            t = 0.5 * i
            bag.write_frame(frames[i])
            bag.write_odometry(odoms[i])
            bag.write_transforms(
                [
                    conv.Transform2D("map", "odom", Pose2D(0.0, 0.0, 0.0), t),
                    conv.Transform2D("odom", "base_link", odoms[i].pose_odom, t),
                ]
            )
            bag.write_scan(_scan(t))
        bag.write_map(grid, 1.0)
        bag.write_semantic_map(smap, 1.0)
        bag.write_json("/semantic_explorer/place", {"place": 0, "label": "laboratory"}, 1.0)
        bag.write_frontiers("/frontiers", [(1.0, 2.0)], 1.0)
    return {"frames": frames, "odoms": odoms, "grid": grid, "semantic": smap}


def test_bag_is_a_standard_rosbag2_mcap_folder(tmp_path: Path) -> None:
    _record(tmp_path / "bag")
    files = sorted(p.name for p in (tmp_path / "bag").iterdir())
    assert "metadata.yaml" in files and any(f.endswith(".mcap") for f in files)
    with Reader(tmp_path / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert reader.message_count == 22
    assert counts == {
        "/camera/color/image_raw": 3,
        "/camera/depth/image_raw": 3,
        "/camera/color/camera_info": 3,
        "/odom": 3,
        "/tf": 3,
        "/scan": 3,
        "/map": 1,
        "/semantic_map": 1,
        "/semantic_explorer/place": 1,
        "/frontiers": 1,
    }
    text = (tmp_path / "bag" / "metadata.yaml").read_text()
    assert "storage_identifier: mcap" in text and "version: 9" in text
    # /map is offered latched (transient local), as map servers do, so a replay latches it.
    assert text.count("durability: transient_local") == 2  # /map and /semantic_map


def test_mcap_package_reads_ros2_cdr_messages(tmp_path: Path) -> None:
    _record(tmp_path / "bag")
    (mcap_file,) = (tmp_path / "bag").glob("*.mcap")
    with mcap_file.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        assert {s.name for s in summary.schemas.values()} >= {
            conv.IMAGE,
            conv.ODOMETRY,
            conv.TF_MESSAGE,
            conv.OCCUPANCY_GRID,
            conv.MARKER_ARRAY,
        }
        topics = [channel.topic for _, channel, _ in reader.iter_messages()]
    assert len(topics) == 22
    # The raw MCAP payload decodes with the ROS 2 definitions.
    with mcap_file.open("rb") as f:
        odoms = [
            conv.odometry_from_msg(conv.from_cdr(message.data, schema.name))
            for schema, _, message in make_reader(f).iter_messages(topics=["/odom"])
            if schema is not None
        ]
    assert [o.stamp_s for o in odoms] == [0.0, 0.5, 1.0]
    assert all(o.linear_mps == pytest.approx(0.2) for o in odoms)


def test_bag_write_read_equality(tmp_path: Path) -> None:
    written = _record(tmp_path / "bag")
    messages, problems = read_bag(tmp_path / "bag")
    got: dict[str, list[conv.Msg]] = {}
    stamps: dict[str, list[float]] = {}
    for m in messages:
        got.setdefault(m.topic, []).append(m.value)
        stamps.setdefault(m.topic, []).append(m.stamp_s)
    assert not problems and problems.lines() == []
    frames = written["frames"]
    assert isinstance(frames, list)
    for i, frame in enumerate(frames):
        np.testing.assert_array_equal(got["/camera/color/image_raw"][i], frame.rgb)
        np.testing.assert_array_equal(got["/camera/depth/image_raw"][i], frame.depth_m)
        assert got["/camera/color/camera_info"][i] == frame.intrinsics
    assert stamps["/camera/color/image_raw"] == [0.0, 0.5, 1.0]
    odoms = written["odoms"]
    assert isinstance(odoms, list)
    for a, b in zip(odoms, got["/odom"], strict=True):
        assert (b.pose_odom.x_m, b.linear_mps, b.stamp_s) == (a.pose_odom.x_m, 0.2, a.stamp_s)
        assert b.pose_odom.yaw_rad == pytest.approx(a.pose_odom.yaw_rad, abs=1e-12)
    last_tf = got["/tf"][-1]
    assert [(t.parent_frame, t.child_frame) for t in last_tf] == [
        ("map", "odom"),
        ("odom", "base_link"),
    ]
    assert last_tf[1].pose.x_m == pytest.approx(0.2)
    np.testing.assert_array_equal(got["/scan"][0].ranges, _scan(0.0).ranges)
    grid = written["grid"]
    assert isinstance(grid, OccupancyGrid)
    geometry, values = got["/map"][0]
    assert geometry == grid.geometry
    np.testing.assert_array_equal(values, grid.to_ros())
    smap = written["semantic"]
    assert isinstance(smap, SemanticMap)
    cats = conv.categories_from_markers(got["/semantic_map"][0], smap.geometry)
    np.testing.assert_array_equal(cats, smap.categories)
    assert got["/semantic_explorer/place"] == [{"place": 0, "label": "laboratory"}]
    np.testing.assert_array_equal(conv.frontiers_from_markers(got["/frontiers"][0]), [[1.0, 2.0]])


def test_topic_selection_and_custom_names(tmp_path: Path) -> None:
    topics = BagTopics(odom="/robot/odom", scan="/robot/scan")
    with BagWriter(tmp_path / "bag", topics) as bag:
        bag.write_odometry(Odometry(Pose2D(1.0, 2.0, 0.0), 0.0, 0.0, 1.0))
        bag.write_scan(_scan(1.0))
    messages, problems = read_bag(tmp_path / "bag", ["/robot/scan"])
    assert [m.topic for m in messages] == ["/robot/scan"]
    assert not problems


def _bad_bag(path: Path) -> None:
    """Odometry whose header stamps go back twice (stored in arrival order), a YUV image, a
    garbage scan, TF with a 2.5 s gap; no /map, /semantic_map, camera_info or depth topics."""
    ts = conv.typestore_for()
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with writer:
        odom = writer.add_connection("/odom", conv.ODOMETRY, typestore=ts)
        image = writer.add_connection("/camera/color/image_raw", conv.IMAGE, typestore=ts)
        scan = writer.add_connection("/scan", conv.LASER_SCAN, typestore=ts)
        tf = writer.add_connection("/tf", conv.TF_MESSAGE, typestore=ts)
        for arrival, t in enumerate((1.0, 2.0, 1.5, 3.0, 2.9)):
            msg = conv.odometry_msg(Odometry(Pose2D(t, 0.0, 0.0), 0.0, 0.0, t), typestore=ts)
            writer.write(odom, conv.stamp_ns(1.0 + arrival), conv.to_cdr(msg, conv.ODOMETRY, ts))
        for t, enc in ((1.0, "rgb8"), (2.0, "yuv422"), (3.0, "yuv422")):
            msg = conv.image_from_rgb(np.zeros((2, 2, 3), np.uint8), "cam", t, typestore=ts)
            msg.encoding = enc
            writer.write(image, conv.stamp_ns(t), conv.to_cdr(msg, conv.IMAGE, ts))
        good_scan = conv.to_cdr(conv.laser_scan_msg(_scan(1.0), typestore=ts), conv.LASER_SCAN, ts)
        writer.write(scan, conv.stamp_ns(1.0), good_scan)
        writer.write(scan, conv.stamp_ns(2.0), good_scan[:20])
        for t in (0.0, 0.5, 3.0):
            msg = conv.tf_message([conv.Transform2D("odom", "base_link", Pose2D(t, 0, 0), t)], ts)
            writer.write(tf, conv.stamp_ns(t), conv.to_cdr(msg, conv.TF_MESSAGE, ts))


def test_bad_bag_is_read_to_the_end_with_counts(tmp_path: Path) -> None:
    _bad_bag(tmp_path / "bad")
    messages, problems = read_bag(tmp_path / "bad", BagTopics())
    assert problems.counts[MISSING_TOPIC] == 4  # known before any message is read
    kept = list(messages)
    by_topic: dict[str, list[float]] = {}
    for m in kept:
        by_topic.setdefault(m.topic, []).append(m.stamp_s)
    assert by_topic["/odom"] == [1.0, 2.0, 3.0]
    assert by_topic["/camera/color/image_raw"] == [1.0]
    assert by_topic["/scan"] == [1.0]
    assert by_topic["/tf"] == [0.0, 0.5, 3.0]
    assert problems.counts == {
        MISSING_TOPIC: 4,
        OUT_OF_ORDER: 2,
        UNKNOWN_ENCODING: 2,
        UNDECODABLE: 1,
        TF_GAP: 1,
    }
    assert problems.skipped == 5
    lines = problems.lines()
    assert len(lines) == 8  # 4 missing topics, one line each for the other four problems
    assert any("/camera/color/image_raw: 2 ×" in ln and "'yuv422'" in ln for ln in lines)
    assert any(ln.startswith("/odom: 2 ×") for ln in lines)
    assert any(ln.startswith("/map:") and "not in the bag" in ln for ln in lines)
    assert any("/scan: 1 ×" in ln and "LaserScan" in ln for ln in lines)
    assert any("/tf: 1 ×" in ln and "base_link" in ln for ln in lines)


def test_static_transforms_are_latched(tmp_path: Path) -> None:
    rotation = CameraMount(pitch_rad=0.25).rotation_base_from_optical()
    msg = conv.static_transform_msg("base_link", "cam", np.array([0.1, 0.0, 0.5]), rotation, 0.0)
    with BagWriter(tmp_path / "bag") as bag:
        bag.write_static_transforms([msg], 0.0)
        with pytest.raises(BagError, match="at least one"):
            bag.write_static_transforms([], 0.0)
    (m,) = list(read_bag(tmp_path / "bag")[0])
    assert m.topic == "/tf_static" and m.msgtype == conv.TF_MESSAGE
    back = m.msg.transforms[0]
    assert back.child_frame_id == "cam" and back.transform.translation.z == 0.5
    np.testing.assert_allclose(
        conv.rotation_from_quaternion(back.transform.rotation), rotation, atol=1e-12
    )
    assert "durability: transient_local" in (tmp_path / "bag" / "metadata.yaml").read_text()


def test_bag_closed_after_an_error_keeps_what_was_written(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError), BagWriter(tmp_path / "bag") as bag:
        bag.write_scan(_scan(0.25))
        raise RuntimeError("mission crashed")
    messages, problems = read_bag(tmp_path / "bag")
    assert [m.stamp_s for m in messages] == [0.25] and not problems


def test_writer_and_reader_refuse_bad_paths(tmp_path: Path) -> None:
    (tmp_path / "exists").mkdir()
    with pytest.raises(BagError, match="exists"), BagWriter(tmp_path / "exists"):
        pass
    with pytest.raises(BagError, match="not a readable rosbag2"):
        read_bag(tmp_path / "exists")
    with pytest.raises(BagError, match="not open"):
        BagWriter(tmp_path / "never").write_scan(_scan(0.0))
    with pytest.raises(BagError, match="tf_gap_s"):
        read_bag(tmp_path / "exists", tf_gap_s=math.nan)
