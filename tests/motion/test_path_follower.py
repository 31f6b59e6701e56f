"""Pure pursuit drives a simulated unicycle along paths within its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapping.geometry import Pose2D
from motion.errors import MotionError
from motion.path_follower import FollowerParams, follow_path

DT_S = 0.1


def _drive(pose: Pose2D, path: np.ndarray, params: FollowerParams, steps: int = 2000):
    """Integrate the follower's commands exactly; return (final pose, commands, arrived)."""
    progress, commands = 0.0, []
    for _ in range(steps):
        out = follow_path(pose, path, progress, params)
        progress = out.progress_m
        if out.arrived:
            return pose, commands, True
        v, w = out.command.linear_mps, out.command.angular_radps
        commands.append((v, w))
        yaw = pose.yaw_rad + w * DT_S / 2
        pose = Pose2D(
            pose.x_m + v * DT_S * math.cos(yaw),
            pose.y_m + v * DT_S * math.sin(yaw),
            pose.yaw_rad + w * DT_S,
        )
    return pose, commands, False


def test_reaches_the_goal_of_an_l_shaped_path_within_tolerance() -> None:
    path = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    params = FollowerParams()
    end, commands, arrived = _drive(Pose2D(0.0, 0.0, 0.0), path, params)
    assert arrived
    assert math.hypot(end.x_m - 2.0, end.y_m - 2.0) <= params.goal_tolerance_m
    v = np.array(commands)
    assert v[:, 0].max() <= params.max_linear_mps + 1e-9
    assert np.abs(v[:, 1]).max() <= params.max_angular_radps + 1e-9
    assert v[:, 0].min() >= 0.0  # never reverses


def test_a_goal_behind_turns_on_the_spot_first() -> None:
    out = follow_path(Pose2D(0.0, 0.0, 0.0), np.array([[-2.0, 0.0]]), 0.0, FollowerParams())
    assert out.command.linear_mps == 0.0 and abs(out.command.angular_radps) == 1.0
    assert not out.arrived


def test_progress_never_runs_backwards_on_a_path_that_doubles_back() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.3], [0.0, 0.3], [-1.0, 0.3]])
    # Robot back near the start, but already 2.3 m along: it must not jump back to the start.
    out = follow_path(Pose2D(0.05, 0.28, math.pi), path, 2.3, FollowerParams())
    assert out.progress_m >= 2.3


@settings(max_examples=25, deadline=None)
@given(gx=st.floats(-4, 4), gy=st.floats(-4, 4), yaw=st.floats(-math.pi, math.pi))
def test_any_straight_goal_is_reached(gx: float, gy: float, yaw: float) -> None:
    path = np.array([[0.0, 0.0], [gx, gy]])
    params = FollowerParams()
    end, _, arrived = _drive(Pose2D(0.0, 0.0, yaw), path, params)
    assert arrived and math.hypot(end.x_m - gx, end.y_m - gy) <= params.goal_tolerance_m


@pytest.mark.parametrize("bad", [np.zeros((0, 2)), np.zeros((3,)), np.array([[0.0, np.nan]])])
def test_bad_paths_are_refused(bad: np.ndarray) -> None:
    with pytest.raises(MotionError, match="path"):
        follow_path(Pose2D(0.0, 0.0, 0.0), bad, 0.0, FollowerParams())


def test_bad_parameters_are_named() -> None:
    with pytest.raises(MotionError, match="lookahead_m=-1"):
        FollowerParams(lookahead_m=-1.0)
