"""CaptureViews: turn on the spot through the 8 view yaws, taking one RGB-D frame at each."""

from __future__ import annotations

from typing import Any

from py_trees.common import Access, Status

from behaviours import keys
from behaviours.ports import ViewListener
from behaviours.robot_behaviour import RobotBehaviour, needs
from mapping.geometry import Pose2D, wrap_angle
from motion.rotation import RotationParams, rotate_to
from perception.sensors import RgbdFrame
from perception.views import N_VIEWS, view_yaws_rad


class CaptureViews(RobotBehaviour):
    """Rotate through `n_views` yaws 360°/n apart, starting at the current heading.

    Blackboard: writes, when done, PLACE_VIEWS (list of RgbdFrame, in capture order),
    PLACE_YAWS (the measured yaw of each, unwrapped so they increase) and PLACE_POSE.
    At each yaw the robot stops, waits `settle_s` on the backend clock, and captures.
    RUNNING while turning; SUCCESS with all views; FAILURE when a turn takes longer than
    `turn_timeout_s` (the base is blocked). Stops the base when pre-empted. Each frame is
    handed, as it is taken, to the `view_listener` of setup() if one is given.
    """

    def __init__(
        self,
        name: str = "Capture 8 views",
        n_views: int = N_VIEWS,
        rotation: RotationParams | None = None,
        settle_s: float = 0.2,
        turn_timeout_s: float = 15.0,
    ) -> None:
        super().__init__(name)
        self.n_views = n_views
        self.rotation = rotation or RotationParams()
        self.settle_s = settle_s
        self.turn_timeout_s = turn_timeout_s
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.PLACE_VIEWS, keys.PLACE_YAWS, keys.PLACE_POSE):
            self.bb.register_key(key=key, access=Access.WRITE)
        self._targets: list[float] = []
        self._frames: list[RgbdFrame] = []
        self._yaws: list[float] = []
        self._start: Pose2D | None = None
        self._reached_at: float | None = None
        self._turn_started: float = 0.0
        self._listener: ViewListener | None = None

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        if kwargs.get("view_listener") is not None:
            self._listener = needs(kwargs, "view_listener", ViewListener, self.name)

    def initialise(self) -> None:
        self._start = self.robot.pose.pose_map()
        self._targets = list(view_yaws_rad(self.n_views, self._start.yaw_rad))
        self._frames = []
        self._yaws = []
        self._reached_at = None
        self._turn_started = self.robot.clock.now_s()
        if self._listener is not None:
            self._listener.views_started()

    def update(self) -> Status:
        robot = self.robot
        now = robot.clock.now_s()
        index = len(self._frames)
        yaw = robot.pose.pose_map().yaw_rad
        command, reached = rotate_to(yaw, self._targets[index], self.rotation)
        if not reached:
            if now - self._turn_started > self.turn_timeout_s:
                robot.base.stop()
                self.feedback_message = (
                    f"view {index}: turn timed out after {self.turn_timeout_s} s"
                )
                return Status.FAILURE
            self._reached_at = None
            robot.base.command_velocity(command.linear_mps, command.angular_radps)
            self.feedback_message = f"turning to view {index + 1}/{self.n_views}"
            return Status.RUNNING
        robot.base.stop()
        if self._reached_at is None:
            self._reached_at = now
        if now - self._reached_at < self.settle_s:
            self.feedback_message = f"settling for view {index + 1}/{self.n_views}"
            return Status.RUNNING
        self._frames.append(robot.camera.capture())
        if self._listener is not None:
            self._listener.view_captured(self._frames[-1].rgb)
        self._yaws.append(self._targets[index] + wrap_angle(yaw - self._targets[index]))
        self._reached_at = None
        self._turn_started = now
        if len(self._frames) == self.n_views:
            self.bb.set(keys.PLACE_VIEWS, list(self._frames))
            self.bb.set(keys.PLACE_YAWS, list(self._yaws))
            self.bb.set(keys.PLACE_POSE, self._start)
            self.feedback_message = f"captured {self.n_views} views"
            return Status.SUCCESS
        self.feedback_message = f"captured view {len(self._frames)}/{self.n_views}"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if self._robot is not None and new_status == Status.INVALID:
            self._robot.base.stop()
