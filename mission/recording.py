"""Record a mission as a rosbag2 (MCAP) folder while it runs: what the robot sensed every tick,
the capture views of every place, and the maps after every place, so that `replay` rebuilds
the grid cell for cell and re-classifies every place.

Once, at the first sensing frame: /tf_static (latched; base_link → base_scan identity, base_link
→ the camera's optical frame from its mount). Per tick (when the sensing behaviour produced a
new scan): /tf (map → odom identity, odom →
base_link = the pose; in the simulator the pose is ground truth, so map = odom), /odom
(velocities by finite differences of the poses), /scan. The scan carries the per-beam
clearing of the sensing behaviour (REP 117): a beam with no return that cleared free space
to range_max is +inf, one that cleared nothing is NaN; a return is its range.
Per place: the 8 capture views (colour rgb8, depth 16UC1 mm, camera_info; header stamps the
capture times, logged when the place is finished), a place event (JSON on
/semantic_explorer/place), /map and /semantic_map (latched). Once: a mission event with the
mapping parameters; on change: the scan's float64 geometry (LaserScan's fields are float32);
per scan whose beams clear only from some range on (SENSOR_CLEAR_FROM > 0, a camera blind
near the robot): a scan_clearing event {stamp_ns, beams: [i], clear_from_m: [m]}. When the
bumper's contacts were marked in the grid (OccupancyGrid.contacts grew): a contact event
{points_m: [[x, y], ...]}, the new points in the map frame.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from behaviours import keys
from behaviours.ports import ObservedPlace
from mapping.geometry import Odometry, Pose2D
from mission.backends.ros2 import conversions as conv
from mission.bags.topics import BagFrames, BagTopics
from mission.bags.writer import BagWriter
from mission.errors import MissionError
from perception.categories import CATEGORIES
from perception.sensors import CameraMount, LaserScan

IDENTITY = Pose2D(0.0, 0.0, 0.0)
BAG_DIR = "bag"
"""The bag folder inside a run's output folder."""


def encode_clearing(scan: LaserScan, clear_m: np.ndarray | None) -> np.ndarray:
    """(N,) float32 ranges of `scan` with its no-return beams coded by REP 117: +inf where the
    beam cleared to range_max (`clear_m` ≥ range_max), NaN where it cleared nothing
    (`clear_m` == 0); returns are kept. Without `clear_m` every no-return beam is +inf.

    Raises MissionError for a clearing strictly between 0 and range_max (REP 117 cannot
    carry it) or of the wrong length.
    """
    ranges = np.asarray(scan.ranges, dtype=np.float32).copy()
    with np.errstate(invalid="ignore"):
        no_return = ranges >= np.float32(scan.range_max)
    if clear_m is None:
        ranges[no_return] = np.inf
        return ranges
    clear = np.asarray(clear_m, dtype=np.float64)
    if clear.shape != ranges.shape:
        raise MissionError(f"clearing has shape {clear.shape} for a scan of {ranges.size} beams")
    partial = no_return & (clear > 0.0) & (clear < scan.range_max)
    if partial.any():
        raise MissionError(
            f"clearing {float(clear[partial][0])} m is between 0 and range_max "
            f"{scan.range_max} m: REP 117 ranges cannot record it"
        )
    ranges[no_return & (clear > 0.0)] = np.inf
    ranges[no_return & (clear <= 0.0)] = np.nan
    return ranges


def scan_geometry_document(scan: LaserScan) -> dict[str, float]:
    """The scan's angles [rad] and limits [m] in float64 (JSON keeps them exactly)."""
    return {
        "angle_min": scan.angle_min,
        "angle_max": scan.angle_max,
        "angle_increment": scan.angle_increment,
        "range_min": scan.range_min,
        "range_max": scan.range_max,
    }


