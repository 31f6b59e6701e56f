"""Errors raised by the motion package; each message names the offending value."""

from __future__ import annotations


class MotionError(ValueError):
    """Base class of every error raised in `motion`."""
