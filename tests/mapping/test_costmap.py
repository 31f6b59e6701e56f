"""Inflated cost map: lethal zone radius, wall cost decay, the robot's trail, input checks."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy import ndimage

from mapping.costmap import CostmapParams, build_costmap, start_zone, trail_mask
from mapping.errors import MappingError
from mapping.geometry import GridGeometry

GEO = GridGeometry(0.05, 0.0, 0.0, 41, 41)


def _point_obstacle() -> tuple[np.ndarray, np.ndarray]:
    occ = np.zeros(GEO.shape, dtype=bool)
    occ[20, 20] = True
    return occ, np.zeros(GEO.shape, dtype=bool)


def test_lethal_zone_is_radius_plus_margin() -> None:
    occ, unk = _point_obstacle()
    cm = build_costmap(occ, unk, GEO, CostmapParams(robot_radius_m=0.18, inflation_margin_m=0.05))
    d = np.hypot(*(np.indices(GEO.shape) - 20)) * 0.05
    assert np.all(~cm.traversable[d <= 0.23 - 1e-9])
    assert np.all(cm.traversable[d > 0.23 + 1e-9])
    assert np.all(cm.cost[cm.traversable] == 1.0)


def test_wall_cost_decays_exponentially() -> None:
    occ, unk = _point_obstacle()
    p = CostmapParams(wall_cost_scale=2.0, wall_cost_decay_m=0.25)
    cm = build_costmap(occ, unk, GEO, p)
    row = cm.cost[20, 26:]
    assert np.all(np.diff(row) < 0)
    d = (np.arange(26, 41) - 20) * 0.05
    assert np.allclose(row, 1.0 + 2.0 * np.exp(-(d - p.inflation_radius_m) / 0.25))


def test_unknown_lethal_switch() -> None:
    occ = np.zeros(GEO.shape, dtype=bool)
    unk = np.zeros(GEO.shape, dtype=bool)
    unk[:5] = True
    assert not build_costmap(occ, unk, GEO).traversable[:5].any()
    assert build_costmap(occ, unk, GEO, CostmapParams(unknown_is_lethal=False)).traversable.all()


def test_bad_inputs_name_the_value() -> None:
    occ, unk = _point_obstacle()
    with pytest.raises(MappingError, match="uint8"):
        build_costmap(occ.astype(np.uint8), unk, GEO)
    with pytest.raises(MappingError, match=r"\(3, 3\)"):
        build_costmap(np.zeros((3, 3), bool), unk, GEO)
    with pytest.raises(MappingError, match="-1"):
        CostmapParams(robot_radius_m=-1)
    for radius in (0.0, 50.0):  # a point, or a base no door lets through
        with pytest.raises(MappingError, match=f"robot_radius_m {radius} must be in"):
            CostmapParams(robot_radius_m=radius)
    with pytest.raises(MappingError, match="nan"):
        CostmapParams(wall_cost_decay_m=math.nan)
    with pytest.raises(MappingError, match="unvouched_cost -1.0 must be finite and ≥ 0"):
        CostmapParams(unvouched_cost=-1.0)
    with pytest.raises(MappingError, match=r"unvouched .*\(3, 3\)"):
        build_costmap(occ, unk, GEO, unvouched=np.zeros((3, 3), bool))


def test_unvouched_open_cells_cost_more_and_lethal_ones_stay_lethal() -> None:
    occ, unk = _point_obstacle()
    unvouched = np.zeros(GEO.shape, dtype=bool)
    unvouched[15:26, :] = True  # a band across the obstacle
    p = CostmapParams(wall_cost_scale=2.0, unvouched_cost=3.0)
    plain = build_costmap(occ, unk, GEO, p)
    cm = build_costmap(occ, unk, GEO, p, unvouched=unvouched)
    open_band = unvouched & plain.traversable
    assert open_band.any() and (unvouched & ~plain.traversable).any()
    np.testing.assert_array_equal(cm.cost[open_band], plain.cost[open_band] + 3.0)
    np.testing.assert_array_equal(cm.cost[~open_band], plain.cost[~open_band])
    off = build_costmap(occ, unk, GEO, replace(p, unvouched_cost=0.0), unvouched=unvouched)
    np.testing.assert_array_equal(off.cost, plain.cost)


def test_the_trail_is_the_cells_its_polyline_passes() -> None:
    geo = GridGeometry(0.05, 0.0, 0.0, 20, 20)
    # east along row 2 from col 2 to col 12, then north along col 12 to row 7
    mask = trail_mask(np.array([[0.12, 0.12], [0.62, 0.12], [0.62, 0.37]]), geo)
    expected = np.zeros(geo.shape, dtype=bool)
    expected[2, 2:13] = True
    expected[2:8, 12] = True
    assert np.array_equal(mask, expected)
    # a point off the grid is left out; the segment's cells on the grid stay
    off = trail_mask(np.array([[0.12, 0.12], [-0.5, 0.12]]), geo)
    assert np.array_equal(np.nonzero(off[2])[0], [0, 1, 2]) and off.sum() == 3
    assert not trail_mask(np.zeros((0, 2)), geo).any()
    assert np.array_equal(np.argwhere(trail_mask(np.array([[0.33, 0.52]]), geo)), [[10, 6]])


def _wall_with_gap() -> tuple[np.ndarray, GridGeometry]:
    """A wall along row 30 of a 61 × 61 grid (0.05 m) with a 9-cell gap at cols 26–34: the
    gap's middle cell is 0.25 m from the wall ends, more than the robot radius 0.18 m, less
    than radius + margin 0.28 m."""
    geo = GridGeometry(0.05, 0.0, 0.0, 61, 61)
    occ = np.zeros(geo.shape, dtype=bool)
    occ[30, :26] = True
    occ[30, 35:] = True
    return occ, geo


def test_along_the_trail_only_the_contact_distance_is_lethal() -> None:
    occ, geo = _wall_with_gap()
    unk = np.zeros(geo.shape, dtype=bool)
    unk[45:, :] = True  # unseen space north of the wall
    p = CostmapParams(robot_radius_m=0.18, inflation_margin_m=0.10, wall_cost_scale=2.0)
    plain = build_costmap(occ, unk, geo, p)
    assert not plain.traversable[30, 26:35].any()  # the gap is shut by the margin
    through = np.array([[1.525, 0.5], [1.525, 2.5]])  # north along col 30, through the gap
    aside = np.array([[1.375, 0.5], [1.375, 2.5]])  # along col 27, 0.10 m from the wall end
    cm = build_costmap(occ, unk, geo, p, trail_mask(through, geo) | trail_mask(aside, geo))
    assert cm.cost[30, 30] == 3.0  # waived, at the highest cost an open cell has
    assert np.isinf(cm.cost[30, 27])  # on the trail but 0.10 m from the wall's end
    assert np.isinf(cm.cost[33, 27])  # 0.180 m: within trail_clearance_m (0.19), not radius
    assert cm.cost[34, 27] == 3.0  # 0.224 m
    assert np.isinf(cm.cost[30, 29])  # beside the trail: the margin holds
    assert cm.cost[47, 30] == 3.0  # unknown, but the robot has been there
    assert np.isinf(cm.cost[47, 31])
    open_cells = np.isfinite(plain.cost)
    assert np.array_equal(cm.cost[open_cells], plain.cost[open_cells])  # the rest unchanged
    with pytest.raises(MappingError, match=r"trail mask has shape \(3, 3\)"):
        build_costmap(occ, unk, geo, p, np.zeros((3, 3), bool))


def test_cells_near_unseen_space_are_lethal_with_a_margin() -> None:
    geo = GridGeometry(0.05, 0.0, 0.0, 40, 20)
    occupied = np.zeros((20, 40), bool)
    unknown = np.zeros((20, 40), bool)
    unknown[:, 30:] = True  # unseen from x = 1.5 m on
    plain = build_costmap(occupied, unknown, geo)
    kept_off = build_costmap(occupied, unknown, geo, CostmapParams(unknown_margin_m=0.25))
    assert np.isfinite(plain.cost[10, 25]) and np.isfinite(plain.cost[10, 29])
    assert np.isinf(kept_off.cost[10, 25:30]).all()  # within 0.25 m of the unseen cells
    assert np.isfinite(kept_off.cost[10, 24])  # 0.3 m away
    with pytest.raises(MappingError, match="unknown_margin_m"):
        CostmapParams(unknown_margin_m=-0.1)


def _array_costmap(
    occupied: np.ndarray, unknown: np.ndarray, res: float, p: CostmapParams
) -> tuple[np.ndarray, np.ndarray]:
    """(cost, clearance) computed per cell with two distance transforms (what the table and
    the dilation replaced, kept as their reference)."""
    clearance = ndimage.distance_transform_edt(~occupied) * res
    lethal = occupied | (clearance <= p.inflation_radius_m + 1e-9)
    if p.unknown_is_lethal:
        lethal |= unknown
        if p.unknown_margin_m > 0.0 and unknown.any():
            lethal |= ndimage.distance_transform_edt(~unknown) * res <= p.unknown_margin_m + 1e-9
    cost = np.ones(occupied.shape)
    if p.wall_cost_scale > 0.0:
        beyond = np.maximum(clearance - p.inflation_radius_m, 0.0)
        cost += p.wall_cost_scale * np.exp(-beyond / p.wall_cost_decay_m)
    cost[lethal] = np.inf
    return cost, clearance


@pytest.mark.parametrize(
    "plan", ["office_a.png", "lab_a_scan_furnitures.png", "Freiburg79_scan.png"]
)
def test_the_cost_map_of_a_real_plan_equals_the_per_cell_computation(
    plan: str, shared_data: Path
) -> None:
    # A real plan's walls as obstacles, its grey outside and random blobs as unseen space;
    # the mission's parameters and two others (no wall cost; a wide margin).
    grey = cv2.imread(str(shared_data / "floorplans" / plan), cv2.IMREAD_GRAYSCALE)
    occupied = grey < 100
    rng = np.random.default_rng(4)
    blobs = ndimage.binary_dilation(rng.random(grey.shape) < 2e-4, iterations=12)
    unknown = ((grey >= 100) & (grey < 250)) | (blobs & ~occupied)
    geo = GridGeometry(0.05, 0.0, 0.0, grey.shape[1], grey.shape[0])
    for params in (
        CostmapParams(
            inflation_margin_m=0.10,
            wall_cost_scale=2.0,
            wall_cost_decay_m=0.3,
            unknown_margin_m=0.25,
        ),
        CostmapParams(unknown_margin_m=0.6),
        CostmapParams(wall_cost_scale=5.0, unknown_is_lethal=False),
    ):
        cost, clearance = _array_costmap(occupied, unknown, 0.05, params)
        costmap = build_costmap(occupied, unknown, geo, params)
        np.testing.assert_array_equal(costmap.clearance_m, clearance)
        np.testing.assert_array_equal(costmap.cost, cost)
        finite = np.isfinite(cost)
        assert 0.1 < finite.mean() < 0.95  # both lethal and open cells to compare
        assert len(np.unique(cost[finite])) > (10 if params.wall_cost_scale > 0 else 0)


def test_the_start_zone_is_the_disc_around_the_start_until_the_robot_leaves_it() -> None:
    geo = GridGeometry(0.05, 0.0, 0.0, 80, 80)
    params = CostmapParams(start_unseen_radius_m=0.8)
    zone = start_zone(np.array([[2.025, 2.025], [2.1, 2.05]]), geo, params)  # turned in place
    xy = geo.cell_to_world(*np.nonzero(zone))
    assert np.hypot(xy[:, 0] - 2.025, xy[:, 1] - 2.025).max() <= 0.8 + 1e-9
    assert zone.sum() == pytest.approx(np.pi * 0.8**2 / 0.05**2, rel=0.05)
    assert not start_zone(np.array([[2.025, 2.025], [2.33, 2.025]]), geo, params).any()  # left
    off = CostmapParams(start_unseen_radius_m=0.0)
    assert not start_zone(np.array([[2.025, 2.025]]), geo, off).any()
    with pytest.raises(MappingError, match="start_unseen_radius_m -1"):
        CostmapParams(start_unseen_radius_m=-1.0)
