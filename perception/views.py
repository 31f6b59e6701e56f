"""The 8-view capture schedule of a place: the yaw of each view and how much neighbours overlap.

The robot turns counter-clockwise on the spot (REP 103: yaw positive to the left), 45° per
view, so with the 58° camera each view shares 13° with its neighbours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.errors import SensorDataError
from perception.sensors import CameraIntrinsics

N_VIEWS = 8
"""Views per place (the paper's panorama)."""
VIEW_STEP_DEG = 360.0 / N_VIEWS
"""Yaw between neighbouring views [deg]."""


@dataclass(frozen=True)
class ViewOverlap:
    """How much two neighbouring views share.

    `degrees`: shared horizontal field of view [deg]. `cylinder_px`: width of the shared band
    after cylindrical warping with the focal length as radius [px]. `image_px`: columns of one
    raw image that its neighbour also sees [px] (wider than `cylinder_px`, because the pinhole
    image stretches towards its edges).
    """

    degrees: float
    cylinder_px: float
    image_px: float


def view_yaw_rad(index: int, n_views: int = N_VIEWS, start_yaw_rad: float = 0.0) -> float:
    """Yaw of view `index` [rad], counter-clockwise from the start heading `start_yaw_rad`.

    Not wrapped: view i is at start + i·2π/n_views, so yaws increase through the sweep.
    Raises SensorDataError for an index outside [0, n_views) or n_views < 2.
    """
    if n_views < 2:
        raise SensorDataError(f"a sweep needs at least 2 views, got n_views={n_views}")
    if not 0 <= index < n_views:
        raise SensorDataError(f"view index {index} not in [0, {n_views})")
    return start_yaw_rad + index * 2.0 * math.pi / n_views


def view_yaws_rad(n_views: int = N_VIEWS, start_yaw_rad: float = 0.0) -> np.ndarray:
    """(n_views,) float64 yaws [rad] of the whole sweep, as `view_yaw_rad` gives them."""
    return np.array([view_yaw_rad(i, n_views, start_yaw_rad) for i in range(n_views)])


def view_overlap(intrinsics: CameraIntrinsics, step_deg: float = VIEW_STEP_DEG) -> ViewOverlap:
    """Overlap of two views `step_deg` apart taken with `intrinsics`.

    Raises SensorDataError when the views do not overlap (step ≥ field of view) or the
    step is not positive.
    """
    if not step_deg > 0.0:
        raise SensorDataError(f"view step {step_deg} deg must be > 0")
    hfov_deg = intrinsics.hfov_deg
    shared_deg = hfov_deg - step_deg
    if shared_deg <= 0.0:
        raise SensorDataError(
            f"views {step_deg} deg apart do not overlap with a {hfov_deg:.2f} deg field of view"
        )
    cylinder_px = intrinsics.fx * math.radians(shared_deg)
    # The neighbour's edge lies at step - hfov/2 from this view's axis; count the raw columns
    # beyond it (pixel edges at -0.5 and width - 0.5).
    edge_col = intrinsics.cx + intrinsics.fx * math.tan(math.radians(step_deg - hfov_deg / 2.0))
    image_px = (intrinsics.width - 0.5) - edge_col
    return ViewOverlap(degrees=shared_deg, cylinder_px=cylinder_px, image_px=image_px)
