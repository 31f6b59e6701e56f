"""Errors raised by the behaviours; each message names where and why."""

from __future__ import annotations


class WedgedError(RuntimeError):
    """The robot is held where it stands: recovery after recovery there did not free it."""
