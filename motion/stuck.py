"""Stuck detection: no progress (translation or rotation) for a while, in the backend's time."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from mapping.geometry import Pose2D, wrap_angle
from motion.errors import MotionError


@dataclass(frozen=True)
class StuckParams:
    """The robot is stuck when, over the last `window_s` seconds of commanded motion, it moved
    less than `min_translation_m` and turned less than `min_rotation_rad` net: turning back
    and forth on the spot (a follower torn between two carrots) is no progress."""

    window_s: float = 6.0
    min_translation_m: float = 0.08
    min_rotation_rad: float = 0.25

    def __post_init__(self) -> None:
        if not self.window_s > 0.0:
            raise MotionError(f"stuck window_s={self.window_s} must be > 0")


class StuckDetector:
    """Feed it the pose at each tick while motion is commanded; ask `is_stuck()`.

    Time comes from the caller (the backend's clock), never from the wall clock.
    """

    def __init__(self, params: StuckParams | None = None) -> None:
        self.params = params or StuckParams()
        self._history: deque[tuple[float, Pose2D]] = deque()

    def reset(self) -> None:
        """Forget the history (call when a new motion starts or the robot was told to stop)."""
        self._history.clear()

    def update(self, stamp_s: float, pose: Pose2D) -> None:
        """Record the pose at time `stamp_s` [s]; stamps must not run backwards."""
        if self._history and stamp_s < self._history[-1][0]:
            raise MotionError(f"stamp {stamp_s} s runs backwards from {self._history[-1][0]} s")
        self._history.append((stamp_s, pose))
        while len(self._history) > 2 and stamp_s - self._history[1][0] >= self.params.window_s:
            self._history.popleft()

    def is_stuck(self) -> bool:
        """True when a full window has passed with too little translation and rotation."""
        if len(self._history) < 2:
            return False
        t0, first = self._history[0]
        t1, last = self._history[-1]
        if t1 - t0 < self.params.window_s:
            return False
        moved = max(first.distance_to(p) for _, p in self._history)
        poses = [p for _, p in self._history]
        turned = abs(
            sum(wrap_angle(b.yaw_rad - a.yaw_rad) for a, b in zip(poses, poses[1:], strict=False))
        )
        return moved < self.params.min_translation_m and turned < self.params.min_rotation_rad
