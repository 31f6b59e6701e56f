"""Stuck detection on simulated time."""

from __future__ import annotations

import pytest

from mapping.geometry import Pose2D
from motion.errors import MotionError
from motion.stuck import StuckDetector, StuckParams


def test_standing_still_for_a_window_is_stuck() -> None:
    det = StuckDetector(StuckParams(window_s=5.0))
    for i in range(40):
        det.update(i * 0.1, Pose2D(1.0, 1.0, 0.0))
    assert not det.is_stuck()  # only 3.9 s
    for i in range(40, 60):
        det.update(i * 0.1, Pose2D(1.0, 1.0, 0.0))
    assert det.is_stuck()


def test_moving_or_turning_is_not_stuck() -> None:
    mover, turner = StuckDetector(), StuckDetector()
    for i in range(200):
        mover.update(i * 0.1, Pose2D(0.02 * i, 0.0, 0.0))
        turner.update(i * 0.1, Pose2D(0.0, 0.0, 0.05 * i))
    assert not mover.is_stuck()
    assert not turner.is_stuck()


def test_turning_back_and_forth_on_the_spot_is_stuck() -> None:
    # office:1 seed 0 before session 29: yaw between -1.43 and -0.98 rad, period 1.6 s.
    det = StuckDetector(StuckParams(window_s=6.0))
    stuck = []
    for i in range(100):
        phase = (i % 8) / 8.0
        yaw = -1.43 + 0.45 * (2.0 * phase if phase < 0.5 else 2.0 - 2.0 * phase)
        det.update(i * 0.2, Pose2D(1.0, 1.0, yaw))
        stuck.append(det.is_stuck())
    assert not any(stuck[:30]) and stuck[-1]


def test_reset_forgets_history() -> None:
    det = StuckDetector(StuckParams(window_s=1.0))
    for i in range(30):
        det.update(i * 0.1, Pose2D(0.0, 0.0, 0.0))
    assert det.is_stuck()
    det.reset()
    assert not det.is_stuck()


def test_time_running_backwards_is_refused() -> None:
    det = StuckDetector()
    det.update(2.0, Pose2D(0.0, 0.0, 0.0))
    with pytest.raises(MotionError, match="backwards"):
        det.update(1.0, Pose2D(0.0, 0.0, 0.0))
