"""In-place rotation to a yaw target, as the capture leaf turns through the 8 views."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mapping.geometry import wrap_angle
from motion.commands import STOP, VelocityCommand


@dataclass(frozen=True)
class RotationParams:
    """Tuning of the in-place rotation controller."""

    max_angular_radps: float = 1.0
    min_angular_radps: float = 0.2
    gain_per_s: float = 4.0
    """Proportional gain: ω = gain · yaw error, clipped to [min, max] in magnitude [1/s]."""
    tolerance_rad: float = math.radians(1.5)


def rotate_to(
    yaw_rad: float, target_yaw_rad: float, params: RotationParams
) -> tuple[VelocityCommand, bool]:
    """One step of turning on the spot towards `target_yaw_rad`; returns (command, reached)."""
    error = wrap_angle(target_yaw_rad - yaw_rad)
    if abs(error) <= params.tolerance_rad:
        return STOP, True
    speed = min(
        max(abs(error) * params.gain_per_s, params.min_angular_radps), params.max_angular_radps
    )
    return VelocityCommand(0.0, math.copysign(speed, error)), False
