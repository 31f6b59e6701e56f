"""A virtual 2D laser from a depth image, with ROS `pointcloud_to_laserscan` semantics.

Pixels are back-projected into the robot base frame (x forward, y left, z up, floor at z = 0),
the points inside a horizontal slice are kept, and each ray keeps its nearest point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.errors import SensorDataError
from perception.sensors import XTION_DEPTH_RANGE_M, CameraIntrinsics, CameraMount, LaserScan

SLICE_HEIGHT_M = 0.28
"""Height [m] above the floor of the paper's laser slice."""


@dataclass(frozen=True)
class VirtualLaserParams:
    """The parameters of pointcloud_to_laserscan, in the robot base frame.

    Points with min_height_m ≤ z ≤ max_height_m [m], range_min_m ≤ hypot(x, y) ≤ range_max_m
    [m] and angle_min_rad ≤ atan2(y, x) ≤ angle_max_rad [rad] are kept. The scan has
    ceil((angle_max − angle_min) / angle_increment) rays; a ray with no point reads +inf, or
    range_max + inf_epsilon [m] when `use_inf` is false. Unlike the original, a point at
    angle_max goes to the last ray instead of one past the end.
    """

    min_height_m: float = SLICE_HEIGHT_M - 0.05
    max_height_m: float = SLICE_HEIGHT_M + 0.05
    angle_min_rad: float = -math.radians(29.0)
    angle_max_rad: float = math.radians(29.0)
    angle_increment_rad: float = 1.0 / 288.7  # 1/fx of a 320-px-wide 58° camera
    range_min_m: float = XTION_DEPTH_RANGE_M[0]
    range_max_m: float = XTION_DEPTH_RANGE_M[1]
    use_inf: bool = True
    inf_epsilon: float = 1.0

    def __post_init__(self) -> None:
        values = (
            self.min_height_m,
            self.max_height_m,
            self.angle_min_rad,
            self.angle_max_rad,
            self.angle_increment_rad,
            self.range_min_m,
            self.range_max_m,
            self.inf_epsilon,
        )
        if not all(math.isfinite(v) for v in values):
            raise SensorDataError(f"virtual laser parameters must be finite, got {self}")
        if not self.min_height_m <= self.max_height_m:
            raise SensorDataError(
                f"min_height {self.min_height_m} m above max_height {self.max_height_m} m"
            )
        if not self.angle_min_rad < self.angle_max_rad:
            raise SensorDataError(
                f"angle_min {self.angle_min_rad} rad not below angle_max {self.angle_max_rad} rad"
            )
        if not self.angle_increment_rad > 0.0:
            raise SensorDataError(f"angle_increment {self.angle_increment_rad} rad must be > 0")
        if not 0.0 <= self.range_min_m < self.range_max_m:
            raise SensorDataError(
                f"range [{self.range_min_m}, {self.range_max_m}] m must satisfy 0 ≤ min < max"
            )
        if self.inf_epsilon < 0.0:
            raise SensorDataError(f"inf_epsilon {self.inf_epsilon} m must be ≥ 0")

    @property
    def ray_count(self) -> int:
        """ceil((angle_max − angle_min) / angle_increment), as pointcloud_to_laserscan."""
        return math.ceil((self.angle_max_rad - self.angle_min_rad) / self.angle_increment_rad)

    @staticmethod
    def for_camera(
        intrinsics: CameraIntrinsics, mount: CameraMount, **overrides: float | bool
    ) -> VirtualLaserParams:
        """Rays spanning the camera's horizontal field of view about its yaw (for a level camera).

        The increment is 1/fx [rad], the angle between the two central pixel columns (the
        widest spacing of any two columns), so a wall seen across the whole image leaves no
        ray empty — an empty ray would read "no return" and clear the map behind the wall.

        Keyword overrides replace any field (e.g. `range_max_m=4.0`).
        """
        # The span runs between the outermost pixel centres, so the end rays are never empty,
        # padded by 1 µrad so that round-off never drops the edge columns.
        right = math.atan((intrinsics.width - 1 - intrinsics.cx) / intrinsics.fx) + 1e-6
        left = math.atan(intrinsics.cx / intrinsics.fx) + 1e-6
        fields: dict[str, float | bool] = {
            "angle_min_rad": mount.yaw_rad - right,
            "angle_max_rad": mount.yaw_rad + left,
            "angle_increment_rad": 1.0 / intrinsics.fx,
        }
        fields.update(overrides)
        return VirtualLaserParams(**fields)  # type: ignore[arg-type]


