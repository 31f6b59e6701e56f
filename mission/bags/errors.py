"""Errors of the rosbag2 recorder and reader; each message names the bag and the value."""

from __future__ import annotations

from mission.errors import MissionError


class BagError(MissionError):
    """A bag cannot be created, written or opened (a damaged message is a problem, not this)."""
