"""Replay of bad or foreign bags: every problem is one line with a count, the replay goes to
the end and writes what it mapped; a robot's bag without place events still gives a map and
the places of its turns in place."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mapping.geometry import Odometry, Pose2D
from mapping.open_fronts import OpenFrontParams
from mapping.semantic_map import SemanticMapParams
from mission.backends.ros2 import conversions as conv
from mission.bags import BagError, BagTopics, BagWriter
from mission.bags.reader import (
    INCOMPLETE_PLACE,
    INVALID,
    MISSING_TOPIC,
    NO_POSE,
    OUT_OF_ORDER,
    TF_GAP,
    UNKNOWN_ENCODING,
)
from mission.cli import main
from mission.errors import UsageError
from mission.recording import mission_info
from mission.replay import load_topics, replay_bag, semantic_params
from perception.categories import CATEGORIES
from perception.sensors import CameraIntrinsics, CameraMount, LaserScan, RgbdFrame
from trees.exploration import TreeParams


class FakeClassifier:
    """Names every place 'office' and counts its calls."""

    def __init__(self) -> None:
        self.calls = 0

    def classify(self, views: object = None, panorama: object = None) -> object:
        self.calls += 1
        p = np.full(8, 0.01)
        p[CATEGORIES.index("office")] = 0.93

        class Result:
            probabilities = p
            label = "office"

        return Result()


def _room_scan(pose: Pose2D, stamp_s: float) -> LaserScan:
    """A 360° scan inside the 4 m × 4 m room [0, 4]²."""
    angles = -math.pi + np.arange(360) * (2 * math.pi / 360)
    ranges = []
    for a in angles + pose.yaw_rad:
        c, s = math.cos(a), math.sin(a)
        tx = ((4.0 - pose.x_m) / c) if c > 1e-9 else ((0.0 - pose.x_m) / c if c < -1e-9 else 1e9)
        ty = ((4.0 - pose.y_m) / s) if s > 1e-9 else ((0.0 - pose.y_m) / s if s < -1e-9 else 1e9)
        ranges.append(min(tx, ty))
    return LaserScan(
        -math.pi, math.pi, 2 * math.pi / 360, 0.1, 8.0, np.array(ranges, np.float32), stamp_s
    )


def _pose(k: int) -> Pose2D:
    return Pose2D(1.0 + 0.02 * k, 2.0, 0.0)


def _write_tf(bag: BagWriter, pose: Pose2D, t: float) -> None:
    bag.write_transforms([conv.Transform2D("odom", "base_link", pose, t)])


def test_a_bag_with_every_problem_is_read_to_the_end(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bad") as bag:
        for k in range(20):
            t = 0.1 * (k + 1)
            if 10 <= k < 13:  # then 2 s later: a TF gap
                continue
            _write_tf(bag, _pose(k), t + (2.0 if k >= 13 else 0.0))
            bag.write_scan(_room_scan(_pose(k), t + (2.0 if k >= 13 else 0.0)))
        old = conv.laser_scan_msg(_room_scan(_pose(0), 0.05))  # stamped before, logged after
        bag.write_message(BagTopics().scan, conv.LASER_SCAN, old, 0.05, log_time_s=4.5)
        img = conv.image_from_rgb(np.zeros((4, 4, 3), np.uint8), "cam", 5.0)
        img.encoding = "yuv422"
        bag.write_message(BagTopics().color, conv.IMAGE, img, 5.0)
    result = replay_bag(tmp_path / "bad", tmp_path / "out", classifier=FakeClassifier())
    report = result.report
    assert report["problems"][OUT_OF_ORDER] == 1
    assert report["problems"][UNKNOWN_ENCODING] == 1
    assert report["problems"][TF_GAP] == 1
    assert report["problems"][MISSING_TOPIC] >= 3  # odom, depth, camera_info, the events
    assert report["scans_integrated"] == 17 and report["places"] == 0
    lines = report["problem_lines"]
    assert any("/scan: 1 × messages older" in line for line in lines)
    assert any(
        "1 × messages with an unknown encoding" in line and "yuv422" in line for line in lines
    )
    assert len(lines) == len(set(lines))
    assert result.grid is not None and result.grid.occupied_mask().sum() > 50
    assert (tmp_path / "out" / "map.yaml").is_file() and (
        tmp_path / "out" / "report.json"
    ).is_file()


def test_bad_event_documents_are_counted_and_the_map_is_kept(tmp_path: Path) -> None:
    """Our JSON events with wrong contents: mission events with a negative and a tiny resolution, a
    scan_geometry without its angles, a scan_clearing with a negative range, a place event
    whose annotated_after_scan_ns is a string. Each is one INVALID line; nothing stops."""
    t = BagTopics()
    with BagWriter(tmp_path / "events") as bag:
        bag.write_json(t.mission, {"resolution_m": -0.05}, 0.05)
        bag.write_json(t.mission, {"resolution_m": 1e-5}, 0.05)  # billions of cells
        bag.write_json(t.scan_geometry, {"angle_min": 0.0}, 0.05)
        for k in range(10):
            stamp = 0.1 * (k + 1)
            _write_tf(bag, _pose(k), stamp)
            if k == 4:
                doc = {"stamp_ns": conv.stamp_ns(stamp), "beams": [0], "clear_from_m": [-1.0]}
                bag.write_json(t.scan_clearing, doc, stamp)
            bag.write_scan(_room_scan(_pose(k), stamp))
        place = {"index": 0, "view_stamps_ns": [], "annotated_after_scan_ns": "soon"}
        bag.write_json(t.place, place, 1.05)
    report = replay_bag(tmp_path / "events", tmp_path / "out", classifier=FakeClassifier()).report
    lines = report["problem_lines"]
    assert report["problems"][INVALID] == 5, lines
    assert any("resolution_m -0.05" in line for line in lines)
    assert any("resolution_m 1e-05 must be in 0.01..0.5 m" in line for line in lines)
    assert any("scan_geometry event" in line for line in lines)
    assert any("clear_from_m" in line and "≥ 0" in line for line in lines)
    assert any("annotated_after_scan_ns 'soon'" in line for line in lines)
    assert report["scans_integrated"] == 10  # the clearing was dropped, not its scan
    assert report["problems"][INCOMPLETE_PLACE] == 1  # the place event names no pose
    assert (tmp_path / "out" / "map.pgm").is_file()


def test_scans_without_a_pose_are_skipped_and_counted(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "nopose") as bag:
        for k in range(5):
            bag.write_scan(_room_scan(_pose(k), 0.1 * (k + 1)))  # before any pose
        for k in range(5, 10):
            t = 0.1 * (k + 1)
            _write_tf(bag, _pose(k), t)
            bag.write_scan(_room_scan(_pose(k), t))
    report = replay_bag(tmp_path / "nopose", tmp_path / "out", classifier=FakeClassifier()).report
    assert report["problems"][NO_POSE] == 5 and report["scans_integrated"] == 5
    assert report["skipped_messages"] == 5


def test_topics_of_another_message_type_are_one_line_before_anything_is_written(
    tmp_path: Path,
) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        for k in range(3):
            _write_tf(bag, _pose(k), 0.1 * (k + 1))
            bag.write_scan(_room_scan(_pose(k), 0.1 * (k + 1)))
    swapped = BagTopics(scan="/tf")  # as a --topics file with `scan: /tf` gives
    with pytest.raises(BagError, match="'/tf' \\(the scan stream\\) holds tf2_msgs/msg/TFMessage"):
        replay_bag(tmp_path / "bag", tmp_path / "out", topics=swapped, classifier=FakeClassifier())
    assert not (tmp_path / "out").exists()


def _frame(yaw: float, t: float) -> RgbdFrame:
    rng = np.random.default_rng(int(yaw * 1000) % 2**31)
    intr = CameraIntrinsics.from_fov(320, 240, 58.0)
    rgb = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    return RgbdFrame(rgb, np.full((240, 320), 2.0, np.float32), intr, CameraMount(), t)


def _turn_bag(path: Path, scan_nan: bool = False) -> None:
    """Odometry only (no TF), colour images at 5°-steps of a full turn, no place events."""
    with BagWriter(path) as bag:
        t = 0.0
        for k in range(80):  # 0..395°: a full turn and a bit
            t += 0.1
            yaw = math.remainder(math.radians(5.0 * k), 2 * math.pi)
            pose = Pose2D(2.0, 2.0, yaw)
            bag.write_odometry(Odometry(pose, 0.0, 0.5, t))
            scan = _room_scan(pose, t)
            if scan_nan:  # a laser that returned nothing usable
                scan = replace(scan, ranges=np.full_like(scan.ranges, np.nan))
            bag.write_scan(scan)
            if k % 3 == 0 or k % 9 == 0:
                bag.write_frame(_frame(yaw, t))
        bag.write_odometry(Odometry(Pose2D(2.0, 2.0, 0.0), 0.0, 0.0, t + 0.1))


def test_a_robot_bag_without_place_events_gives_its_turn_in_place(tmp_path: Path) -> None:
    _turn_bag(tmp_path / "robot")
    classifier = FakeClassifier()
    report = replay_bag(tmp_path / "robot", tmp_path / "out", classifier=classifier).report
    assert report["places_from"] == "turns"
    assert report["places"] == 1 and classifier.calls == 1 and report["labels"] == ["office"]
    assert report["scans_integrated"] == 80
    assert (tmp_path / "out" / "places" / "000" / "view_7.png").is_file()


def test_a_place_where_no_scan_mapped_anything_is_counted_and_the_maps_written(
    tmp_path: Path,
) -> None:
    _turn_bag(tmp_path / "nan", scan_nan=True)
    report = replay_bag(tmp_path / "nan", tmp_path / "out", classifier=FakeClassifier()).report
    assert report["places"] == 0 and report["problems"][INCOMPLETE_PLACE] == 1
    assert any("outside the map" in line for line in report["problem_lines"])
    assert (tmp_path / "out" / "report.json").is_file()


def test_topics_file_renames_and_bad_keys_are_one_line(tmp_path: Path) -> None:
    good = tmp_path / "topics.yaml"
    good.write_text("scan: /base_scan\nframes: {base: base_footprint}\n")
    topics, frames = load_topics(good)
    assert topics.scan == "/base_scan" and frames.base == "base_footprint"
    bad = tmp_path / "bad.yaml"
    bad.write_text("laser: /scan\n")
    with pytest.raises(UsageError, match="unknown key 'laser'"):
        load_topics(bad)
    bad.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(UsageError, match="cannot read it"):
        load_topics(bad)


def test_a_folder_that_is_not_a_bag_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(BagError):
        replay_bag(tmp_path, tmp_path / "out", classifier=FakeClassifier())
    assert main(["replay", str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 1
    (tmp_path / "metadata.yaml").write_bytes(b"\xff\xfe\x00binary")  # not even text
    with pytest.raises(BagError, match="not a readable rosbag2 folder"):
        replay_bag(tmp_path, tmp_path / "out", classifier=FakeClassifier())


def test_contact_events_mark_the_replayed_grid_and_a_bad_one_is_one_line(tmp_path: Path) -> None:
    t = BagTopics()
    with BagWriter(tmp_path / "contacts") as bag:
        bag.write_json(t.mission, {"resolution_m": 0.05}, 0.05)
        for k in range(10):
            stamp = 0.1 * (k + 1)
            _write_tf(bag, _pose(k), stamp)
            bag.write_scan(_room_scan(_pose(k), stamp))
            if k == 3:  # the bumper met something the scans then pass through
                bag.write_json(t.contact, {"points_m": [[2.5, 2.0], [2.5, 2.05]]}, stamp)
            if k == 6:
                bag.write_json(t.contact, {"points_m": "here"}, stamp)
    result = replay_bag(tmp_path / "contacts", tmp_path / "out", classifier=FakeClassifier())
    lines = result.report["problem_lines"]
    assert result.report["problems"][INVALID] == 1, lines  # (the bag lacks images: missing)
    ours = [line for line in lines if line.startswith(f"{t.contact}:")]
    assert len(ours) == 1 and "contact event" in ours[0], lines
    grid = result.grid
    assert grid is not None and grid.contacts.tolist() == [[2.5, 2.0], [2.5, 2.05]]
    cells = grid.geometry.world_to_cell(grid.contacts[:, 0], grid.contacts[:, 1])
    assert grid.occupied_mask()[cells[:, 0], cells[:, 1]].all()
    beside = grid.geometry.world_to_cell(2.5, 1.8)
    assert grid.free_mask()[beside[0], beside[1]]  # the scans cleared the room around them


def test_the_semantic_map_params_travel_in_the_mission_event(tmp_path: Path) -> None:
    fronts = OpenFrontParams(enabled=False, max_gap_m=3.0)
    params = TreeParams(semantic_map=SemanticMapParams(doorway_radius_m=0.4, fronts=fronts))
    info = mission_info(params, "default", 0, 0.2)
    assert semantic_params(json.loads(json.dumps(info["semantic_map"]))) == params.semantic_map
    recorded_before_fronts = {k: v for k, v in info["semantic_map"].items() if k != "fronts"}
    assert semantic_params(recorded_before_fronts).fronts == OpenFrontParams(enabled=False)
    t = BagTopics()
    with BagWriter(tmp_path / "bad") as bag:
        bag.write_json(t.mission, {"resolution_m": 0.05, "semantic_map": {"rooms": 3}}, 0.05)
        bag.write_json(t.mission, {"semantic_map": {"doorway_radius_m": -1.0}}, 0.06)
        for k in range(5):
            stamp = 0.1 * (k + 1)
            _write_tf(bag, _pose(k), stamp)
            bag.write_scan(_room_scan(_pose(k), stamp))
    report = replay_bag(tmp_path / "bad", tmp_path / "out", classifier=FakeClassifier()).report
    text = " ".join(report["problem_lines"])
    assert report["problems"][INVALID] == 2, report["problem_lines"]
    assert "semantic_map {'rooms': 3}" in text, text
    assert "doorway_radius_m -1.0" in text
