"""Replay a rosbag2 mission offline: rebuild the occupancy grid from /scan and the poses,
re-stitch and re-classify every place from its views, annotate, and write what `run` writes.

Poses: the TF chain map → odom → base_link (map = odom when the bag has no map → odom), else
/odom. A scan takes the pose stamped exactly at its stamp, else the one interpolated between
the poses around it (no pose within `max_pose_gap_s` of it: the scan is skipped, no_pose).
Scans follow REP 117: +inf = no return, clear to range_max; NaN = no return, clear nothing.
A scan_geometry event (our bags) restores the float64 angles that LaserScan rounds to float32,
a scan_clearing event the ranges below which a beam clears nothing, a contact event the
points the bumper met (OccupancyGrid.mark_contacts, as the live grid had them). A scan is
integrated once a message logged after its stamp arrives (so every message of its tick is in)
or at the end.

Places: from the place events of our bags (the 8 views named by their stamps, the measured
yaws; annotated on the grid as it was when the live mission annotated it); in a bag without
place events (a real robot's), every turn in place found in the colour images: the robot
stays within `TurnParams.radius_m` of where the turn began while its yaw sweeps 360°, and
the image nearest each of 8 yaws 45° apart (within `tolerance_rad`) becomes a view.
Bad input never stops the replay: each problem is one line with a count (BagProblems).
"""

from __future__ import annotations

import bisect
import logging
import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import yaml

from behaviours import keys
from behaviours.ports import ObservedPlace, PlaceClassifierPort
from mapping.errors import MappingError
from mapping.geometry import Pose2D, wrap_angle
from mapping.occupancy import MISSION_RESOLUTION_M, OccupancyGrid, OccupancyParams
from mapping.open_fronts import OpenFrontParams
from mapping.rooms import RoomSegmentationParams
from mapping.semantic import PlaceObservation
from mapping.semantic_map import SemanticMap, SemanticMapParams, build_semantic_map
from mission.backends.ros2 import conversions as conv
from mission.bags.errors import BagError
from mission.bags.reader import (
    INCOMPLETE_PLACE,
    INVALID,
    NO_POSE,
    BagMessage,
    BagProblems,
    bag_topics,
    read_bag,
)
from mission.bags.topics import BagFrames, BagTopics
from mission.errors import MissionError, UsageError
from mission.outputs import MissionOutputs, mission_log, write_json_atomic
from perception.errors import PerceptionError
from perception.sensors import CameraIntrinsics, CameraMount, LaserScan, RgbdFrame
from perception.stitching import stitch_views
from trees.exploration import TreeParams

_IMAGE_BUFFER = 64
"""Colour/depth images kept while waiting for the place event that names them."""


@dataclass(frozen=True)
class TurnParams:
    """How a turn in place is found in a bag without place events (a real robot's)."""

    radius_m: float = 0.15
    """The robot stays within this distance [m] of where the turn began."""
    tolerance_rad: float = math.radians(6.0)
    """A view is the image nearest its target yaw, at most this far from it [rad]."""
    min_spacing_m: float = 0.5
    """A new turn starts only this far [m] from the previous place."""
    n_views: int = 8


def load_topics(path: str | Path | None) -> tuple[BagTopics, BagFrames]:
    """BagTopics (and BagFrames under `frames:`) from a YAML file of field: topic name;
    UsageError naming the file and the key for an unknown key or a non-string value."""
    if path is None:
        return BagTopics(), BagFrames()
    src = Path(path)
    try:
        document = yaml.safe_load(src.read_text(encoding="utf-8")) or {}
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise UsageError(f"--topics {src}: cannot read it ({err})") from err
    if not isinstance(document, dict):
        raise UsageError(f"--topics {src}: must be a mapping of topic names")
    frames_doc = document.pop("frames", {}) or {}
    topic_fields = {f.name for f in fields(BagTopics)}
    frame_fields = {f.name for f in fields(BagFrames)}
    for key, value in document.items():
        if key not in topic_fields:
            raise UsageError(f"--topics {src}: unknown key {key!r} (known: {sorted(topic_fields)})")
        if not isinstance(value, str) or not value:
            raise UsageError(f"--topics {src}: {key} {value!r} must be a topic name")
    if not isinstance(frames_doc, dict):
        raise UsageError(f"--topics {src}: frames must be a mapping")
    for key, value in frames_doc.items():
        if key not in frame_fields:
            raise UsageError(f"--topics {src}: unknown frame key frames.{key}")
        if not isinstance(value, str) or not value:
            raise UsageError(f"--topics {src}: frames.{key} {value!r} must be a frame id")
    return BagTopics(**document), BagFrames(**frames_doc)


