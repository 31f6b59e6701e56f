"""Shared test fixtures: paths to the shared real data; small maps used by several layers."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from mapping.geometry import GridGeometry
from mapping.occupancy import OccupancyGrid

os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The real data in ../shared/data (floor plans, laser logs, RGB-D frames)."""
    if not SHARED_DATA.is_dir():
        pytest.fail(f"shared data not found at {SHARED_DATA}")
    return SHARED_DATA


@pytest.fixture
def room_with_narrow_exit() -> OccupancyGrid:
    """A walled 3 m × 3 m room, free and seen, whose east wall (x = 3.0 m) has a 0.35 m gap at
    y 1.35–1.70 m: its middle is 0.20 m from the wall ends, more than the follower's contact
    distance (0.19 m), less than radius + margin (0.23 m). Beyond it a walled passage to
    x = 4.8 m, seen, then unseen space (more than the goal radius from the room)."""
    geo = GridGeometry(0.05, 0.0, 0.0, 130, 60)
    log_odds = np.zeros(geo.shape, np.float32)
    log_odds[1:59, 1:60] = -2.0
    log_odds[[0, 59], :61] = 3.0
    log_odds[:, [0, 60]] = 3.0
    log_odds[27:34, 60] = -2.0
    log_odds[22:39, 61:96] = -2.0
    log_odds[[21, 39], 61:96] = 3.0
    return OccupancyGrid(geo, log_odds)


@pytest.fixture
def corridor_with_offices() -> Callable[[int], np.ndarray]:
    """Free masks (80, 240) bool on 0.05 m cells, origin (0, 0): a 1.6 m x 11.5 m corridor
    (x 0.25–11.75 m, y 0.25–1.85 m) and, behind a 0.25 m wall and 0.9 m doors, 1 or 2
    offices of 1.6 m x 1.6 m (x 5.0–6.6 m, then x 8.0–9.6 m; y 2.1–3.7 m), each with under
    the rooms' 1.75 m² of core, so that the segmentation keeps it with the corridor."""

    def free_mask(offices: int = 1) -> np.ndarray:
        free = np.zeros((80, 240), bool)
        free[5:37, 5:235] = True
        for c0 in (100, 160)[:offices]:
            free[42:74, c0 : c0 + 32] = True
            free[37:42, c0 + 7 : c0 + 25] = True
        return free

    return free_mask
