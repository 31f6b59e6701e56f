"""The 23 geometric features of a 360° laser scan of Mozos et al. ("Semantic labeling of
places", 2005), as listed in ipa_room_segmentation's `features.cpp`, for the SVM and AdaBoost
baselines of the paper's Table 1.

The definitions are implemented as written in that file's comments (a few of its formulas
deviate from their own description — the std of beam differences subtracting the mean
difference from the beams, a missing square in feature 11 — and we follow the description).
Beams without a return count as `range_max_m`. Units: metres, m², radians.
"""

from __future__ import annotations

import cv2
import numpy as np

from perception.errors import SensorDataError
from perception.sensors import LaserScan

FEATURE_NAMES: tuple[str, ...] = (
    "beam_diff_mean",
    "beam_diff_std",
    "capped_beam_diff_mean",
    "capped_beam_diff_std",
    "beam_mean",
    "beam_std",
    "gaps",
    "minima_distance",
    "minima_angle",
    "beam_ratio_mean",
    "beam_ratio_std",
    "relative_gaps",
    "kurtosis",
    "polygon_area",
    "polygon_perimeter",
    "area_over_perimeter",
    "centroid_distance_mean",
    "centroid_distance_std",
    "ellipse_major",
    "ellipse_minor",
    "ellipse_ratio",
    "normalised_beam_mean",
    "normalised_beam_std",
)
GAP_THRESHOLD_M = 0.5
"""A neighbouring-beam difference above this is a gap [m] (Mozos et al.)."""
RELATIVE_GAP_THRESHOLD = 0.5
"""A neighbouring-beam ratio (short/long) below this is a relative gap."""


def scan_features(scan: LaserScan, cap_m: float | None = None) -> np.ndarray:
    """(23,) float64 features of a scan covering 360°, in `FEATURE_NAMES` order.

    Non-finite ranges or ranges beyond range_max count as range_max; `cap_m` (default
    range_max) is the cap of features 3–4. Raises SensorDataError for fewer than 8 beams.
    """
    beams = np.asarray(scan.ranges, dtype=np.float64)
    if beams.size < 8:
        raise SensorDataError(f"a scan of {beams.size} beams is too short for laser features")
    beams = np.where(np.isfinite(beams) & (beams <= scan.range_max), beams, scan.range_max)
    beams = np.maximum(beams, 1e-3)
    angles = scan.angles_rad()
    return features_of_beams(beams, angles, scan.range_max if cap_m is None else cap_m)


def features_of_beams(beams: np.ndarray, angles: np.ndarray, cap_m: float) -> np.ndarray:
    """(23,) features of (N,) positive beam lengths [m] at (N,) angles [rad], cyclic."""
    nxt = np.roll(beams, -1)
    diff = np.abs(beams - nxt)
    capped = np.minimum(beams, cap_m)
    capped_diff = np.abs(capped - np.roll(capped, -1))
    ratio = np.minimum(beams, nxt) / np.maximum(beams, nxt)
    mean, std = beams.mean(), beams.std(ddof=1)
    kurtosis = float(np.mean((beams - mean) ** 4) / std**4 - 3.0) if std > 0 else 0.0

    two_smallest = np.argsort(beams, kind="stable")[:2]
    pts_min = np.stack([np.cos(angles[two_smallest]), np.sin(angles[two_smallest])], 1)
    pts_min *= beams[two_smallest, None]
    minima_distance = float(np.linalg.norm(pts_min[0] - pts_min[1]))
    cos_between = np.dot(pts_min[0], pts_min[1]) / (beams[two_smallest].prod())
    minima_angle = float(np.arccos(np.clip(cos_between, -1.0, 1.0)))

    polygon = np.stack([beams * np.cos(angles), beams * np.sin(angles)], axis=1)
    area = float(cv2.contourArea(polygon.astype(np.float32)))
    perimeter = float(cv2.arcLength(polygon.astype(np.float32), closed=True))
    centroid = polygon.mean(axis=0)
    centroid_dist = np.linalg.norm(polygon - centroid, axis=1)
    (_, _), (ax_a, ax_b), _ = cv2.fitEllipse(polygon.astype(np.float32))
    major, minor = max(ax_a, ax_b) / 2.0, min(ax_a, ax_b) / 2.0
    normalised = beams / beams.max()

    return np.array(
        [
            diff.mean(),
            diff.std(ddof=1),
            capped_diff.mean(),
            capped_diff.std(ddof=1),
            mean,
            std,
            float((diff > GAP_THRESHOLD_M).sum()),
            minima_distance,
            minima_angle,
            ratio.mean(),
            ratio.std(ddof=1),
            float((ratio < RELATIVE_GAP_THRESHOLD).sum()),
            kurtosis,
            area,
            perimeter,
            area / perimeter if perimeter > 0 else 0.0,
            centroid_dist.mean(),
            centroid_dist.std(ddof=1),
            major,
            minor,
            major / (minor + 1e-4),
            normalised.mean(),
            normalised.std(ddof=1),
        ]
    )
