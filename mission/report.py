"""The mission's report: coverage and semantic accuracy against the simulator's ground truth,
path, time, places, T90, collisions, termination, and median seconds per stage."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mapping.metrics import explored_fraction, semantic_accuracy
from mapping.occupancy import OccupancyGrid
from mapping.semantic_map import SemanticMap
from mission.backends.sim.world import World


@dataclass
class CoverageTrace:
    """Explored fraction of the reachable free space over simulated time."""

    times_s: list[float] = field(default_factory=list)
    coverage: list[float] = field(default_factory=list)

    def add(self, time_s: float, grid: OccupancyGrid, world: World) -> float:
        """Measure the grid against the world's reachable free space at `time_s`."""
        value = explored_fraction(grid, world.reachable_free, world.geometry)
        self.times_s.append(time_s)
        self.coverage.append(value)
        return value

    def time_to(self, fraction: float) -> float | None:
        """First simulated time [s] the coverage reached `fraction`, None if never."""
        for t, c in zip(self.times_s, self.coverage, strict=True):
            if c >= fraction:
                return t
        return None


def semantic_accuracy_of(semantic: SemanticMap | None, grid: OccupancyGrid, world: World) -> float:
    """Fraction of the explored free cells whose painted category is the true one (0 when
    nothing was painted)."""
    if semantic is None or semantic.geometry != grid.geometry:
        return 0.0
    return semantic_accuracy(
        semantic.categories, grid.free_mask(), grid.geometry, world.category_map, world.geometry
    )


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
    places: int,
    collisions: int,
    termination_reason: str,
    stage_seconds: dict[str, list[float]],
    error: str = "",
) -> dict[str, Any]:
    """report.json's content."""
    coverage = explored_fraction(grid, world.reachable_free, world.geometry) if grid else 0.0
    return {
        "world": world.name,
        "coverage": coverage,
        "semantic_accuracy": semantic_accuracy_of(semantic, grid, world) if grid else 0.0,
        "path_length_m": path_length_m,
        "sim_time_s": sim_time_s,
        "wall_time_s": wall_time_s,
        "places": places,
        "t90_s": trace.time_to(0.90),
        "t95_s": trace.time_to(0.95),
        "collisions": collisions,
        "termination_reason": termination_reason,
        "error": error,
        "median_stage_s": stage_medians(stage_seconds),
        "coverage_trace": {"time_s": trace.times_s, "coverage": trace.coverage},
    }
