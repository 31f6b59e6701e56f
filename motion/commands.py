"""The velocity command every controller returns."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class VelocityCommand:
    """A differential-drive command: forward speed v [m/s], turn rate ω [rad/s] (CCW > 0)."""

    linear_mps: float
    angular_radps: float


STOP = VelocityCommand(0.0, 0.0)
