"""report.json's semantic figures: the accuracy and its largest confusions."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest

from mapping.geometry import GridGeometry
from mapping.metrics import semantic_accuracy
from mission.report import SEMANTIC_ERRORS_LISTED, semantic_figures


def _case(painted: list[int], truth: list[int]) -> tuple[Any, Any, Any]:
    """A painted semantic map, an all-free grid and a world, one row of cells each."""
    geo = GridGeometry(0.5, 0.0, 0.0, len(painted), 1)
    semantic = SimpleNamespace(geometry=geo, categories=np.array([painted], dtype=np.int16))
    grid = SimpleNamespace(geometry=geo, free_mask=lambda: np.ones((1, len(painted)), bool))
    world = SimpleNamespace(geometry=geo, category_map=np.array([truth], dtype=np.int8))
    return cast(Any, semantic), cast(Any, grid), cast(Any, world)


def test_the_largest_confusions_come_first_with_their_share() -> None:
    # truth: 3 doorway cells painted corridor, 2 office cells unpainted, 1 corridor as office.
    case = _case([0, 0, 0, -1, -1, 4, 0, 4], [1, 1, 1, 4, 4, 0, 0, 4])
    accuracy, errors = semantic_figures(*case)
    assert errors == [
        {"truth": "doorway", "painted": "corridor", "cells": 3, "fraction": 3 / 8},
        {"truth": "office", "painted": "none", "cells": 2, "fraction": 2 / 8},
        {"truth": "corridor", "painted": "office", "cells": 1, "fraction": 1 / 8},
    ]
    assert accuracy == pytest.approx(1.0 - sum(e["fraction"] for e in errors))
    semantic, grid, world = case
    assert accuracy == semantic_accuracy(
        semantic.categories, grid.free_mask(), grid.geometry, world.category_map, world.geometry
    )


def test_only_the_largest_confusions_are_listed() -> None:
    painted = [0] * 7  # every truth category but corridor, painted corridor: 7 confusions
    _, errors = semantic_figures(*_case(painted, list(range(1, 8))))
    assert len(errors) == SEMANTIC_ERRORS_LISTED


def test_a_map_painted_on_another_geometry_scores_nothing() -> None:
    semantic, grid, world = _case([0, 1], [0, 1])
    semantic.geometry = GridGeometry(0.5, 0.0, 0.0, 3, 1)
    assert semantic_figures(semantic, grid, world) == (0.0, [])
    assert semantic_figures(None, grid, world) == (0.0, [])
