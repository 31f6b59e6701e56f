"""Errors of the embedded simulator: bad world specs, floor plans, positions, GL backends."""

from __future__ import annotations

from mission.errors import MissionError


class SimError(MissionError):
    """Base class of the simulator's errors; each message names the offending value."""


class WorldSpecError(SimError):
    """A world spec, floor-plan file or ground truth that cannot be turned into a world."""


class PositionError(SimError):
    """A requested robot position lies inside a wall or furniture, or outside the building."""


class RenderError(SimError):
    """Off-screen rendering could not start (for instance an unusable MUJOCO_GL)."""