class PoseHistory:
    """Map-frame base poses by stamp, from TF (preferred) or odometry."""

    def __init__(self, frames: BagFrames, max_gap_s: float) -> None:
        self.frames = frames
        self.max_gap_ns = round(max_gap_s * 1e9)
        self.map_odom: Pose2D | None = None
        self.stamps: deque[int] = deque(maxlen=4096)
        self.poses: deque[Pose2D] = deque(maxlen=4096)
        self.from_tf = False

    def add_transforms(self, transforms: list[conv.Transform2D]) -> None:
        f = self.frames
        for t in transforms:
            if t.parent_frame == f.map and t.child_frame == f.odom:
                self.map_odom = t.pose
        for t in transforms:
            if t.parent_frame == f.odom and t.child_frame == f.base:
                self.from_tf = True
                pose = t.pose if self.map_odom is None else self.map_odom.compose(t.pose)
                self._add(conv.stamp_ns(t.stamp_s), pose)
            elif t.parent_frame == f.map and t.child_frame == f.base:
                self.from_tf = True
                self._add(conv.stamp_ns(t.stamp_s), t.pose)

    def add_odometry(self, stamp_ns: int, pose_odom: Pose2D) -> None:
        if self.from_tf:
            return
        pose = pose_odom if self.map_odom is None else self.map_odom.compose(pose_odom)
        self._add(stamp_ns, pose)

    def _add(self, stamp_ns: int, pose: Pose2D) -> None:
        if self.stamps and stamp_ns <= self.stamps[-1]:
            if stamp_ns == self.stamps[-1]:
                self.poses[-1] = pose
            return
        self.stamps.append(stamp_ns)
        self.poses.append(pose)

    @property
    def latest_ns(self) -> int | None:
        return self.stamps[-1] if self.stamps else None

    def at(self, stamp_ns: int) -> Pose2D | None:
        """The pose at `stamp_ns`: exact, interpolated, or the latest one within the gap
        before it; None when there is none near enough."""
        if not self.stamps:
            return None
        i = bisect.bisect_left(self.stamps, stamp_ns)
        if i < len(self.stamps) and self.stamps[i] == stamp_ns:
            return self.poses[i]
        if i == 0:
            return None
        t0, p0 = self.stamps[i - 1], self.poses[i - 1]
        if i == len(self.stamps):
            return p0 if stamp_ns - t0 <= self.max_gap_ns else None
        t1, p1 = self.stamps[i], self.poses[i]
        if t1 - t0 > self.max_gap_ns:
            return None
        a = (stamp_ns - t0) / (t1 - t0)
        return Pose2D(
            p0.x_m + a * (p1.x_m - p0.x_m),
            p0.y_m + a * (p1.y_m - p0.y_m),
            wrap_angle(p0.yaw_rad + a * wrap_angle(p1.yaw_rad - p0.yaw_rad)),
        )


@dataclass
class _Turn:
    anchor: Pose2D
    last_yaw: float
    sweep: float = 0.0
    best: dict[int, tuple[float, float, int, np.ndarray]] | None = None
    """slot → (error, unwrapped sweep, stamp_ns, rgb)."""


