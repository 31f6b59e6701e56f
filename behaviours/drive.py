"""DrivePath: follow the planned path with regulated pure pursuit until arrival, a bump,
being stuck, or no way ahead clear of the mapped obstacles."""

from __future__ import annotations

import dataclasses

import numpy as np
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.board import squeezing
from behaviours.robot_behaviour import RobotBehaviour
from motion.path_follower import FollowerParams, follow_path
from motion.safety import SafetyParams, obstacles_near, suspect_floor_near, unseen_near
from motion.stuck import StuckDetector, StuckParams


class DrivePath(RobotBehaviour):
    """Drive along EXPLORE_PATH.

    Blackboard: reads EXPLORE_PATH, MAP_OCCUPANCY (when present) and EXPLORE_SQUEEZE; writes
    EXPLORE_FAILURE ("bumped", "stuck", "blocked" or ""). Every command is checked against
    the mapped obstacles near the robot (motion.safety); when no carrot gives a clear arc the
    drive fails as "blocked" before touching anything. Floor that may hide an obstacle
    (motion.safety.suspect_floor_near: unvouched floor at a mapped obstacle's edge) and
    unknown cells (motion.safety.unseen_near: the planner keeps its margin from them, but pure
    pursuit cuts corners, and a pocket no beam entered may be a seat whose edge no beam hit)
    are kept clear of where a carrot allows it, and never block. A path planned along the
    robot's own trail with the margins waived (EXPLORE_SQUEEZE) is checked against `contact_m`
    instead of `clearance_m`: the robot came in through that gap. RUNNING while driving;
    SUCCESS within the goal tolerance; FAILURE on a bump, when blocked, or when no progress
    is made for the stuck window (backend clock). Stops the base when it ends or is pre-empted.
    """

    def __init__(
        self,
        name: str = "Drive",
        params: FollowerParams | None = None,
        stuck: StuckParams | None = None,
        safety: SafetyParams | None = None,
    ) -> None:
        super().__init__(name)
        self.params = params or FollowerParams()
        self.safety = safety or SafetyParams()
        self.stuck = StuckDetector(stuck)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.EXPLORE_PATH, access=Access.READ)
        self.bb.register_key(key=keys.MAP_OCCUPANCY, access=Access.READ)
        self.bb.register_key(key=keys.EXPLORE_SQUEEZE, access=Access.READ)
        self.bb.register_key(key=keys.EXPLORE_FAILURE, access=Access.WRITE)
        self._path = np.zeros((0, 2))
        self._progress_m = 0.0
        self._check = self.safety

    def initialise(self) -> None:
        self._path = np.asarray(self.bb.get(keys.EXPLORE_PATH), dtype=np.float64)
        self._progress_m = 0.0
        self._check = (
            dataclasses.replace(self.safety, clearance_m=self.safety.contact_m)
            if squeezing(self.bb)
            else self.safety
        )
        self.stuck.reset()
        self.bb.set(keys.EXPLORE_FAILURE, "")

    def update(self) -> Status:
        robot = self.robot
        if robot.base.is_bumped():
            robot.base.stop()
            self.bb.set(keys.EXPLORE_FAILURE, "bumped")
            self.feedback_message = "bumped into something"
            return Status.FAILURE
        pose = robot.pose.pose_map()
        obstacles = suspect = None
        if self.bb.exists(keys.MAP_OCCUPANCY):
            grid = self.bb.get(keys.MAP_OCCUPANCY)
            reach_m = self.params.lookahead_m + self.safety.clearance_m
            obstacles = obstacles_near(grid, pose.x_m, pose.y_m, reach_m)
            suspect = np.concatenate(
                [
                    suspect_floor_near(grid, pose.x_m, pose.y_m, reach_m, self.safety.skirt_m),
                    unseen_near(grid, pose.x_m, pose.y_m, reach_m),
                ]
            )
        out = follow_path(
            pose, self._path, self._progress_m, self.params, obstacles, self._check, suspect
        )
        self._progress_m = out.progress_m
        if out.arrived:
            robot.base.stop()
            self.feedback_message = "arrived"
            return Status.SUCCESS
        if out.blocked:
            robot.base.stop()
            self.bb.set(keys.EXPLORE_FAILURE, "blocked")
            self.feedback_message = f"no clear way ahead with {out.remaining_m:.1f} m to go"
            return Status.FAILURE
        self.stuck.update(robot.clock.now_s(), pose)
        if self.stuck.is_stuck():
            robot.base.stop()
            self.bb.set(keys.EXPLORE_FAILURE, "stuck")
            self.feedback_message = f"stuck with {out.remaining_m:.1f} m to go"
            return Status.FAILURE
        robot.base.command_velocity(out.command.linear_mps, out.command.angular_radps)
        self.feedback_message = f"{out.remaining_m:.1f} m to go"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if self._robot is not None and new_status in (Status.INVALID, Status.FAILURE):
            self._robot.base.stop()
