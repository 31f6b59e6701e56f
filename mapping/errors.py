"""Errors raised by the mapping package; each message names the offending value."""

from __future__ import annotations


class MappingError(ValueError):
    """Base class of every error raised in `mapping`."""
