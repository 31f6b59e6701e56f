"""Place leaves: segment rooms, stitch, classify (fake classifier), annotate the map, record
(fake recorder)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import py_trees
import pytest
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.place import (
    AnnotateMap,
    ClassifyPlace,
    RecordPlace,
    SegmentRooms,
    StitchPanorama,
)
from behaviours.ports import ObservedPlace
from mapping.geometry import GridGeometry, Pose2D
from mapping.occupancy import OccupancyGrid
from mapping.semantic_map import SemanticMapParams, segment_layout
from perception.categories import CATEGORIES
from perception.cylindrical import view_from_strip
from perception.errors import ClassifierError
from perception.sensors import CameraIntrinsics, CameraMount, LaserScan, RgbdFrame

INTR = CameraIntrinsics.from_fov(160, 120, 58.0)


def _frames() -> list[RgbdFrame]:
    rng = np.random.default_rng(0)
    width = int(round(2 * math.pi * INTR.fx))
    strip = (rng.random((60, width // 8, 3)) * 255).astype(np.uint8)
    strip = np.repeat(np.repeat(strip, 8, axis=1)[:, :width], 6, axis=0)  # blocky texture
    views = [view_from_strip(strip, 180.0, INTR.fy, INTR, i * math.pi / 4) for i in range(8)]
    depth = np.ones((120, 160), np.float32)
    return [RgbdFrame(v, depth, INTR, CameraMount(), float(i)) for i, v in enumerate(views)]


@dataclass
class _Result:
    probabilities: np.ndarray
    label: str


class FakeClassifier:
    def __init__(self, category: str = "office", fail: bool = False) -> None:
        self.category, self.fail, self.calls = category, fail, 0

    def classify(self, views=None, panorama=None):  # type: ignore[no-untyped-def]
        self.calls += 1
        if self.fail:
            raise ClassifierError("view 3 is all black (max value 0)")
        p = np.full(8, 0.02)
        p[CATEGORIES.index(self.category)] = 0.86
        return _Result(p, self.category)


class FakeRecorder:
    def __init__(self) -> None:
        self.places: list[ObservedPlace] = []
        self.finished = 0

    def place_observed(self, place: ObservedPlace, blackboard: dict[str, object]) -> None:
        assert keys.MAP_SEMANTIC in blackboard
        self.places.append(place)

    def mission_finished(self, blackboard: dict[str, object]) -> None:
        self.finished += 1


def _board() -> py_trees.blackboard.Client:
    bb = py_trees.blackboard.Client(name="test")
    for key in (keys.PLACE_VIEWS, keys.PLACE_YAWS, keys.PLACE_POSE, keys.MAP_OCCUPANCY):
        bb.register_key(key=key, access=Access.WRITE)
    bb.set(keys.PLACE_VIEWS, _frames())
    bb.set(keys.PLACE_YAWS, [i * math.pi / 4 for i in range(8)])
    bb.set(keys.PLACE_POSE, Pose2D(1.0, 1.0, 0.0))
    grid = OccupancyGrid.fixed(GridGeometry(0.05, -1.0, -1.0, 80, 80))
    angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    scan = LaserScan(
        -math.pi, math.pi, angles[1] - angles[0], 0.05, 3.0, np.full(360, 1.5, np.float32)
    )
    grid.update(scan, Pose2D(1.0, 1.0, 0.0))
    bb.set(keys.MAP_OCCUPANCY, grid)
    return bb


def test_stitch_classify_annotate_record_a_place() -> None:
    _board()
    classifier, recorder = FakeClassifier("office"), FakeRecorder()
    segment, stitch, classify, annotate, record = (
        SegmentRooms(),
        StitchPanorama(),
        ClassifyPlace(),
        AnnotateMap(),
        RecordPlace(),
    )
    segment.setup()
    classify.setup(classifier=classifier)
    record.setup(recorder=recorder)
    for leaf in (segment, stitch, classify, annotate, record):
        leaf.tick_once()
        assert leaf.status == Status.SUCCESS, leaf.feedback_message
    assert stitch.bb.get(keys.PLACE_PANORAMA).shape[1] == int(round(2 * math.pi * INTR.fx))
    assert classify.feedback_message == "office (p = 0.86)"
    semantic = annotate.bb.get(keys.MAP_SEMANTIC)
    assert len(semantic.observations) == 1 and len(semantic.beliefs) == 1
    assert recorder.places[0].index == 0 and recorder.places[0].label == "office"
    assert record.bb.get(keys.PLACE_COUNT) == 1


def test_a_place_in_no_room_yet_is_kept_and_joins_its_room_later() -> None:
    bb = _board()
    mapped = bb.get(keys.MAP_OCCUPANCY)
    bb.set(keys.MAP_OCCUPANCY, OccupancyGrid.fixed(mapped.geometry))  # nothing seen yet
    segment, stitch = SegmentRooms(), StitchPanorama()
    classify, annotate = ClassifyPlace(), AnnotateMap()
    segment.setup()
    classify.setup(classifier=FakeClassifier("office"))
    for leaf in (segment, stitch, classify, annotate):
        leaf.tick_once()
        assert leaf.status == Status.SUCCESS, leaf.feedback_message
    semantic = annotate.bb.get(keys.MAP_SEMANTIC)
    assert len(semantic.observations) == 1 and semantic.beliefs == {}
    assert annotate.feedback_message == "1 places in 0 of 0 rooms, 1 in no room yet"
    # The next place, once the room is mapped: both are fused into it.
    bb.set(keys.MAP_OCCUPANCY, mapped)
    bb.set(keys.PLACE_POSE, Pose2D(1.2, 1.0, 0.0))
    for leaf in (segment, stitch, classify, annotate):
        leaf.tick_once()
    semantic = annotate.bb.get(keys.MAP_SEMANTIC)
    assert [len(b.observations) for b in semantic.beliefs.values()] == [2]
    assert annotate.feedback_message == "2 places in 1 of 1 rooms"


def test_a_classifier_error_fails_the_leaf_with_its_message() -> None:
    _board()
    StitchPanorama().tick_once()
    classify = ClassifyPlace()
    classify.setup(classifier=FakeClassifier(fail=True))
    classify.tick_once()
    assert classify.status == Status.FAILURE and "all black" in classify.feedback_message


def test_leaves_without_their_middleware_say_so() -> None:
    with pytest.raises(TypeError, match="needs classifier"):
        ClassifyPlace().setup()
    with pytest.raises(TypeError, match="needs recorder"):
        RecordPlace().setup(recorder=object())


def test_rooms_are_segmented_from_the_grid_as_it_was_at_the_capture() -> None:
    bb = _board()
    grid = bb.get(keys.MAP_OCCUPANCY)
    expected = segment_layout(grid)
    segment = SegmentRooms()
    segment.setup()
    segment.tick_once()
    assert segment.status == Status.SUCCESS and segment.feedback_message == "segmenting 80x80 cells"
    # Sensing goes on while the rooms are segmented: a wall across the room.
    scan = LaserScan(0.0, 0.0, 0.01, 0.05, 3.0, np.array([0.3], np.float32))
    for _ in range(20):
        grid.update(scan, Pose2D(1.0, 1.0, 0.0))
    layout = segment.bb.get(keys.PLACE_ROOMS).result(timeout=30.0)
    assert layout.rooms.max() >= 1
    assert np.array_equal(layout.rooms, expected.rooms)
    assert not np.array_equal(segment_layout(grid).rooms, expected.rooms)


def test_segment_rooms_needs_setup() -> None:
    _board()
    segment = SegmentRooms()
    with pytest.raises(RuntimeError, match="ticked before setup"):
        segment.tick_once()


def test_rooms_are_segmented_with_the_behaviour_s_params() -> None:
    _board()
    params = SemanticMapParams(doorway_radius_m=0.4)
    segment = SegmentRooms(params)
    segment.setup()
    segment.tick_once()
    layout = segment.bb.get(keys.PLACE_ROOMS).result(timeout=30.0)
    assert layout.params is params
