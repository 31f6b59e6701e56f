"""Cylindrical warping: a point lands where the cylinder model puts it, a yaw becomes a shift."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from perception.cylindrical import (
    cylinder_geometry,
    project_to_cylinder,
    view_from_strip,
    warp_to_cylinder,
)
from perception.errors import SensorDataError
from perception.sensors import CameraIntrinsics

K = CameraIntrinsics.from_fov(320, 240, 58.0)


def _textured_strip(rng: np.random.Generator, width: int = 1814, height: int = 300) -> np.ndarray:
    strip = rng.integers(0, 256, (height // 4, width // 4, 3), dtype=np.uint8)
    return cv2.resize(strip, (width, height), interpolation=cv2.INTER_CUBIC)


def test_geometry_holds_every_column_of_the_view() -> None:
    geometry = cylinder_geometry(K)
    hfov_rad = math.radians(K.hfov_deg)
    assert geometry.width == math.floor(K.fx * hfov_rad)
    assert geometry.height == K.height
    assert geometry.axis_col == pytest.approx((geometry.width - 1) / 2.0, abs=0.5)
    assert geometry.theta_rad()[0] >= -hfov_rad / 2.0
    assert geometry.theta_rad()[-1] <= hfov_rad / 2.0


@pytest.mark.parametrize(("x", "y"), [(40, 30), (160, 120), (290, 200), (75, 215)])
def test_a_point_lands_where_the_cylinder_puts_it(x: int, y: int) -> None:
    image = np.zeros((K.height, K.width, 3), np.uint8)
    image[y - 1 : y + 2, x - 1 : x + 2] = 255
    warped = warp_to_cylinder(image, K)
    grey = warped.image[..., 0].astype(float)
    rows, cols = np.indices(grey.shape)
    found = np.array([np.sum(cols * grey), np.sum(rows * grey)]) / grey.sum()
    ray_x, ray_y = (x - K.cx) / K.fx, (y - K.cy) / K.fy
    geometry = cylinder_geometry(K)
    expected = np.array(
        [
            geometry.axis_col + K.fx * math.atan(ray_x),
            geometry.axis_row + K.fy * ray_y / math.hypot(ray_x, 1.0),
        ]
    )
    np.testing.assert_allclose(found, expected, atol=0.2)


def test_mask_marks_pixels_from_inside_the_image() -> None:
    image = np.full((K.height, K.width, 3), 200, np.uint8)
    warped = warp_to_cylinder(image, K)
    assert warped.mask.shape == warped.image.shape[:2]
    centre = int(round(cylinder_geometry(K).axis_col))
    assert warped.mask[:, centre].all()  # the axis column keeps its full height
    assert not warped.mask[0, 0] and not warped.mask[-1, -1]  # corners bow inwards
    assert (warped.image[~warped.mask] == 0).all()
    assert (warped.image[warped.mask] == 200).all()


def test_a_yaw_becomes_a_horizontal_shift_of_fx_times_the_angle() -> None:
    strip = _textured_strip(np.random.default_rng(1))
    shift_px = 37
    yaw = shift_px / K.fx  # a turn to the left moves the scene right by fx·yaw
    first = warp_to_cylinder(view_from_strip(strip, 150.0, K.fy, K, 0.0), K)
    turned = warp_to_cylinder(view_from_strip(strip, 150.0, K.fy, K, yaw), K)
    both = first.mask[:, :-shift_px] & turned.mask[:, shift_px:]
    a = first.image[:, :-shift_px].astype(float)
    b = turned.image[:, shift_px:].astype(float)
    aligned = np.abs(a - b)[both].mean()
    off_by_two = np.abs(
        first.image[:, : -shift_px - 2].astype(float) - turned.image[:, shift_px + 2 :]
    )[both[:, :-2]].mean()
    assert aligned < 2.0
    assert off_by_two > 5.0 * aligned


def test_cached_maps_are_not_shared_with_callers() -> None:
    image = _textured_strip(np.random.default_rng(2), K.width, K.height)
    first = warp_to_cylinder(image, K)
    first.mask[:] = False
    first.image[:] = 0
    second = warp_to_cylinder(image, K)
    assert second.mask.any() and second.image.any()


def test_project_to_cylinder_matches_the_cached_warp() -> None:
    image = _textured_strip(np.random.default_rng(3), K.width, K.height)
    geometry = cylinder_geometry(K)
    direct = project_to_cylinder(image, K, geometry.theta_rad(), geometry.h())
    cached = warp_to_cylinder(image, K)
    assert (direct.mask == cached.mask).mean() > 0.999
    both = direct.mask & cached.mask
    diff = np.abs(direct.image.astype(int) - cached.image.astype(int))[both]
    assert diff.max() <= 2  # fixed-point maps round positions to 1/32 px


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.zeros((240, 320, 3), np.float32), "uint8"),
        (np.zeros((240, 320), np.uint8), r"\(H, W, 3\)"),
        (np.zeros((240, 320, 4), np.uint8), r"\(H, W, 3\)"),
        (np.zeros((480, 640, 3), np.uint8), "intrinsics"),
        ([[0, 0, 0]], "numpy array"),
    ],
)
def test_bad_images_raise(image: object, message: str) -> None:
    with pytest.raises(SensorDataError, match=message):
        warp_to_cylinder(image, K)  # type: ignore[arg-type]


def test_a_strip_too_short_for_the_view_raises() -> None:
    strip = np.zeros((100, 1814, 3), np.uint8)
    with pytest.raises(SensorDataError, match="100 rows"):
        view_from_strip(strip, 50.0, K.fy, K, 0.0)
