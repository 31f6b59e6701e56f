"""Coverage metric: explored fraction of the reachable free space, across grid extents."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mapping.errors import GridError
from mapping.geometry import GridGeometry, Pose2D
from mapping.map_files import MapFile
from mapping.metrics import (
    ExploredFraction,
    explored_fraction,
    semantic_accuracy,
    semantic_confusion,
)
from mapping.occupancy import OccupancyGrid
from perception.sensors import LaserScan


def _map_free_left_half() -> MapFile:
    """A 4 m × 2 m map at 0.05 m whose left half (x < 2) is free."""
    g = GridGeometry(0.05, 0.0, 0.0, 80, 40)
    occ = np.full(g.shape, -1, np.int8)
    occ[:, :40] = 0
    return MapFile(occ, g)


def test_half_explored_at_the_same_grid() -> None:
    m = _map_free_left_half()
    truth = np.ones(m.geometry.shape, bool)
    assert explored_fraction(m, truth, m.geometry) == pytest.approx(0.5)


def test_truth_on_a_coarser_larger_grid() -> None:
    m = _map_free_left_half()
    # Truth at 0.1 m over 8 m × 2 m: free everywhere; the map covers x ∈ [0, 4) and knows
    # x ∈ [0, 2) as free, so a quarter of the truth is explored.
    truth_geometry = GridGeometry(0.1, -2.0, 0.0, 80, 20)
    truth = np.ones(truth_geometry.shape, bool)
    assert explored_fraction(m, truth, truth_geometry) == pytest.approx(0.25)
    # Only the truth's free cells count.
    truth[:, :20] = False  # x < 0 is not reachable free space
    assert explored_fraction(m, truth, truth_geometry) == pytest.approx(1 / 3)


def test_an_occupancy_grid_after_a_scan() -> None:
    grid = OccupancyGrid.growing(0.05)
    scan = LaserScan(-math.pi, math.pi, math.pi / 360, 0.0, 1.0, np.full(720, np.inf, np.float32))
    grid.update(scan, Pose2D(0.0, 0.0, 0.0))  # clears a disc of radius 1 m
    truth_geometry = GridGeometry(0.02, -2.0, -2.0, 200, 200)
    xy = truth_geometry.cell_to_world(*np.indices(truth_geometry.shape))
    truth = np.hypot(xy[..., 0], xy[..., 1]) < 2.0
    assert explored_fraction(grid, truth, truth_geometry) == pytest.approx(0.25, abs=0.02)


def test_one_measure_follows_a_grid_as_it_grows() -> None:
    # Truth cell centres off the map's cell boundaries: one exactly on a boundary falls on
    # either side by rounding, which differs from one grid geometry to the next.
    truth_geometry = GridGeometry(0.02, -4.001, -2.001, 400, 200)
    xy = truth_geometry.cell_to_world(*np.indices(truth_geometry.shape))
    truth = np.hypot(xy[..., 0], xy[..., 1]) < 2.0
    measure = ExploredFraction(truth, truth_geometry)
    grid = OccupancyGrid.growing(0.05)
    scan = LaserScan(-math.pi, math.pi, math.pi / 360, 0.0, 1.0, np.full(720, np.inf, np.float32))
    seen, geometries = [], set()
    for x in (0.0, -1.5, -3.0, -4.5):  # scans further west grow the grid: new geometries
        grid.update(scan, Pose2D(x, 0.0, 0.0))
        geometries.add(grid.geometry)
        seen.append(measure(grid))
        assert seen[-1] == explored_fraction(grid, truth, truth_geometry)
    assert len(geometries) >= 2
    assert seen == sorted(seen) and seen[0] < seen[-1]


def test_bad_truth_raises() -> None:
    m = _map_free_left_half()
    with pytest.raises(GridError, match="no free cells"):
        explored_fraction(m, np.zeros(m.geometry.shape, bool), m.geometry)
    with pytest.raises(GridError, match="bool of shape"):
        explored_fraction(m, np.ones((3, 3), bool), m.geometry)


def _semantic_case() -> tuple[np.ndarray, np.ndarray, GridGeometry, np.ndarray, GridGeometry]:
    """A 1 × 5 map over a 1 × 5 truth: truth corridor, doorway, doorway, none, office; painted
    corridor, corridor, unpainted, seminar room, office; the last cell not explored."""
    geo = GridGeometry(0.5, 0.0, 0.0, 5, 1)
    painted = np.array([[0, 0, -1, 5, 4]], dtype=np.int16)
    free = np.array([[True, True, True, True, False]])
    truth = np.array([[0, 1, 1, -1, 4]], dtype=np.int8)
    return painted, free, geo, truth, geo


def test_semantic_confusion_counts_scored_cells_by_truth_and_painted_category() -> None:
    counts = semantic_confusion(*_semantic_case())
    assert counts.shape == (8, 9) and counts.sum() == 3  # no truth at cell 3, cell 4 unseen
    assert counts[0, 0] == 1  # corridor painted corridor
    assert counts[1, 0] == 1  # doorway painted corridor
    assert counts[1, 8] == 1  # doorway left unpainted
    assert semantic_accuracy(*_semantic_case()) == pytest.approx(1 / 3)


def test_semantic_confusion_names_an_out_of_range_category() -> None:
    painted, free, geo, truth, tgeo = _semantic_case()
    painted[0, 0] = 8
    with pytest.raises(GridError, match="painted category indices span -1..8"):
        semantic_confusion(painted, free, geo, truth, tgeo)
