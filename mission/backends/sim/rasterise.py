"""Rasterise furniture footprints onto the world grid (for collisions and ground truth)."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from mapping.geometry import GridGeometry
from mission.backends.sim.world import Primitive


def rasterise_primitives(primitives: Sequence[Primitive], geometry: GridGeometry) -> np.ndarray:
    """(H, W) bool mask of the cells whose centre lies under any primitive's footprint.

    Boxes are filled as their rotated rectangle, cylinders as a disc.
    """
    canvas = np.zeros(geometry.shape, dtype=np.uint8)
    res = geometry.resolution_m
    for prim in primitives:
        if prim.shape == "cylinder":
            col = (prim.center_m[0] - geometry.origin_x_m) / res - 0.5
            row = (prim.center_m[1] - geometry.origin_y_m) / res - 0.5
            radius = max(int(round(prim.half_size_m[0] / res)), 0)
            cv2.circle(canvas, (int(round(col)), int(round(row))), radius, 1, thickness=-1)
        else:
            corners = prim.footprint_corners_m()
            cols = (corners[:, 0] - geometry.origin_x_m) / res - 0.5
            rows = (corners[:, 1] - geometry.origin_y_m) / res - 0.5
            pts = np.round(np.stack([cols, rows], axis=1)).astype(np.int32)
            cv2.fillConvexPoly(canvas, pts, 1)
    return canvas.astype(bool)
