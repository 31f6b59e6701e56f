"""Cylindrical warping of pinhole views: the cylinder's radius is the focal length, so a pure
yaw of the camera becomes a horizontal shift of fx·Δyaw pixels on the warped image.

Cylinder coordinates: θ [rad], the azimuth of a ray from the optical axis, positive to the
right (image +x); h, the ray's height over its horizontal distance (unitless, positive down).
Column u of a warped image is at θ = (u - axis_col)/fx, row v at h = (v - axis_row)/fy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from perception.errors import SensorDataError
from perception.sensors import CameraIntrinsics


@dataclass(frozen=True)
class CylinderGeometry:
    """The cylindrical image of one view: `width` × `height` pixels.

    `axis_col`, `axis_row`: the (fractional) column and row of the optical axis (θ = 0, h = 0).
    `fx`, `fy`: pixels per radian of azimuth and per unit of h; `fx` is the cylinder's radius.
    """

    fx: float
    fy: float
    axis_col: float
    axis_row: float
    width: int
    height: int

    def theta_rad(self) -> np.ndarray:
        """(width,) float64 azimuth of each column [rad]."""
        return (np.arange(self.width) - self.axis_col) / self.fx

    def h(self) -> np.ndarray:
        """(height,) float64 height ratio of each row (unitless, positive down)."""
        return (np.arange(self.height) - self.axis_row) / self.fy


@dataclass(frozen=True, eq=False)
class WarpedImage:
    """A view on the cylinder. image: (H, W, 3) uint8, black where invalid; mask: (H, W) bool,
    True where the pixel comes from inside the source image."""

    image: np.ndarray
    mask: np.ndarray


def check_view_image(image: object, intrinsics: CameraIntrinsics, name: str = "image") -> None:
    """Raise SensorDataError unless `image` is a (height, width, 3) uint8 array for `intrinsics`."""
    if not isinstance(image, np.ndarray):
        raise SensorDataError(f"{name} must be a numpy array, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise SensorDataError(f"{name} must be uint8, got {image.dtype}")
    if image.ndim != 3 or image.shape[2] != 3:
        raise SensorDataError(f"{name} must have shape (H, W, 3), got {image.shape}")
    expected = (intrinsics.height, intrinsics.width, 3)
    if image.shape != expected:
        raise SensorDataError(f"{name} has shape {image.shape} but the intrinsics give {expected}")


def cylinder_geometry(intrinsics: CameraIntrinsics) -> CylinderGeometry:
    """The warped image that just holds every column of a view taken with `intrinsics`."""
    # Image columns span the pixel edges -0.5 .. width - 0.5.
    theta_left = math.atan((-0.5 - intrinsics.cx) / intrinsics.fx)
    theta_right = math.atan((intrinsics.width - 0.5 - intrinsics.cx) / intrinsics.fx)
    width = int(math.floor(intrinsics.fx * (theta_right - theta_left)))
    axis_col = -theta_left * intrinsics.fx - 0.5
    return CylinderGeometry(
        fx=intrinsics.fx,
        fy=intrinsics.fy,
        axis_col=axis_col,
        axis_row=intrinsics.cy,
        width=width,
        height=intrinsics.height,
    )


def source_maps(
    intrinsics: CameraIntrinsics, theta_rad: np.ndarray, h: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Where in the pinhole image each cylinder sample lies.

    theta_rad: (W',) azimuths [rad], within (-π/2, π/2); h: (H',) height ratios. Returns
    map_x, map_y: (H', W') float32 source column and row [px], as cv2.remap takes them.
    """
    theta = np.asarray(theta_rad, dtype=np.float64)
    if theta.size and np.max(np.abs(theta)) >= math.pi / 2.0:
        raise SensorDataError(f"azimuths up to {np.max(np.abs(theta)):.3f} rad reach ±π/2")
    x = intrinsics.cx + intrinsics.fx * np.tan(theta)
    inv_cos = 1.0 / np.cos(theta)
    y = intrinsics.cy + intrinsics.fy * np.outer(np.asarray(h, dtype=np.float64), inv_cos)
    map_x = np.broadcast_to(x.astype(np.float32), y.shape).copy()
    return map_x, y.astype(np.float32)


