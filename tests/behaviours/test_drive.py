"""DrivePath with a fake robot: running, arrival, bump, stuck, and pre-emption."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import py_trees
from fakes import FakeRobot
from py_trees.common import Status

from behaviours import keys
from behaviours.drive import DrivePath
from mapping.geometry import GridGeometry
from mapping.occupancy import OccupancyGrid
from motion.safety import suspect_floor_near
from motion.stuck import StuckParams


def _drive(robot: FakeRobot, path: list[list[float]], **kwargs: object) -> DrivePath:
    bb = py_trees.blackboard.Client(name="test")
    bb.register_key(key=keys.EXPLORE_PATH, access=py_trees.common.Access.WRITE)
    bb.set(keys.EXPLORE_PATH, np.array(path))
    leaf = DrivePath(**kwargs)  # type: ignore[arg-type]
    leaf.setup(robot=robot.ports())
    return leaf


def _run(
    leaf: DrivePath, robot: FakeRobot, ticks: int, each_tick: Callable[[], None] | None = None
) -> list[Status]:
    """Tick `leaf` until it stops running (at most `ticks` times), the robot advancing 0.1 s
    between ticks; `each_tick` is called after every tick."""
    statuses = []
    for _ in range(ticks):
        leaf.tick_once()
        statuses.append(leaf.status)
        if each_tick is not None:
            each_tick()
        if leaf.status != Status.RUNNING:
            break
        robot.advance(0.1)
    return statuses


def test_drives_to_the_goal_running_then_success() -> None:
    robot = FakeRobot()
    leaf = _drive(robot, [[0.0, 0.0], [1.5, 0.0], [1.5, 1.0]])
    statuses = _run(leaf, robot, 400)
    assert statuses[0] == Status.RUNNING and statuses[-1] == Status.SUCCESS
    assert np.hypot(robot.pose.x_m - 1.5, robot.pose.y_m - 1.0) <= 0.15
    assert leaf.feedback_message == "arrived"
    assert robot.command == (0.0, 0.0)


def test_a_bump_fails_and_says_so() -> None:
    robot = FakeRobot(wall_x_m=0.8)
    leaf = _drive(robot, [[0.0, 0.0], [2.0, 0.0]])
    statuses = _run(leaf, robot, 200)
    assert statuses[-1] == Status.FAILURE
    assert leaf.bb.get(keys.EXPLORE_FAILURE) == "bumped"
    assert "bumped" in leaf.feedback_message


def test_no_progress_on_the_backend_clock_is_stuck() -> None:
    robot = FakeRobot()
    robot.blocked = True
    leaf = _drive(robot, [[0.0, 0.0], [2.0, 0.0]], stuck=StuckParams(window_s=3.0))
    statuses = _run(leaf, robot, 100)
    assert statuses[-1] == Status.FAILURE
    assert leaf.bb.get(keys.EXPLORE_FAILURE) == "stuck"
    assert 3.0 <= robot.time_s <= 3.3  # decided on simulated time, not wall time


def test_pre_emption_stops_the_base() -> None:
    robot = FakeRobot()
    leaf = _drive(robot, [[0.0, 0.0], [2.0, 0.0]])
    leaf.tick_once()
    assert robot.command[0] > 0.0
    leaf.stop(Status.INVALID)
    assert robot.command == (0.0, 0.0) and leaf.status == Status.INVALID


def _put_map(grid: OccupancyGrid) -> None:
    """Set MAP_OCCUPANCY on the blackboard."""
    bb = py_trees.blackboard.Client(name="map")
    bb.register_key(key=keys.MAP_OCCUPANCY, access=py_trees.common.Access.WRITE)
    bb.set(keys.MAP_OCCUPANCY, grid)


def _map_with_wall_at(x_m: float) -> None:
    geo = GridGeometry(0.05, -2.0, -2.0, 120, 80)
    log_odds = np.zeros((80, 120), np.float32)
    col = int((x_m + 2.0) / 0.05)
    log_odds[:, col] = 3.0
    _put_map(OccupancyGrid(geo, log_odds))


def test_a_mapped_obstacle_across_the_path_blocks_before_the_bumper_does() -> None:
    robot = FakeRobot(wall_x_m=1.05)  # the real wall, just behind the mapped one
    _map_with_wall_at(1.0)
    leaf = _drive(robot, [[0.0, 0.0], [2.0, 0.0]])
    statuses = _run(leaf, robot, 200)
    assert statuses[-1] == Status.FAILURE
    assert leaf.bb.get(keys.EXPLORE_FAILURE) == "blocked"
    assert not robot.bumped and robot.command == (0.0, 0.0)
    assert 0.6 < robot.pose.x_m < 1.0 - 0.18
    assert "no clear way ahead" in leaf.feedback_message


def _map_with_post_at(x_m: float, y_m: float) -> None:
    """A mapped obstacle cell centred on (x_m, y_m) (cells of 0.05 m from (−2, −2))."""
    geo = GridGeometry(0.05, -2.0, -2.0, 120, 80)
    log_odds = np.zeros((80, 120), np.float32)
    log_odds[int((y_m + 2.0) / 0.05), int((x_m + 2.0) / 0.05)] = 3.0
    _put_map(OccupancyGrid(geo, log_odds))


def _squeeze(on: bool) -> None:
    bb = py_trees.blackboard.Client(name="squeeze")
    bb.register_key(key=keys.EXPLORE_SQUEEZE, access=py_trees.common.Access.WRITE)
    bb.set(keys.EXPLORE_SQUEEZE, on)


def test_along_its_own_trail_the_robot_passes_nearer_than_the_clearance() -> None:
    # A post 0.225 m beside the path: nearer than clearance_m (0.25), farther than contact_m
    # (0.19).
    for squeeze, expected in ((False, Status.FAILURE), (True, Status.SUCCESS)):
        robot = FakeRobot()
        _map_with_post_at(1.025, 0.225)
        _squeeze(squeeze)
        leaf = _drive(robot, [[0.0, 0.0], [2.0, 0.0]])
        statuses = _run(leaf, robot, 400)
        assert statuses[-1] == expected, squeeze
        if squeeze:
            assert robot.pose.x_m > 1.8 and not robot.bumped
        else:
            assert leaf.bb.get(keys.EXPLORE_FAILURE) == "blocked" and robot.pose.x_m < 1.025


def test_floor_the_camera_never_vouched_for_beside_the_path_does_not_block() -> None:
    # A post 0.325 m beside the path, its floor unvouched all round: the skirt (0.12 m)
    # reaches 0.225 m from the path, nearer than clearance_m, yet only a mapped obstacle blocks.
    geo = GridGeometry(0.05, -2.0, -2.0, 120, 80)
    main = np.full((80, 120), -2.0, np.float32)
    main[int(2.325 / 0.05), int(3.025 / 0.05)] = 3.0  # centre (1.025, 0.325)
    layer = np.where(main > 0, main, 0.0).astype(np.float32)
    grid = OccupancyGrid(geo, main, vouched_log_odds=layer)
    suspect = suspect_floor_near(grid, 1.0, 0.0, 0.7, 0.12)
    assert np.min(np.abs(suspect[:, 1])) < 0.25
    _put_map(grid)
    _squeeze(False)
    robot = FakeRobot()
    leaf = _drive(robot, [[0.0, 0.0], [2.0, 0.0]])
    assert _run(leaf, robot, 400)[-1] == Status.SUCCESS
    assert robot.pose.x_m > 1.8 and not robot.bumped


def _corner_run(pocket: bool) -> tuple[list[Status], float]:
    """Drive round a 45° bend, (0, 0) → (1, 0) → (2, 1), past a 0.1 m square of cells inside
    it whose nearest cell centre, (0.875, 0.275), lies 0.275 and 0.283 m from the legs (beyond
    the planner's unknown margin, 0.25 m): unknown when `pocket` (the inside of a seat no beam
    hit), else free like the rest. Returns the statuses and the robot's least distance [m] to
    that cell centre."""
    geo = GridGeometry(0.05, -2.0, -2.0, 120, 80)
    log_odds = np.full((80, 120), -2.0, np.float32)
    if pocket:
        log_odds[45:47, 56:58] = 0.0  # cells x 0.80 … 0.90 m, y 0.25 … 0.35 m
    _put_map(OccupancyGrid(geo, log_odds))
    _squeeze(False)
    robot = FakeRobot()
    leaf = _drive(robot, [[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]])
    distances: list[float] = []

    def watch() -> None:
        distances.append(float(np.hypot(robot.pose.x_m - 0.875, robot.pose.y_m - 0.275)))

    return _run(leaf, robot, 400, watch), min(distances)


def test_the_robot_keeps_clear_of_unknown_cells_where_pure_pursuit_would_cut_a_corner() -> None:
    # Free all round, pure pursuit cuts the bend to within the clearance (0.25 m) of where the
    # cells are (0.234 m); with them unknown it keeps the clearance from them, and arrives.
    cut, cut_nearest = _corner_run(pocket=False)
    kept, kept_nearest = _corner_run(pocket=True)
    assert cut[-1] == kept[-1] == Status.SUCCESS
    assert cut_nearest < 0.24
    assert kept_nearest >= 0.25