class TurnDetector:
    """Finds turns in place in a stream of (stamp, pose, colour image); see the module doc."""

    def __init__(self, params: TurnParams) -> None:
        self.params = params
        self.turn: _Turn | None = None
        self.last_place: Pose2D | None = None

    def add(
        self, stamp_ns: int, pose: Pose2D, rgb: np.ndarray
    ) -> tuple[Pose2D, list[tuple[int, np.ndarray]], list[float]] | None:
        """Feed one image; returns (start pose, [(stamp, rgb)] by increasing yaw, yaws) when
        a turn is complete."""
        p = self.params
        if self.turn is None or self.turn.anchor.distance_to(pose) > p.radius_m:
            if self.last_place is not None and self.last_place.distance_to(pose) < p.min_spacing_m:
                self.turn = None
                return None
            self.turn = _Turn(pose, pose.yaw_rad, best={})
        turn = self.turn
        turn.sweep += wrap_angle(pose.yaw_rad - turn.last_yaw)
        turn.last_yaw = pose.yaw_rad
        assert turn.best is not None
        step = 2.0 * math.pi / p.n_views
        slot = round(abs(turn.sweep) / step)
        if slot < p.n_views:
            target = math.copysign(slot * step, turn.sweep) if slot else 0.0
            error = abs(turn.sweep - target)
            if error <= p.tolerance_rad and (slot not in turn.best or error < turn.best[slot][0]):
                turn.best[slot] = (error, turn.sweep, stamp_ns, rgb)
        done = abs(turn.sweep) > (p.n_views - 1) * step + p.tolerance_rad
        if not done:
            return None
        self.turn = None
        if len(turn.best) < p.n_views:
            return None
        views = sorted(turn.best.values(), key=lambda v: v[1])
        self.last_place = turn.anchor
        yaws = [turn.anchor.yaw_rad + v[1] for v in views]
        start = Pose2D(turn.anchor.x_m, turn.anchor.y_m, wrap_angle(yaws[0]))
        return start, [(v[2], v[3]) for v in views], yaws


@dataclass
class _PendingPlace:
    document: dict[str, Any]
    after_scan_ns: int | None