class VirtualLaser:
    """Depth images of one camera → `LaserScan`s in the base frame.

    The per-pixel viewing directions are computed once here, so build one per camera and
    call `scan` every tick.
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        mount: CameraMount,
        params: VirtualLaserParams | None = None,
    ) -> None:
        self.intrinsics = intrinsics
        self.mount = mount
        self.params = params or VirtualLaserParams.for_camera(intrinsics, mount)
        u, v = np.meshgrid(
            np.arange(intrinsics.width, dtype=np.float64),
            np.arange(intrinsics.height, dtype=np.float64),
        )
        # Optical-frame direction of each pixel scaled so its z (the depth axis) is 1.
        rays_optical = np.stack(
            [
                (u - intrinsics.cx) / intrinsics.fx,
                (v - intrinsics.cy) / intrinsics.fy,
                np.ones_like(u),
            ],
            axis=0,
        ).reshape(3, -1)
        dirs = mount.rotation_base_from_optical() @ rays_optical
        self._dir = dirs.astype(np.float32)  # (3, H·W), base frame, per metre of depth
        self._origin = mount.translation_m().astype(np.float32)  # (3,) [m]
        # Pixels looking down whose sight line meets the floor within the depth range: they
        # cannot read 0 for being too far (see `near_blocked`). Fixed by the geometry.
        with np.errstate(divide="ignore", invalid="ignore"):
            floor_depth = -self._origin[2] / self._dir[2]  # optical depth at which z = 0
        self._floor_in_range = (
            (self._dir[2] < 0.0)
            & (floor_depth >= self.params.range_min_m)
            & (floor_depth <= self.params.range_max_m)
        )

    def points_base(self, depth_m: np.ndarray) -> np.ndarray:
        """(H·W, 3) float32 base-frame points [m] of every pixel (NaN/0 depth give junk rows)."""
        d = self._checked(depth_m).reshape(-1)
        return (self._origin[:, None] + self._dir * d[None, :]).T

    def scan(self, depth_m: np.ndarray, stamp_s: float = 0.0) -> LaserScan:
        """The scan of one depth image.

        depth_m: (H, W) float, metres along the optical axis; 0, negative, NaN and inf pixels
        are skipped. Returns a `LaserScan` whose ranges are float32 [m].
        """
        p = self.params
        d = self._checked(depth_m).reshape(-1)
        with np.errstate(invalid="ignore"):
            z = self._origin[2] + self._dir[2] * d
            keep = np.flatnonzero((z >= p.min_height_m) & (z <= p.max_height_m) & (d > 0.0))
            dd = d[keep].astype(np.float64)
            x = float(self._origin[0]) + self._dir[0, keep] * dd
            y = float(self._origin[1]) + self._dir[1, keep] * dd
            r = np.hypot(x, y)
            angle = np.arctan2(y, x)
            ok = (
                np.isfinite(r)
                & (r >= p.range_min_m)
                & (r <= p.range_max_m)
                & (angle >= p.angle_min_rad)
                & (angle <= p.angle_max_rad)
            )
        r, angle = r[ok], angle[ok]
        n = p.ray_count
        index = np.floor((angle - p.angle_min_rad) / p.angle_increment_rad).astype(np.int64)
        np.clip(index, 0, n - 1, out=index)
        fill = np.inf if p.use_inf else p.range_max_m + p.inf_epsilon
        ranges = np.full(n, fill, dtype=np.float32)
        np.minimum.at(ranges, index, r.astype(np.float32))
        return LaserScan(
            angle_min=p.angle_min_rad,
            angle_max=p.angle_max_rad,
            angle_increment=p.angle_increment_rad,
            range_min=p.range_min_m,
            range_max=p.range_max_m,
            ranges=ranges,
            stamp_s=stamp_s,
        )

    def floor_seen(
        self, depth_m: np.ndarray, near_m: float = 1.6, floor_tolerance_m: float = 0.05
    ) -> np.ndarray:
        """(N,) bool per ray of `scan`: whether the camera sees the floor within `near_m`
        [m] in that direction (points with |z| ≤ floor_tolerance_m).

        A depth camera reads 0 both beyond its range and too close (< 0.8 m for an Xtion), so
        a ray with no return may hide an obstacle at arm's length. Floor seen near the robot
        in that direction rules this out: the sight line to a floor point at distance d
        passes above the slice height only before 0.44·d, so every obstacle in the slice
        between about half a metre and d would have hidden it.
        """
        d = self._checked(depth_m).reshape(-1)
        with np.errstate(invalid="ignore"):
            z = self._origin[2] + self._dir[2] * d
            keep = np.flatnonzero((np.abs(z) <= floor_tolerance_m) & (d > 0.0))
            dd = d[keep].astype(np.float64)
            x = float(self._origin[0]) + self._dir[0, keep] * dd
            y = float(self._origin[1]) + self._dir[1, keep] * dd
            near = np.hypot(x, y) <= near_m
        return self._rays_towards(np.arctan2(y[near], x[near]))

    def near_blocked(self, depth_m: np.ndarray) -> np.ndarray:
        """(N,) bool per ray of `scan`: whether something closer than range_min hides the
        floor in that direction.

        A pixel looking down whose sight line meets the floor within [range_min, range_max]
        cannot read 0 because the scene is too far, so an invalid reading there means a
        surface nearer than range_min (a chair seat, a door leaf seen edge-on) — exactly what
        a camera cannot range and a robot must not drive into.
        """
        d = self._checked(depth_m).reshape(-1)
        invalid = ~(d > 0.0) | ~np.isfinite(d)
        suspect = np.flatnonzero(invalid & self._floor_in_range)
        return self._rays_towards(np.arctan2(self._dir[1, suspect], self._dir[0, suspect]))

    def _rays_towards(self, angle: np.ndarray) -> np.ndarray:
        """(N,) bool: the rays of `scan` that some bearing in `angle` [rad] falls into."""
        p = self.params
        inside = (angle >= p.angle_min_rad) & (angle <= p.angle_max_rad)
        index = np.floor((angle[inside] - p.angle_min_rad) / p.angle_increment_rad).astype(np.int64)
        mask = np.zeros(p.ray_count, dtype=bool)
        mask[np.clip(index, 0, p.ray_count - 1)] = True
        return mask

    def _checked(self, depth_m: np.ndarray) -> np.ndarray:
        shape = (self.intrinsics.height, self.intrinsics.width)
        if not isinstance(depth_m, np.ndarray) or depth_m.shape != shape:
            got = getattr(depth_m, "shape", type(depth_m).__name__)
            raise SensorDataError(f"depth image must have shape {shape}, got {got}")
        if depth_m.dtype.kind != "f":
            raise SensorDataError(f"depth image must be float metres, got dtype {depth_m.dtype}")
        return depth_m.astype(np.float32, copy=False)