def place_document(
    place: ObservedPlace, yaws_rad: list[float], scan_stamp_s: float | None
) -> dict[str, Any]:
    """The JSON of a place event.

    index, stamp_s (when the place was finished), pose {x, y, yaw} (map frame, where the
    sweep began), view_stamps_ns (the 8 colour images' header stamps, integer ns),
    view_yaws_rad (measured, unwrapped, increasing: what the stitcher used), label,
    distribution {category: p}, annotated_after_scan_ns (the stamp of the last scan the
    grid held when the place was annotated, or null).
    """
    return {
        "index": place.index,
        "stamp_s": place.stamp_s,
        "pose": {"x": place.pose.x_m, "y": place.pose.y_m, "yaw": place.pose.yaw_rad},
        "view_stamps_ns": [conv.stamp_ns(f.stamp_s) for f in place.views],
        "view_yaws_rad": [float(y) for y in yaws_rad],
        "label": place.label,
        "distribution": {c: float(p) for c, p in zip(CATEGORIES, place.probabilities, strict=True)},
        "annotated_after_scan_ns": None if scan_stamp_s is None else conv.stamp_ns(scan_stamp_s),
    }


class MissionRecorder:
    """Writes a running mission into a bag; a Recorder (place_observed, mission_finished)
    and the mission's tick hook (`on_tick`). Use it as a context manager: the bag is closed
    on errors and Ctrl-C too, with everything written so far readable.

    `mission_info` is the JSON of the mission event (mapping parameters: resolution_m,
    occupancy, …), written at the first tick.
    """

    def __init__(
        self,
        bag_dir: str | Path,
        mission_info: dict[str, Any],
        topics: BagTopics | None = None,
        frames: BagFrames | None = None,
    ) -> None:
        self.topics = topics or BagTopics()
        self.frames = frames or BagFrames()
        self.writer = BagWriter(bag_dir, self.topics, self.frames)
        self.mission_info = dict(mission_info)
        self._last_scan: LaserScan | None = None
        self._last_geometry: dict[str, float] | None = None
        self._last_pose: tuple[float, Pose2D] | None = None
        self._started = False
        self._static_written = False
        self._contacts_written = 0

    @property
    def path(self) -> Path:
        """The bag folder."""
        return self.writer.path

    def __enter__(self) -> MissionRecorder:
        self.writer.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.writer.close()

    # ------------------------------------------------------------------ every tick
    def on_tick(self, blackboard: Mapping[str, Any], backend_time_s: float) -> None:
        """Record this tick's pose and, when the sensing behaviour made a new one, its scan."""
        t = backend_time_s
        if not self._started:
            self.writer.write_json(self.topics.mission, self.mission_info, t)
            self._started = True
        frame = blackboard.get(keys.SENSOR_FRAME)
        if not self._static_written and frame is not None:
            self._write_static(frame.mount, t)
        pose: Pose2D | None = blackboard.get(keys.ROBOT_POSE)
        if pose is not None and (self._last_pose is None or t > self._last_pose[0]):
            self._write_pose(pose, t)
        grid = blackboard.get(keys.MAP_OCCUPANCY)
        if grid is not None and len(grid.contacts) > self._contacts_written:
            new = grid.contacts[self._contacts_written :]
            self.writer.write_json(self.topics.contact, {"points_m": new.tolist()}, t)
            self._contacts_written = len(grid.contacts)
        scan: LaserScan | None = blackboard.get(keys.SENSOR_SCAN)
        if scan is None or scan is self._last_scan:
            return
        self._last_scan = scan
        geometry = scan_geometry_document(scan)
        if geometry != self._last_geometry:
            self.writer.write_json(self.topics.scan_geometry, geometry, scan.stamp_s)
            self._last_geometry = geometry
        ranges = encode_clearing(scan, blackboard.get(keys.SENSOR_CLEAR))
        coded = dataclasses.replace(scan, ranges=ranges)
        self.writer.write_scan(coded)
        clear_from = blackboard.get(keys.SENSOR_CLEAR_FROM)
        if clear_from is not None:
            start = np.broadcast_to(np.asarray(clear_from, dtype=np.float64), ranges.shape)
            beams = np.flatnonzero(start > 0.0)
            if beams.size:
                document = {
                    "stamp_ns": conv.stamp_ns(scan.stamp_s),
                    "beams": beams.tolist(),
                    "clear_from_m": start[beams].tolist(),
                }
                self.writer.write_json(self.topics.scan_clearing, document, scan.stamp_s)

    def _write_static(self, mount: CameraMount, t: float) -> None:
        """/tf_static: base → laser (the virtual scan lies in the base frame: identity) and
        base → camera optical frame (the camera mount)."""
        f = self.frames
        self.writer.write_static_transforms(
            [
                conv.static_transform_msg(f.base, f.laser, np.zeros(3), np.eye(3), t),
                conv.static_transform_msg(
                    f.base, f.camera, mount.translation_m(), mount.rotation_base_from_optical(), t
                ),
            ],
            t,
        )
        self._static_written = True

    def _write_pose(self, pose: Pose2D, t: float) -> None:
        linear = angular = 0.0
        if self._last_pose is not None:
            t0, p0 = self._last_pose
            dt = t - t0
            dx, dy = pose.x_m - p0.x_m, pose.y_m - p0.y_m
            heading = math.cos(p0.yaw_rad) * dx + math.sin(p0.yaw_rad) * dy
            linear = heading / dt
            angular = math.remainder(pose.yaw_rad - p0.yaw_rad, 2.0 * math.pi) / dt
        self._last_pose = (t, pose)
        f = self.frames
        self.writer.write_transforms(
            [
                conv.Transform2D(f.map, f.odom, IDENTITY, t),
                conv.Transform2D(f.odom, f.base, pose, t),
            ]
        )
        self.writer.write_odometry(Odometry(pose, linear, angular, t))

    # ------------------------------------------------------------------ places
    def place_observed(self, place: ObservedPlace, blackboard: dict[str, object]) -> None:
        """The place's 8 views, its event, then the maps, all logged at the place's time."""
        t = place.stamp_s
        for frame in place.views:
            self.writer.write_frame(frame, log_time_s=t)
        yaws = blackboard.get(keys.PLACE_YAWS)
        scan = blackboard.get(keys.SENSOR_SCAN)
        scan_stamp = scan.stamp_s if isinstance(scan, LaserScan) else None
        document = place_document(place, list(yaws) if isinstance(yaws, list) else [], scan_stamp)
        self.writer.write_json(self.topics.place, document, t)
        self._write_maps(blackboard, t)

    def mission_finished(self, blackboard: dict[str, object]) -> None:
        """The final maps."""
        stamps = [self._last_pose[0]] if self._last_pose is not None else [0.0]
        self._write_maps(blackboard, max(stamps))

    def _write_maps(self, blackboard: Mapping[str, object], t: float) -> None:
        grid = blackboard.get(keys.MAP_OCCUPANCY)
        if grid is None:
            return
        self.writer.write_map(grid, t)  # type: ignore[arg-type]
        semantic = blackboard.get(keys.MAP_SEMANTIC)
        if semantic is not None:
            self.writer.write_semantic_map(semantic, t)  # type: ignore[arg-type]


