"""The 360° merge of per-view scans: beams land at their yaw-shifted angles, nearest wins."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from perception.errors import SensorDataError
from perception.scan_merge import merge_scans
from perception.sensors import LaserScan
from perception.views import view_yaws_rad


def _partial(value_m: float, half_width_rad: float = math.radians(29.0)) -> LaserScan:
    inc = math.radians(0.25)
    n = int(round(2 * half_width_rad / inc)) + 1
    return LaserScan(
        -half_width_rad, half_width_rad, inc, 0.8, 3.5, np.full(n, value_m, np.float32)
    )


def test_each_view_lands_at_its_yaw_with_the_nearest_range_in_the_overlaps() -> None:
    yaws = view_yaws_rad(8, 0.7)
    values = [1.0 + 0.25 * i for i in range(8)]  # view i sees everything at 1 + 0.25 i m
    merged = merge_scans([_partial(v) for v in values], yaws)
    assert merged.ranges.shape == (360,)
    assert merged.angle_min == pytest.approx(-math.pi)
    angles = merged.angles_rad() + merged.angle_increment / 2  # ray centres
    assert np.isfinite(merged.ranges).all()  # 8 × 58° covers 360°
    for i, v in enumerate(values):
        # the centre of view i's field, in the frame of view 0
        centre = (yaws[i] - yaws[0] + math.pi) % (2 * math.pi) - math.pi
        k = int(np.argmin(np.abs(np.angle(np.exp(1j * (angles - centre))))))
        assert merged.ranges[k] == pytest.approx(v)
    # in the 13° overlap between views 0 and 1 the nearer view (0, 1.0 m) wins
    k = int(np.argmin(np.abs(angles - math.radians(22.5))))
    assert merged.ranges[k] == pytest.approx(1.0)


def test_rays_no_view_covers_stay_infinite_and_invalid_beams_are_dropped() -> None:
    scan = _partial(2.0, math.radians(10.0))
    ranges = scan.ranges.copy()
    ranges[0] = np.inf
    ranges[1] = 9.0  # beyond range_max
    bad = LaserScan(scan.angle_min, scan.angle_max, scan.angle_increment, 0.8, 3.5, ranges)
    merged = merge_scans([bad], [0.0])
    finite = np.isfinite(merged.ranges)
    assert 18 <= finite.sum() <= 21  # about 20° of 360 one-degree rays
    assert np.all(merged.ranges[finite] == pytest.approx(2.0))


@settings(max_examples=30, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-3.0, 3.0))
def test_a_single_beam_lands_in_the_ray_of_its_rotated_angle(beam: float, yaw: float) -> None:
    scan = LaserScan(beam, beam, 0.01, 0.0, 10.0, np.array([1.5], np.float32))
    merged = merge_scans([scan], [yaw], reference_yaw_rad=0.0)
    k = int(np.flatnonzero(np.isfinite(merged.ranges))[0])
    expected = (beam + yaw + math.pi) % (2 * math.pi) - math.pi
    lo = merged.angle_min + k * merged.angle_increment
    diff = (expected - lo) % (2 * math.pi)
    assert diff <= merged.angle_increment + 1e-9 or diff >= 2 * math.pi - 1e-9


def test_bad_input_is_refused() -> None:
    with pytest.raises(SensorDataError, match="no scans"):
        merge_scans([], [])
    with pytest.raises(SensorDataError, match="2 yaws"):
        merge_scans([_partial(1.0)], [0.0, 1.0])
    with pytest.raises(SensorDataError, match="finite"):
        merge_scans([_partial(1.0)], [math.nan])
