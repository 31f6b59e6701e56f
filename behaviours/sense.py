"""Sensing, every tick: the robot's pose, then depth → virtual scan → occupancy update."""

from __future__ import annotations

import numpy as np
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.robot_behaviour import RobotBehaviour
from mapping.occupancy import OccupancyGrid, OccupancyParams
from perception.sensors import DepthFrame, LaserScan
from perception.virtual_laser import VirtualLaser, VirtualLaserParams


class UpdatePose(RobotBehaviour):
    """Read the pose. Writes ROBOT_POSE, appends to ROBOT_PATH (every `min_step_m`), and sets
    MISSION_START on the first tick. Always SUCCESS."""

    def __init__(self, name: str = "Pose", min_step_m: float = 0.05) -> None:
        super().__init__(name)
        self.min_step_m = min_step_m
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.ROBOT_POSE, keys.ROBOT_PATH, keys.MISSION_START):
            self.bb.register_key(key=key, access=Access.WRITE)

    def update(self) -> Status:
        pose = self.robot.pose.pose_map()
        self.bb.set(keys.ROBOT_POSE, pose)
        if not self.bb.exists(keys.MISSION_START):
            self.bb.set(keys.MISSION_START, pose)
        path = self.bb.get(keys.ROBOT_PATH) if self.bb.exists(keys.ROBOT_PATH) else []
        if not path or (pose.x_m - path[-1][0]) ** 2 + (pose.y_m - path[-1][1]) ** 2 >= (
            self.min_step_m**2
        ):
            path.append((pose.x_m, pose.y_m))
        self.bb.set(keys.ROBOT_PATH, path)
        self.feedback_message = f"({pose.x_m:.2f}, {pose.y_m:.2f}, {pose.yaw_rad:.2f})"
        return Status.SUCCESS


