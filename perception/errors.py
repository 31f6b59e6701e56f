"""Errors raised by the perception package; each message names the offending value."""

from __future__ import annotations


class PerceptionError(ValueError):
    """Base class of every error raised in `perception`."""


class SensorDataError(PerceptionError):
    """An image, depth map, intrinsics or scan has the wrong shape, dtype or values."""


class StitchingError(PerceptionError):
    """A set of views cannot be stitched: wrong count, mismatched sizes, yaws that leave gaps."""


class ClassifierError(PerceptionError):
    """A model, checkpoint or classifier input is unusable."""
