"""In-place rotation reaches each of the 8 view yaws, taking the short way round."""

from __future__ import annotations

import math

import pytest

from mapping.geometry import wrap_angle
from motion.rotation import RotationParams, rotate_to


@pytest.mark.parametrize("target_deg", [0, 45, 90, 135, 180, 225, 270, 315])
def test_reaches_every_view_yaw(target_deg: float) -> None:
    params = RotationParams()
    yaw, target = 0.3, math.radians(target_deg)
    for _ in range(500):
        cmd, reached = rotate_to(yaw, target, params)
        if reached:
            break
        assert cmd.linear_mps == 0.0
        assert abs(cmd.angular_radps) <= params.max_angular_radps
        yaw += cmd.angular_radps * 0.05
    assert reached
    assert abs(wrap_angle(yaw - target)) <= params.tolerance_rad


def test_turns_the_short_way() -> None:
    cmd, _ = rotate_to(math.radians(170), math.radians(-170), RotationParams())
    assert cmd.angular_radps > 0.0
