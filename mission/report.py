"""The mission's report: coverage, semantic accuracy and its largest confusions against the
simulator's ground truth, path, time, places, T90, collisions, termination, and median seconds
per stage."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mapping.metrics import (
    ExploredFraction,
    confusion_accuracy,
    explored_fraction,
    semantic_confusion,
)
from mapping.occupancy import OccupancyGrid
from mapping.semantic_map import SemanticMap
from mission.backends.sim.world import World
from perception.categories import CATEGORIES


@dataclass
class CoverageTrace:
    """Explored fraction of one world's reachable free space over simulated time."""

    times_s: list[float] = field(default_factory=list)
    coverage: list[float] = field(default_factory=list)
    path_m: list[float] = field(default_factory=list)
    _measure: ExploredFraction | None = field(default=None, repr=False)

    def add(self, time_s: float, grid: OccupancyGrid, world: World, path_m: float) -> float:
        """Measure the grid against the world's reachable free space at `time_s`, when the
        robot has driven `path_m` [m]."""
        if self._measure is None:
            self._measure = ExploredFraction(world.reachable_free, world.geometry)
        value = self._measure(grid)
        self.times_s.append(time_s)
        self.coverage.append(value)
        self.path_m.append(path_m)
        return value

    def time_to(self, fraction: float) -> float | None:
        """First simulated time [s] the coverage reached `fraction`, None if never."""
        k = self._first(fraction)
        return None if k is None else self.times_s[k]

    def path_to(self, fraction: float) -> float | None:
        """Path length [m] driven when the coverage first reached `fraction`, None if never."""
        k = self._first(fraction)
        return None if k is None else self.path_m[k]

    def _first(self, fraction: float) -> int | None:
        return next((k for k, c in enumerate(self.coverage) if c >= fraction), None)


SEMANTIC_ERRORS_LISTED = 5
"""How many of the largest truth → painted confusions report.json lists."""


def semantic_figures(
    semantic: SemanticMap | None, grid: OccupancyGrid | None, world: World
) -> tuple[float, list[dict[str, Any]]]:
    """The semantic map against the truth, from one count of its scored cells: the fraction of
    the explored free cells painted their true category, and the SEMANTIC_ERRORS_LISTED largest
    confusions, largest first, each {"truth", "painted" (a category, or "none" for a scored
    cell left unpainted), "cells", "fraction" (of the scored cells)}. (0.0, []) when nothing
    was painted on the grid as it is."""
    if grid is None or semantic is None or semantic.geometry != grid.geometry:
        return 0.0, []
    counts = semantic_confusion(
        semantic.categories, grid.free_mask(), grid.geometry, world.category_map, world.geometry
    )
    names = (*CATEGORIES, "none")
    wrong = [
        (int(counts[t, p]), CATEGORIES[t], names[p])
        for t in range(counts.shape[0])
        for p in range(counts.shape[1])
        if p != t and counts[t, p] > 0
    ]
    wrong.sort(key=lambda w: -w[0])
    total = int(counts.sum())
    errors = [
        {"truth": t, "painted": p, "cells": n, "fraction": n / total}
        for n, t, p in wrong[:SEMANTIC_ERRORS_LISTED]
    ]
    return confusion_accuracy(counts), errors


def stage_medians(stage_seconds: dict[str, list[float]]) -> dict[str, float | None]:
    """Median wall-clock seconds per execution of each stage (None when it never ran)."""
    return {
        name: (float(np.median(values)) if values else None)
        for name, values in stage_seconds.items()
    }


def build_report(
    *,
    grid: OccupancyGrid | None,
    semantic: SemanticMap | None,
    world: World,
    trace: CoverageTrace,
    path_length_m: float,
    sim_time_s: float,
    wall_time_s: float,
    cpu_time_s: float,
    places: int,
    collisions: int,
    termination_reason: str,
    stage_seconds: dict[str, list[float]],
    error: str = "",
    distance_to_start_m: float | None = None,
) -> dict[str, Any]:
    """report.json's content. distance_to_start_m: from where the robot ended to where it
    started [m] (None when either is unknown)."""
    coverage = explored_fraction(grid, world.reachable_free, world.geometry) if grid else 0.0
    accuracy, errors = semantic_figures(semantic, grid, world)
    return {
        "world": world.name,
        "coverage": coverage,
        "semantic_accuracy": accuracy,
        "semantic_errors": errors,
        "path_length_m": path_length_m,
        "sim_time_s": sim_time_s,
        "wall_time_s": wall_time_s,
        "cpu_time_s": cpu_time_s,
        "places": places,
        "t90_s": trace.time_to(0.90),
        "t95_s": trace.time_to(0.95),
        "path_to_90_m": trace.path_to(0.90),
        "path_to_95_m": trace.path_to(0.95),
        "collisions": collisions,
        "termination_reason": termination_reason,
        "error": error,
        "distance_to_start_m": distance_to_start_m,
        "median_stage_s": stage_medians(stage_seconds),
        "coverage_trace": {
            "time_s": trace.times_s,
            "coverage": trace.coverage,
            "path_m": trace.path_m,
        },
    }