class IntegrateDepth(RobotBehaviour):
    """Capture a frame, turn its depth into a virtual scan, update the occupancy grid.

    Blackboard: reads ROBOT_POSE and MAP_OCCUPANCY (creating a growing grid when absent);
    writes SENSOR_FRAME, SENSOR_SCAN, SENSOR_CLEAR and SENSOR_CLEAR_FROM (per beam, how far
    a no-return beam cleared and from where any beam cleared) and
    MAP_OCCUPANCY, so the grid can be rebuilt from scans, poses and clearing ranges alone
    (its vouched layer, OccupancyGrid's docstring, from the camera's geometry too). A
    beam with no return clears up to range_max only where the camera sees the floor within
    `floor_near_m` in its direction and nothing too close hides the floor
    (VirtualLaser.floor_seen, .near_blocked): an Xtion also reads 0 closer than 0.8 m, and
    clearing then would erase what the robot stands next to. `band_m` = (min_height,
    max_height) of the points that make the scan [m]: the paper slices at 0.28 m, which
    misses chair seats and table edges the robot then drives into, so the mission's default
    band spans the robot's height. `occupancy` is the inverse sensor model of a new grid.
    With a laser among the robot's ports its scans are used instead of the camera's (+inf
    beams clear to range_max, REP 117), and with a mapper (SLAM's /map) its grid is taken as
    MAP_OCCUPANCY as it is, with the contacts of the previous grid that lie on it
    (OccupancyGrid.mark_contacts_of: the mapper does not know what the bumper felt). SUCCESS, or
    FAILURE when the camera's depth frames are not exact up to the band's top
    (DepthFrame.exact_below_m).
    """

    def __init__(
        self,
        name: str = "Depth to map",
        resolution_m: float = 0.05,
        floor_near_m: float = 1.6,
        band_m: tuple[float, float] = (0.03, 0.55),
        occupancy: OccupancyParams | None = None,
    ) -> None:
        super().__init__(name)
        self.occupancy = occupancy
        self.resolution_m = resolution_m
        self.floor_near_m = floor_near_m
        self.band_m = band_m
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.ROBOT_POSE, access=Access.READ)
        for key in (
            keys.SENSOR_FRAME,
            keys.SENSOR_SCAN,
            keys.SENSOR_CLEAR,
            keys.SENSOR_CLEAR_FROM,
            keys.MAP_OCCUPANCY,
        ):
            self.bb.register_key(key=key, access=Access.WRITE)
        self._laser: VirtualLaser | None = None

    def update(self) -> Status:
        robot = self.robot
        if robot.map is not None:  # a mapper on the robot (SLAM) owns the grid
            grid = robot.map.occupancy()
            previous = (
                self.bb.get(keys.MAP_OCCUPANCY) if self.bb.exists(keys.MAP_OCCUPANCY) else None
            )
            if previous is not None and previous is not grid:  # the bumper's contacts are ours
                grid.mark_contacts_of(previous)
            self.bb.set(keys.MAP_OCCUPANCY, grid)
            self.feedback_message = "map from the robot's mapper"
            return Status.SUCCESS
        frame: DepthFrame | None = None
        if robot.laser is not None:
            scan = robot.laser.scan()
            # REP 117: +inf is no return (clears to range_max); NaN and −inf are skipped.
            clear_m = np.full(scan.ranges.shape, float(scan.range_max))
            clear_from_m = np.zeros(scan.ranges.shape)
            vouch_from_m = None  # a planar laser sees its own plane, all it is asked for
        else:
            frame = robot.camera.capture_depth()
            if frame.exact_below_m < self.band_m[1]:
                self.feedback_message = (
                    f"the camera's depth frames are exact only below {frame.exact_below_m} m, "
                    f"under the top of the laser band {self.band_m[1]} m"
                )
                return Status.FAILURE
            scan, clear_m, clear_from_m, vouch_from_m = self._virtual_scan(frame)
        if self.bb.exists(keys.MAP_OCCUPANCY):
            grid = self.bb.get(keys.MAP_OCCUPANCY)
        else:
            grid = OccupancyGrid.growing(self.resolution_m, self.occupancy)
        used = grid.update(
            scan,
            self.bb.get(keys.ROBOT_POSE),
            no_return_clear_m=clear_m,
            clear_from_m=clear_from_m,
            vouch_from_m=vouch_from_m,
        )
        if frame is not None:
            self.bb.set(keys.SENSOR_FRAME, frame)
        self.bb.set(keys.SENSOR_SCAN, scan)
        self.bb.set(keys.SENSOR_CLEAR, clear_m)
        self.bb.set(keys.SENSOR_CLEAR_FROM, clear_from_m)
        self.bb.set(keys.MAP_OCCUPANCY, grid)
        self.feedback_message = f"{used} beams integrated"
        return Status.SUCCESS

    def _virtual_scan(
        self, frame: DepthFrame
    ) -> tuple[LaserScan, np.ndarray, np.ndarray, np.ndarray]:
        """The depth frame's virtual scan, how far each no-return beam may clear, from where
        each beam may clear (VirtualLaser.floor_seen, .near_blocked) and from where it may
        clear the grid's vouched layer (VirtualLaser.band_seen_from_m)."""
        if (
            self._laser is None
            or self._laser.intrinsics != frame.intrinsics
            or self._laser.mount != frame.mount
        ):
            params = VirtualLaserParams.for_camera(
                frame.intrinsics,
                frame.mount,
                min_height_m=self.band_m[0],
                max_height_m=self.band_m[1],
            )
            self._laser = VirtualLaser(frame.intrinsics, frame.mount, params)
        scan = self._laser.scan(frame.depth_m, frame.stamp_s)
        # Floor points are those under the band, so no point counts as both.
        floor_tolerance_m = min(0.05, self.band_m[0] / 2.0)
        floor = self._laser.floor_seen(frame.depth_m, self.floor_near_m, floor_tolerance_m)
        hidden = self._laser.near_blocked(frame.depth_m)
        clear_m = np.where(floor & ~hidden, scan.range_max, 0.0)
        # Where something nearer than the camera's minimum range hides the floor, what the
        # beam passed over near the robot was not seen (a chair seat under the far wall's
        # return): keep what the grid believed there.
        clear_from_m = np.where(hidden, self._laser.params.range_min_m, 0.0)
        return scan, clear_m, clear_from_m, self._laser.band_seen_from_m
