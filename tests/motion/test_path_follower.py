"""Pure pursuit drives a simulated unicycle along paths within its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapping.astar import plan_path
from mapping.costmap import CostmapParams, build_costmap
from mapping.geometry import GridGeometry, Pose2D
from motion.errors import MotionError
from motion.path_follower import FollowerParams, follow_path
from motion.safety import SafetyParams

DT_S = 0.1
TICK_S = 0.2
"""The mission's tick (5 Hz), for drives with the safety check."""


def _advance(pose: Pose2D, v: float, w: float, dt_s: float) -> Pose2D:
    """A unicycle moved by (v [m/s], w [rad/s]) for dt_s [s] (midpoint heading)."""
    yaw = pose.yaw_rad + w * dt_s / 2
    return Pose2D(
        pose.x_m + v * dt_s * math.cos(yaw),
        pose.y_m + v * dt_s * math.sin(yaw),
        pose.yaw_rad + w * dt_s,
    )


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
        pose = _advance(pose, v, w, DT_S)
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


def _follow_safely(path: np.ndarray, pose: Pose2D, obstacles: np.ndarray):
    """Drive the follower along `path` with the safety check against `obstacles` (K, 2) [m],
    integrating its commands at the mission's tick; returns (arrived, blocked, the closest
    any pose came to an obstacle [m])."""
    progress, closest = 0.0, math.inf
    for _ in range(300):
        out = follow_path(pose, path, progress, FollowerParams(), obstacles, SafetyParams())
        if out.arrived or out.blocked:
            return out.arrived, out.blocked, closest
        progress = out.progress_m
        pose = _advance(pose, out.command.linear_mps, out.command.angular_radps, TICK_S)
        closest = min(closest, float(np.hypot(*(obstacles - (pose.x_m, pose.y_m)).T).min()))
    return False, False, closest


def test_a_path_planned_from_inside_the_inflated_zone_is_driven_out_of_it() -> None:
    """office_b seed 2: driving along a cabinet it had just mapped, the robot stands 0.23 m
    beside the cabinet's line and 0.26 m from its corner, inside the planner's 0.28 m zone
    (tests/mapping/test_astar.py plans this)."""
    occ = np.zeros((60, 80), dtype=bool)
    occ[30, 10:40] = True  # the cabinet, x 0.5–2.0 m
    geo = GridGeometry(0.05, 0.0, 0.0, 80, 60)
    cm = build_costmap(occ, np.zeros_like(occ), geo, CostmapParams(inflation_margin_m=0.10))
    start = Pose2D(0.525 - 0.12, 1.525 - 0.23, 0.0)
    wall = geo.cell_to_world(*np.nonzero(occ))
    path = plan_path(cm, (start.x_m, start.y_m), (3.0, start.y_m)).points_m
    arrived, blocked, closest = _follow_safely(path, start, wall)
    assert arrived and not blocked
    assert closest >= SafetyParams().contact_m
    # Without the escape cell (the path as planned before), straight on: no clear way ahead.
    assert _follow_safely(np.delete(path, 1, axis=0), start, wall)[1]


def test_unseen_cells_behind_a_turning_robot_do_not_make_it_turn_back_and_forth() -> None:
    """office:1 seed 0 (session 29): at the start, facing the cells behind it that the camera
    had not yet seen, the robot turned left for the full carrot (turning on the spot clears
    anything) and right for the quarter carrot (the arcs towards the others came near the
    unseen cells) for the whole mission. With each carrot judged by the line to it as well
    as its arc, and a turn towards the first whose line is clear, the choice holds while it
    turns, and it drives off along the path."""
    pose = Pose2D(0.0, 0.0, -1.09)
    path = np.array([[0.0, 0.04], [-0.05, -0.12], [0.0, -0.16], [1.74, -0.16]])
    block = [(x, y) for x in np.arange(-0.2, 0.11, 0.05) for y in np.arange(0.14, 0.69, 0.05)]
    row = [(x, 0.69) for x in np.arange(-0.7, 0.71, 0.05)]
    unseen = np.array(block + row)
    none = np.zeros((0, 2))
    params, progress, start = FollowerParams(), 0.0, pose
    for _ in range(50):  # 10 s at the mission's tick
        out = follow_path(pose, path, progress, params, none, None, unseen)
        assert not out.blocked
        progress = out.progress_m
        pose = _advance(pose, out.command.linear_mps, out.command.angular_radps, TICK_S)
    assert np.hypot(pose.x_m - start.x_m, pose.y_m - start.y_m) > 1.0


def test_when_only_the_line_to_a_carrot_is_clear_the_robot_turns_towards_it_first() -> None:
    """Suspect cells in a row 0.26 m beside a straight path: from a heading 0.69 rad off,
    every carrot's arc bulges towards them, the line to the carrot does not. The robot turns
    on the spot (where without them it would drive the arc), then drives along the path
    keeping its clearance from them."""
    path = np.array([[0.0, 0.0], [2.0, 0.0]])
    suspect = np.array([[x, 0.26] for x in np.arange(-0.3, 2.3, 0.02)])
    none, params = np.zeros((0, 2)), FollowerParams()
    pose = Pose2D(0.0, 0.0, 0.69)
    assert follow_path(pose, path, 0.0, params, none).command.linear_mps > 0.0
    first = follow_path(pose, path, 0.0, params, none, None, suspect).command
    assert first.linear_mps == 0.0 and first.angular_radps < 0.0
    progress, closest = 0.0, math.inf
    for _ in range(25):  # 5 s at the mission's tick
        out = follow_path(pose, path, progress, params, none, None, suspect)
        progress = out.progress_m
        pose = _advance(pose, out.command.linear_mps, out.command.angular_radps, TICK_S)
        closest = min(closest, float(np.hypot(*(suspect - (pose.x_m, pose.y_m)).T).min()))
    assert pose.x_m > 1.0
    assert closest >= SafetyParams().clearance_m - 0.01
