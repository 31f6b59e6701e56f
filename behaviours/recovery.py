"""Recovery when bumped or stuck: back up, spin, wait (Nav2's round-robin idea), and the
guard that asks whether recovery is needed. Timers run on the backend's clock."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.board import robot_trail
from behaviours.errors import WedgedError
from behaviours.robot_behaviour import RobotBehaviour
from mapping.geometry import Pose2D
from motion.commands import VelocityCommand
from motion.safety import SafetyParams, arc_is_clear, obstacles_near


class NeedsRecovery(RobotBehaviour):
    """Condition "Bumped or stuck?": SUCCESS when the bumper is pressed or the last drive
    failed as "bumped"/"stuck", else FAILURE. Reads EXPLORE_FAILURE; writes ROBOT_BUMPED.

    Each SUCCESS begins a recovery. When `max_in_place` recoveries in a row have begun
    within `in_place_m` [m] of the previous one's start, the robot never getting farther in
    between, and another is needed there, it raises WedgedError naming the place: the
    mission ends with an error (everything seen is kept) instead of spinning there until the
    time limit.
    """

    def __init__(
        self, name: str = "Bumped or stuck?", max_in_place: int = 5, in_place_m: float = 0.1
    ) -> None:
        super().__init__(name)
        self.max_in_place = max_in_place
        self.in_place_m = in_place_m
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.EXPLORE_FAILURE, access=Access.READ)
        self.bb.register_key(key=keys.ROBOT_BUMPED, access=Access.WRITE)
        self._last_start: tuple[float, float] | None = None
        self._in_place = 0

    def update(self) -> Status:
        bumped = self.robot.base.is_bumped()
        self.bb.set(keys.ROBOT_BUMPED, bumped)
        failure = self.bb.get(keys.EXPLORE_FAILURE) if self.bb.exists(keys.EXPLORE_FAILURE) else ""
        pose = self.robot.pose.pose_map()
        last = self._last_start
        near = last is not None and (
            math.hypot(pose.x_m - last[0], pose.y_m - last[1]) <= self.in_place_m
        )
        if bumped or failure in ("bumped", "stuck"):
            self._count_in_place(pose, near)
            self.feedback_message = "bumped" if bumped else failure
            return Status.SUCCESS
        if not near:
            self._in_place = 0  # it got away from there: the next recovery counts anew
        self.feedback_message = "clear"
        return Status.FAILURE

    def _count_in_place(self, pose: Pose2D, near: bool) -> None:
        self._in_place = self._in_place + 1 if near else 1
        self._last_start = (pose.x_m, pose.y_m)
        if self._in_place > self.max_in_place:
            raise WedgedError(
                f"wedged at ({pose.x_m:.2f}, {pose.y_m:.2f}): {self.max_in_place} recoveries "
                "there in a row did not free the robot"
            )


CONTACT_HALF_ARC_RAD = math.pi / 3
"""The bumper (the Kobuki's three cells span the front half) says only that it was pressed:
a contact is marked along this half-angle either side of the heading."""
CONTACT_STEP_RAD = math.pi / 12
"""Spacing of the marked points along that arc (5 cm apart at the robot's radius)."""


class MarkContact(RobotBehaviour):
    """Leaf "Mark the contact": when ROBOT_BUMPED, mark an arc ahead of the robot, at its contact
    distance (SafetyParams.contact_m) plus half a cell, ±CONTACT_HALF_ARC_RAD about the
    heading, as contacts in MAP_OCCUPANCY (OccupancyGrid.mark_contacts: occupied whatever the
    laser says later), so that the planner and the follower go round what the camera did not
    see. Ahead, because the follower drives forwards and backing up only goes where the map
    shows free space. Reads ROBOT_BUMPED; writes MAP_OCCUPANCY (the grid, in place). SUCCESS,
    also when only stuck (nothing to mark). Instant.
    """

    def __init__(self, name: str = "Mark the contact", safety: SafetyParams | None = None):
        super().__init__(name)
        self.safety = safety or SafetyParams()
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.ROBOT_BUMPED, access=Access.READ)
        self.bb.register_key(key=keys.MAP_OCCUPANCY, access=Access.WRITE)

    def update(self) -> Status:
        bumped = self.bb.exists(keys.ROBOT_BUMPED) and self.bb.get(keys.ROBOT_BUMPED)
        if not bumped or not self.bb.exists(keys.MAP_OCCUPANCY):
            self.feedback_message = "no contact to mark"
            return Status.SUCCESS
        grid = self.bb.get(keys.MAP_OCCUPANCY)
        pose = self.robot.pose.pose_map()
        reach_m = self.safety.contact_m + 0.5 * grid.geometry.resolution_m
        n = round(CONTACT_HALF_ARC_RAD / CONTACT_STEP_RAD)
        angles = pose.yaw_rad + CONTACT_STEP_RAD * np.arange(-n, n + 1)
        points = np.stack(
            [pose.x_m + reach_m * np.cos(angles), pose.y_m + reach_m * np.sin(angles)], axis=1
        )
        grid.mark_contacts(points)
        self.feedback_message = f"contact marked ahead of ({pose.x_m:.2f}, {pose.y_m:.2f})"
        return Status.SUCCESS


class TimedMotion(RobotBehaviour):
    """Drive at a fixed (v, ω) for `duration_s` of backend time, then stop: SUCCESS.

    v = 0 and ω = 0 makes it a wait. The bumper is not consulted: backing away from a
    contact is the point. Stops the base when pre-empted.
    """

    def __init__(self, name: str, linear_mps: float, angular_radps: float, duration_s: float):
        super().__init__(name)
        if not (math.isfinite(duration_s) and duration_s > 0.0):
            raise ValueError(f"{name}: duration_s={duration_s} must be > 0")
        self.linear_mps = linear_mps
        self.angular_radps = angular_radps
        self.duration_s = duration_s
        self._started = 0.0

    def initialise(self) -> None:
        self._started = self.robot.clock.now_s()

    def update(self) -> Status:
        elapsed = self.robot.clock.now_s() - self._started
        if elapsed >= self.duration_s:
            self.robot.base.stop()
            self.feedback_message = f"done after {elapsed:.1f} s"
            return Status.SUCCESS
        self.robot.base.command_velocity(self.linear_mps, self.angular_radps)
        self.feedback_message = f"{elapsed:.1f}/{self.duration_s:.1f} s"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if self._robot is not None and new_status == Status.INVALID:
            self._robot.base.stop()


class BackUp(TimedMotion):
    """Reverse `distance_m` at `speed_mps`, unless the mapped obstacles or unseen cells behind
    leave no room (motion.safety): then SUCCESS without moving, since there is no camera at
    the back and the spin that follows frees a disc robot anyway. Unseen cells the robot's
    body has covered (within `contact_m` of ROBOT_PATH) leave room: the camera never sees the
    floor the robot drove over, and backing up mostly retraces it. Reads MAP_OCCUPANCY and
    ROBOT_PATH when present."""

    def __init__(
        self, distance_m: float, speed_mps: float, safety: SafetyParams | None = None
    ) -> None:
        super().__init__("Back up", -abs(speed_mps), 0.0, abs(distance_m) / abs(speed_mps))
        self.distance_m = abs(distance_m)
        self.safety = safety or SafetyParams()
        self.bb = self.attach_blackboard_client(name="Back up")
        self.bb.register_key(key=keys.MAP_OCCUPANCY, access=Access.READ)
        self.bb.register_key(key=keys.ROBOT_PATH, access=Access.READ)
        self._room = True

    def initialise(self) -> None:
        super().initialise()
        self._room = True
        if self.bb.exists(keys.MAP_OCCUPANCY):
            pose = self.robot.pose.pose_map()
            reach = self.distance_m + self.safety.clearance_m
            grid = self.bb.get(keys.MAP_OCCUPANCY)
            near = obstacles_near(
                grid,
                pose.x_m,
                pose.y_m,
                reach,
                unknown=True,
                swept_xy_m=robot_trail(self.bb),
                swept_radius_m=self.safety.contact_m,
            )
            command = VelocityCommand(self.linear_mps, 0.0)
            self._room = arc_is_clear(pose, command, self.distance_m, near, self.safety)

    def update(self) -> Status:
        if not self._room:
            self.robot.base.stop()
            self.feedback_message = "no room behind: not backing up"
            return Status.SUCCESS
        return super().update()


def back_up(
    distance_m: float = 0.15, speed_mps: float = 0.1, safety: SafetyParams | None = None
) -> BackUp:
    """Reverse `distance_m` at `speed_mps` where the map leaves room behind."""
    return BackUp(distance_m, speed_mps, safety)


def spin(angle_rad: float = math.pi / 2, rate_radps: float = 0.8) -> TimedMotion:
    """Turn on the spot by `angle_rad` (sign gives the direction)."""
    return TimedMotion(
        "Spin", 0.0, math.copysign(rate_radps, angle_rad), abs(angle_rad) / rate_radps
    )


def wait(duration_s: float = 1.0) -> TimedMotion:
    """Stand still for `duration_s`."""
    return TimedMotion("Wait", 0.0, 0.0, duration_s)