def valid_mask(intrinsics: CameraIntrinsics, map_x: np.ndarray, map_y: np.ndarray) -> np.ndarray:
    """(H', W') bool: True where (map_x, map_y) falls inside the source image's pixel area."""
    w, h = intrinsics.width, intrinsics.height
    return (map_x >= -0.5) & (map_x <= w - 0.5) & (map_y >= -0.5) & (map_y <= h - 0.5)


def project_to_cylinder(
    image: np.ndarray, intrinsics: CameraIntrinsics, theta_rad: np.ndarray, h: np.ndarray
) -> WarpedImage:
    """Sample `image` ((H, W, 3) uint8) at the cylinder points θ × h (bilinear).

    Returns a (len(h), len(theta_rad)) warped image; outside the source it is black and masked.
    """
    check_view_image(image, intrinsics)
    map_x, map_y = source_maps(intrinsics, theta_rad, h)
    mask = valid_mask(intrinsics, map_x, map_y)
    warped = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    warped[~mask] = 0
    return WarpedImage(warped, mask)


@lru_cache(maxsize=16)
def _cached_maps(
    intrinsics: CameraIntrinsics,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    geometry = cylinder_geometry(intrinsics)
    map_x, map_y = source_maps(intrinsics, geometry.theta_rad(), geometry.h())
    mask = valid_mask(intrinsics, map_x, map_y)
    fixed_xy, fixed_frac = cv2.convertMaps(map_x, map_y, cv2.CV_16SC2)
    for array in (fixed_xy, fixed_frac, mask):
        array.setflags(write=False)  # shared through the cache
    return fixed_xy, fixed_frac, mask


def warp_to_cylinder(image: np.ndarray, intrinsics: CameraIntrinsics) -> WarpedImage:
    """Warp one view ((H, W, 3) uint8) onto its cylinder, `cylinder_geometry(intrinsics)`.

    The remap tables are computed once per intrinsics and cached.
    """
    check_view_image(image, intrinsics)
    fixed_xy, fixed_frac, mask = _cached_maps(intrinsics)
    warped = cv2.remap(
        image, fixed_xy, fixed_frac, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    warped[~mask] = 0
    return WarpedImage(warped, mask.copy())


def view_from_strip(
    strip: np.ndarray,
    strip_axis_row: float,
    strip_fy: float,
    intrinsics: CameraIntrinsics,
    yaw_rad: float,
) -> np.ndarray:
    """Render the pinhole view at `yaw_rad` [rad, counter-clockwise] of a 360° cylindrical strip.

    strip: (Hs, Ws, 3) uint8; column s looks at azimuth -s·2π/Ws [rad] (columns run
    clockwise from azimuth 0), row r at height ratio (r - strip_axis_row)/strip_fy. Used to
    synthesise views with a known answer (tests, benchmarks). Returns (height, width, 3) uint8.
    Raises SensorDataError if the strip is not tall enough for the view.
    """
    if strip.dtype != np.uint8 or strip.ndim != 3 or strip.shape[2] != 3:
        raise SensorDataError(f"strip must be (H, W, 3) uint8, got {strip.dtype} {strip.shape}")
    strip_h, strip_w = strip.shape[:2]
    x = np.arange(intrinsics.width, dtype=np.float64)
    y = np.arange(intrinsics.height, dtype=np.float64)
    theta = np.arctan((x - intrinsics.cx) / intrinsics.fx)
    cols = np.mod((theta - yaw_rad) * strip_w / (2.0 * math.pi), strip_w)
    h = np.outer((y - intrinsics.cy) / intrinsics.fy, np.cos(theta))
    rows = strip_axis_row + h * strip_fy
    if rows.min() < 0.0 or rows.max() > strip_h - 1:
        raise SensorDataError(
            f"strip of {strip_h} rows too short: the view needs rows {rows.min():.1f}"
            f"..{rows.max():.1f}"
        )
    map_x = np.broadcast_to(cols.astype(np.float32), rows.shape).copy()
    return cv2.remap(
        strip, map_x, rows.astype(np.float32), cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP
    )