class Replay:
    """The state of one replay; `feed` each message in bag order, then `finish`."""

    def __init__(
        self,
        out_dir: Path,
        classifier: PlaceClassifierPort,
        problems: BagProblems,
        topics: BagTopics,
        frames: BagFrames,
        log: logging.Logger,
        *,
        max_pose_gap_s: float = 1.0,
        turn: TurnParams | None = None,
        find_turns: bool = False,
    ) -> None:
        self.topics, self.frames = topics, frames
        self.classifier = classifier
        self.problems = problems
        self.log = log
        self.outputs = MissionOutputs(out_dir, log, self._checkpoint)
        self.place_log_odds: np.ndarray | None = None
        """The grid's log-odds when the latest place was recorded (a copy)."""
        self.poses = PoseHistory(frames, max_pose_gap_s)
        defaults = TreeParams()
        self.resolution_m = defaults.resolution_m
        self.occupancy: OccupancyParams = defaults.occupancy
        self.stitch_mode = defaults.stitch_mode
        self.semantic_params = defaults.semantic_map
        self.grid: OccupancyGrid | None = None
        self.semantic: SemanticMap | None = None
        self.scan_geometry: dict[str, float] | None = None
        self.pending_scans: deque[LaserScan] = deque()
        self.clear_from: dict[int, tuple[list[int], list[float]]] = {}
        self.log_ns = -1
        self.pending_places: list[_PendingPlace] = []
        self.colour: dict[int, np.ndarray] = {}
        self.depth: dict[int, np.ndarray] = {}
        self.intrinsics: CameraIntrinsics | None = None
        self.turns = TurnDetector(turn or TurnParams()) if find_turns else None
        self.indices: set[int] = set()
        """The indices of the places written (places/NNN)."""
        self.index_shift = 0
        """How far the places after a reused index are moved on, so that none is overwritten."""
        self.last_scan_ns: int | None = None
        self.scans = 0
        self.path_m = 0.0
        self.path: list[tuple[float, float]] = []
        self.first_s: float | None = None
        self.last_s = 0.0

    def _checkpoint(self, blackboard: dict[str, Any]) -> None:
        """Keep the grid of the place just recorded (nothing to save later)."""
        grid = blackboard.get(keys.MAP_OCCUPANCY)
        if grid is not None:
            self.place_log_odds = np.array(grid.log_odds, copy=True)

    # ------------------------------------------------------------------ input
    def feed(self, m: BagMessage) -> None:
        self.first_s = m.stamp_s if self.first_s is None else min(self.first_s, m.stamp_s)
        self.last_s = max(self.last_s, m.stamp_s)
        t = self.topics
        self.log_ns = max(self.log_ns, conv.stamp_ns(m.log_time_s))
        if m.topic == t.scan_clearing:
            try:
                doc = m.value
                beams = [int(i) for i in doc["beams"]]
                values = [float(v) for v in doc["clear_from_m"]]
                if len(beams) != len(values) or not all(
                    math.isfinite(v) and v >= 0 for v in values
                ):
                    raise ValueError(f"{len(beams)} beams, clear_from_m {values[:4]} must be ≥ 0")
                self.clear_from[int(doc["stamp_ns"])] = (beams, values)
            except (KeyError, TypeError, ValueError) as err:
                self.problems.add(INVALID, t.scan_clearing, f"scan_clearing event: {err}")
        elif m.topic == t.contact:
            self._contact_event(m.value)
        elif m.topic == t.mission:
            self._mission_event(m.value)
        elif m.topic == t.scan_geometry:
            self._scan_geometry_event(m.value)
        elif m.topic == t.tf:
            self.poses.add_transforms(m.value)
        elif m.topic == t.odom:
            self.poses.add_odometry(conv.stamp_ns(m.value.stamp_s), m.value.pose_odom)
        elif m.topic == t.scan:
            self.pending_scans.append(self._exact(m.value))
        elif m.topic == t.camera_info:
            self.intrinsics = m.value
        elif m.topic == t.color:
            self._image(self.colour, m)
            if self.turns is not None:
                self._turn_image(m)
        elif m.topic == t.depth:
            self._image(self.depth, m)
        elif m.topic == t.place:
            after = m.value.get("annotated_after_scan_ns")
            if after is not None and not (isinstance(after, int) and not isinstance(after, bool)):
                self.problems.add(
                    INVALID, t.place, f"annotated_after_scan_ns {after!r} is not an integer"
                )
                after = None  # annotate on the grid as it is now
            self.pending_places.append(_PendingPlace(m.value, after))
            self._places_due(self.last_scan_ns)
        self._pose_added()

    def _mission_event(self, doc: dict[str, Any]) -> None:
        try:
            resolution_m = float(doc.get("resolution_m", self.resolution_m))
            low, high = MISSION_RESOLUTION_M
            if not low <= resolution_m <= high:  # NaN fails too
                raise ValueError(f"resolution_m {resolution_m} must be in {low}..{high} m")
            occupancy = OccupancyParams(**doc["occupancy"]) if "occupancy" in doc else None
            semantic = semantic_params(doc["semantic_map"]) if "semantic_map" in doc else None
        except (TypeError, ValueError, MappingError) as err:  # keep the defaults
            self.problems.add(INVALID, self.topics.mission, f"mission event: {err}")
            return
        self.resolution_m = resolution_m
        self.occupancy = occupancy or self.occupancy
        self.semantic_params = semantic or self.semantic_params
        self.stitch_mode = str(doc.get("stitch_mode", self.stitch_mode))

    def _scan_geometry_event(self, doc: dict[str, Any]) -> None:
        names = ("angle_min", "angle_max", "angle_increment", "range_min", "range_max")
        try:
            geometry = {k: float(doc[k]) for k in names}
        except (KeyError, TypeError, ValueError) as err:
            self.problems.add(INVALID, self.topics.scan_geometry, f"scan_geometry event: {err}")
            return
        self.scan_geometry = geometry

    def _exact(self, scan: LaserScan) -> LaserScan:
        g = self.scan_geometry
        if g is None:
            return scan
        same = all(
            np.float32(g[k]) == np.float32(getattr(scan, k))
            for k in ("angle_min", "angle_max", "angle_increment", "range_min", "range_max")
        )
        if not same:
            return scan
        return LaserScan(
            float(g["angle_min"]),
            float(g["angle_max"]),
            float(g["angle_increment"]),
            float(g["range_min"]),
            float(g["range_max"]),
            scan.ranges,
            scan.stamp_s,
        )

    def _image(self, buffer: dict[int, np.ndarray], m: BagMessage) -> None:
        buffer[conv.stamp_ns(m.stamp_s)] = m.value
        while len(buffer) > _IMAGE_BUFFER:
            del buffer[next(iter(buffer))]

    # ------------------------------------------------------------------ scans
    def _pose_added(self) -> None:
        latest = self.poses.latest_ns
        while self.pending_scans:
            scan = self.pending_scans[0]
            stamp = conv.stamp_ns(scan.stamp_s)
            if stamp >= self.log_ns:
                return  # messages of its tick may still come
            if latest is None or stamp > latest:
                if latest is not None and stamp - latest > self.poses.max_gap_ns:
                    self.pending_scans.popleft()
                    self.problems.add(NO_POSE, self.topics.scan, "no pose within the gap")
                    continue
                return
            self.pending_scans.popleft()
            self._integrate(scan, stamp)

    def _grid(self) -> OccupancyGrid:
        """The grid being rebuilt, a growing one from the first scan or contact on."""
        if self.grid is None:
            self.grid = OccupancyGrid.growing(self.resolution_m, self.occupancy)
        return self.grid

    def _contact_event(self, doc: Any) -> None:
        """Mark the bumper's contact points in the grid (a growing one if none yet)."""
        try:
            points = np.asarray(doc["points_m"], dtype=np.float64).reshape(-1, 2)
            self._grid().mark_contacts(points)
        except (KeyError, TypeError, ValueError, MappingError) as err:
            self.problems.add(INVALID, self.topics.contact, f"contact event: {err}")

    def _integrate(self, scan: LaserScan, stamp_ns: int) -> None:
        pose = self.poses.at(stamp_ns)
        if pose is None:
            self.problems.add(NO_POSE, self.topics.scan, "no pose within the gap")
            return
        self._places_due(stamp_ns - 1)
        grid = self._grid()
        for stale in [k for k in self.clear_from if k < stamp_ns]:
            del self.clear_from[stale]  # its scan was skipped
        clear_from = None
        if stamp_ns in self.clear_from:
            beams, values = self.clear_from.pop(stamp_ns)
            clear_from = np.zeros(scan.ranges.shape)
            try:
                clear_from[beams] = values
            except (IndexError, ValueError):
                self.problems.add(INVALID, self.topics.scan_clearing, "beam index out of range")
                clear_from = None
        try:
            grid.update(scan, pose, clear_from_m=clear_from)
        except MappingError as err:
            self.problems.add(INVALID, self.topics.scan, f"{type(err).__name__}: {err}")
            return
        self.scans += 1
        self.last_scan_ns = stamp_ns
        if self.path:
            self.path_m += math.hypot(pose.x_m - self.path[-1][0], pose.y_m - self.path[-1][1])
        self.path.append((pose.x_m, pose.y_m))

    # ------------------------------------------------------------------ places
    def _places_due(self, integrated_to_ns: int | None) -> None:
        """Finish every pending place whose annotation grid is complete: the grid holds the
        scans up to `annotated_after_scan_ns` and no later one."""
        keep = []
        for pending in self.pending_places:
            after = pending.after_scan_ns
            if after is None or (integrated_to_ns is not None and integrated_to_ns >= after):
                self._event_place(pending.document)
            else:
                keep.append(pending)
        self.pending_places = keep

    def _event_place(self, doc: dict[str, Any]) -> None:
        topic = self.topics.place
        try:
            stamps = [int(s) for s in doc["view_stamps_ns"]]
            yaws = [float(y) for y in doc["view_yaws_rad"]]
            pose = Pose2D(float(doc["pose"]["x"]), float(doc["pose"]["y"]), doc["pose"]["yaw"])
            index = int(doc["index"])
            if not stamps:
                raise ValueError("views: the event names none")
            stamp_s = float(doc.get("stamp_s", stamps[-1] * 1e-9))
        except (KeyError, TypeError, ValueError) as err:
            self.problems.add(INCOMPLETE_PLACE, topic, f"place event lacks {err}")
            return
        missing = [s for s in stamps if s not in self.colour]
        if missing or len(yaws) != len(stamps):
            self.problems.add(
                INCOMPLETE_PLACE, topic, f"{len(missing)} of {len(stamps)} colour views missing"
            )
            return
        views = [(s, self.colour[s]) for s in stamps]
        written = index + self.index_shift
        if written in self.indices:  # never over another place's folder
            free = max(self.indices) + 1
            self.problems.add(
                INVALID, topic, f"place event index {index} was used before: written as {free}"
            )
            self.index_shift += free - written  # the places after it keep their order
            written = free
        self._place(written, pose, views, yaws, stamp_s)

    def _turn_image(self, m: BagMessage) -> None:
        assert self.turns is not None
        stamp = conv.stamp_ns(m.stamp_s)
        pose = self.poses.at(stamp)
        if pose is None:
            return
        found = self.turns.add(stamp, pose, m.value)
        if found is not None:
            start, views, yaws = found
            self._place(self.outputs.place_count, start, views, yaws, m.stamp_s)

    def _place(
        self,
        index: int,
        pose: Pose2D,
        views: list[tuple[int, np.ndarray]],
        yaws: list[float],
        stamp_s: float,
    ) -> None:
        topic = self.topics.place if self.turns is None else self.topics.color
        if self.intrinsics is None:
            self.problems.add(INCOMPLETE_PLACE, topic, "no camera_info before the place")
            return
        if self.grid is None:
            self.problems.add(INCOMPLETE_PLACE, topic, "no scan before the place")
            return
        intr = self.intrinsics
        frames = []
        for stamp, rgb in views:
            if rgb.shape[:2] != (intr.height, intr.width):
                self.problems.add(
                    INCOMPLETE_PLACE, topic, f"view {rgb.shape[1]}x{rgb.shape[0]} != camera_info"
                )
                return
            depth = self.depth.get(stamp)
            if depth is None or depth.shape != rgb.shape[:2]:
                depth = np.zeros(rgb.shape[:2], dtype=np.float32)
            frames.append(RgbdFrame(rgb, depth, intr, CameraMount(), stamp * 1e-9))
        try:
            pano = stitch_views([f.rgb for f in frames], intr, yaws, self.stitch_mode)  # type: ignore[arg-type]
            result: Any = self.classifier.classify(
                views=[f.rgb for f in frames], panorama=pano.image
            )
        except PerceptionError as err:
            self.problems.add(INCOMPLETE_PLACE, topic, f"{type(err).__name__}: {err}")
            return
        probabilities = np.asarray(result.probabilities, dtype=np.float64)
        before = self.semantic.observations if self.semantic is not None else ()
        observation = PlaceObservation(pose, probabilities)
        try:  # e.g. every scan so far was NaN: no mapped space holds the place
            semantic = build_semantic_map(self.grid, (*before, observation), self.semantic_params)
        except MappingError as err:
            self.problems.add(INCOMPLETE_PLACE, topic, f"{type(err).__name__}: {err}")
            return
        self.semantic = semantic
        place = ObservedPlace(
            index=index,
            pose=pose,
            views=tuple(frames),
            panorama=pano.image,
            stitch=pano,
            probabilities=probabilities,
            label=str(result.label),
            stamp_s=stamp_s,
        )
        self.outputs.place_observed(place, self.snapshot())
        self.indices.add(index)

    # ------------------------------------------------------------------ end
    def snapshot(self) -> dict[str, Any]:
        """What write_maps reads: the grid, the semantic map, the path."""
        return {
            keys.MAP_OCCUPANCY: self.grid,
            keys.MAP_SEMANTIC: self.semantic,
            keys.ROBOT_PATH: list(self.path),
        }

    def finish(self) -> None:
        """Integrate the scans still waiting for a pose, finish pending places, save maps."""
        try:
            while self.pending_scans:
                scan = self.pending_scans.popleft()
                self.counted(self.topics.scan, self._integrate, scan, conv.stamp_ns(scan.stamp_s))
            last = self.last_scan_ns if self.last_scan_ns is not None else 0
            self.counted(self.topics.place, self._places_due, last)
            while self.pending_places:
                pending = self.pending_places.pop(0)
                self.counted(self.topics.place, self._event_place, pending.document)
        finally:  # whatever happened, the maps are written
            self.pending_places = []
            self.outputs.mission_finished(self.snapshot())

    def counted(self, topic: str, step: Callable[..., None], *args: Any) -> None:
        """`step(*args)`; a ValueError or mission error is counted as invalid on `topic`, and
        the replay goes on (each message of the bag, and each step of `finish`)."""
        try:
            step(*args)
        except (ValueError, MissionError) as err:
            self.problems.add(INVALID, topic, f"{type(err).__name__}: {err}")


