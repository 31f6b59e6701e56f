"""Collision checking of commands against mapped obstacles, and the follower's use of it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mapping.geometry import GridGeometry, Pose2D
from mapping.occupancy import OccupancyGrid
from motion.commands import VelocityCommand
from motion.errors import MotionError
from motion.path_follower import FollowerParams, follow_path
from motion.safety import (
    SafetyParams,
    _window,
    arc_is_clear,
    arc_poses,
    obstacles_near,
    suspect_floor_near,
    unseen_near,
)


def test_arc_poses_follow_straight_lines_and_circles() -> None:
    straight = arc_poses(Pose2D(1.0, 2.0, math.pi / 2), VelocityCommand(0.3, 0.0), 0.5, 0.1)
    np.testing.assert_allclose(straight[-1], [1.0, 2.5], atol=1e-12)
    np.testing.assert_allclose(straight[:, 0], 1.0, atol=1e-12)
    # A quarter circle of radius 1 (v/ω = 1 m) to the left.
    arc = arc_poses(Pose2D(0.0, 0.0, 0.0), VelocityCommand(0.5, 0.5), math.pi / 2, 0.01)
    np.testing.assert_allclose(arc[-1], [1.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(np.hypot(arc[:, 0], arc[:, 1] - 1.0), 1.0, atol=1e-9)
    back = arc_poses(Pose2D(0.0, 0.0, 0.0), VelocityCommand(-0.1, 0.0), 0.2, 0.05)
    np.testing.assert_allclose(back[-1], [-0.2, 0.0], atol=1e-12)


def test_an_arc_into_an_obstacle_is_refused_and_one_past_it_is_not() -> None:
    obstacle = np.array([[1.0, 0.0]])
    pose = Pose2D(0.0, 0.0, 0.0)
    assert not arc_is_clear(pose, VelocityCommand(0.3, 0.0), 1.0, obstacle)
    assert arc_is_clear(pose, VelocityCommand(0.3, 0.0), 0.7, obstacle)  # stops 0.3 m short
    # Passing 0.2 m to the side is under the 0.23 m clearance; 0.3 m is not.
    assert not arc_is_clear(pose, VelocityCommand(0.3, 0.0), 2.0, np.array([[1.0, 0.2]]))
    assert arc_is_clear(pose, VelocityCommand(0.3, 0.0), 2.0, np.array([[1.0, 0.3]]))
    assert arc_is_clear(pose, VelocityCommand(0.0, 1.0), 1.0, obstacle)  # turning on the spot
    assert arc_is_clear(pose, VelocityCommand(0.3, 0.0), 1.0, np.zeros((0, 2)))


def test_a_robot_too_close_may_go_along_or_away_but_not_closer() -> None:
    pose = Pose2D(0.0, 0.0, 0.0)
    behind = np.array([[-0.2, 0.0]])  # nearer than the clearance already
    assert arc_is_clear(pose, VelocityCommand(0.3, 0.0), 0.5, behind)
    assert not arc_is_clear(pose, VelocityCommand(-0.1, 0.0), 0.1, behind)
    # Beside a wall 0.21 m to the left: along it or away from it, yes; towards it, no.
    wall = np.array([[x, 0.21] for x in np.arange(-1.0, 1.0, 0.05)])
    assert arc_is_clear(pose, VelocityCommand(0.3, 0.0), 0.3, wall)
    assert arc_is_clear(Pose2D(0.0, 0.0, -0.6), VelocityCommand(0.3, 0.0), 0.3, wall)
    assert not arc_is_clear(Pose2D(0.0, 0.0, 0.6), VelocityCommand(0.3, 0.0), 0.3, wall)
    # A slow drift closer stops at contact_m (0.19 m), whatever the start.
    assert not arc_is_clear(pose, VelocityCommand(0.3, 0.02), 1.0, wall)


def test_obstacles_near_lists_occupied_cell_centres_in_the_window() -> None:
    geo = GridGeometry(0.05, 0.0, 0.0, 100, 100)
    log_odds = np.zeros((100, 100), np.float32)
    log_odds[40, 60] = 3.0  # centre (3.025, 2.025)
    log_odds[5, 5] = 3.0  # far away
    grid = OccupancyGrid(geo, log_odds)
    near = obstacles_near(grid, 3.0, 2.0, 0.5)
    np.testing.assert_allclose(near, [[3.025, 2.025]])
    assert obstacles_near(grid, 30.0, 30.0, 0.5).shape == (0, 2)  # window outside the grid


def test_the_window_holds_the_cells_world_to_cell_gives_for_its_corners() -> None:
    geo = GridGeometry(0.05, -3.2, 1.7, 90, 70)
    grid = OccupancyGrid(geo, np.zeros((70, 90), np.float32))
    rng = np.random.default_rng(0)
    windows = rng.uniform([-4.0, 1.0, 0.0], [2.0, 5.5, 1.0], size=(300, 3))  # x, y, half [m]
    for x, y, half in windows:
        (r0, c0), (r1, c1) = geo.world_to_cell([x - half, x + half], [y - half, y + half])
        expected = np.zeros((70, 90), bool)
        expected[max(r0, 0) : max(r1 + 1, 0), max(c0, 0) : max(c1 + 1, 0)] = True
        box = _window(grid, x, y, half)
        got = np.zeros_like(expected)
        if box is not None:
            got[box] = True
        assert np.array_equal(got, expected)
        assert (box is None) == (not expected.any())


def test_unknown_cells_the_robot_has_driven_over_are_left_out() -> None:
    geo = GridGeometry(0.05, 0.0, 0.0, 20, 20)
    log_odds = np.full((20, 20), -2.0, np.float32)
    log_odds[10, :] = 0.0  # an unseen row at y = 0.525 m
    log_odds[10, 2] = 3.0  # with one occupied cell in it, centre (0.125, 0.525)
    grid = OccupancyGrid(geo, log_odds)
    assert obstacles_near(grid, 0.5, 0.5, 0.4).shape == (1, 2)  # occupied only
    every = obstacles_near(grid, 0.5, 0.5, 0.4, unknown=True)
    assert np.all(every[:, 1] == 0.525) and every.shape[0] >= 16  # row 10 across the window
    # Driven north along x = 0.525 m to y = 0.6 m, then east: the unseen cells of row 10
    # within 0.19 m of that are left out (from x = 0.375 m on: 0.325 m is 0.20 m away).
    trail = np.array([[0.525, 0.0], [0.525, 0.6], [0.9, 0.6]])
    left = obstacles_near(grid, 0.5, 0.5, 0.4, True, trail, 0.19)
    kept = every[every[:, 0] < 0.35]
    np.testing.assert_allclose(np.sort(left[:, 0]), np.sort(kept[:, 0]))
    assert np.all(left[:, 1] == 0.525)
    assert np.isclose(left, [0.125, 0.525]).all(axis=1).any()  # the occupied cell stays
    one = obstacles_near(grid, 0.5, 0.5, 0.4, True, np.array([[0.525, 0.525]]), 0.19)
    assert one.shape[0] == every.shape[0] - 7  # a single position: x 0.375 … 0.675 m out
    long_leg = np.array([[0.525, -5.0], [0.525, 5.0]])  # both ends far outside the window
    far = obstacles_near(grid, 0.5, 0.5, 0.4, True, long_leg, 0.19)
    assert far.shape[0] == every.shape[0] - 7
    crossed = log_odds.copy()
    crossed[10, 11] = 3.0  # an occupied cell under the trail is never left out
    near = obstacles_near(OccupancyGrid(geo, crossed), 0.5, 0.5, 0.4, True, trail, 0.19)
    assert np.isclose(near, [0.575, 0.525]).all(axis=1).any()


def test_unseen_near_lists_the_unknown_cells_only() -> None:
    geo = GridGeometry(0.05, 0.0, 0.0, 20, 20)
    log_odds = np.full((20, 20), -2.0, np.float32)
    log_odds[10, 4:8] = 0.0  # unknown, centres x 0.225 … 0.375, y 0.525
    log_odds[10, 8] = 3.0  # occupied
    log_odds[10, 9] = -0.1  # undecided (between the free and occupied thresholds)
    grid = OccupancyGrid(geo, log_odds)
    unseen = unseen_near(grid, 0.5, 0.5, 0.4)
    np.testing.assert_allclose(np.sort(unseen[:, 0]), [0.225, 0.275, 0.325, 0.375, 0.475])
    assert np.all(unseen[:, 1] == 0.525)
    swept = unseen_near(grid, 0.5, 0.5, 0.4, np.array([[0.225, 0.0], [0.225, 1.0]]), 0.06)
    np.testing.assert_allclose(np.sort(swept[:, 0]), [0.325, 0.375, 0.475])
    assert unseen_near(grid, 30.0, 30.0, 0.5).shape == (0, 2)


def test_the_follower_shortens_its_carrot_round_a_corner_and_blocks_in_a_dead_end() -> None:
    # An L-shaped path with an obstacle mapped late just beside its second leg: the full
    # lookahead's arc swings round to it, a nearer carrot keeps to the first leg.
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pose = Pose2D(0.75, 0.0, 0.0)
    params = FollowerParams(lookahead_m=0.45)
    late = np.array([[1.15, 0.2]])
    free = follow_path(pose, path, 0.75, params)
    assert not arc_is_clear(pose, free.command, 0.45, late)
    guarded = follow_path(pose, path, 0.75, params, late)
    assert not guarded.blocked
    assert guarded.command != free.command
    ahead = arc_poses(pose, guarded.command, 0.225, 0.02)
    assert np.min(np.hypot(*(ahead - late[0]).T)) >= SafetyParams().clearance_m
    wall = np.array([[0.9, y] for y in np.linspace(-0.5, 0.5, 21)])
    blocked = follow_path(Pose2D(0.6, 0.0, 0.0), path, 0.6, params, wall)
    assert blocked.blocked and blocked.command == VelocityCommand(0.0, 0.0)


def _seat_edge_grid(vouched: bool = True) -> OccupancyGrid:
    """Free floor with a mapped edge at x = 1.025 m (column 20, y 0.525–1.475 m); the vouched
    layer holds the floor east of it (x ≥ 1.05 m) unvouched, and one cell at (0.275, 0.275)
    occupied that the main layer holds free (a seat looked over from too near)."""
    geo = GridGeometry(0.05, 0.0, 0.0, 40, 40)
    main = np.full((40, 40), -2.0, np.float32)
    main[10:30, 20] = 3.0
    layer = np.full((40, 40), -2.0, np.float32)
    layer[:, 21:] = 0.0
    layer[10:30, 20] = 3.0
    layer[5, 5] = 3.0
    return OccupancyGrid(geo, main, vouched_log_odds=layer if vouched else None)


def test_suspect_floor_is_unvouched_floor_at_an_obstacles_edge() -> None:
    grid = _seat_edge_grid()
    suspect = suspect_floor_near(grid, 1.0, 1.0, 0.6, 0.12)
    # Columns 21 and 22 (x 1.075, 1.125 m: within 0.12 m of the edge), not the edge itself,
    # not column 23 (0.15 m away), not the vouched floor west of the edge.
    assert suspect.shape[0] > 0
    np.testing.assert_allclose(np.unique(np.round(suspect[:, 0], 3)), [1.075, 1.125])
    assert np.isclose(suspect, [1.125, 1.025]).all(axis=1).any()
    assert np.all(np.abs(suspect - [1.0, 1.0]) <= 0.6 + 0.025)
    # What only the vouched layer holds occupied is suspect; the vouched floor round it is not.
    np.testing.assert_allclose(suspect_floor_near(grid, 0.3, 0.3, 0.2, 0.12), [[0.275, 0.275]])
    assert suspect_floor_near(_seat_edge_grid(vouched=False), 1.0, 1.0, 0.6, 0.12).shape == (0, 2)
    assert suspect_floor_near(grid, 1.0, 1.0, 0.6, 0.0).shape == (0, 2)


def test_the_follower_keeps_clear_of_suspect_floor_where_it_can_but_is_not_blocked_by_it() -> None:
    # The L-shaped path of the test above, the late cell now only suspect: a nearer carrot
    # keeps clear of it.
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pose = Pose2D(0.75, 0.0, 0.0)
    params = FollowerParams(lookahead_m=0.45)
    none = np.zeros((0, 2))
    suspect = np.array([[1.15, 0.2]])
    free = follow_path(pose, path, 0.75, params, none)
    kept = follow_path(pose, path, 0.75, params, none, None, suspect)
    assert not kept.blocked and kept.command != free.command
    ahead = arc_poses(pose, kept.command, 0.225, 0.02)
    assert np.min(np.hypot(*(ahead - suspect[0]).T)) >= SafetyParams().clearance_m
    # Suspect floor all across the way: the robot goes on as if it were not there.
    wall = np.array([[0.9, y] for y in np.linspace(-0.5, 0.5, 21)])
    start = Pose2D(0.6, 0.0, 0.0)
    through = follow_path(start, path, 0.6, params, none, None, wall)
    assert not through.blocked
    assert through.command == follow_path(start, path, 0.6, params, none).command


def test_safety_parameters_are_checked() -> None:
    with pytest.raises(MotionError, match="clearance_m=-1"):
        SafetyParams(clearance_m=-1.0)
    with pytest.raises(MotionError, match="skirt_m=-0.1"):
        SafetyParams(skirt_m=-0.1)
    assert SafetyParams(skirt_m=0.0).skirt_m == 0.0


def test_a_blocked_robot_first_turns_to_face_its_path() -> None:
    path = np.array([[0.0, 0.0], [2.0, 0.0]])
    obstacle = np.array([[0.2, -0.05]])  # just right of the path, close ahead
    turned = follow_path(Pose2D(0.0, 0.0, 0.5), path, 0.0, FollowerParams(), obstacle)
    assert not turned.blocked
    assert turned.command.linear_mps == 0.0 and turned.command.angular_radps < 0.0
    facing = follow_path(Pose2D(0.0, 0.0, 0.0), path, 0.0, FollowerParams(), obstacle)
    assert facing.blocked
