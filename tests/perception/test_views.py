"""The 8-view schedule: yaws 45° apart and the 13° overlap of the 58° camera."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from perception.errors import PerceptionError, SensorDataError
from perception.sensors import XTION_HFOV_DEG, CameraIntrinsics
from perception.views import N_VIEWS, VIEW_STEP_DEG, view_overlap, view_yaw_rad, view_yaws_rad


def test_schedule_is_eight_views_45_degrees_apart_counter_clockwise() -> None:
    yaws = view_yaws_rad()
    assert N_VIEWS == 8 and yaws.shape == (8,)
    assert yaws[0] == 0.0
    np.testing.assert_allclose(np.diff(yaws), math.radians(45.0))
    assert view_yaw_rad(3) == pytest.approx(math.radians(135.0))
    assert view_yaw_rad(2, start_yaw_rad=1.0) == pytest.approx(1.0 + math.pi / 2.0)


@pytest.mark.parametrize(("index", "n_views"), [(-1, 8), (8, 8), (0, 1)])
def test_bad_view_index_or_count_raises(index: int, n_views: int) -> None:
    with pytest.raises(SensorDataError, match=str(index) if n_views > 1 else "n_views=1"):
        view_yaw_rad(index, n_views)


@pytest.mark.parametrize(("width", "height"), [(320, 240), (640, 480)])
def test_xtion_views_overlap_13_degrees(width: int, height: int) -> None:
    intrinsics = CameraIntrinsics.from_fov(width, height, XTION_HFOV_DEG)
    overlap = view_overlap(intrinsics)
    assert overlap.degrees == pytest.approx(13.0)
    assert overlap.cylinder_px == pytest.approx(intrinsics.fx * math.radians(13.0))
    # Count the raw columns whose ray is also inside the neighbour's field of view, which
    # starts 45° - 29° = 16° right of this view's axis.
    x = np.arange(width)
    azimuth_deg = np.degrees(np.arctan((x - intrinsics.cx) / intrinsics.fx))
    shared_columns = int(np.sum(azimuth_deg >= VIEW_STEP_DEG - XTION_HFOV_DEG / 2.0))
    assert abs(overlap.image_px - shared_columns) <= 1.0
    assert overlap.image_px > overlap.cylinder_px  # the pinhole image stretches at its edges


def test_views_that_do_not_overlap_raise() -> None:
    narrow = CameraIntrinsics.from_fov(320, 240, 40.0)
    with pytest.raises(SensorDataError, match="do not overlap"):
        view_overlap(narrow)
    with pytest.raises(PerceptionError, match="-5"):
        view_overlap(narrow, step_deg=-5.0)


@given(
    hfov_deg=st.floats(min_value=46.0, max_value=170.0),
    width=st.integers(min_value=64, max_value=1280),
)
def test_overlap_is_field_of_view_minus_step(hfov_deg: float, width: int) -> None:
    intrinsics = CameraIntrinsics.from_fov(width, width * 3 // 4, hfov_deg)
    overlap = view_overlap(intrinsics)
    assert overlap.degrees == pytest.approx(hfov_deg - 45.0, abs=1e-9)
    assert 0.0 < overlap.cylinder_px <= overlap.image_px + 1e-9