class Recorders:
    """Several Recorders as one (the run's files, then the bag), in order."""

    def __init__(self, *recorders: Any) -> None:
        self.recorders = [r for r in recorders if r is not None]

    def place_observed(self, place: ObservedPlace, blackboard: dict[str, object]) -> None:
        for recorder in self.recorders:
            recorder.place_observed(place, blackboard)

    def mission_finished(self, blackboard: dict[str, object]) -> None:
        for recorder in self.recorders:
            recorder.mission_finished(blackboard)


def mission_info(params: Any, world: str, seed: int, dt_s: float) -> dict[str, Any]:
    """The mission event of a simulated run from its TreeParams: the grid's resolution and
    inverse sensor model (what replay needs to rebuild the grid), the laser band, the
    stitching mode, the semantic map's params, the world and seed."""
    return {
        "source": "semantic-explorer sim",
        "world": world,
        "seed": seed,
        "dt_s": dt_s,
        "resolution_m": params.resolution_m,
        "occupancy": dataclasses.asdict(params.occupancy),
        "laser_band_m": list(params.laser_band_m),
        "stitch_mode": params.stitch_mode,
        "semantic_map": dataclasses.asdict(params.semantic_map),
    }


@contextlib.contextmanager
def maybe_record(bag_dir: Path | None, info: dict[str, Any]) -> Iterator[MissionRecorder | None]:
    """A MissionRecorder writing `bag_dir`, open for the `with` block, or None when
    `bag_dir` is None (no recording)."""
    if bag_dir is None:
        yield None
        return
    with MissionRecorder(bag_dir, info) as recorder:
        yield recorder
