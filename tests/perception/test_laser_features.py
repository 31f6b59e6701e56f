"""Laser features on scans whose geometry is known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception.errors import SensorDataError
from perception.laser_features import FEATURE_NAMES, scan_features
from perception.sensors import LaserScan

N = 360


def _scan(ranges: np.ndarray, range_max: float = 10.0) -> LaserScan:
    inc = 2 * math.pi / len(ranges)
    return LaserScan(-math.pi, math.pi - inc, inc, 0.1, range_max, ranges.astype(np.float32))


def _named(values: np.ndarray) -> dict[str, float]:
    return dict(zip(FEATURE_NAMES, values, strict=True))


def test_there_are_23_features() -> None:
    assert len(FEATURE_NAMES) == 23
    assert scan_features(_scan(np.full(N, 2.0))).shape == (23,)


def test_a_circle_of_radius_two() -> None:
    f = _named(scan_features(_scan(np.full(N, 2.0))))
    assert f["beam_mean"] == pytest.approx(2.0)
    assert f["beam_std"] == pytest.approx(0.0, abs=1e-9)
    assert f["gaps"] == 0 and f["relative_gaps"] == 0
    assert f["polygon_area"] == pytest.approx(math.pi * 4, rel=1e-3)
    assert f["polygon_perimeter"] == pytest.approx(4 * math.pi, rel=1e-3)
    assert f["ellipse_major"] == pytest.approx(2.0, rel=1e-2)
    assert f["ellipse_ratio"] == pytest.approx(1.0, rel=1e-2)
    assert f["normalised_beam_mean"] == pytest.approx(1.0)


def test_a_long_narrow_corridor_is_elongated() -> None:
    angles = -math.pi + 2 * math.pi * np.arange(N) / N
    # A 1 m wide corridor: the wall at |y| = 0.5 hit at 0.5/|sin|, capped at 10 m.
    ranges = np.minimum(0.5 / np.maximum(np.abs(np.sin(angles)), 1e-9), 10.0)
    f = _named(scan_features(_scan(ranges)))
    assert f["ellipse_ratio"] > 5.0
    assert f["minima_distance"] == pytest.approx(1.0, abs=0.02)  # the two walls at ±90°
    assert f["minima_angle"] == pytest.approx(math.pi, abs=0.02)


def test_a_step_in_range_counts_as_gaps() -> None:
    ranges = np.full(N, 2.0)
    ranges[100:150] = 5.0  # two steps of 3 m, ratio 0.4 < 0.5
    f = _named(scan_features(_scan(ranges)))
    assert f["gaps"] == 2 and f["relative_gaps"] == 2
    assert f["beam_diff_mean"] == pytest.approx(6.0 / N)
    ranges[100:150] = 4.0  # ratio exactly 0.5 is not a relative gap
    assert _named(scan_features(_scan(ranges)))["relative_gaps"] == 0


def test_no_returns_count_as_range_max() -> None:
    ranges = np.full(N, np.inf)
    f = _named(scan_features(_scan(ranges, range_max=3.5)))
    assert f["beam_mean"] == pytest.approx(3.5)


def test_a_too_short_scan_is_refused() -> None:
    with pytest.raises(SensorDataError, match="3 beams"):
        scan_features(_scan(np.ones(3)))
