"""A virtual 2D laser from a depth image, with ROS `pointcloud_to_laserscan` semantics.

Pixels are back-projected into the robot base frame (x forward, y left, z up, floor at z = 0),
the points inside a horizontal slice are kept, and each ray keeps its nearest point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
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
        p = self.params
        # For a camera above the base origin (x = y = 0) a pixel's bearing, hence its ray,
        # and its horizontal range per metre of depth do not depend on the depth: they are
        # computed once, (H·W,) int64 ray (−1 outside the scan) and float64 range per metre.
        # Per point, x and y would be exact products of the direction and the depth, so
        # atan2 would see the same quotient y/x, and hypot differ only in a float64's last
        # bits, which the float32 range all but always rounds away (the tests compare the two
        # on real frames). Other mounts get empty tables and the kernels work per point.
        self._ray = np.zeros(0, dtype=np.int64)
        self._reach = np.zeros(0, dtype=np.float64)
        if self._origin[0] == 0.0 and self._origin[1] == 0.0:
            dx, dy = self._dir[0].astype(np.float64), self._dir[1].astype(np.float64)
            self._ray = _rays_of(np.arctan2(dy, dx), p)
            self._reach = np.hypot(dx, dy)
        # Pixels looking down whose sight line meets the floor within the depth range: they
        # cannot read 0 for being too far (see `near_blocked`). Fixed by the geometry, and
        # so is the ray each one looks along ((H·W,) int64, −1 for the other pixels).
        with np.errstate(divide="ignore", invalid="ignore"):
            floor_depth = -self._origin[2] / self._dir[2]  # optical depth at which z = 0
        floor_in_range = (
            (self._dir[2] < 0.0) & (floor_depth >= p.range_min_m) & (floor_depth <= p.range_max_m)
        )
        bearing = np.arctan2(self._dir[1], self._dir[0])  # float32
        self._floor_ray = np.where(floor_in_range, _rays_of(bearing, p), -1)
        self._band_seen_from_m = self._band_bottom_reach()

    def _band_bottom_reach(self) -> np.ndarray:
        """(N,) float64 per ray [m]: the nearest horizontal range at which a pixel of that
        ray sees a point at the band's bottom (min_height_m) within the depth range;
        range_max_m for a ray none of whose pixels does (it vouches for nothing). Nearer than
        this, the camera looks over what lies low in the band (a chair's star base 3–6 cm
        high): a level Xtion 0.5 m up, at the mission's 160 × 120 sensing size, sees 3 cm
        above the floor from 1.14 m on (1.30 m at the image's edge), not closer."""
        p = self.params
        dirs = self._dir.astype(np.float64)
        origin = self._origin.astype(np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = (p.min_height_m - origin[2]) / dirs[2]  # optical depth at min_height
        seen = (depth >= p.range_min_m) & (depth <= p.range_max_m)
        x = origin[0] + dirs[0] * depth
        y = origin[1] + dirs[1] * depth
        ray = np.where(seen, _rays_of(np.arctan2(y, x), p), -1)
        reach = np.full(p.ray_count, p.range_max_m)
        np.minimum.at(reach, ray[ray >= 0], np.hypot(x, y)[ray >= 0])
        return reach

    @property
    def band_seen_from_m(self) -> np.ndarray:
        """(N,) float64 per ray of `scan` [m], read-only: nearer than this the ray cannot
        see the bottom of the band, so it cannot vouch that the space there is free
        (`_band_bottom_reach`; OccupancyGrid.update's vouch_from_m)."""
        view = self._band_seen_from_m.view()
        view.flags.writeable = False
        return view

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
        fill = np.inf if p.use_inf else p.range_max_m + p.inf_epsilon
        ranges = _scan_kernel(
            self._checked(depth_m).reshape(-1),
            self._beams(),
            np.float32(p.min_height_m),
            np.float32(p.max_height_m),
            p.range_min_m,
            p.range_max_m,
            np.float32(fill),
        )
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
        return _floor_kernel(
            self._checked(depth_m).reshape(-1), self._beams(), np.float32(floor_tolerance_m), near_m
        )

    def near_blocked(self, depth_m: np.ndarray) -> np.ndarray:
        """(N,) bool per ray of `scan`: whether something closer than range_min hides the
        floor in that direction.

        A pixel looking down whose sight line meets the floor within [range_min, range_max]
        cannot read 0 because the scene is too far, so an invalid reading there means a
        surface nearer than range_min (a chair seat, a door leaf seen edge-on) — exactly what
        a camera cannot range and a robot must not drive into.
        """
        return _near_blocked_kernel(
            self._checked(depth_m).reshape(-1), self._floor_ray, self.params.ray_count
        )

    def _beams(self) -> tuple:
        """What the kernels need to find a pixel's ray and horizontal range (`_beam`)."""
        p = self.params
        return (
            self._dir,
            self._origin,
            self._ray,
            self._reach,
            p.angle_min_rad,
            p.angle_max_rad,
            p.angle_increment_rad,
            p.ray_count,
        )

    def _checked(self, depth_m: np.ndarray) -> np.ndarray:
        shape = (self.intrinsics.height, self.intrinsics.width)
        if not isinstance(depth_m, np.ndarray) or depth_m.shape != shape:
            got = getattr(depth_m, "shape", type(depth_m).__name__)
            raise SensorDataError(f"depth image must have shape {shape}, got {got}")
        if depth_m.dtype.kind != "f":
            raise SensorDataError(f"depth image must be float metres, got dtype {depth_m.dtype}")
        return depth_m.astype(np.float32, copy=False)


def _rays_of(bearing: np.ndarray, p: VirtualLaserParams) -> np.ndarray:
    """(N,) int64: the ray of `scan` each bearing [rad] falls into, −1 outside the scan;
    computed in the bearings' own dtype (float32 bearings compare as float32)."""
    inside = (bearing >= p.angle_min_rad) & (bearing <= p.angle_max_rad)
    ray = np.floor((bearing - p.angle_min_rad) / p.angle_increment_rad).astype(np.int64)
    return np.where(inside, np.clip(ray, 0, p.ray_count - 1), -1)


# The kernels follow NumPy's dtypes step by step: heights in float32 (the depth and the ray
# directions are float32, and so are the band limits compared with them), positions, ranges
# and bearings in float64. tests/perception/test_virtual_laser.py keeps the array code they
# replaced and checks that they give its numbers.


@numba.njit(cache=True, inline="always")
def _beam(
    i: int,
    dd: float,
    beams: tuple,
) -> tuple[float, int]:  # pragma: no cover - compiled
    """(horizontal range [m], ray index or −1) of pixel i's point at depth dd [m]; `beams`
    is VirtualLaser._beams(): the direction (3, H·W) float32 and origin (3,) float32, the
    fixed per-pixel ray and range tables (empty unless the camera is above the base origin)
    and the scan's angle_min, angle_max, increment [rad] and ray count."""
    dirs, origin, ray, reach, a_min, a_max, a_inc, n_rays = beams
    if reach.size:
        return reach[i] * dd, ray[i]
    x = np.float64(origin[0]) + np.float64(dirs[0, i]) * dd
    y = np.float64(origin[1]) + np.float64(dirs[1, i]) * dd
    angle = math.atan2(y, x)
    if not a_min <= angle <= a_max:
        return math.hypot(x, y), -1
    return math.hypot(x, y), min(max(int(math.floor((angle - a_min) / a_inc)), 0), n_rays - 1)


@numba.njit(cache=True)
def _scan_kernel(
    depth: np.ndarray,
    beams: tuple,
    z_min: np.float32,
    z_max: np.float32,
    r_min: float,
    r_max: float,
    fill: np.float32,
) -> np.ndarray:  # pragma: no cover - compiled
    """(n_rays,) float32 ranges: per ray the nearest point of the slice z_min ≤ z ≤ z_max
    [m] within r_min..r_max [m], `fill` where none. depth: (H·W,) float32 [m]."""
    dirs, origin, n_rays = beams[0], beams[1], beams[7]
    ranges = np.full(n_rays, fill, dtype=np.float32)
    for i in range(depth.size):
        d = depth[i]
        if not d > 0.0:
            continue
        z = origin[2] + dirs[2, i] * d
        if not (z >= z_min and z <= z_max):
            continue
        r, k = _beam(i, np.float64(d), beams)
        if k < 0 or not (math.isfinite(r) and r_min <= r <= r_max):
            continue
        r32 = np.float32(r)
        if r32 < ranges[k]:
            ranges[k] = r32
    return ranges


@numba.njit(cache=True)
def _floor_kernel(
    depth: np.ndarray, beams: tuple, tolerance: np.float32, near_m: float
) -> np.ndarray:  # pragma: no cover - compiled
    """(n_rays,) bool: the rays towards a floor point (|z| ≤ tolerance [m]) within near_m [m]
    of the base; depth (H·W,) float32 [m]."""
    dirs, origin, n_rays = beams[0], beams[1], beams[7]
    seen = np.zeros(n_rays, dtype=np.bool_)
    for i in range(depth.size):
        d = depth[i]
        if not d > 0.0:
            continue
        z = origin[2] + dirs[2, i] * d
        if not abs(z) <= tolerance:
            continue
        r, k = _beam(i, np.float64(d), beams)
        if k >= 0 and r <= near_m:
            seen[k] = True
    return seen


@numba.njit(cache=True)
def _near_blocked_kernel(
    depth: np.ndarray, floor_ray: np.ndarray, n_rays: int
) -> np.ndarray:  # pragma: no cover - compiled
    """(n_rays,) bool: rays of the pixels in `floor_ray` ((H·W,) int64, −1 = none) whose
    depth (H·W,) float32 is invalid (0, negative, NaN or inf)."""
    blocked = np.zeros(n_rays, dtype=np.bool_)
    for i in range(depth.size):
        k = floor_ray[i]
        d = depth[i]
        if k >= 0 and not (d > 0.0 and math.isfinite(d)):
            blocked[k] = True
    return blocked
