"""Inflated cost map: lethal zone radius, wall cost decay, input checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mapping.costmap import CostmapParams, build_costmap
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
    with pytest.raises(MappingError, match="nan"):
        CostmapParams(wall_cost_decay_m=math.nan)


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
