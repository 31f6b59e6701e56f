"""Errors of the ROS 2 backend and its message conversions; each message names the value."""

from __future__ import annotations

from mission.errors import MissionError


class Ros2Error(MissionError):
    """Base class of the ROS 2 backend's errors."""


class ConversionError(Ros2Error):
    """A ROS 2 message (or one of our values) cannot be converted: unknown image encoding,
    data of the wrong length, a non-finite stamp, a quaternion of zero length, …"""


class EncodingError(ConversionError):
    """An image encoding this module does not read or write (names the encoding)."""
