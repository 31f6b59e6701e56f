"""The exact Euclidean distance transform the mapping modules share.

OpenCV's exact transform (Felzenszwalb's, DIST_MASK_PRECISE) is 4–8× faster than
scipy.ndimage.distance_transform_edt on our maps but returns float32; since every exact
distance is the square root of an integer number of squared cells, that integer is recovered
and the root taken again in float64, which gives scipy's values bit for bit.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy import ndimage

from mapping.errors import MappingError

_EXACT_BELOW_CELLS = 2000.0
"""float32 keeps d² within ±0.5 of its integer for d below this (relative error 2⁻²⁴)."""


def distance_to_false(mask: np.ndarray) -> np.ndarray:
    """(H, W) float64: the distance [cells] from each cell of `mask` ((H, W) bool) to the
    nearest False cell, 0 on False cells, +inf everywhere when no cell is False.

    Equal to scipy.ndimage.distance_transform_edt(mask) whenever `mask` has a False cell.
    """
    mask = np.asarray(mask)
    if mask.dtype != np.bool_ or mask.ndim != 2:
        raise MappingError(
            f"distance transform needs a 2-D bool mask, got {mask.dtype} of shape {mask.shape}"
        )
    if mask.all():
        return np.full(mask.shape, np.inf)
    approx = cv2.distanceTransform(mask.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    if float(approx.max()) >= _EXACT_BELOW_CELLS:
        # Too far for float32 to pin d² down: scipy's exact transform, in float64 throughout.
        return ndimage.distance_transform_edt(mask)
    return np.sqrt(np.rint(approx.astype(np.float64) ** 2))
