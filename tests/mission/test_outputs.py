"""MissionOutputs: places written on the background thread, in order, from the state the
mission was in when the place was finished; failed writes are raised, not lost."""

from __future__ import annotations

import logging
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from behaviours import keys
from behaviours.ports import ObservedPlace
from mapping.geometry import GridGeometry, Pose2D
from mapping.map_files import load_map
from mapping.occupancy import OccupancyGrid
from mission import outputs
from mission.outputs import MissionOutputs
from perception.sensors import CameraIntrinsics, CameraMount, LaserScan, RgbdFrame


def _place(index: int) -> ObservedPlace:
    intr = CameraIntrinsics.from_fov(16, 12, 58.0)
    rgb = np.full((12, 16, 3), index, np.uint8)
    frame = RgbdFrame(rgb, np.ones((12, 16), np.float32), intr, CameraMount(), 1.0 + index)
    p = np.full(8, 0.02)
    p[4] = 0.86
    return ObservedPlace(
        index, Pose2D(1.0, 1.0, 0.0), (frame,), np.zeros((12, 40, 3), np.uint8), None, p,
        "office", 1.0 + index,
    )  # fmt: skip


def _grid() -> OccupancyGrid:
    return OccupancyGrid(GridGeometry(0.05, 0.0, 0.0, 60, 40))


def _scan_east(grid: OccupancyGrid) -> None:
    """Integrate one beam from (0.5, 1.0) m east to a hit at 1.5 m."""
    scan = LaserScan(0.0, 0.0, 0.01, 0.05, 3.0, np.array([1.5], np.float32))
    grid.update(scan, Pose2D(0.5, 1.0, 0.0))


def _outputs(tmp_path: Path, **kwargs: Any) -> MissionOutputs:
    return MissionOutputs(tmp_path, logging.getLogger("test_outputs"), **kwargs)


def test_places_maps_and_checkpoints_are_written_in_order(tmp_path: Path) -> None:
    saved: list[tuple[int, bool]] = []

    def checkpoint(blackboard: dict[str, Any]) -> Any:
        count = blackboard[keys.PLACE_COUNT]
        # Run on the writer after the place's files: they must be there already.
        return lambda: saved.append((count, (tmp_path / f"places/{count - 1:03d}").is_dir()))

    out = _outputs(tmp_path, checkpoint=checkpoint)
    grid = _grid()
    for i in range(3):
        out.place_observed(_place(i), {keys.MAP_OCCUPANCY: grid, keys.PLACE_COUNT: i + 1})
    assert out.place_count == 3  # counted at once, written in the background
    out.flush()
    assert saved == [(1, True), (2, True), (3, True)]
    assert sorted(p.name for p in (tmp_path / "places").iterdir()) == ["000", "001", "002"]
    assert (tmp_path / "map.yaml").is_file()


def test_the_maps_show_the_grid_as_it_was_when_the_place_was_finished(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    release = threading.Event()
    write_place = outputs.write_place

    def slow_write_place(out_dir: Path, place: ObservedPlace) -> Path:
        assert release.wait(10.0)
        return write_place(out_dir, place)

    monkeypatch.setattr(outputs, "write_place", slow_write_place)
    out = _outputs(tmp_path)
    grid, path = _grid(), [(0.5, 1.0)]
    before = grid.copy()
    out.place_observed(_place(0), {keys.MAP_OCCUPANCY: grid, keys.ROBOT_PATH: path})
    _scan_east(grid)  # the mission goes on while the writer waits
    path.append((0.7, 1.0))
    assert not np.array_equal(grid.free_mask(), before.free_mask())
    release.set()
    out.flush()
    written = load_map(tmp_path / "map.yaml")
    assert np.array_equal(written.free_mask(), before.free_mask())


def test_a_failed_write_is_raised_with_the_folder(tmp_path: Path) -> None:
    out = _outputs(tmp_path)
    (tmp_path / "places").write_text("a file where the places folder belongs")
    out.place_observed(_place(0), {})
    with pytest.raises(OSError, match=f"writing a place into {tmp_path}"):
        out.flush()
    out.flush()  # reported once: the next place may still be written
