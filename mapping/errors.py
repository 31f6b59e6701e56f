"""Errors raised by the mapping package; each message names the offending value."""

from __future__ import annotations


class MappingError(ValueError):
    """Base class of every error raised in `mapping`."""


class GridError(MappingError):
    """An occupancy grid's parameters, bounds or update inputs are invalid."""


class MapFileError(MappingError):
    """A map YAML or its image cannot be read or written (names the file and the value)."""


class LogFormatError(MappingError):
    """A laser log line cannot be parsed (names the file and the line number)."""


class NoPathError(MappingError):
    """A planner found no collision-free path between the named start and goal."""


class NoFrontierError(MappingError):
    """No frontier goal is left to choose (all explored, unreachable or blacklisted)."""
