"""The bumper's contacts outlive a resume and go into the bag (the grid's `contacts`); the
grid's vouched layer outlives a resume too."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from behaviours import keys
from mapping.geometry import Pose2D
from mapping.occupancy import OccupancyGrid, OccupancyParams
from mission.bags import BagTopics, read_bag
from mission.recording import MissionRecorder
from mission.resume import load_state, save_state
from perception.sensors import LaserScan

POINTS = [[1.0, 0.5], [1.05, 0.5]]


def _grid() -> OccupancyGrid:
    grid = OccupancyGrid.growing(0.05)
    grid.mark_contacts(np.array(POINTS))
    return grid


def test_a_resumed_grid_keeps_its_contacts(tmp_path: Path) -> None:
    board = {keys.MAP_OCCUPANCY: _grid(), keys.MISSION_START: Pose2D(0.0, 0.0, 0.0)}
    save_state(
        tmp_path, board, pose=Pose2D(0.2, 0.0, 0.0), time_s=3.0, path_length_m=0.2,
        collisions=1, trace=([0.0], [0.0], [0.0]),
    )  # fmt: skip
    state = load_state(tmp_path, OccupancyParams())
    assert state.grid.contacts.tolist() == POINTS
    # and the laser cannot clear them after the resume either
    cells = state.grid.geometry.world_to_cell(1.0, 0.5)
    assert state.grid.log_odds[cells[0], cells[1]] == state.grid.params.log_odds_max


def test_a_resumed_grid_keeps_its_vouched_layer_and_one_without_stays_without(
    tmp_path: Path,
) -> None:
    grid = _grid()
    scan = LaserScan(0.0, 1e-3, 1e-3, 0.05, 3.5, np.array([2.0], np.float32))
    grid.update(scan, Pose2D(0.0, 0.5, 0.0), vouch_from_m=1.2)
    for source in (grid, _grid()):
        board = {keys.MAP_OCCUPANCY: source, keys.MISSION_START: Pose2D(0.0, 0.0, 0.0)}
        save_state(
            tmp_path, board, pose=Pose2D(0.2, 0.0, 0.0), time_s=3.0, path_length_m=0.2,
            collisions=0, trace=([0.0], [0.0], [0.0]),
        )  # fmt: skip
        resumed = load_state(tmp_path, OccupancyParams()).grid
        if source.vouched_log_odds is None:
            assert resumed.vouched_log_odds is None
        else:
            assert resumed.vouched_log_odds is not None
            np.testing.assert_array_equal(resumed.vouched_log_odds, source.vouched_log_odds)
            assert resumed.unvouched_mask().any()


def test_new_contacts_are_recorded_once_as_a_contact_event(tmp_path: Path) -> None:
    grid = _grid()
    board = {keys.MAP_OCCUPANCY: grid, keys.ROBOT_POSE: Pose2D(0.8, 0.5, 0.0)}
    with MissionRecorder(tmp_path / "bag", {"resolution_m": 0.05}) as recorder:
        recorder.on_tick(board, 1.0)
        recorder.on_tick(board, 1.2)  # nothing new: no second event
        grid.mark_contacts(np.array([[2.0, 0.5]]))
        recorder.on_tick(board, 1.4)
    messages, _ = read_bag(tmp_path / "bag", [BagTopics().contact])
    docs = [m.value if isinstance(m.value, dict) else json.loads(m.value) for m in messages]
    assert docs == [{"points_m": POINTS}, {"points_m": [[2.0, 0.5]]}]
