"""Merge the partial virtual scans of the 8 views of a place into one 360° scan.

Each view's scan is in the robot base frame at that view's yaw; the merged scan is in the base
frame at the first view's yaw (`reference_yaw_rad`), as a laser mounted on the robot at the
start of the sweep would see it. Where several beams fall into one merged ray the nearest wins.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from perception.errors import SensorDataError
from perception.sensors import LaserScan

DEFAULT_RAYS = 360
"""Rays of a merged scan: one per degree, the resolution of the Mozos et al. features."""


def merge_scans(
    scans: Sequence[LaserScan],
    yaws_rad: Sequence[float] | np.ndarray,
    reference_yaw_rad: float | None = None,
    n_rays: int = DEFAULT_RAYS,
) -> LaserScan:
    """One 360° scan from partial scans taken at base yaws `yaws_rad` [rad] at one position.

    Beam j of scan i points at `yaws_rad[i] − reference + scans[i].angle_min + j·increment`
    in the merged frame (reference: `yaws_rad[0]` when None). The merged scan has `n_rays`
    rays from −π with increment 2π/n_rays; ray k covers [−π + k·inc, −π + (k+1)·inc) and
    holds the smallest finite range of the beams in it, +inf where none. Ranges are float32
    [m]; range_min/range_max are the extremes of the inputs'. Raises SensorDataError for no
    scans, a count mismatch, non-finite yaws or n_rays < 8.
    """
    yaws = np.asarray(yaws_rad, dtype=np.float64).reshape(-1)
    if len(scans) == 0:
        raise SensorDataError("no scans to merge")
    if yaws.size != len(scans):
        raise SensorDataError(f"{len(scans)} scans but {yaws.size} yaws")
    if not np.all(np.isfinite(yaws)):
        raise SensorDataError(f"yaws must be finite, got {yaws.tolist()}")
    if n_rays < 8:
        raise SensorDataError(f"a merged scan needs at least 8 rays, got {n_rays}")
    reference = float(yaws[0]) if reference_yaw_rad is None else float(reference_yaw_rad)
    increment = 2.0 * math.pi / n_rays
    merged = np.full(n_rays, np.inf, dtype=np.float32)
    for scan, yaw in zip(scans, yaws, strict=True):
        ranges = np.asarray(scan.ranges, dtype=np.float32)
        ok = np.isfinite(ranges) & (ranges <= scan.range_max) & (ranges >= scan.range_min)
        angles = scan.angles_rad()[ok] + (yaw - reference)
        wrapped = np.mod(angles + math.pi, 2.0 * math.pi)  # [0, 2π) from −π
        index = np.floor(wrapped / increment).astype(np.int64)
        np.clip(index, 0, n_rays - 1, out=index)
        np.minimum.at(merged, index, ranges[ok])
    return LaserScan(
        angle_min=-math.pi,
        angle_max=-math.pi + increment * (n_rays - 1),
        angle_increment=increment,
        range_min=min(s.range_min for s in scans),
        range_max=max(s.range_max for s in scans),
        ranges=merged,
        stamp_s=scans[0].stamp_s,
    )
