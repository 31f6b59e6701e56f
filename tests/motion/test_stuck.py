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
