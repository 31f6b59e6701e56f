"""DrivePath: follow the planned path with regulated pure pursuit until arrival, a bump or
being stuck."""

from __future__ import annotations

import numpy as np
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.robot_behaviour import RobotBehaviour
from motion.path_follower import FollowerParams, follow_path
from motion.stuck import StuckDetector, StuckParams


class DrivePath(RobotBehaviour):
    """Drive along EXPLORE_PATH.

    Blackboard: reads EXPLORE_PATH; writes EXPLORE_FAILURE ("bumped", "stuck" or "").
    RUNNING while driving; SUCCESS within the goal tolerance; FAILURE on a bump or when no
    progress is made for the stuck window (backend clock). Stops the base when it ends or
    is pre-empted.
    """

    def __init__(
        self,
        name: str = "Drive",
        params: FollowerParams | None = None,
        stuck: StuckParams | None = None,
    ) -> None:
        super().__init__(name)
        self.params = params or FollowerParams()
        self.stuck = StuckDetector(stuck)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.EXPLORE_PATH, access=Access.READ)
        self.bb.register_key(key=keys.EXPLORE_FAILURE, access=Access.WRITE)
        self._path = np.zeros((0, 2))
        self._progress_m = 0.0

    def initialise(self) -> None:
        self._path = np.asarray(self.bb.get(keys.EXPLORE_PATH), dtype=np.float64)
        self._progress_m = 0.0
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
        out = follow_path(pose, self._path, self._progress_m, self.params)
        self._progress_m = out.progress_m
        if out.arrived:
            robot.base.stop()
            self.feedback_message = "arrived"
            return Status.SUCCESS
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