def replay_bag(
    bag: str | Path,
    out_dir: str | Path,
    *,
    classifier: PlaceClassifierPort | None = None,
    model: str | Path | None = None,
    topics: BagTopics | None = None,
    frames: BagFrames | None = None,
    turn: TurnParams | None = None,
    runtime: str = "onnx",
    progress: TextIO | None = None,
) -> ReplayResult:
    """Replay `bag` into `out_dir` (places/NNN, maps, mission.log, report.json). Raises
    BagError, before anything is written, when `bag` is not a readable rosbag2 folder at all
    or one of `topics` holds another message type than its stream needs."""
    started, started_cpu = time.perf_counter(), time.process_time()
    src, out = Path(bag), Path(out_dir)
    topics, frames = topics or BagTopics(), frames or BagFrames()
    wanted = [topics.tf, topics.odom, topics.scan, topics.color, topics.depth, topics.camera_info]
    wanted += list(topics.events())
    available = bag_topics(src)
    for name, (topic, msgtype) in topics.replayed_types().items():
        if available.get(topic, msgtype) != msgtype:
            raise BagError(
                f"{src}: topic {topic!r} (the {name} stream) holds {available[topic]}, "
                f"not {msgtype}: check --topics"
            )
    if topics.contact in available:  # only a mission that bumped has contacts
        wanted.append(topics.contact)
    messages, problems = read_bag(src, wanted)
    out.mkdir(parents=True, exist_ok=True)
    log = mission_log(out, "replay")
    if classifier is None:
        from perception.classifier.classifier import PlaceClassifier
        from perception.classifier.shipped_model import shipped_model_path

        classifier = PlaceClassifier(model or shipped_model_path(), runtime=runtime)
    has_events = topics.place in available
    replay = Replay(
        out, classifier, problems, topics, frames, log, turn=turn, find_turns=not has_events
    )
    log.info("replay of %s (places from %s)", src, "events" if has_events else "turns in place")
    count = 0
    try:
        for message in messages:
            replay.counted(message.topic, replay.feed, message)  # one bad one never ends it
            count += 1
            if progress is not None and count % 500 == 0:
                progress.write(f"\r{count} messages  places {replay.outputs.place_count:3d}")
                progress.flush()
    finally:
        replay.finish()  # whatever stopped the loop (Ctrl-C, a bug), the maps are written
    if progress is not None:
        progress.write("\n")
    for line in problems.lines():
        log.info("problem: %s", line)
    report = {
        "bag": str(src),
        "messages": count,
        "scans_integrated": replay.scans,
        "places": replay.outputs.place_count,
        "labels": [p.label for p in replay.outputs.places],
        "path_length_m": replay.path_m,
        "sim_time_s": replay.last_s - (replay.first_s or 0.0),
        "wall_time_s": time.perf_counter() - started,
        "cpu_time_s": time.process_time() - started_cpu,
        "places_from": "events" if has_events else "turns",
        "skipped_messages": problems.skipped,
        "problems": dict(problems.counts),
        "problem_lines": problems.lines(),
    }
    write_json_atomic(out / "report.json", report)
    log.info("replay ended: %d places, %d scans", report["places"], report["scans_integrated"])
    return ReplayResult(report, replay.grid, replay.semantic, replay.place_log_odds)


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """report: what report.json holds; grid, semantic: the final maps (None when the bag
    gave no scan / no place); place_log_odds: (H, W) float32 log-odds of the grid when the
    last place was recorded."""

    report: dict[str, Any]
    grid: OccupancyGrid | None
    semantic: SemanticMap | None
    place_log_odds: np.ndarray | None


def semantic_params(value: Any) -> SemanticMapParams:
    """The SemanticMapParams of a mission event's `semantic_map` entry (a dict with nested
    `rooms` and `fronts` dicts; an event recorded before fronts existed has none, and its map is
    rebuilt as it was made, without them); raises TypeError or MappingError on a wrong
    entry."""
    if not isinstance(value, dict) or not all(
        isinstance(value.get(name, {}), dict) for name in ("rooms", "fronts")
    ):
        raise TypeError(f"semantic_map {value!r} is not a mapping")
    values = dict(value)
    rooms = RoomSegmentationParams(**values.pop("rooms", {}))
    fronts = OpenFrontParams(**values.pop("fronts", {"enabled": False}))
    return SemanticMapParams(rooms=rooms, fronts=fronts, **values)
